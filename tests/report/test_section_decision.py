"""Decision section: verdict names the chosen model; test metrics and confusion equal the result."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np

from tests.conftest import make_toy_context
from workbench.evaluation import cross_validate
from workbench.report.model import ReportContext, Table, Text
from workbench.report.sections.decision import info
from workbench.stages.decision import STAGE, DecisionParams
from workbench.stages.significance import STAGE as SIGNIFICANCE
from workbench.stages.significance import SignificanceParams


def _run(ctx):
    up = SimpleNamespace(scores={m: cross_validate(m, ctx.dataset, ctx.splits, seed=0) for m in ("zero_r", "j48")})
    sig = SIGNIFICANCE(ctx, SignificanceParams(), baselines=up)
    res = STAGE(ctx, DecisionParams(), significance=sig)
    return res, info(res, ReportContext(ctx.config, ctx.dataset, ctx.splits, {}, {}))


def test_verdict_and_test_tables(tmp_path):
    res, sec = _run(make_toy_context(protocol="holdout", workdir=tmp_path))
    verdict = [b for b in sec.blocks if isinstance(b, Text) and b.kind == "verdict"]
    assert verdict and res.chosen in verdict[0].text
    tables = {b.title: b.frame for b in sec.blocks if isinstance(b, Table)}
    metrics = tables["Test-set metrics"].set_index("metric")
    for k, v in res.test_metrics.items():
        assert metrics.loc[k, "test"] == v
    cm = tables["Test confusion matrix (counts)"].set_index("true")
    assert np.array_equal(cm.to_numpy(), res.test_confusion.to_numpy())
    assert str(round(res.test_metrics["accuracy"], 3)) in sec.summary


def test_no_test_set_warns(tmp_path):
    res, sec = _run(make_toy_context(workdir=tmp_path))
    assert any(isinstance(b, Text) and b.kind == "warning" for b in sec.blocks)
    cv = next(b.frame for b in sec.blocks if isinstance(b, Table) and b.title == "Cross-validated metrics")
    assert cv.set_index("metric").loc["accuracy", "cv_mean"] == res.cv_summary["accuracy_mean"]
