"""Baselines report section: the tables carry the result's numbers, the figure its means and stds."""

from __future__ import annotations

import numpy as np
import pytest

from tests.conftest import make_toy_context
from workbench.report.model import Figure, ReportContext, Table, Text
from workbench.report.sections.baselines import info
from workbench.stages.baselines import STAGE, BaselinesParams


@pytest.fixture(scope="module")
def section(tmp_path_factory):
    ctx = make_toy_context(workdir=tmp_path_factory.mktemp("b"))
    result = STAGE(ctx, BaselinesParams(models=["zero_r", "one_r", "j48"]))
    rc = ReportContext(config=ctx.config, dataset=ctx.dataset, splits=ctx.splits, manifest={},
                       results={"baselines": result})
    return result, info(result, rc)


def _block(sec, cls, title_part):
    return next(b for b in sec.blocks if isinstance(b, cls) and title_part in b.title)


def test_table_one_numbers_equal_fold_means_and_stds(section):
    result, sec = section
    frame = _block(sec, Table, "Table I").frame.set_index("model")
    assert list(frame.index) == ["zero_r", "one_r", "j48"]
    for label, fs in result.scores.items():
        kappa, acc = fs.metrics["kappa"], fs.metrics["accuracy"]
        assert frame.loc[label, "kappa_mean"] == pytest.approx(kappa.mean())
        assert frame.loc[label, "kappa_std"] == pytest.approx(kappa.std(ddof=1))
        assert frame.loc[label, "pct_correct_mean"] == pytest.approx(100 * acc.mean())
        assert frame.loc[label, "pct_correct_std"] == pytest.approx(100 * acc.std(ddof=1))
        assert frame.loc[label, "kappa"] == f"{kappa.mean():.4f} ± {kappa.std(ddof=1):.4f}"
    assert frame.loc["zero_r", "beats ZeroR"] == "baseline"


def test_bar_chart_has_kappa_and_accuracy_with_error_bars(section):
    result, sec = section
    fig = _block(sec, Figure, "Kappa and accuracy").figure
    kappa = next(t for t in fig.data if t.name == "kappa")
    acc = next(t for t in fig.data if t.name == "accuracy")
    np.testing.assert_allclose(kappa.y, [fs.mean("kappa") for fs in result.scores.values()])
    np.testing.assert_allclose(acc.error_y.array, [fs.std("accuracy") for fs in result.scores.values()])


def test_verdict_pvalues_rule_and_times(section):
    result, sec = section
    verdict = next(b for b in sec.blocks if isinstance(b, Text) and b.kind == "verdict")
    assert ("Learnable" in verdict.text) == bool(result.learnable)
    tests = _block(sec, Table, "against zero_r").frame
    np.testing.assert_allclose(tests["p_adjusted"], result.tests["p_adjusted"])
    rule = next(b for b in sec.blocks if isinstance(b, Text) and "OneR rule" in b.text)
    assert result.one_r.feature in rule.text and "-> low" in rule.text
    assert "0.3493956331103909" not in rule.text  # thresholds rounded, not 16 digits
    times = _block(sec, Table, "times").frame.set_index("model")
    assert times.loc["j48", "fit_s_total"] == pytest.approx(result.scores["j48"].fit_seconds.sum())
    assert sec.id == "baselines" and sec.summary
