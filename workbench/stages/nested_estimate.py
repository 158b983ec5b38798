"""Nested estimate of the whole selection procedure (the honest headline figure).

Every CV figure of a selected or tuned model carries selection bias: the filter, the wrapper,
the leaf sweep and the Optuna search chose on the same folds that then score the choice
(Cawley & Talbot 2010; Varma & Simon 2006). This stage re-runs the study's **own** choosing chain
-- the enabled ones of ``filter_selection``, ``wrapper_selection``, ``baselines``, ``tuning``,
``significance`` and ``decision``, called through their stage interface with the study's own
params -- inside each outer fold of an outer split, on that fold's training rows only:

* outer split: whole runs out where the data has a run/group column (``StratifiedGroupKFold``),
  else stratified k-fold (:func:`workbench.data.splits.outer_folds`); default 5 folds;
* inner folds: drawn from the outer training rows only, with the same split builder
  (:func:`workbench.data.splits.inner_splits`), grouped the same way; there is no dev or test part
  inside, so no stage can read an outer test row;
* the chosen model (and each intermediate step's pick) is refitted on the outer training rows and
  scored once on the outer test fold.

The procedure's expected accuracy and kappa (MAE for regression) is the mean over the outer folds
with the t interval of :func:`workbench.stats.intervals.t_interval`. The optimism gap is shown step
by step: for each step's pick, its inner CV mean (what a paper would report) minus its outer score;
the growth of the gap from one step to the next is what that step's choosing added.

A lighter inner protocol is allowed and said in the result (``protocol``): ``inner_splits`` x
``inner_repeats`` folds instead of the study's, Optuna searches capped at ``max_trials`` trials,
the filter computing only its threshold statistic (the one that chooses: the other rankings are
shown in the study's own report and change no choice); every choosing step still runs inside
every outer fold. Each outer fold is cached in the store
under its own key (a killed run resumes with the folds it finished) and the outer folds run in
parallel on the study's executor (each fold's own fits run serially in its worker); folds left over
when they do not fill every worker's last round (5 folds on 2 workers: the fifth) run one at a
time afterwards with their own fits spread over the pool, so no core idles for a whole fold.
"""

from __future__ import annotations

import graphlib
import math
import time
from dataclasses import dataclass
from importlib import import_module
from typing import Any

import numpy as np
import pandas as pd
from pydantic import Field

from workbench.data.splits import Fold, inner_splits, outer_folds
from workbench.engine.context import RunContext
from workbench.engine.executor import SerialExecutor
from workbench.engine.fingerprint import hash_arrays, hash_json, library_versions
from workbench.engine.progress import Progress
from workbench.engine.stage import StageParams, StageSpec, stage
from workbench.engine.store import ResultStore
from workbench.errors import ConfigError
from workbench.evaluation.cross_validation import HoldoutJob, run_holdout_job
from workbench.evaluation.models import model_identity
from workbench.stages import baselines as _baselines
from workbench.stages import decision as _decision
from workbench.stages import filter_selection as _filter
from workbench.stages import significance as _significance
from workbench.stages import tuning as _tuning
from workbench.stages import wrapper_selection as _wrapper
from workbench.stages._nested_steps import NestedEstimateResult, OuterFoldResult, assemble, step_picks
from workbench.stages.context import StageContext
from workbench.stats import classification_scores, confusion_matrix, regression_scores

#: The choosing chain, re-run inside every outer fold (the study's enabled ones, in graph order).
CHAIN = {s.name: s for s in (_filter.STAGE, _wrapper.STAGE, _baselines.STAGE, _tuning.STAGE, _significance.STAGE,
                             _decision.STAGE)}
VERSION = 1


class NestedEstimateParams(StageParams):
    """Parameters of the ``nested_estimate`` stage.

    Attributes
    ----------
    outer_folds
        Outer folds (whole runs out where the data has a run column).
    group
        Column whose groups the outer and inner folds keep whole (default: the dataset's run
        column when it has one); ``""`` for row-level stratified outer folds.
    inner_splits, inner_repeats
        Inner folds (drawn from each outer training part); default ``k = min(study n_splits, 5)`` x
        ``min(study n_repeats, ceil(10 / k))`` repeats: at least 10 paired results where the study
        has them, so the inner decision rule keeps the power the study's own has (with 3 paired
        results "not significantly worse than the best" holds for nearly every model, and the
        simplest -- ZeroR -- would be chosen).
    max_trials
        Cap on each Optuna family's ``n_trials`` inside an outer fold (None: the study's).
    wrapper_max_features
        Cap on the inner wrapper's SFFS subset size (None: the study's).
    level
        Confidence level of the interval.
    row_level_test
        With a grouped ``dev_cv_test`` study, also refit the chosen model on the *row-level*
        (paper 001) dev/CV/test split and score its test part, for comparison with the paper.
    """

    outer_folds: int = Field(5, ge=2, le=50)
    group: str | None = None
    inner_splits: int | None = Field(None, ge=2, le=20)
    inner_repeats: int | None = Field(None, ge=1, le=100)
    max_trials: int | None = Field(20, ge=1)
    wrapper_max_features: int | None = Field(None, ge=1)
    level: float = Field(0.95, gt=0.5, lt=1.0)
    row_level_test: bool = True


@dataclass(frozen=True)
class _OuterJob:
    config: Any
    dataset: Any
    seed: int
    workdir: Any
    fold: Fold
    params: NestedEstimateParams
    chain: tuple[str, ...]
    stage_params: dict[str, Any]
    groups: np.ndarray | None
    key: str


def _lighter(name: str, p: Any, params: NestedEstimateParams) -> Any:
    """The study's stage params with the allowed lightening (and without anything reading outside the pool)."""
    if name == "filter_selection":
        # Only the threshold statistic chooses (the features it marks irrelevant); the other
        # rankings are shown in the study's own report and change nothing downstream.
        return p.model_copy(update={"rows": "pool", "methods": (p.threshold_method,)})
    if name == "tuning":
        search = {k: f.model_copy(update={"n_trials": min(f.n_trials, params.max_trials or f.n_trials)})
                  for k, f in p.search.items()}
        return p.model_copy(update={"search": search, "parallel_trials": False})
    if name == "wrapper_selection" and params.wrapper_max_features is not None:
        cap = min(p.sffs_max_features or params.wrapper_max_features, params.wrapper_max_features)
        return p.model_copy(update={"sffs_max_features": cap})
    if name == "significance":
        return p.model_copy(update={"mcnemar": False, "five_by_two": False})
    if name == "decision":
        # run_outer_fold refits each pick on the outer training rows; the inner decision's own
        # deployable fit (the chosen model on the same rows, another seed) was never read.
        return p.model_copy(update={"refit": False})
    return p


def _split_for_workers(jobs: list, workers: int) -> tuple[list, list]:
    """``(pooled, leftover)``: the folds that fill whole rounds of the workers, and the rest.

    Five outer folds on two workers take three rounds, the third with one worker idle for a whole
    fold; the leftover fold instead runs in this process with its own fits spread over the pool.
    """
    if workers <= 1 or len(jobs) <= workers or len(jobs) % workers == 0:
        return jobs, []
    cut = len(jobs) - len(jobs) % workers
    return jobs[:cut], jobs[cut:]


def _score(dataset, y_pred, rows) -> dict[str, float]:
    y_true = dataset.y[rows]
    if dataset.task == "classification":
        s = classification_scores(y_true, np.asarray(y_pred, dtype=object), tuple(dataset.classes))
        return {k: float(v) for k, v in s.items()}
    return {k: float(v) for k, v in regression_scores(np.asarray(y_true, float), np.asarray(y_pred, float)).items()}


def run_outer_fold(job: _OuterJob, executor=None) -> OuterFoldResult:
    """Run the choosing chain on one outer fold's training rows; score its picks on the outer test rows.

    Runs in a worker with a serial executor for its own fits; or, for the folds left over when the
    outer folds do not fill every worker (:func:`_split_for_workers`), in this process with the
    study's pool as ``executor``. Fits are seeded by fold and model, so the result is the same
    either way.
    """
    t0 = time.perf_counter()
    ds, fold, params = job.dataset, job.fold, job.params
    n_splits, n_repeats = inner_protocol(job.config.splits, params)
    inner = inner_splits(job.config.splits, ds.y, fold.train, seed=job.seed + 1000 * (fold.fold + 1),
                         groups=job.groups, task=ds.task, n_splits=n_splits, n_repeats=n_repeats)
    # One Optuna SQLite file per outer fold (the folds run in parallel; SQLite serialises writers badly);
    # a server database named by the study is shared as it is.
    config = job.config if job.config.optuna.storage else job.config.model_copy(
        update={"name": f"{job.config.name}.nested-{fold.fold}"})
    ctx = RunContext(config=config, dataset=ds, splits=inner, seed=job.seed, executor=executor or SerialExecutor(),
                     progress=Progress(), workdir=job.workdir)
    results: dict[str, Any] = {}
    for name in job.chain:
        spec = _spec(name)
        inputs = {d: results[d] for d in spec.inputs if d in results}
        results[name] = spec.fn(ctx, job.stage_params[name], **inputs)
    picks = step_picks(results, ds)
    rows = []
    metrics: dict[str, float] = {}
    confusion = None
    # Two steps picking the same model on the same features (the decision keeping the tuned model)
    # share one refit: same spec, rows and seed, so the same predictions.
    keys = [(model_identity(p.spec), p.features) for p in picks]
    specs: dict[tuple[str, tuple[str, ...]], Any] = {}
    for key, pick in zip(keys, picks, strict=True):
        specs.setdefault(key, pick.spec)
    refit_jobs = [HoldoutJob(spec, ds, fold.train, fold.test, ctx.seed_for("nested", identity), features)
                  for (identity, features), spec in specs.items()]
    refits = {k: out[1] for k, out in zip(specs, ctx.executor.map(run_holdout_job, refit_jobs), strict=True)}
    for pick, key in zip(picks, keys, strict=True):
        pred = refits[key]
        outer = _score(ds, pred, fold.test)
        rows.append({"step": pick.step, "label": pick.label, "features": " + ".join(pick.features),
                     **{f"inner_{m}": v for m, v in pick.inner.items()},
                     **{f"outer_{m}": outer.get(m, np.nan) for m in pick.inner}})
        if pick.step == "decision":
            metrics = outer
            if ds.task == "classification":
                confusion = confusion_matrix(ds.y[fold.test], np.asarray(pred, dtype=object), tuple(ds.classes))
    chosen = picks[-1]
    result = OuterFoldResult(
        fold=fold.fold, train_rows=len(fold.train), test_rows=np.asarray(fold.test, np.int64),
        test_groups=tuple(str(g) for g in np.unique(job.groups[fold.test])) if job.groups is not None else (),
        inner_rows=np.asarray(inner.pool, np.int64), chosen=chosen.label, spec=chosen.spec, features=chosen.features,
        metrics=metrics, steps=pd.DataFrame(rows), confusion=confusion, stages=job.chain,
        seconds=time.perf_counter() - t0,
    )
    ResultStore(job.workdir / "cache").put(job.key, result, {"stage": "nested_estimate.fold", "fold": fold.fold,
                                                            "study": job.config.name})
    return result


def inner_protocol(splits_config: Any, params: NestedEstimateParams) -> tuple[int, int]:
    """``(k, r)`` of the inner folds (see :class:`NestedEstimateParams`)."""
    k = params.inner_splits or min(splits_config.n_splits, 5)
    r = params.inner_repeats or min(splits_config.n_repeats, math.ceil(10 / k))
    return k, r


def _spec(name: str) -> StageSpec:
    """The stage spec of ``name``: one of :data:`CHAIN`, else the ``STAGE`` of ``workbench/stages/<name>.py``."""
    if name in CHAIN:
        return CHAIN[name]
    spec = getattr(import_module(f"workbench.stages.{name}"), "STAGE", None)
    if not isinstance(spec, StageSpec):  # pragma: no cover - a stage input always names a stage module
        raise ConfigError(f"stages.nested_estimate: cannot find the stage {name!r} the decision depends on")
    return spec


def _chain(ctx) -> tuple[str, ...]:
    """The study's enabled stages upstream of the decision (and the decision), in graph order."""
    enabled = set(ctx.config.stages)
    graph: dict[str, set[str]] = {}
    todo = ["decision"]
    while todo:
        name = todo.pop()
        if name in graph:
            continue
        # the stage's declared input order, not a set: the chain (and the report's sentence naming
        # it) must not depend on the process's string-hash seed
        graph[name] = tuple(d for d in _spec(name).inputs if d in enabled)
        todo.extend(graph[name])
    return tuple(graphlib.TopologicalSorter(graph).static_order())


def _outer_groups(ctx, params: NestedEstimateParams) -> tuple[np.ndarray | None, str | None]:
    ds = ctx.dataset
    name = params.group if params.group is not None else (ds.group or "")
    if not name:
        return None, None
    if name not in ds.frame:
        if params.group is None:
            return None, None
        raise ConfigError(f"stages.nested_estimate.group: the data has no column {name!r}; "
                          f"columns: {', '.join(map(str, ds.frame.columns))}")
    return ds.frame[name].to_numpy(), name


def _outer_for_runs(params: NestedEstimateParams, groups: np.ndarray | None) -> NestedEstimateParams:
    """At most one outer fold per run when the default 5 is more than the runs (never an explicit setting)."""
    n = len(np.unique(groups)) if groups is not None else 0
    if "outer_folds" not in params.model_fields_set and 2 <= n < params.outer_folds:
        return params.model_copy(update={"outer_folds": n})
    return params


def _inner_for_runs(params: NestedEstimateParams, groups: np.ndarray | None, splits_config: Any,
                    folds: list[Fold]) -> NestedEstimateParams:
    """The default inner k (the study's, at most 5) lowered to the fewest runs an outer training part holds.

    A table of 6 runs thus gets 5 outer folds of whole runs and 4-fold inner CV; the protocol text
    states the k used. An explicit ``inner_splits`` is never changed.
    """
    if groups is None or params.inner_splits is not None:
        return params
    fewest = min(len(np.unique(groups[f.train])) for f in folds)
    if 2 <= fewest < inner_protocol(splits_config, params)[0]:
        return params.model_copy(update={"inner_splits": fewest})
    return params


@stage("nested_estimate", version=VERSION, params=NestedEstimateParams)
def nested_estimate(ctx: StageContext, params: NestedEstimateParams, *, decision: _decision.DecisionResult,
                    wrapper_selection=None, tuning=None, baselines=None) -> NestedEstimateResult:
    """Re-run the choosing chain inside grouped outer folds; the procedure's honest score with its interval."""
    ds = ctx.dataset
    chain = _chain(ctx)
    if "decision" not in chain:  # pragma: no cover - decision is a required input
        raise ConfigError("stages.nested_estimate needs the decision stage")
    groups, group = _outer_groups(ctx, params)
    params = _outer_for_runs(params, groups)
    folds, grouped = outer_folds(ds.y, groups, params.outer_folds, seed=ctx.seed_for("nested", "outer") % (2**31),
                                 task=ds.task, group=group or "run")
    params = _inner_for_runs(params, groups, ctx.config.splits, folds)
    stage_params = {n: _lighter(n, ctx.config.stages[n], params) for n in chain}
    store = ResultStore(ctx.workdir / "cache")
    base = {"stage": "nested_estimate.fold", "version": VERSION, "params": params, "data": ds.fingerprint,
            "chain": {n: [_spec(n).version, stage_params[n]] for n in chain}, "seed": ctx.seed, "libraries": library_versions(),
            "config": ctx.config.splits}
    jobs, cached = [], {}
    for f in folds:
        key = hash_json({**base, "fold": f.fold, "rows": hash_arrays(f.train, f.test)})
        try:
            cached[f.fold] = store.get(key)
        except KeyError:
            jobs.append(_OuterJob(ctx.config, ds, ctx.seed, ctx.workdir, f, params, chain, stage_params, groups, key))
    # A Dask cluster's workers are many and remote: every fold goes there (no leftover split).
    workers = int(getattr(ctx.executor, "n_workers", 1)) if ctx.executor.backend == "joblib" else 1
    pooled, leftover = _split_for_workers(jobs, workers)
    with ctx.progress.task(f"nested estimate: {len(jobs)} outer folds ({len(cached)} cached)", len(jobs)) as advance:
        done = ctx.executor.map(run_outer_fold, pooled, on_done=advance)
        for job in leftover:
            done.append(run_outer_fold(job, ctx.executor))
            advance()
    for job, r in zip(jobs, done, strict=True):  # a remote (Dask) worker's store is not this one
        store.put(job.key, r, {"stage": "nested_estimate.fold", "fold": r.fold, "study": ctx.config.name})
    by_fold = {**cached, **{r.fold: r for r in done}}
    fold_results = tuple(by_fold[f.fold] for f in folds)
    return assemble(ctx, params, fold_results, grouped=grouped, group=group, chain=chain, cached=len(cached),
                    decision=decision, wrapper=wrapper_selection, tuning=tuning, baselines=baselines,
                    inner=inner_protocol(ctx.config.splits, params))


STAGE = nested_estimate

__all__ = ["CHAIN", "STAGE", "NestedEstimateParams", "NestedEstimateResult", "OuterFoldResult", "run_outer_fold"]
