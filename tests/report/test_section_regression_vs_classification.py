"""Section of regression_vs_classification: the numbers in its tables equal the stage result."""

import numpy as np
import plotly.graph_objects as go
import pytest

from tests.conftest import make_toy_context
from workbench.report.model import Figure, ReportContext, Table, Text
from workbench.report.sections.regression_vs_classification import ablation_pivot, info, leaderboard
from workbench.stages.regression_vs_classification import STAGE, RegressionVsClassificationParams

PARAMS = dict(
    regressors=[{"kind": "gpr"}, {"kind": "krr", "grid": {"alpha": [0.1], "gamma": [0.5]}}],
    classifiers=[{"name": "svm_rbf", "label": "SVC"}],
    gpr_restarts=0, gpr_path="fast", gpr_subsample=40, tune_subsample=60, runs_splits=3,
    ablation_max_train=None, torque_features=["f1"],
)


@pytest.fixture(scope="module")
def section(tmp_path_factory):
    ctx = make_toy_context(protocol="holdout", n_splits=3, n_repeats=1, workdir=tmp_path_factory.mktemp("w"))
    res = STAGE(ctx, RegressionVsClassificationParams(**PARAMS))
    rc = ReportContext(config=ctx.config, dataset=ctx.dataset, splits=ctx.splits, manifest={}, results={})
    return res, info(res, rc)


def _table(sec, start):
    return next(b for b in sec.blocks if isinstance(b, Table) and b.title.startswith(start))


def test_leaderboard_numbers_equal_result(section):
    res, sec = section
    t = _table(sec, "Regressors and classifiers").frame
    assert len(t) == 3 * 5  # 3 protocols x (ZeroR, median, 2 regressors, 1 classifier)
    zero = t[(t["protocol"] == "holdout") & (t["model"] == "ZeroR (mean)")].iloc[0]
    assert zero["mae_mean"] == pytest.approx(res.protocols["holdout"].models["ZeroR (mean)"].mean("mae"))
    row = t[(t["protocol"] == "leave_runs_out") & (t["model"] == "GPR")].iloc[0]
    run = res.protocols["leave_runs_out"].models["GPR"]
    assert row["mae_mean"] == pytest.approx(run.mean("mae"))
    assert row["kappa_mean"] == pytest.approx(run.mean("kappa"))
    assert row["fit_seconds"] == pytest.approx(np.mean(run.fit_seconds))
    svc = t[(t["protocol"] == "holdout") & (t["model"] == "SVC")].iloc[0]
    assert np.isnan(svc["mae_mean"]) and svc["accuracy_mean"] == pytest.approx(
        res.protocols["holdout"].models["SVC"].mean("accuracy"))
    assert leaderboard(res).shape == t.shape


def test_ablation_pivot_ratio(section):
    res, sec = section
    piv = _table(sec, "Feature ablation: MAE with all").frame.set_index("regressor")
    ab = res.ablation[res.ablation["regressor"] == "GPR"]
    full = ab.loc[ab["is_full"], "mae"].iloc[0]
    torque = ab.loc[ab["subset"] == "f1", "mae"].iloc[0]
    assert piv.loc["GPR", "mae_all_features"] == pytest.approx(full)
    assert piv.loc["GPR", "torque_only_over_all"] == pytest.approx(torque / full)
    assert ablation_pivot(res).shape[0] == 2


def test_calibration_table_and_figures(section):
    res, sec = section
    cal = _table(sec, "GPR calibration").frame.set_index("protocol")
    c = res.protocols["holdout"].calibration
    assert cal.loc["holdout", "coverage_95"] == pytest.approx(c.coverage.set_index("level").loc[0.95, "empirical"])
    assert cal.loc["holdout", "nlpd"] == pytest.approx(c.nlpd)
    figs = [b for b in sec.blocks if isinstance(b, Figure)]
    assert all(isinstance(f.figure, go.Figure) for f in figs)
    titles = " | ".join(f.title for f in figs)
    for part in ("Confusion matrices", "Fig. 7d", "Reliability", "Fig. 5b"):
        assert part in titles
    cm_fig = next(f.figure for f in figs if f.title.startswith("Confusion"))
    gpr_counts = np.asarray(cm_fig.data[0].z)
    np.testing.assert_array_equal(gpr_counts, res.protocols["holdout"].models["GPR"].confusion)


def test_verdict_states_flattery(section):
    _, sec = section
    verdict = next(b for b in sec.blocks if isinstance(b, Text) and b.kind == "verdict")
    assert "leave-runs-out" in verdict.text and "points" in verdict.text


def test_flattery_verdict_without_repeated_cv_has_no_nan(tmp_path):
    # The default study runs hold-out and leave-runs-out only: the verdict names no repeated-CV gap.
    ctx = make_toy_context(protocol="holdout", n_splits=3, n_repeats=1, workdir=tmp_path)
    params = {**PARAMS, "regressors": [{"kind": "gpr"}], "ablation": False, "protocols": ["holdout", "leave_runs_out"]}
    res = STAGE(ctx, RegressionVsClassificationParams(**params))
    rc = ReportContext(config=ctx.config, dataset=ctx.dataset, splits=ctx.splits, manifest={}, results={})
    verdict = next(b.text for b in info(res, rc).blocks if isinstance(b, Text) and "flatter" in b.text)
    assert "nan" not in verdict and "repeated CV" not in verdict and "points against leave-runs-out" in verdict
