"""Tuning: a one-parameter sweep (paper 001, V.B.2, Figs 2-3) and an Optuna search per model family.

1. **Sweep.** One estimator parameter over a list of values (default: the minimum leaf size of
   ``j48``, the entropy-tree J48 stand-in, 1..10, as paper 001), each value scored on the study's shared folds with
   :func:`~workbench.evaluation.cross_validate`. The best value is tested against the
   estimator's default with the corrected resampled t-test; paper 001 kept the default
   because the difference was not significant.
2. **Search.** A TPE search (Optuna) per model family over a declared space. The objective is
   the mean score over an inner stratified k-fold of the study's *pool* rows (never the
   untouched test rows; with a grouped protocol the inner folds are grouped too). Each inner
   fold's running mean is reported so a :class:`optuna.pruners.MedianPruner` can stop poor
   trials early. Studies live in the study's RDB (``ctx.optuna_storage``) under a name that
   hashes the space, model, seed, features and data, so an interrupted search resumes and
   completes up to ``n_trials`` (complete + pruned trials count; failed ones do not).
   Each family's best configuration is then scored on the shared folds, so the significance
   stage can compare tuned and default models on the same folds.

Reproducibility: trials run one at a time (``n_jobs=1``), the sampler is seeded from
``ctx.seed_for("tuning", family, n_done)`` where ``n_done`` is the number of trials already in
the storage — an uninterrupted search with the same seed gives identical trials, and a resumed
one is deterministic given where it stopped (a fresh sampler with the *same* seed would repeat
the first random start-up points). With ``parallel_trials: true`` the trials of a family run on
the executor's workers instead (one ``study.optimize`` per worker against the shared RDB storage,
``n_trials`` split between them; each worker's TPE sampler is seeded from
``ctx.seed_for("tuning", family, n_done, "worker", w)``): faster on a Dask cluster, but *not*
bit-reproducible, since the history each worker's sampler sees depends on timing. Inner folds are not parallelised: one fold of a tree on
~10k rows takes milliseconds, less than the cost of shipping it to a worker.
"""

from __future__ import annotations

import difflib
import hashlib
import json
import time
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
import pandas as pd
from pydantic import BaseModel, ConfigDict, Field, field_validator, model_validator

from workbench.config_errors import did_you_mean
from workbench.engine.fingerprint import hash_json
from workbench.engine.stage import StageParams, stage
from workbench.errors import ConfigError
from workbench.evaluation import (
    CVRequest,
    FoldScores,
    ModelSpec,
    build_model,
    cross_validate,
    cross_validate_many,
)
from workbench.evaluation.cross_validation import discretise_codes
from workbench.evaluation.models import ZOO, param_problem
from workbench.stages.context import StageContext
from workbench.stages.wrapper_selection import WrapperResult
from workbench.stats import HIGHER_IS_BETTER, classification_scores, corrected_ttest, regression_scores
from workbench.stats.metrics import UNDEFINED_KAPPA
from workbench.stats.significance_rule import is_significant

Choice = str | int | float | bool | None | list[int]


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, protected_namespaces=())


class Distribution(_Strict):
    """One search dimension: ``int``/``float`` in ``[low, high]`` (optionally ``log``), or ``categorical``.

    ``choices`` of a categorical may be lists of integers (e.g. ``hidden_layer_sizes: [[16], [32, 16]]``);
    they are given to the estimator as tuples.
    """

    type: Literal["int", "float", "categorical"]
    low: float | None = None
    high: float | None = None
    log: bool = False
    step: float | None = None
    choices: list[Choice] | None = None

    @model_validator(mode="after")
    def _consistent(self) -> Distribution:
        if self.type == "categorical":
            if not self.choices:
                raise ValueError("a categorical dimension needs a non-empty 'choices' list")
            if self.low is not None or self.high is not None or self.log or self.step is not None:
                raise ValueError("a categorical dimension takes only 'choices' (no low/high/log/step)")
            keys = [json.dumps(c) for c in self.choices]
            if len(set(keys)) != len(keys):
                raise ValueError(f"'choices' has duplicates: {self.choices!r}")
            return self
        if self.choices is not None:
            raise ValueError(f"an {self.type} dimension takes low/high, not 'choices'")
        if self.low is None or self.high is None:
            raise ValueError(f"an {self.type} dimension needs both 'low' and 'high'")
        if not self.low < self.high:
            raise ValueError(f"'low' must be below 'high', got low={self.low:g}, high={self.high:g}")
        if self.type == "int" and (self.low != int(self.low) or self.high != int(self.high)):
            raise ValueError(f"an int dimension needs integer bounds, got low={self.low:g}, high={self.high:g}")
        if self.log and self.low <= 0:
            raise ValueError(f"a log dimension needs low > 0, got low={self.low:g}")
        if self.log and self.step is not None:
            raise ValueError("'step' and 'log' cannot be combined (Optuna)")
        if self.step is not None and self.step <= 0:
            raise ValueError(f"'step' must be positive, got {self.step:g}")
        return self


def _d(type_: str, low=None, high=None, *, log=False, choices=None) -> Distribution:
    return Distribution(type=type_, low=low, high=high, log=log, choices=choices)


_TREE_SPACE = {
    "min_samples_leaf": _d("int", 1, 50, log=True),
    "max_depth": _d("int", 2, 30),
    "min_samples_split": _d("int", 2, 50, log=True),
    "criterion": _d("categorical", choices=["entropy", "gini"]),
}

#: Default search spaces, by zoo model name (parameters of the final estimator).
DEFAULT_SPACES: dict[str, dict[str, Distribution]] = {
    "j48": _TREE_SPACE,
    "decision_tree": _TREE_SPACE,
    "random_forest": {
        "n_estimators": _d("int", 50, 300, log=True),
        "max_depth": _d("int", 2, 30),
        "min_samples_leaf": _d("int", 1, 20, log=True),
        "max_features": _d("categorical", choices=["sqrt", "log2", None]),
    },
    "mlp": {
        "hidden_layer_sizes": _d("categorical", choices=[[4], [8], [16], [32], [16, 8]]),
        "alpha": _d("float", 1e-6, 1e-1, log=True),
        "learning_rate_init": _d("float", 1e-4, 1e-1, log=True),
        "activation": _d("categorical", choices=["logistic", "relu", "tanh"]),
    },
    "svm": {"C": _d("float", 1e-2, 1e3, log=True)},
    "svm_rbf": {"C": _d("float", 1e-2, 1e3, log=True), "gamma": _d("float", 1e-4, 1e1, log=True)},
    "gradient_boosting": {
        "learning_rate": _d("float", 0.01, 0.3, log=True),
        "max_iter": _d("int", 50, 300, log=True),
        "max_leaf_nodes": _d("int", 8, 64, log=True),
        "min_samples_leaf": _d("int", 5, 100, log=True),
        "l2_regularization": _d("float", 1e-6, 1.0, log=True),
    },
    "knn": {
        "n_neighbors": _d("int", 1, 50, log=True),
        "weights": _d("categorical", choices=["uniform", "distance"]),
        "p": _d("int", 1, 2),
    },
}


def _as_param(value: Any) -> Any:
    """A study-file value as the estimator takes it (lists become tuples, e.g. hidden_layer_sizes)."""
    return tuple(value) if isinstance(value, list) else value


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


class SearchFamily(_Strict):
    """An Optuna search over one zoo model's parameters."""

    model: str
    space: dict[str, Distribution] | None = None
    """Parameter -> distribution; default :data:`DEFAULT_SPACES` of the model."""
    n_trials: int = Field(100, ge=1, le=100_000)
    timeout_s: float | None = Field(None, gt=0)
    base_params: dict[str, Any] = Field(default_factory=dict)
    """Fixed overrides applied before the searched parameters."""

    @field_validator("model")
    @classmethod
    def _zoo(cls, v: str) -> str:
        if v not in ZOO:
            raise ValueError(f"unknown model {v!r}" + did_you_mean(v, list(ZOO))
                             + f" Known: {', '.join(ZOO)}")
        return v

    @model_validator(mode="after")
    def _has_space(self) -> SearchFamily:
        if self.space is None and self.model not in DEFAULT_SPACES:
            raise ValueError(
                f"model {self.model!r} has no default search space; give 'space' "
                f"(defaults exist for {', '.join(DEFAULT_SPACES)})"
            )
        if self.space is not None and not self.space:
            raise ValueError("'space' is empty; give at least one parameter")
        if self.base_params:
            problem = param_problem(self.model, self.base_params, known_only=True)
            if problem:
                raise ValueError(f"base_params: {problem}")
        for name, dim in (self.space or {}).items():
            ends = dim.choices if dim.type == "categorical" else [dim.low, dim.high]
            for v in ends:
                value = int(v) if dim.type == "int" else _as_param(v)
                problem = param_problem(self.model, {**self.base_params, name: value}, known_only=True)
                if problem:
                    raise ValueError(f"space.{name}: {value!r} is not accepted by model {self.model!r}: {problem}")
        return self

    @property
    def resolved_space(self) -> dict[str, Distribution]:
        return dict(self.space) if self.space is not None else dict(DEFAULT_SPACES[self.model])


class TuningParams(StageParams):
    """Parameters of the ``tuning`` stage.

    Attributes
    ----------
    sweep
        The one-parameter sweep (``null`` to skip).
    search
        Family name -> Optuna search (``{}`` to skip). Default: ``j48`` (entropy tree, J48 stand-in) with 100 trials.
    inner_folds
        k of the inner stratified k-fold the Optuna objective averages over.
    objective
        Metric the search maximises (minimised for errors such as ``rmse``).
    pruning
        Median pruning on the inner folds' running mean.
    use_selected_features
        Use the ``best`` subset of the upstream ``wrapper_selection`` stage when present.
    features
        Explicit feature subset (overrides the wrapper's).
    alpha
        Level of the best-vs-default test of the sweep.
    evaluate_best
        Score each family's best configuration on the shared folds.
    parallel_trials
        Run each family's trials on the executor's workers (a Dask cluster, or joblib's local
        processes), all against the study's shared Optuna RDB storage: one ``study.optimize`` per
        worker with ``n_trials`` split between them. Faster on a cluster, but **not
        bit-reproducible**: which trial sees which history depends on timing, so two runs with the
        same seed can propose different configurations (the shared-fold scoring of the best one
        stays deterministic given the best parameters). Off by default; use a server database
        (PostgreSQL/MySQL, ``optuna.storage``) rather than SQLite when the workers are on other
        machines.
    """

    sweep: SweepParams | None = SweepParams()
    search: dict[str, SearchFamily] = Field(default_factory=lambda: {"j48": SearchFamily(model="j48")})
    inner_folds: int = Field(3, ge=2, le=20)
    objective: str = "accuracy"
    pruning: bool = True
    use_selected_features: bool = True
    features: tuple[str, ...] | None = None
    alpha: float = Field(0.05, gt=0, lt=1)
    evaluate_best: bool = True
    parallel_trials: bool = False

    @field_validator("objective")
    @classmethod
    def _metric(cls, v: str) -> str:
        if v not in HIGHER_IS_BETTER:
            raise ValueError(f"unknown metric {v!r}" + did_you_mean(v, list(HIGHER_IS_BETTER))
                             + f" Known: {', '.join(HIGHER_IS_BETTER)}")
        return v


# --------------------------------------------------------------------------- results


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


@dataclass(frozen=True)
class FamilyResult:
    """One Optuna search and its best configuration on the shared folds."""

    family: str
    model: str
    study_name: str
    space: dict[str, dict[str, Any]]
    n_trials: int
    timeout_s: float | None
    direction: str
    best_params: dict[str, Any]
    best_value: float | None
    best_trial: int | None
    trials: pd.DataFrame
    """``number``, ``value``, ``state``, ``duration_s``, ``params`` (dict), ``param_<name>`` columns."""
    history: pd.DataFrame
    """``number``, ``value``, ``best_value`` (best so far) over finished trials."""
    importances: dict[str, float] | None
    importance_note: str
    n_finished: int
    n_run_now: int
    n_resumed: int
    seconds: float
    stopped_by: str
    """``"n_trials"`` or ``"timeout"``."""
    tuned_spec: ModelSpec | None
    tuned_scores: FoldScores | None


@dataclass(frozen=True)
class TuningResult:
    """The sweep, every family's search, and the tuned models' scores on the shared folds."""

    sweep: SweepResult | None
    families: dict[str, FamilyResult]
    features: tuple[str, ...]
    features_from: str
    """``"dataset"``, ``"params"`` or ``"wrapper_selection"``."""
    objective: str
    inner_folds: int
    inner_rows: int
    test_train_ratio: float

    @property
    def tuned_specs(self) -> dict[str, ModelSpec]:
        return {k: f.tuned_spec for k, f in self.families.items() if f.tuned_spec is not None}

    @property
    def scores(self) -> dict[str, FoldScores]:
        """Label -> shared-fold scores of each tuned model (what the significance stage compares)."""
        return self.tuned_scores

    @property
    def specs(self) -> dict[str, ModelSpec]:
        """Label (e.g. ``"j48 (tuned)"``) -> ModelSpec of each tuned model."""
        return {f.tuned_scores.label: f.tuned_spec for f in self.families.values() if f.tuned_scores is not None}

    @property
    def tuned_scores(self) -> dict[str, FoldScores]:
        return {f.tuned_scores.label: f.tuned_scores for f in self.families.values() if f.tuned_scores is not None}


# --------------------------------------------------------------------------- helpers


def _final_params(spec: ModelSpec, n_features: int, n_classes: int) -> dict[str, Any]:
    from sklearn.pipeline import Pipeline

    est = build_model(ModelSpec(name=spec.name), n_features=n_features, n_classes=n_classes)
    target = est.steps[-1][1] if isinstance(est, Pipeline) else est
    return target.get_params(deep=False)


def _check_param(name: str, valid: dict[str, Any], key: str, model: str) -> None:
    if name not in valid:
        raise ConfigError(
            f"{key}: {name!r} is not a parameter of model {model!r}"
            + did_you_mean(name, list(valid))
            + f" Valid: {', '.join(sorted(valid))}"
        )


def _resolve_features(params: TuningParams, dataset, wrapper) -> tuple[tuple[str, ...], str]:
    available = tuple(dataset.features)
    if params.features is not None:
        chosen, source, key = tuple(params.features), "params", "stages.tuning.features"
    elif params.use_selected_features and wrapper is not None and getattr(wrapper, "best", None) is not None:
        best = wrapper.best
        chosen = tuple(getattr(best, "features", best))
        source, key = "wrapper_selection", "wrapper_selection.best"
    else:
        return available, "dataset"
    for f in chosen:
        if f not in available:
            hint = difflib.get_close_matches(str(f), list(available), n=1, cutoff=0.5)
            raise ConfigError(f"{key}: unknown feature {f!r}" + (f"; did you mean {hint[0]!r}?" if hint else "")
                              + f" Features: {', '.join(available)}")
    if not chosen:
        raise ConfigError(f"{key}: expected at least one feature")
    return chosen, source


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


def _to_estimator_value(value: Any) -> Any:
    return tuple(value) if isinstance(value, list) else value


class _Objective:
    """Mean inner-fold score of one configuration; reports each fold's running mean for pruning."""

    def __init__(self, family: SearchFamily, space, X, y_fit, y_true, labels, edges, inner, seed, metric, pruning):
        self.family, self.space = family, space
        self.X, self.y_fit, self.y_true, self.labels, self.edges = X, y_fit, y_true, labels, edges
        self.inner, self.seed, self.metric, self.pruning = inner, seed, metric, pruning

    def suggest(self, trial) -> dict[str, Any]:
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
            values.append(_inner_score(pred, self.y_true[te], self.y_fit[te], self.labels, self.edges, self.metric))
            if self.pruning and i < len(self.inner) - 1:
                trial.report(float(np.mean(values)), i)
                if trial.should_prune():
                    raise optuna.TrialPruned()
        return float(np.mean(values))


def _inner_score(pred, y_true, y_cont, labels, edges, metric: str) -> float:
    if labels:
        if np.asarray(pred).dtype.kind == "f" and edges is not None and metric not in ("mae", "rmse", "r2"):
            pred = np.asarray(labels, object)[discretise_codes(pred, edges)]
            return float(classification_scores(y_true, pred, labels, kappa_undefined=UNDEFINED_KAPPA)[metric])
        if metric in ("mae", "rmse", "r2"):
            return float(regression_scores(y_cont, pred)[metric])
        return float(classification_scores(y_true, pred, labels, kappa_undefined=UNDEFINED_KAPPA)[metric])
    return float(regression_scores(y_true, pred)[metric])


def _inner_folds(ctx, k: int, family: str) -> list[tuple[np.ndarray, np.ndarray]]:
    from sklearn.model_selection import GroupKFold, KFold, StratifiedGroupKFold, StratifiedKFold

    ds = ctx.dataset
    pool = np.asarray(ctx.splits.pool)
    y = ds.y[pool]
    seed = ctx.seed_for("tuning", family, "inner") % (2**31 - 1)
    groups = ds.groups[pool] if (ctx.splits.grouped and ds.groups is not None) else None
    if groups is not None:
        if len(np.unique(groups)) < k:
            raise ConfigError(f"stages.tuning.inner_folds: {k} grouped inner folds need at least {k} groups in "
                              f"the training rows, found {len(np.unique(groups))}")
        # Rows of one run are autocorrelated: keep the inner folds as honest as the outer ones.
        if ds.task == "classification":
            parts = StratifiedGroupKFold(n_splits=k, shuffle=True, random_state=seed).split(
                np.zeros(len(pool)), y, groups)
        else:
            parts = GroupKFold(n_splits=k).split(np.zeros(len(pool)), y, groups)
    elif ds.task == "classification":
        _, counts = np.unique(y, return_counts=True)
        if counts.min() < k:
            raise ConfigError(f"stages.tuning.inner_folds: {k} stratified inner folds need {k} rows per class "
                              f"in the training rows; the smallest class has {counts.min()}")
        parts = StratifiedKFold(n_splits=k, shuffle=True, random_state=seed).split(np.zeros(len(pool)), y)
    else:
        parts = KFold(n_splits=k, shuffle=True, random_state=seed).split(np.zeros(len(pool)))
    # Positions into the pool -> row positions into the dataset.
    return [(pool[tr], pool[te]) for tr, te in parts]


def _trials_frame(study, names: list[str]) -> pd.DataFrame:
    from optuna.trial import TrialState

    rows = []
    for t in study.get_trials(deepcopy=False):
        if t.state not in (TrialState.COMPLETE, TrialState.PRUNED, TrialState.FAIL):
            continue
        dur = (t.datetime_complete - t.datetime_start).total_seconds() if t.datetime_complete and t.datetime_start \
            else float("nan")
        value = t.value if t.state == TrialState.COMPLETE else (
            t.intermediate_values[max(t.intermediate_values)] if t.intermediate_values else None)
        row = {"number": t.number, "value": np.nan if value is None else float(value), "state": t.state.name,
               "duration_s": dur, "params": dict(t.params)}
        for n in names:
            row[f"param_{n}"] = t.params.get(n)
        rows.append(row)
    cols = ["number", "value", "state", "duration_s", "params"] + [f"param_{n}" for n in names]
    return pd.DataFrame(rows, columns=cols)


def _history(trials: pd.DataFrame, higher: bool) -> pd.DataFrame:
    done = trials[trials["state"] == "COMPLETE"].sort_values("number")
    best = done["value"].cummax() if higher else done["value"].cummin()
    return pd.DataFrame({"number": done["number"].to_numpy(), "value": done["value"].to_numpy(),
                         "best_value": best.to_numpy()})


def _importances(study, seed: int, n_complete: int, n_params: int) -> tuple[dict[str, float] | None, str]:
    import optuna

    if n_params < 2:
        return None, "one searched parameter: importance is trivially 1"
    if n_complete < 4:
        return None, f"too few complete trials ({n_complete}) to estimate parameter importances"
    try:
        imp = optuna.importance.get_param_importances(
            study, evaluator=optuna.importance.FanovaImportanceEvaluator(seed=seed))
    except (ValueError, RuntimeError, ZeroDivisionError) as exc:
        return None, f"parameter importances unavailable: {exc}"
    return {k: float(v) for k, v in imp.items()}, "fANOVA (Hutter et al. 2014) over the complete trials"


def _space_dict(space: dict[str, Distribution]) -> dict[str, dict[str, Any]]:
    return {k: v.model_dump(exclude_none=True) for k, v in space.items()}


@dataclass(frozen=True)
class _TrialsJob:
    """One worker's share of a parallel search (see ``TuningParams.parallel_trials``)."""

    storage: str
    study_name: str
    objective: Any
    n_trials: int
    seed: int
    pruning: bool
    deadline: float | None
    """Wall-clock (``time.time()``) deadline, or None."""


def _optimize_on_worker(job: _TrialsJob) -> str:
    """Run ``job.n_trials`` finished (complete or pruned) trials against the shared storage."""
    import optuna
    from optuna.trial import TrialState

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    pruner = optuna.pruners.MedianPruner(n_startup_trials=5, n_warmup_steps=0) if job.pruning \
        else optuna.pruners.NopPruner()
    study = optuna.load_study(storage=job.storage, study_name=job.study_name,
                              sampler=optuna.samplers.TPESampler(seed=job.seed), pruner=pruner)
    finished = attempts = 0
    mine: list = []
    while finished < job.n_trials and attempts < 2 * job.n_trials:
        left = None if job.deadline is None else job.deadline - time.time()
        if left is not None and left <= 0:
            return "timeout"
        # The callback sees this worker's own trial (the study's last trial may be another worker's).
        study.optimize(job.objective, n_trials=1, timeout=left, catch=(ValueError,), n_jobs=1, gc_after_trial=False,
                       show_progress_bar=False, callbacks=[lambda _s, t: mine.append(t.state)])
        attempts += 1
        if mine and mine[-1] in (TrialState.COMPLETE, TrialState.PRUNED):
            finished += 1
    return "n_trials"


def run_search(ctx, family_name: str, family: SearchFamily, features: tuple[str, ...], *, objective: str,
               inner_folds: int, pruning: bool, evaluate_best: bool = True, parallel: bool = False) -> FamilyResult:
    """Run (or resume) one family's Optuna search and score its best configuration on the shared folds."""
    import optuna
    from optuna.trial import TrialState

    ds = ctx.dataset
    key = f"stages.tuning.search.{family_name}"
    space = family.resolved_space
    valid = _final_params(ModelSpec(name=family.model), len(features), len(ds.classes or ()))
    for name in list(space) + list(family.base_params):
        where = f"{key}.space.{name}" if name in space else f"{key}.base_params.{name}"
        _check_param(name, valid, where, family.model)
    is_regressor = ZOO[family.model][1] == "regression"
    if ds.task == "regression" and not is_regressor:
        raise ConfigError(f"{key}.model: {family.model!r} is a classifier; this study's task is regression")
    if ds.task == "regression" and objective not in ("mae", "rmse", "r2"):
        raise ConfigError(f"stages.tuning.objective: {objective!r} is a classification metric; this is a "
                          "regression study (use rmse, mae or r2)")
    if is_regressor and ds.task == "classification" and (ds.y_continuous is None or ds.class_edges is None):
        raise ConfigError(f"{key}.model: {family.model!r} is a regressor; tuning it on a classification study "
                          "needs a continuous target and class edges")
    X = ds.frame.loc[:, list(features)].to_numpy(dtype=np.float64)
    y_true = ds.y
    y_fit = ds.y_continuous if (is_regressor and ds.task == "classification") else ds.y
    labels = tuple(ds.classes) if ds.classes else None
    inner = _inner_folds(ctx, inner_folds, family_name)
    direction = "maximize" if HIGHER_IS_BETTER[objective] else "minimize"
    seed = ctx.seed_for("tuning", family_name)
    fingerprint = hash_json({
        "model": family.model, "base": family.base_params, "space": _space_dict(space), "seed": seed,
        "data": getattr(ds, "fingerprint", None), "pool": ctx.splits.fingerprint, "features": features,
        "inner_folds": inner_folds, "objective": objective, "pruning": pruning,
    })[:16]
    study_name = f"{ctx.config.name}.tuning.{family_name}.{fingerprint}"

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    storage = ctx.optuna_storage
    # One search at a time per Optuna study on this machine: two processes running the same study
    # (same work dir) would each run the remaining trials (n_trials exceeded) and would mark each
    # other's RUNNING trial failed below. The second waits, then finds the trials done.
    with _search_lock(ctx, study_name):
        # Load first to count what an earlier (interrupted) run finished; the sampler seed depends on it.
        probe = optuna.create_study(storage=storage, study_name=study_name, direction=direction, load_if_exists=True)
        for t in probe.get_trials(deepcopy=False, states=(TrialState.RUNNING, TrialState.WAITING)):
            # Left RUNNING by a killed process (trials of one search run one at a time, in this process).
            probe.tell(t.number, state=TrialState.FAIL)
        done_states = (TrialState.COMPLETE, TrialState.PRUNED)
        n_before = len(probe.get_trials(deepcopy=False, states=done_states))
        sampler = optuna.samplers.TPESampler(seed=ctx.seed_for("tuning", family_name, n_before))
        pruner = optuna.pruners.MedianPruner(n_startup_trials=5, n_warmup_steps=0) if pruning \
            else optuna.pruners.NopPruner()
        study = optuna.load_study(storage=storage, study_name=study_name, sampler=sampler, pruner=pruner)
        remaining = family.n_trials - n_before
        obj = _Objective(family, space, X, y_fit, y_true, labels, ds.class_edges, inner, seed, objective, pruning)
        t0 = time.perf_counter()
        stopped_by = "n_trials"
        n_workers = max(1, int(getattr(ctx.executor, "n_workers", 1)))
        if remaining > 0 and parallel and n_workers > 1 and remaining > 1:
            quotas = [len(q) for q in np.array_split(np.arange(remaining), min(n_workers, remaining))]
            wall_deadline = None if family.timeout_s is None else time.time() + family.timeout_s
            jobs = [_TrialsJob(storage, study_name, obj, q, ctx.seed_for("tuning", family_name, n_before, "worker", w),
                               pruning, wall_deadline)
                    for w, q in enumerate(quotas)]
            with ctx.progress.task(f"tuning: optuna {family_name} on {len(jobs)} workers", total=len(jobs)) as advance:
                outs = ctx.executor.map(_optimize_on_worker, jobs, on_done=advance)
            if any(o == "timeout" for o in outs):
                stopped_by = "timeout"
            study = optuna.load_study(storage=storage, study_name=study_name, sampler=sampler, pruner=pruner)
        elif remaining > 0:
            total = remaining
            with ctx.progress.task(f"tuning: optuna {family_name}", total=total) as advance:
                finished = 0
                deadline = None if family.timeout_s is None else t0 + family.timeout_s
                # Loop until `remaining` trials are complete or pruned (a failed trial does not count),
                # bounded so a configuration that always fails cannot loop forever.
                attempts = 0
                while finished < remaining and attempts < 2 * remaining:
                    left = None if deadline is None else deadline - time.perf_counter()
                    if left is not None and left <= 0:
                        stopped_by = "timeout"
                        break
                    study.optimize(obj, n_trials=1, timeout=left, catch=(ValueError,), n_jobs=1,
                                   gc_after_trial=False, show_progress_bar=False)
                    attempts += 1
                    last = study.get_trials(deepcopy=False)[-1]
                    if last.state in done_states:
                        finished += 1
                        advance(1)
    seconds = time.perf_counter() - t0
    names = list(space)
    trials = _trials_frame(study, names)
    n_finished = int(trials["state"].isin(["COMPLETE", "PRUNED"]).sum())
    n_complete = int((trials["state"] == "COMPLETE").sum())
    if n_complete:
        best = study.best_trial
        best_params = {k: (json.loads(v) if isinstance(v, str) and v.startswith("[") else v)
                       for k, v in best.params.items()}
        best_value, best_trial = float(best.value), int(best.number)
    else:
        best_params, best_value, best_trial = {}, None, None
    importances, note = _importances(study, seed, n_complete, len(names))
    tuned_spec = tuned_scores = None
    if evaluate_best and n_complete:
        tuned_spec = ModelSpec(name=family.model, label=f"{family_name} (tuned)",
                               params={**family.base_params,
                                       **{k: _to_estimator_value(v) for k, v in best_params.items()}})
        tuned_scores = _cv(ctx, tuned_spec, features, f"{family_name} (tuned) on the shared folds")
    return FamilyResult(
        family=family_name, model=family.model, study_name=study_name, space=_space_dict(space),
        n_trials=family.n_trials, timeout_s=family.timeout_s, direction=direction, best_params=best_params,
        best_value=best_value, best_trial=best_trial, trials=trials, history=_history(trials, direction == "maximize"),
        importances=importances, importance_note=note, n_finished=n_finished, n_run_now=n_finished - n_before,
        n_resumed=n_before, seconds=seconds, stopped_by=stopped_by, tuned_spec=tuned_spec, tuned_scores=tuned_scores,
    )


@stage("tuning", version=1, params=TuningParams)
def tuning(ctx: StageContext, params: TuningParams, *, wrapper_selection: WrapperResult | None = None) -> TuningResult:
    """Sweep one parameter on the shared folds and run a seeded Optuna search per model family."""
    features, source = _resolve_features(params, ctx.dataset, wrapper_selection)
    sweep = None
    if params.sweep is not None:
        sweep = _run_sweep(ctx, params.sweep, features, params.objective, params.alpha)
    families = {
        name: run_search(ctx, name, fam, features, objective=params.objective, inner_folds=params.inner_folds,
                         pruning=params.pruning, evaluate_best=params.evaluate_best, parallel=params.parallel_trials)
        for name, fam in params.search.items()
    }
    return TuningResult(
        sweep=sweep, families=families, features=features, features_from=source, objective=params.objective,
        inner_folds=params.inner_folds, inner_rows=len(ctx.splits.pool), test_train_ratio=ctx.splits.test_train_ratio,
    )



@contextmanager
def _search_lock(ctx, study_name: str):
    """Hold an exclusive lock file for one Optuna study (``<work dir>/optuna/locks/``) while it runs.

    ``filelock`` (an OS file lock, released by the OS if the process dies, so a killed run never
    leaves it held). It serialises processes on one machine that share the work dir; runs on
    different machines against one server database are not serialised (use ``parallel_trials``).
    """
    from filelock import FileLock

    folder = ctx.workdir / "optuna" / "locks"
    folder.mkdir(parents=True, exist_ok=True)
    name = hashlib.sha256(f"{ctx.optuna_storage}|{study_name}".encode()).hexdigest()[:24]
    with FileLock(str(folder / f"{name}.lock")):
        yield

STAGE = tuning

__all__ = ["DEFAULT_SPACES", "STAGE", "Distribution", "FamilyResult", "SearchFamily", "SweepParams",
           "SweepResult", "TuningParams", "TuningResult", "run_search"]
