"""The one-parameter sweep (paper 001, V.B.2, Figs 2-3): each value scored on the shared folds,
the best tested against the estimator's default with the corrected resampled t-test.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd
from pydantic import field_validator, model_validator

from workbench.errors import ConfigError
from workbench.evaluation import (
    CVRequest,
    FoldScores,
    ModelSpec,
    cross_validate,
    cross_validate_many,
)
from workbench.evaluation.models import param_problem
from workbench.stages.tuning.space import _as_param, _check_param, _final_params, _Strict
from workbench.stats import HIGHER_IS_BETTER, corrected_ttest
from workbench.stats.significance_rule import is_significant


class SweepParams(_Strict):
    """One estimator parameter over a list of values, on the shared folds (paper 001 Figs 2-3)."""

    model: ModelSpec = ModelSpec(name="j48")
    parameter: str = "min_samples_leaf"
    values: tuple[Any, ...] = tuple(range(1, 11))

    @field_validator("model", mode="before")
    @classmethod
    def _coerce(cls, v):
        return ModelSpec.coerce(v)

    @field_validator("values")
    @classmethod
    def _distinct(cls, v: tuple[Any, ...]) -> tuple[Any, ...]:
        if not v:
            raise ValueError("expected at least one value")
        keys = [json.dumps(x, default=str) for x in v]
        if len(set(keys)) != len(keys):
            raise ValueError(f"values must be distinct, got {list(v)!r}")
        return v

    @model_validator(mode="after")
    def _values_accepted(self) -> SweepParams:
        # Asked of the estimator now (its _parameter_constraints), not found out at the first fit;
        # an unknown parameter name is reported by the stage with its full key path.
        for v in self.values:
            problem = param_problem(self.model.name, {**self.model.params, self.parameter: _as_param(v)}, known_only=True)
            if problem:
                raise ValueError(f"values: {self.parameter}={v!r} is not accepted by model {self.model.name!r}: {problem}")
        return self


@dataclass(frozen=True)
class SweepResult:
    """The sweep curve: one row per value, and best vs default."""

    model: ModelSpec
    parameter: str
    values: tuple[Any, ...]
    curve: pd.DataFrame
    """``value``, ``label``, then ``<metric>_mean``/``<metric>_std`` for accuracy and kappa (and the objective)."""
    scores: dict[str, FoldScores]
    """Label of each swept spec -> its per-fold scores."""
    metric: str
    best_value: Any
    best_label: str
    default_value: Any
    default_label: str
    test: dict[str, Any]
    """Best vs default on ``metric`` (and kappa): mean_diff, t, p, significant, per metric."""
    significant: bool


def _score_key(metric: str, scores: FoldScores) -> str:
    if metric not in scores.metrics:
        raise ConfigError(
            f"stages.tuning.objective: metric {metric!r} is not computed for this study; "
            f"available: {', '.join(scores.metrics)}"
        )
    return metric


def _cv(ctx, spec: ModelSpec, features: tuple[str, ...], what: str) -> FoldScores:
    with ctx.progress.task(f"tuning: {what}", total=len(ctx.splits.folds)) as advance:
        return cross_validate(spec, ctx.dataset, ctx.splits, executor=ctx.executor, seed=ctx.seed,
                              features=features, on_done=advance)


def _run_sweep(ctx, sweep: SweepParams, features, metric: str, alpha: float) -> SweepResult:
    ds = ctx.dataset
    valid = _final_params(sweep.model, len(features), len(ds.classes or ()))
    _check_param(sweep.parameter, valid, "stages.tuning.sweep.parameter", sweep.model.name)
    base = dict(sweep.model.params)
    default_value = base.get(sweep.parameter, valid[sweep.parameter])
    scores: dict[str, FoldScores] = {}
    rows = []
    labels = []
    sweep_specs = []
    for v in sweep.values:
        params = {**base, sweep.parameter: v}
        label = f"{sweep.model.label} [{sweep.parameter}={v}]" if sweep.model.label else None
        sweep_specs.append(ModelSpec(name=sweep.model.name, label=label, params=params))
    # Every value's fold fits in one executor map (one map per value leaves workers idle at each tail).
    n_fits = len(sweep_specs) * len(ctx.splits.folds)
    with ctx.progress.task(f"tuning: sweep {sweep.parameter} ({len(sweep_specs)} values)", total=n_fits) as advance:
        many = cross_validate_many([CVRequest(spec, features) for spec in sweep_specs], ds, ctx.splits,
                                   executor=ctx.executor, seed=ctx.seed, on_done=advance)
    for v, fs in zip(sweep.values, many, strict=True):
        scores[fs.label] = fs
        labels.append(fs.label)
        row = {"value": v, "label": fs.label}
        for m in dict.fromkeys(("accuracy", "kappa", _score_key(metric, fs))):
            if m in fs.metrics:
                row[f"{m}_mean"] = fs.mean(m)
                row[f"{m}_std"] = fs.std(m)
        rows.append(row)
    curve = pd.DataFrame(rows)
    higher = HIGHER_IS_BETTER[metric]
    means = curve[f"{metric}_mean"].to_numpy()
    best_i = int(np.argmax(means) if higher else np.argmin(means))  # first best on ties
    best_value, best_label = sweep.values[best_i], labels[best_i]
    if default_value in sweep.values:
        default_label = labels[list(sweep.values).index(default_value)]
    else:
        fs = _cv(ctx, sweep.model, features, "default")
        default_label = fs.label + " (default)" if fs.label in scores else fs.label
        scores[default_label] = fs
    test: dict[str, Any] = {}
    for m in dict.fromkeys((metric, "kappa")):
        if m not in scores[best_label].metrics:
            continue
        res = corrected_ttest(scores[best_label].metrics[m], scores[default_label].metrics[m],
                              test_train_ratio=ctx.splits.test_train_ratio)
        test[m] = {"mean_diff": res.mean_diff, "t": res.t, "p": res.p_value,
                   "significant": bool(is_significant(res.p_value, alpha) and res.mean_diff != 0)}
    return SweepResult(
        model=sweep.model, parameter=sweep.parameter, values=tuple(sweep.values), curve=curve, scores=scores,
        metric=metric, best_value=best_value, best_label=best_label, default_value=default_value,
        default_label=default_label, test=test, significant=bool(test[metric]["significant"]),
    )
