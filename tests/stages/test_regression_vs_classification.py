"""regression_vs_classification stage on toy data; calibration maths against hand-computed values."""

import math

import numpy as np
import pandas as pd
import pytest

from tests.conftest import make_toy_context, make_toy_dataset
from workbench.errors import ConfigError
from workbench.stages.regression_vs_classification import (
    STAGE,
    RegressionVsClassificationParams,
    RegressorSpec,
)
from workbench.stats.calibration import (
    brier_score,
    class_probabilities,
    expected_calibration_error,
    interval_coverage,
    mean_nlpd,
    reliability_table,
)

FAST = dict(
    regressors=[{"kind": "gpr"}, {"kind": "svr", "grid": {"C": [10.0], "epsilon": [1.0, 5.0]}},
                {"kind": "krr", "grid": {"alpha": [0.1], "gamma": [0.5]}}],
    classifiers=[{"name": "svm_rbf", "label": "SVC"}],
    gpr_restarts=0, gpr_path="fast", gpr_subsample=40, tune_subsample=60, ablation_max_train=None,
)


# ----------------------------------------------------------------- calibration maths, by hand


def test_interval_coverage_hand_computed():
    y = np.array([0.0, 1.0, 2.5, -1.9, 0.5])
    mu = np.zeros(5)
    sd = np.ones(5)
    # z(0.68) = 0.99446, z(0.95) = 1.95996: |y| <= z -> [T, F(1.0 > .994), F, F, T] and [T, T, F, T, T]
    assert interval_coverage(y, mu, sd, 0.68) == pytest.approx(2 / 5)
    assert interval_coverage(y, mu, sd, 0.95) == pytest.approx(4 / 5)


def test_nlpd_hand_computed():
    # y=1, mu=0, sigma=2: 0.5*log(2*pi*4) + 1/8 ; y=0, mu=0, sigma=1: 0.5*log(2*pi)
    expected = (0.5 * math.log(8 * math.pi) + 0.125 + 0.5 * math.log(2 * math.pi)) / 2
    assert mean_nlpd(np.array([1.0, 0.0]), np.zeros(2), np.array([2.0, 1.0])) == pytest.approx(expected)


def test_class_probabilities_hand_computed():
    p = class_probabilities(np.array([30.0, 45.0]), np.array([10.0, 15.0]), (30.0, 60.0))
    # mu on the lower edge: P(low) = Phi(0) = .5; P(moderate) = Phi(3) - Phi(0); P(high) = 1 - Phi(3)
    np.testing.assert_allclose(p[0], [0.5, 0.998650102 - 0.5, 1 - 0.998650102], atol=1e-8)
    # mu mid-class, sigma 15: P(low) = Phi(-1) = .158655, P(high) = 1 - Phi(1)
    np.testing.assert_allclose(p[1], [0.158655254, 1 - 2 * 0.158655254, 0.158655254], atol=1e-8)
    np.testing.assert_allclose(p.sum(axis=1), 1.0)


def test_class_probabilities_zero_sigma_is_the_discretised_class():
    p = class_probabilities(np.array([29.9, 30.0, 60.0]), np.zeros(3), (30.0, 60.0))
    np.testing.assert_array_equal(p, [[1, 0, 0], [0, 1, 0], [0, 0, 1]])


def test_reliability_table_hand_computed():
    prob = np.array([[0.05, 0.95], [0.15, 0.85], [0.95, 0.05], [0.9, 0.1]])
    observed = np.array([1, 0, 0, 1])
    tab = reliability_table(prob, observed, ("a", "b"), 2)
    a = tab[tab["class"] == "a"].set_index("bin")
    assert a.loc[0, "count"] == 2 and a.loc[0, "mean_predicted"] == pytest.approx(0.10)
    assert a.loc[0, "observed_frequency"] == pytest.approx(0.5)  # row 1 is class a
    assert a.loc[1, "mean_predicted"] == pytest.approx(0.925) and a.loc[1, "observed_frequency"] == pytest.approx(0.5)
    # ECE = sum(count * |obs - pred|) / sum(count), over 4 bins of 2 rows each
    b = tab[tab["class"] == "b"].set_index("bin")
    gaps = [abs(0.5 - 0.1), abs(0.5 - 0.925), abs(b.loc[0, "observed_frequency"] - 0.075), abs(0.5 - 0.9)]
    assert expected_calibration_error(tab) == pytest.approx(np.mean(gaps))


def test_brier_score_hand_computed():
    # row 0: (0.7-1)^2 + 0.2^2 + 0.1^2 = 0.14; row 1: 0.5^2 + (0.5-1)^2 + 0 = 0.5 -> mean 0.32
    prob = np.array([[0.7, 0.2, 0.1], [0.5, 0.5, 0.0]])
    assert brier_score(prob, np.array([0, 1])) == pytest.approx(0.32)


# ----------------------------------------------------------------- the stage


@pytest.fixture(scope="module")
def result(tmp_path_factory):
    ctx = make_toy_context(protocol="holdout", n_splits=3, n_repeats=1, workdir=tmp_path_factory.mktemp("w"))
    return ctx, STAGE(ctx, RegressionVsClassificationParams(**FAST, runs_splits=3))


def test_three_protocols_same_models(result):
    ctx, res = result
    assert list(res.protocols) == ["holdout", "repeated_cv", "leave_runs_out"]
    assert res.protocols["holdout"].source == "study splits"
    assert res.protocols["repeated_cv"].source == "study splits"
    assert res.protocols["leave_runs_out"].source.startswith("in-stage")
    assert res.protocols["holdout"].n_folds == 1 and res.protocols["leave_runs_out"].n_folds == 3
    for pr in res.protocols.values():
        assert list(pr.models) == ["ZeroR (mean)", "median (baseline)", "GPR", "SVR", "KRR", "SVC"]
        assert pr.table["model"].tolist() == ["ZeroR (mean)", "median (baseline)", "GPR", "SVR", "KRR", "SVC"]
        if len(pr.tests):  # the baselines are in every table, never in the paired tests
            assert not {"ZeroR (mean)", "median (baseline)"} & (set(pr.tests["model_a"]) | set(pr.tests["model_b"]))


def test_holdout_uses_study_test_rows_and_metrics_recompute(result):
    ctx, res = result
    ds = ctx.dataset
    run = res.protocols["holdout"].models["GPR"]
    test = ctx.splits.test
    assert np.isfinite(run.value[0, test]).all()
    assert np.isnan(np.delete(run.value[0], test)).all()
    pred = run.value[0, test].astype(float)
    mae = np.mean(np.abs(pred - ds.y_continuous[test]))
    assert run.metrics["mae"][0] == pytest.approx(mae, rel=1e-5)
    truth = np.digitize(ds.y_continuous[test], [30, 60])
    assert run.confusion.sum() == len(test)
    assert np.trace(run.confusion) / len(test) == pytest.approx(run.metrics["accuracy"][0])
    assert run.metrics["accuracy"][0] == pytest.approx(np.mean(truth == np.digitize(pred, [30, 60])), abs=1e-6)
    row = res.protocols["holdout"].table.set_index("model").loc["GPR"]
    assert row["mae_mean"] == pytest.approx(run.mean("mae"))


def test_classifier_confusion_matches_oof(result):
    ctx, res = result
    run = res.protocols["repeated_cv"].models["SVC"]
    assert run.kind == "classifier" and run.value is None
    assert run.confusion.sum() == sum(len(f.test) for f in ctx.splits.folds)
    assert np.trace(run.confusion) / run.confusion.sum() == pytest.approx(
        np.average(run.metrics["accuracy"], weights=[len(f.test) for f in ctx.splits.folds]))


def test_paired_tests_within_protocol(result):
    _, res = result
    cv = res.protocols["repeated_cv"]
    assert cv.test_kind == "corrected resampled t-test"
    assert len(cv.tests) == 2 * 6  # accuracy and kappa, 4 models -> 6 pairs each
    assert res.protocols["holdout"].test_kind.startswith("McNemar") and len(res.protocols["holdout"].tests) == 6


def test_gpr_uncertainty_and_paths(result):
    _, res = result
    cal = res.protocols["holdout"].calibration
    assert cal.coverage["level"].tolist() == [0.68, 0.95]
    assert 0 <= cal.coverage["empirical"].min() <= cal.coverage["empirical"].max() <= 1
    assert np.isfinite(cal.nlpd) and cal.n == res.protocols["holdout"].models["GPR"].confusion.sum()
    assert set(res.gpr_fits["path"]) == {"fast"}  # threshold 50 < training rows
    # default method: the 40-row start is refined on every training row (block composite likelihood)
    assert set(res.gpr_fits["hyperparameter_method"]) == {"local_blocks"}
    assert (res.gpr_fits["n_hyperparameter"] == res.gpr_fits["n_train"]).all()
    assert (res.gpr_fits["n_blocks"] >= 1).all()
    assert set(res.gpr_fits["factor"]) <= {"float32", "float64"}  # the posterior factor's precision is reported
    assert set(res.series["protocol"]) == {"holdout", "leave_runs_out"}
    assert not res.tuning.empty and set(res.tuning["model"]) == {"SVR", "KRR"}


def test_ablation_every_subset_for_every_regressor(result):
    _, res = result
    ab = res.ablation
    assert len(ab) == 3 * 7  # 3 features -> 7 non-empty subsets
    assert ab.groupby("regressor").size().to_dict() == {"GPR": 7, "KRR": 7, "SVR": 7}
    assert ab["is_full"].sum() == 3


def test_flattery_gap_is_difference_of_protocol_means(result):
    _, res = result
    row = res.flattery.set_index(["model", "metric"]).loc[("SVC", "accuracy")]
    lro = res.protocols["leave_runs_out"].models["SVC"].mean("accuracy")
    assert row["holdout_minus_lro"] == pytest.approx(res.protocols["holdout"].models["SVC"].mean("accuracy") - lro)


def test_deterministic(tmp_path):
    params = RegressionVsClassificationParams(**{**FAST, "protocols": ["holdout"], "ablation": False})
    a = STAGE(make_toy_context(protocol="holdout", n_splits=3, n_repeats=1, workdir=tmp_path), params)
    b = STAGE(make_toy_context(protocol="holdout", n_splits=3, n_repeats=1, workdir=tmp_path), params)
    pd.testing.assert_frame_equal(a.protocols["holdout"].table.drop(columns=["fit_seconds", "predict_seconds"]),
                                  b.protocols["holdout"].table.drop(columns=["fit_seconds", "predict_seconds"]))


def test_regression_table_gets_classes(tmp_path):
    from dataclasses import replace

    ds = make_toy_dataset()
    reg = replace(ds, frame=ds.frame.drop(columns=["slip_class"]), target="slip", task="regression", classes=None,
                  continuous=None, class_edges=None)
    ctx = make_toy_context(reg, protocol="repeated_kfold", n_splits=3, n_repeats=1, workdir=tmp_path)
    res = STAGE(ctx, RegressionVsClassificationParams(**{**FAST, "protocols": ["holdout"], "ablation": False}))
    assert res.labels == ("low", "moderate", "high") and res.edges == (30.0, 60.0)
    assert res.protocols["holdout"].source.startswith("in-stage")


def test_sklearn_regressor_by_path_and_bad_names():
    spec = RegressorSpec(kind="sklearn", estimator="sklearn.linear_model.Ridge")
    assert spec.display == "Ridge"
    with pytest.raises(ValueError, match="inside 'sklearn.'"):
        RegressorSpec(kind="sklearn", estimator="os.system")
    with pytest.raises(ValueError, match="zoo classifier"):
        RegressorSpec(kind="zoo", estimator="j48")
    with pytest.raises(ValueError, match="share the label"):
        RegressionVsClassificationParams(regressors=[{"kind": "gpr"}, {"kind": "gpr"}])


def test_classification_dataset_without_continuous_target_is_a_config_error(tmp_path):
    from dataclasses import replace

    ds = replace(make_toy_dataset(), continuous=None)
    ctx = make_toy_context(ds, workdir=tmp_path)
    with pytest.raises(ConfigError, match="continuous target"):
        STAGE(ctx, RegressionVsClassificationParams(**FAST))


def test_gpr_path_by_estimated_cost_is_reported(tmp_path):
    base = {**FAST, "protocols": ["holdout"], "ablation": False, "regressors": [{"kind": "gpr"}], "classifiers": []}
    ctx = make_toy_context(protocol="holdout", n_splits=3, n_repeats=1, workdir=tmp_path)
    auto = STAGE(ctx, RegressionVsClassificationParams(**{**base, "gpr_path": "auto"}))
    assert set(auto.gpr_fits["path"]) == {"exact"}  # 84 rows: far within the budget
    assert auto.gpr_choice.startswith("exact GPR: est. ") and any(n.startswith("exact GPR") for n in auto.notes)
    tight = STAGE(ctx, RegressionVsClassificationParams(**{**base, "gpr_path": "auto", "gpr_exact_budget": 1e-6}))
    assert set(tight.gpr_fits["path"]) == {"fast"} and "exact GPR would take" in tight.gpr_choice


def test_max_train_rows_caps_every_fit_and_keeps_the_test_rows(tmp_path):
    params = RegressionVsClassificationParams(**{**FAST, "protocols": ["holdout", "leave_runs_out"], "ablation": False,
                                                 "runs_splits": 3, "max_train_rows": 50})
    ctx = make_toy_context(protocol="holdout", n_splits=3, n_repeats=1, workdir=tmp_path)
    res = STAGE(ctx, params)
    assert (res.gpr_fits["n_train"] == 50).all()
    assert res.protocols["holdout"].n_train_mean == 50 and "capped at 50" in res.protocols["holdout"].source
    assert res.protocols["holdout"].models["SVC"].confusion.sum() == len(ctx.splits.test)  # same test rows for all


def test_dropping_a_protocol_leaves_the_others_unchanged(result, tmp_path):
    # The default study runs hold-out and leave-runs-out only: their figures must be those of the
    # three-protocol run (seeds are keyed on protocol, model and fold, not on the protocol list).
    ctx, full = result
    two = STAGE(ctx, RegressionVsClassificationParams(**FAST, runs_splits=3, protocols=["holdout", "leave_runs_out"]))
    assert list(two.protocols) == ["holdout", "leave_runs_out"]
    timings = ["fit_seconds", "predict_seconds"]
    for name in two.protocols:
        pd.testing.assert_frame_equal(two.protocols[name].table.drop(columns=timings),
                                      full.protocols[name].table.drop(columns=timings))
        pd.testing.assert_frame_equal(two.protocols[name].tests, full.protocols[name].tests)
    pd.testing.assert_frame_equal(two.ablation.drop(columns="fit_seconds"), full.ablation.drop(columns="fit_seconds"))
    assert "repeated_cv_minus_lro" not in two.flattery and "holdout_minus_lro" in two.flattery


# ----------------------------------------------------------------- undefined fold metrics (issue #21)

ONE_KRR = {**FAST, "regressors": [{"kind": "krr", "grid": {"alpha": [0.1], "gamma": [0.5]}}], "classifiers": [],
           "protocols": ["leave_runs_out"], "ablation": False, "runs_splits": None}


def test_r2_on_a_constant_target_fold_is_undefined_and_named(tmp_path):
    from dataclasses import replace

    ds = make_toy_dataset()
    frame = ds.frame.copy()
    frame.loc[frame["run"] == 0, "slip"] = 45.0  # run 0: one constant slip, all "moderate"
    frame.loc[frame["run"] == 0, "slip_class"] = "moderate"
    ds = replace(ds, frame=frame)
    res = STAGE(make_toy_context(ds, protocol="holdout", n_splits=3, n_repeats=1, workdir=tmp_path),
                RegressionVsClassificationParams(**ONE_KRR))
    run = res.protocols["leave_runs_out"].models["KRR"]
    r2 = run.metrics["r2"]
    assert len(r2) == 6 and np.isnan(r2).sum() == 1  # one fold per run; only run 0's R^2 is undefined
    assert np.isfinite(run.metrics["mae"]).all() and np.isfinite(run.metrics["accuracy"]).all()
    assert run.mean("r2") == pytest.approx(np.mean(r2[np.isfinite(r2)]))
    row = res.protocols["leave_runs_out"].table.set_index("model").loc["KRR"]
    assert row["r2_mean"] == pytest.approx(run.mean("r2"))
    notes = [n for n in res.notes if n.startswith("R^2 undefined")]
    assert len(notes) == 1  # one per fold, for the baselines and KRR alike
    assert "fold 1 (test run 0)" in notes[0] and "leave_runs_out" in notes[0] and "slip = 45" in notes[0]


class _NaNOnSecondFit:
    """A regressor whose second fit predicts NaN for its first test row (a model that breaks on one fold)."""

    fits = 0

    def fit(self, X, y):
        type(self).fits += 1
        self.broken_, self.mean_ = type(self).fits == 2, float(np.mean(y))
        return self

    def predict(self, X):
        out = np.full(len(X), self.mean_)
        if self.broken_:
            out[0] = np.nan
        return out


def test_nan_prediction_on_one_fold_is_a_user_error_naming_the_fit(tmp_path, monkeypatch):
    from workbench.errors import UserError
    from workbench.stages import _regcls_fit

    real = _regcls_fit.build_regressor
    monkeypatch.setattr(_NaNOnSecondFit, "fits", 0)
    monkeypatch.setattr(_regcls_fit, "build_regressor", lambda spec, settings, d, seed: (
        _NaNOnSecondFit() if spec.display == "broken" else real(spec, settings, d, seed)))
    params = RegressionVsClassificationParams(**{**ONE_KRR, "regressors": [
        {"kind": "sklearn", "estimator": "sklearn.dummy.DummyRegressor", "label": "broken"}]})
    ctx = make_toy_context(protocol="holdout", n_splits=3, n_repeats=1, workdir=tmp_path)  # n_jobs 1: in process
    with pytest.raises(UserError) as err:
        STAGE(ctx, params)
    msg = str(err.value)
    assert "model 'broken'" in msg and "under protocol leave_runs_out" in msg and "fold 2" in msg
    assert "(test run " in msg and "non-finite prediction for 1 of its" in msg and "mae, rmse, r2 and accuracy" in msg


def test_job_cost_orders_the_default_fits_as_measured():
    from workbench.evaluation.regressors import RegressorSettings
    from workbench.stages._regcls_fit import RegJob, job_cost

    def job(kind, n):
        return RegJob(RegressorSpec(kind=kind), RegressorSettings(), np.zeros((1, 1)), np.zeros(1), np.arange(n),
                      np.arange(1), 0, False)

    costs = [job_cost(job(k, 8800)) for k in ("gpr", "krr", "svr")] + [job_cost(job("gpr", 3000))]
    assert costs == sorted(costs, reverse=True)
