"""A non-finite prediction or metric value on one fold fails at once, naming model, repeat, fold, test runs, metric.

Issue #21: before, a NaN from one fold reached an interval or a test and failed there with
"expected finite scores", naming neither the model nor the fold.
"""

from __future__ import annotations

import numpy as np
import pytest
from sklearn.base import BaseEstimator, RegressorMixin

import workbench.evaluation.fold_fit as fold_fit
import workbench.evaluation.fold_scoring as fold_scoring
from tests.conftest import make_toy_dataset
from workbench.config import SplitConfig
from workbench.data.splits import make_splits
from workbench.errors import UserError
from workbench.evaluation import ModelSpec, cross_validate
from workbench.stats.metrics import regression_scores


class _NaNOnRun(RegressorMixin, BaseEstimator):
    """Predicts 20 % slip, except NaN for rows whose first feature is exactly ``marker``."""

    def __init__(self, marker: float = 0.0):
        self.marker = marker

    def fit(self, X, y):
        self.n_features_in_ = X.shape[1]
        return self

    def predict(self, X):
        return np.where(X[:, 0] == self.marker, np.nan, 20.0)


def _grouped():
    ds = make_toy_dataset(n_per_class=20, n_runs=4)
    splits = make_splits(SplitConfig(protocol="group_kfold", n_splits=4, n_repeats=1, group="run"), ds.y, seed=0,
                         groups=ds.groups)
    return ds, splits


def test_a_nan_prediction_on_one_fold_names_model_repeat_fold_and_test_runs(monkeypatch):
    ds, splits = _grouped()
    fold = 2
    row = int(splits.folds[fold].test[0])
    run = ds.groups[row]
    marker = float(ds.frame["f1"].iloc[row])
    monkeypatch.setattr(fold_fit, "build_model", lambda spec, **kw: _NaNOnRun(marker))
    with pytest.raises(UserError) as err:
        cross_validate(ModelSpec(name="tree_regressor"), ds, splits, seed=0)
    msg = str(err.value)
    assert f"model 'tree_regressor', repeat 1, fold {fold + 1} (test run {run})" in msg
    assert f"predicted nan for test row {row}" in msg


def test_a_nan_metric_on_one_fold_names_the_metric_and_the_fold(monkeypatch):
    ds, splits = _grouped()
    calls = []

    def nan_r2_on_the_second_fold(y_true, y_pred):
        calls.append(1)
        scores = regression_scores(y_true, y_pred)
        return {**scores, "r2": float("nan")} if len(calls) == 2 else scores

    monkeypatch.setattr(fold_scoring, "regression_scores", nan_r2_on_the_second_fold)
    with pytest.raises(UserError, match=r"model 'tree_regressor', repeat 1, fold 2 \(test run \d\): metric 'r2' is nan"):
        cross_validate(ModelSpec(name="tree_regressor"), ds, splits, seed=0)


def test_finite_folds_still_score():
    ds, splits = _grouped()
    res = cross_validate(ModelSpec(name="tree_regressor"), ds, splits, seed=0)
    assert all(np.isfinite(v).all() for v in res.metrics.values())
