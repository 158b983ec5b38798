"""The Optuna search of one model family: a seeded TPE search over an inner k-fold of the pool rows,
resumable from the study's RDB storage (``ctx.optuna_storage``, locked with ``ctx.search_lock``).
"""

from __future__ import annotations

import json
import time
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd
from pydantic import Field, field_validator, model_validator

from workbench.config_errors import known_name
from workbench.engine.fingerprint import hash_json
from workbench.errors import ConfigError
from workbench.evaluation import FoldScores, ModelSpec
from workbench.evaluation.models import ZOO, param_problem
from workbench.stages.tuning.objective import Objective
from workbench.stages.tuning.space import (
    DEFAULT_SPACES,
    Distribution,
    _as_param,
    _check_param,
    _final_params,
    _space_dict,
    _Strict,
    _to_estimator_value,
)
from workbench.stages.tuning.sweep import _cv
from workbench.stats import HIGHER_IS_BETTER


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
        return known_name(v, ZOO, "model")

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
    # lazy: start-up time (optuna and its SQLAlchemy storage take ~1 s to import)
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
    with ctx.search_lock(f"{storage}|{study_name}"):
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
        obj = Objective(family_name, family, space, X, y_fit, y_true, labels, ds.class_edges, inner, seed, objective,
                        pruning, groups=ds.groups, group=ds.group)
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
                states: list = []  # each trial's final state, from the callback (no re-read of every trial)
                while finished < remaining and attempts < 2 * remaining:
                    left = None if deadline is None else deadline - time.perf_counter()
                    if left is not None and left <= 0:
                        stopped_by = "timeout"
                        break
                    n_seen = len(states)
                    study.optimize(obj, n_trials=1, timeout=left, catch=(ValueError,), n_jobs=1,
                                   gc_after_trial=False, show_progress_bar=False,
                                   callbacks=[lambda _s, t: states.append(t.state)])
                    attempts += 1
                    if len(states) > n_seen and states[-1] in done_states:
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
