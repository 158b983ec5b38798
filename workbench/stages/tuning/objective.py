"""The Optuna objective of one search family: the mean inner-fold score of one configuration.

Each trial fits the family's model with the trial's parameters on every inner training part of
the pool and scores the inner test part on the search metric; the mean over the inner folds is
the trial's value (with each fold's running mean reported for the median pruner).

Undefined scores follow the cross-validation loop's rule (issue #21,
:func:`workbench.evaluation.fold_scoring.score_folds`): kappa on a fold where it is undefined is
carried as :data:`~workbench.stats.metrics.UNDEFINED_KAPPA`; a regressor's non-finite
prediction, or a metric value that is still non-finite, stops the search with a
:class:`~workbench.errors.UserError` that names the model and its parameters, the trial, the
inner fold and its test runs, and the metric. A NaN handed back to Optuna would instead be
recorded as a failed trial, silently: the search would go on choosing among the others.
"""

from __future__ import annotations

import json
from typing import Any

import numpy as np
import pandas as pd

from workbench.errors import UserError
from workbench.evaluation import ModelSpec, build_model
from workbench.evaluation.cross_validation import discretise_codes
from workbench.stages.tuning.space import _to_estimator_value
from workbench.stats import classification_scores, regression_scores
from workbench.stats.metrics import UNDEFINED_KAPPA


def inner_score(pred, y_true, y_cont, labels, edges, metric: str) -> float:
    """One inner fold's ``metric`` of the predictions ``pred`` (kappa's undefined case as ``UNDEFINED_KAPPA``)."""
    if labels:
        if np.asarray(pred).dtype.kind == "f" and edges is not None and metric not in ("mae", "rmse", "r2"):
            pred = np.asarray(labels, object)[discretise_codes(pred, edges)]
            return float(classification_scores(y_true, pred, labels, kappa_undefined=UNDEFINED_KAPPA)[metric])
        if metric in ("mae", "rmse", "r2"):
            return float(regression_scores(y_cont, pred)[metric])
        return float(classification_scores(y_true, pred, labels, kappa_undefined=UNDEFINED_KAPPA)[metric])
    return float(regression_scores(y_true, pred)[metric])


def describe_inner_fold(family: str, spec: ModelSpec, trial: int, fold: int, n_folds: int,
                        test: np.ndarray, groups: np.ndarray | None, group: str | None) -> str:
    """``stages.tuning.search.F: model 'm' {params}, trial t, inner fold k of K (test runs a, b)``."""
    text = (f"stages.tuning.search.{family}: model {spec.name!r} with {json.dumps(spec.params, default=str)}, "
            f"trial {trial}, inner fold {fold + 1} of {n_folds}")
    if groups is not None:
        names = sorted(str(g) for g in pd.unique(np.asarray(groups[test]).ravel()))
        shown = ", ".join(names[:6]) + (f" and {len(names) - 6} more" if len(names) > 6 else "")
        text += f" (test {group or 'group'}{'s' if len(names) > 1 else ''} {shown})"
    return text


class Objective:
    """Mean inner-fold score of one configuration; reports each fold's running mean for pruning.

    Parameters
    ----------
    family_name, family
        The search family's key and its :class:`~workbench.stages.tuning.search.SearchFamily`.
    space
        Parameter -> :class:`~workbench.stages.tuning.space.Distribution`.
    X, y_fit, y_true
        Model matrix (every dataset row), fitted target and true labels.
    labels, edges
        Class order and class edges (None for a regression study).
    inner
        ``(train_rows, test_rows)`` of each inner fold (dataset row positions).
    seed, metric, pruning
        Fit seed of the first fold, the search metric, whether the median pruner is on.
    groups, group
        Run (group) of every dataset row and the column's name, to name a fold in an error; None
        without groups.
    """

    def __init__(self, family_name: str, family, space, X, y_fit, y_true, labels, edges, inner, seed, metric,
                 pruning, groups: np.ndarray | None = None, group: str | None = None):
        self.family_name, self.family, self.space = family_name, family, space
        self.X, self.y_fit, self.y_true, self.labels, self.edges = X, y_fit, y_true, labels, edges
        self.inner, self.seed, self.metric, self.pruning = inner, seed, metric, pruning
        self.groups, self.group = groups, group

    def suggest(self, trial) -> dict[str, Any]:
        """The trial's value of every searched parameter (lists through their JSON text)."""
        out: dict[str, Any] = {}
        for name, dist in self.space.items():
            if dist.type == "int":
                step = int(dist.step) if dist.step else 1
                out[name] = trial.suggest_int(name, int(dist.low), int(dist.high), step=step, log=dist.log)
            elif dist.type == "float":
                out[name] = trial.suggest_float(name, dist.low, dist.high, step=dist.step, log=dist.log)
            else:
                # Optuna's categorical choices must be scalars: lists go through their JSON text.
                keys = [json.dumps(c) if isinstance(c, list) else c for c in dist.choices]
                picked = trial.suggest_categorical(name, keys)
                out[name] = json.loads(picked) if isinstance(picked, str) and picked.startswith("[") else picked
        return out

    def _checked(self, value: float, pred: np.ndarray, spec: ModelSpec, trial, i: int, test: np.ndarray) -> float:
        """``value``, or a UserError naming the fit when it (or a regressor's prediction) is non-finite."""
        pred = np.asarray(pred)
        bad = np.flatnonzero(~np.isfinite(pred)) if pred.dtype.kind == "f" else np.empty(0, np.int64)
        if np.isfinite(value) and not len(bad):
            return value
        where = describe_inner_fold(self.family_name, spec, trial.number, i, len(self.inner), test, self.groups,
                                    self.group)
        if len(bad):
            raise UserError(f"{where}: the model predicted {float(pred[bad[0]])!r} for row {int(test[bad[0]])} "
                            f"({len(bad)} of {len(pred)} predictions non-finite), so metric {self.metric!r} is not "
                            "defined on this fold; the model diverged or its input has extreme values there")
        raise UserError(f"{where}: metric {self.metric!r} is {value!r} on this fold (from finite predictions); "
                        "the search's mean over the inner folds is not defined with it")

    def __call__(self, trial) -> float:
        import optuna

        params = {**self.family.base_params,
                  **{k: _to_estimator_value(v) for k, v in self.suggest(trial).items()}}
        spec = ModelSpec(name=self.family.model, params=params)
        values = []
        for i, (tr, te) in enumerate(self.inner):
            est = build_model(spec, n_features=self.X.shape[1], n_classes=len(self.labels or ()), seed=self.seed + i,
                              classes=self.labels)
            est.fit(self.X[tr], self.y_fit[tr])
            pred = est.predict(self.X[te])
            value = inner_score(pred, self.y_true[te], self.y_fit[te], self.labels, self.edges, self.metric)
            values.append(self._checked(value, pred, spec, trial, i, te))
            if self.pruning and i < len(self.inner) - 1:
                trial.report(float(np.mean(values)), i)
                if trial.should_prune():
                    raise optuna.TrialPruned()
        return float(np.mean(values))


__all__ = ["Objective", "describe_inner_fold", "inner_score"]
