"""The baselines stage: ZeroR by hand, scores equal direct cross_validate calls, the learnability verdict."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from tests.conftest import make_toy_context, make_toy_dataset
from workbench.data.dataset import Dataset
from workbench.engine.fingerprint import hash_frame
from workbench.errors import ConfigError
from workbench.evaluation import ModelSpec, cross_validate
from workbench.stages.baselines import STAGE, BaselinesParams
from workbench.study import parse_study


def _separable_dataset(n_per_class: int = 30, seed: int = 0) -> Dataset:
    """Three classes far apart on f1: any sensible learner beats the majority class."""
    rng = np.random.default_rng(seed)
    # Unequal class sizes so the majority class is unique: 40 / 30 / 20.
    sizes = {"low": n_per_class + 10, "moderate": n_per_class, "high": n_per_class - 10}
    parts = [pd.DataFrame({"f1": rng.normal(10 * k, 0.3, n), "f2": rng.normal(0, 1, n), "slip_class": name})
             for k, (name, n) in enumerate(sizes.items())]
    frame = pd.concat(parts).sample(frac=1.0, random_state=seed).reset_index(drop=True)
    return Dataset(frame=frame, features=("f1", "f2"), target="slip_class", task="classification",
                   fingerprint=hash_frame(frame), source="toy-separable", classes=("low", "moderate", "high"))


def test_zero_r_accuracy_is_the_majority_share_of_each_test_fold(tmp_path):
    ctx = make_toy_context(_separable_dataset(), workdir=tmp_path)
    res = STAGE(ctx, BaselinesParams(models=["zero_r", "j48"], repeats=None))
    y = ctx.dataset.y
    expected = []
    for fold in ctx.splits.folds:
        # ZeroR predicts the training fold's majority class; share of that class in the test fold.
        values, counts = np.unique(y[fold.train], return_counts=True)
        majority = values[np.argmax(counts)]
        expected.append(np.mean(y[fold.test] == majority))
    np.testing.assert_allclose(res.scores["zero_r"].metrics["accuracy"], expected)
    np.testing.assert_allclose(res.scores["zero_r"].metrics["kappa"], 0.0)


def test_every_models_scores_equal_direct_cross_validate_calls(tmp_path):
    ctx = make_toy_context(workdir=tmp_path)
    models = ["zero_r", "one_r", "j48", {"name": "j48", "label": "j48 leaf 5", "params": {"min_samples_leaf": 5}}]
    res = STAGE(ctx, BaselinesParams(models=models, features=("f1", "f2"), repeats=None))
    assert list(res.scores) == ["zero_r", "one_r", "j48", "j48 leaf 5"]
    for spec in models:
        direct = cross_validate(ModelSpec.coerce(spec), ctx.dataset, ctx.splits, seed=ctx.seed, features=("f1", "f2"))
        got = res.scores[direct.label]
        for metric, values in direct.metrics.items():
            np.testing.assert_array_equal(got.metrics[metric], values, err_msg=f"{direct.label} {metric}")
        np.testing.assert_array_equal(got.oof, direct.oof)
    row = res.table.set_index("model").loc["j48"]
    assert row["kappa_mean"] == pytest.approx(np.mean(res.scores["j48"].metrics["kappa"]))
    assert row["accuracy_pct_std"] == pytest.approx(100 * np.std(res.scores["j48"].metrics["accuracy"], ddof=1))


def test_learnable_on_separable_data(tmp_path):
    ctx = make_toy_context(_separable_dataset(), workdir=tmp_path, n_splits=5, n_repeats=2)
    res = STAGE(ctx, BaselinesParams(models=["zero_r", "one_r", "j48", "naive_bayes"]))
    assert res.learnable is True
    assert res.verdicts == {"one_r": True, "j48": True, "naive_bayes": True}
    tests = res.tests.set_index(["model", "metric"])
    # Holm over the 3 models of one metric: adjusted p >= raw p, and the test is the corrected t-test.
    assert (tests["p_adjusted"] >= tests["p"] - 1e-15).all()
    assert set(tests.index.get_level_values("metric")) == {"accuracy", "kappa"}
    assert res.one_r.feature == "f1"
    assert res.one_r.rule.startswith("f1:")
    assert res.test_train_ratio == pytest.approx(ctx.splits.test_train_ratio)


def test_not_learnable_when_a_model_equals_zero_r(tmp_path):
    ctx = make_toy_context(_separable_dataset(), workdir=tmp_path)
    copy = {"name": "zero_r", "label": "majority again"}
    res = STAGE(ctx, BaselinesParams(models=["zero_r", "j48", copy]))
    assert res.verdicts["j48"] is True
    assert res.verdicts["majority again"] is False
    assert res.learnable is False
    row = res.tests.set_index(["model", "metric"]).loc[("majority again", "accuracy")]
    # Identical per-fold scores: every difference is zero, so p = 1 (Weka's convention).
    assert row["mean_diff"] == 0.0 and row["p"] == 1.0


def test_zero_r_is_added_when_missing(tmp_path):
    ctx = make_toy_context(workdir=tmp_path)
    res = STAGE(ctx, BaselinesParams(models=["j48"]))
    assert res.baseline_added and res.baseline == "zero_r"
    assert list(res.scores) == ["zero_r", "j48"]


def test_default_lineup_is_paper_001():
    names = [m.name for m in BaselinesParams().models]
    assert names == ["zero_r", "one_r", "mlp", "j48", "random_forest", "svm"]


def test_bad_params_give_config_errors(tmp_path):
    registry = {"baselines": STAGE}
    base = {"name": "t", "data": {"source": "table", "path": "x.csv", "target": "y"}}
    with pytest.raises(ConfigError, match=r"stages\.baselines\.models.*unknown model 'j84'"):
        parse_study({**base, "stages": {"baselines": {"models": ["j84"]}}}, "t.yaml", registry)
    with pytest.raises(ConfigError, match=r"stages\.baselines\.metrics.*did you mean 'kappa'"):
        parse_study({**base, "stages": {"baselines": {"metrics": ["kapa"]}}}, "t.yaml", registry)
    ctx = make_toy_context(workdir=tmp_path)
    with pytest.raises(ConfigError, match=r"stages\.baselines\.features.*'f3'.*did you mean 'f2'"):
        STAGE(ctx, BaselinesParams(models=["zero_r"], features=("f3",)))


def _regression_context(tmp_path):
    ds = make_toy_dataset()
    reg = Dataset(frame=ds.frame, features=ds.features, target="slip", task="regression",
                  fingerprint=ds.fingerprint, source="toy-regression")
    ctx = make_toy_context(ds, workdir=tmp_path)
    return type(ctx)(config=ctx.config, dataset=reg, splits=ctx.splits, seed=0, workdir=tmp_path)


def test_regression_study_scores_the_mean_and_median_baselines(tmp_path):
    ctx = _regression_context(tmp_path)
    res = STAGE(ctx, BaselinesParams())
    assert list(res.scores)[:2] == ["zero_r_regressor", "median_regressor"]
    assert res.baseline == "zero_r_regressor" and res.one_r is None
    assert {"rmse_mean", "mae_mean", "r2_mean"} <= set(res.table.columns)
    # ZeroR for a numeric class predicts the training fold's mean: check its MAE on every fold by hand.
    y = ctx.dataset.frame["slip"].to_numpy()
    expected = [np.mean(np.abs(y[f.test] - y[f.train].mean())) for i, f in enumerate(ctx.splits.folds)
                if i in res.scores["zero_r_regressor"].fold_ids]
    np.testing.assert_allclose(res.scores["zero_r_regressor"].metrics["mae"], expected)
    med = [np.mean(np.abs(y[f.test] - np.median(y[f.train]))) for i, f in enumerate(ctx.splits.folds)
           if i in res.scores["median_regressor"].fold_ids]
    np.testing.assert_allclose(res.scores["median_regressor"].metrics["mae"], med)
    assert set(res.tests["metric"]) == {"rmse", "mae"}


def test_regression_study_refuses_a_classifier_with_a_clear_error(tmp_path):
    with pytest.raises(ConfigError, match="j48 is a classifier; this is a regression study"):
        STAGE(_regression_context(tmp_path), BaselinesParams(models=["j48"]))


def test_default_scores_the_first_repetition_only(tmp_path):
    ctx = make_toy_context(workdir=tmp_path)  # 3 folds x 2 repetitions
    res = STAGE(ctx, BaselinesParams(models=["zero_r", "j48"]))
    first = tuple(i for i, f in enumerate(ctx.splits.folds) if f.repeat == 0)
    direct = cross_validate("j48", ctx.dataset, ctx.splits, seed=ctx.seed, folds=first)
    assert res.scores["j48"].fold_ids == first == (0, 1, 2)
    np.testing.assert_array_equal(res.scores["j48"].metrics["accuracy"], direct.metrics["accuracy"])


def test_an_undefined_score_skips_its_test_and_names_model_metric_and_fold(tmp_path):
    from workbench.stages.baselines import _tests

    ctx = make_toy_context(workdir=tmp_path)
    res = STAGE(ctx, BaselinesParams(models=["zero_r", "j48"], repeats=None))
    scores = dict(res.scores)
    broken = scores["j48"].metrics["kappa"].copy()
    broken[4] = np.nan
    scores["j48"] = type(scores["j48"])(**{**scores["j48"].__dict__, "metrics": {**scores["j48"].metrics,
                                                                                  "kappa": broken}})
    tests = _tests(scores, "zero_r", ("accuracy", "kappa"), 0.5, 0.05, "holm", splits=ctx.splits,
                   groups=ctx.dataset.groups)
    row = tests.set_index("metric").loc["kappa"]
    assert np.isnan(row["p"]) and not row["significant"]
    fold = ctx.splits.folds[4]
    assert row["undefined"].startswith(f"j48: kappa is not finite on 1 fold(s), first repeat {fold.repeat + 1}, "
                                       f"fold {fold.fold + 1} (runs ")
    assert np.isfinite(tests.set_index("metric").loc["accuracy", "p"])
