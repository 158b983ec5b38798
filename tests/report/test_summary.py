"""The answer summary: built from a run's results, first in the report, in summary.json and the index."""

from __future__ import annotations

import json

import numpy as np
import pytest

from tests.conftest import make_toy_dataset
from tests.stages.test_nested_estimate import SMALL, _config
from workbench.report.build import build_study_report
from workbench.report.summary import (
    INDEX_COLUMNS,
    _worst_cell,
    index_columns,
    run_summary,
    summary_lines,
    summary_text,
)
from workbench.study import run_study

SCHEMA = {"model", "params", "features", "headline", "optimistic", "zero_r", "published", "warnings"}


@pytest.fixture(scope="module")
def toy_run(tmp_path_factory):
    wd = tmp_path_factory.mktemp("wd")
    ds = make_toy_dataset(n_per_class=40, n_runs=6)
    cfg = _config(SMALL, name="summary_toy")
    return cfg, ds, wd, run_study(cfg, dataset=ds, workdir=wd)


@pytest.mark.slow
def test_run_summary_headlines_the_nested_figure(toy_run):
    cfg, ds, wd, out = toy_run
    s = run_summary(out)
    assert SCHEMA <= set(s)
    ne, dec = out.results["nested_estimate"], out.results["decision"]
    est = ne.estimates["accuracy"]
    assert s["model"] == dec.chosen and s["features"] == list(dec.features)
    assert s["headline"]["value"] == pytest.approx(est.estimate)
    assert s["headline"]["ci"] == pytest.approx([est.low, est.high])
    assert s["headline"]["protocol"].startswith("nested: 3 outer folds with whole 'run' groups out")
    assert s["optimistic"]["value"] == pytest.approx(dec.fold_scores.mean("accuracy"))
    assert s["gap"] == pytest.approx(s["optimistic"]["value"] - s["headline"]["value"])
    assert s["zero_r"]["metric"] == "accuracy" and s["published"] is None
    assert s["params"]  # the fitted estimator's full parameters
    kinds = {w["kind"] for w in s["warnings"]}
    assert "row_level_folds" in kinds and "low_power" in kinds  # row-level 3 x 1 folds on data with runs
    text = summary_text(s)
    assert dec.chosen in text and "Honest figure" in text and "Reproduce" in text
    json.dumps(s)  # JSON-able


@pytest.mark.slow
def test_report_opens_with_the_answer_and_writes_summary_json(toy_run, tmp_path):
    cfg, ds, wd, _ = toy_run
    report = build_study_report(cfg, tmp_path / "reports", wd, strict=True)
    assert report.sections[0].id == "summary" and report.sections[1].id == "overview"
    ids = [s.id for s in report.sections]
    assert "nested_estimate" in ids
    data = json.loads((tmp_path / "reports" / "summary_toy" / "summary.json").read_text())
    assert SCHEMA <= set(data) and data["study"] == "summary_toy" and data["path"] == "index.html"
    assert set(data["headline"]) >= {"metric", "value", "ci", "protocol"}
    assert set(data["optimistic"]) >= {"metric", "value", "protocol"}
    index = (tmp_path / "reports" / "index.html").read_text()
    for col in INDEX_COLUMNS:
        assert f">{col}</th>" in index
    assert index_columns(data)[0] == data["model"]


def test_worst_confusion_cell_hand_computed():
    cm = np.array([[8, 2, 0], [5, 10, 1], [0, 3, 7]])
    cell = _worst_cell(cm, ("low", "moderate", "high"))
    assert cell == {"kind": "confusion", "true": "moderate", "predicted": "low", "count": 5,
                    "share_of_true": pytest.approx(5 / 16)}
    assert _worst_cell(np.eye(3), ("a", "b", "c")) is None


def test_a_study_without_an_honest_estimate_has_no_honest_figure_and_says_so(tmp_path):
    """decision without nested_estimate or test set: the fold mean that chose the model is not headlined as honest."""
    ds = make_toy_dataset(n_per_class=30, n_runs=6)
    stages = {"baselines": {"models": ["zero_r", "naive_bayes"]}, "significance": {"mcnemar": False}, "decision": {}}
    out = run_study(_config(stages, name="no_nested_toy"), dataset=ds, workdir=tmp_path)
    s = run_summary(out)
    dec = out.results["decision"]
    assert s["headline"] is None and s["gap"] is None
    assert s["optimistic"]["value"] == pytest.approx(dec.fold_scores.mean("accuracy"))
    first = s["warnings"][0]
    assert first["kind"] == "no_honest_figure" and "nested_estimate" in first["message"]
    assert f"{s['optimistic']['value']:.3f}" in first["message"]
    honest = dict(summary_lines(s))
    assert honest["Honest figure"].startswith("- (not estimated")
    assert index_columns(s)[1] == "-"
    json.dumps(s)


def test_an_interval_reaching_past_the_metric_range_is_cut_and_says_so():
    """Rover: MAE 3.473 with a corrected-CV interval -1.243 .. 8.189 (few repetitions): an MAE is never below 0."""
    from workbench.report.summary import _figure

    fig = _figure("mae", 3.473, "path-level", (-1.243, 8.189))
    assert fig["ci"] == [0.0, 8.189] and fig["value"] == 3.473
    assert "lower end is cut at the range of mae (0 to inf)" in fig["protocol"]
    acc = _figure("accuracy", 0.97, "nested", (0.93, 1.01))
    assert acc["ci"] == [0.93, 1.0] and "upper end is cut" in acc["protocol"]
    inside = _figure("kappa", 0.5, "nested", (0.2, 0.8))
    assert inside == {"metric": "kappa", "value": 0.5, "protocol": "nested", "ci": [0.2, 0.8]}
