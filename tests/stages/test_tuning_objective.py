"""The tuning search objective: issue #21's rule for undefined inner-fold scores."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import optuna
import pytest

from tests.conftest import make_toy_context
from workbench.errors import UserError
from workbench.stages.tuning import SearchFamily, run_search
from workbench.stages.tuning import objective as objective_module
from workbench.stages.tuning.objective import inner_score
from workbench.stats.metrics import UNDEFINED_KAPPA

SPACE = {"min_samples_leaf": {"type": "int", "low": 1, "high": 20, "log": True}}


def _ctx(tmp_path):
    ctx = make_toy_context(workdir=tmp_path)
    optuna_cfg = ctx.config.optuna.model_copy(update={"storage": f"sqlite:///{tmp_path / 'db.sqlite3'}"})
    return replace(ctx, config=ctx.config.model_copy(update={"optuna": optuna_cfg}))


def test_kappa_on_a_one_class_inner_fold_is_carried_as_the_undefined_value():
    # Hand-computed: every true and predicted label is "a": p_o = p_e = 1, kappa = 0/0, undefined.
    labels = ("a", "b")
    y = np.array(["a", "a", "a"], dtype=object)
    assert inner_score(y.copy(), y, None, labels, None, "kappa") == UNDEFINED_KAPPA
    # and a defined case: 2 of 3 right with one "b" missed -> accuracy 2/3
    assert inner_score(np.array(["a", "a", "a"], dtype=object), np.array(["a", "a", "b"], dtype=object), None,
                       labels, None, "accuracy") == pytest.approx(2 / 3)


def test_a_non_finite_inner_score_stops_the_search_naming_model_trial_fold_runs_and_metric(tmp_path, monkeypatch):
    ctx = _ctx(tmp_path)
    monkeypatch.setattr(objective_module, "inner_score", lambda *a, **k: float("nan"))
    with pytest.raises(UserError) as err:
        run_search(ctx, "j48", SearchFamily(model="j48", space=SPACE, n_trials=3), tuple(ctx.dataset.features),
                   objective="balanced_accuracy", inner_folds=3, pruning=False, evaluate_best=False)
    text = str(err.value)
    assert "stages.tuning.search.j48" in text and "model 'j48'" in text and "min_samples_leaf" in text
    assert "trial 0" in text and "inner fold 1 of 3" in text and "'balanced_accuracy'" in text and "nan" in text
    if ctx.dataset.groups is not None:
        assert "test run" in text or f"test {ctx.dataset.group}" in text


def test_a_non_finite_prediction_is_refused_even_when_the_metric_is_finite(tmp_path, monkeypatch):
    ctx = _ctx(tmp_path)

    class _NaNTree:
        def __init__(self, inner):
            self.inner = inner

        def fit(self, X, y):
            self.inner.fit(X, y)
            return self

        def predict(self, X):
            return np.full(len(X), np.nan)

    real = objective_module.build_model
    monkeypatch.setattr(objective_module, "build_model", lambda *a, **k: _NaNTree(real(*a, **k)))
    monkeypatch.setattr(objective_module, "inner_score", lambda *a, **k: 0.5)
    with pytest.raises(UserError, match=r"inner fold 1 of 3.*predicted nan for row \d+ \(\d+ of \d+ predictions"):
        run_search(ctx, "j48", SearchFamily(model="j48", space=SPACE, n_trials=2), tuple(ctx.dataset.features),
                   objective="accuracy", inner_folds=3, pruning=False, evaluate_best=False)


def test_finite_scores_leave_the_search_unchanged(tmp_path):
    ctx = _ctx(tmp_path)
    res = run_search(ctx, "j48", SearchFamily(model="j48", space=SPACE, n_trials=3), tuple(ctx.dataset.features),
                     objective="accuracy", inner_folds=3, pruning=False, evaluate_best=False)
    study = optuna.load_study(study_name=res.study_name, storage=ctx.optuna_storage)
    assert [t.state for t in study.trials] == [optuna.trial.TrialState.COMPLETE] * 3
    assert res.best_value is not None and np.isfinite(res.best_value)
