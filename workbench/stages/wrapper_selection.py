"""Wrapper feature selection (Sarkar 2017, V.B.1 "Wrapper Method"; Gonzalez et al., Fig. 6).

Feature subsets are scored by the study's model (``j48``, the entropy-tree stand-in for paper 001's J48, by default) on the study's
shared folds, so every subset's per-fold scores can be paired with any other model's.

* At most ``max_exhaustive`` candidate features: every non-empty subset (2^p - 1). With the four
  paper features that is 15 subsets, which include paper 000's torque-only vs IMU + torque
  comparison (its Fig. 6).
* More features: sequential floating forward selection (SFFS; P. Pudil, J. Novovicova and
  J. Kittler, "Floating search methods in feature selection", Pattern Recognition Letters 15(11),
  1119-1125, 1994), written here on top of the shared folds. scikit-learn's
  ``SequentialFeatureSelector`` is not floating and makes its own CV splits; mlxtend (which has
  SFFS) is not a dependency of the workbench.

Speed: the fold fits of all subsets of one search step go to ``ctx.executor`` in one batched
``map``: each work item is a chunk of folds x a chunk of subsets and carries the feature matrix
once, instead of one pickled matrix per (subset, fold). The fits use the same estimator
(:func:`~workbench.evaluation.build_model`) and the same per-fold seeds
(:func:`~workbench.evaluation.cross_validation.fold_seed`) as
:func:`~workbench.evaluation.cross_validate`, and the predictions are then scored *by*
``cross_validate`` itself (through an executor that replays them), so each subset's
:class:`~workbench.evaluation.FoldScores` is exactly what a direct ``cross_validate`` call gives.

``best`` is the subset with the best mean ``metric``; ``recommended`` the smallest subset that is
not significantly worse than ``best`` by the corrected resampled t-test (Nadeau & Bengio 2003) at
level ``alpha`` -- among equally small ones, the best scoring.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, replace
from itertools import combinations
from typing import Any

import numpy as np
import pandas as pd
from pydantic import Field, field_validator

from workbench.engine.stage import StageParams, stage
from workbench.errors import ConfigError
from workbench.evaluation import FoldScores, ModelSpec, build_model, cross_validate, model_label
from workbench.evaluation.cross_validation import fold_seed
from workbench.evaluation.models import model_identity, model_input
from workbench.selection.naive_bayes_subsets import GaussianNBSubsets
from workbench.stages.context import StageContext
from workbench.stages.filter_selection import FilterResult
from workbench.stats import HIGHER_IS_BETTER, TTestResult, corrected_ttest
from workbench.stats.significance_rule import is_significant


class WrapperSelectionParams(StageParams):
    """Parameters of the ``wrapper_selection`` stage."""

    model: ModelSpec = ModelSpec(name="j48")
    """The model that scores each subset (any zoo model; default ``j48``, the entropy-tree stand-in for paper 001's J48)."""
    metric: str | None = None
    """Score to select by; None = ``accuracy`` (classification) or ``mae`` (regression studies)."""
    max_exhaustive: int = Field(10, ge=1, le=20)
    """Exhaustive search up to this many candidate features, SFFS above."""
    use_filter: bool = True
    """Drop the features ``filter_selection`` marked irrelevant (when that stage is in the study)."""
    alpha: float = Field(0.05, gt=0.0, lt=1.0)
    """Level of the corrected t-test behind ``recommended``."""
    sffs_max_features: int | None = Field(None, ge=1)
    """SFFS stops when the current subset reaches this size (default: all candidates)."""

    @field_validator("model", mode="before")
    @classmethod
    def _coerce_model(cls, v: Any) -> ModelSpec:
        return ModelSpec.coerce(v)


@dataclass(frozen=True)
class TorqueComparison:
    """Paper 000 Fig. 6: the torque-only subset against all candidate features (same folds)."""

    torque: tuple[str, ...]
    all_features: tuple[str, ...]
    metric: str
    torque_mean: float
    all_mean: float
    test: TTestResult
    """``corrected_ttest(all, torque)``: positive ``mean_diff`` = all features score higher."""


@dataclass(frozen=True)
class WrapperResult:
    """Every evaluated subset with its per-fold scores, the best and the recommended subset.

    Attributes
    ----------
    table : DataFrame
        One row per evaluated subset, best first: ``subset`` (names joined by " + "), ``size``,
        ``<m>_mean``/``<m>_std`` for every metric, ``p_vs_best``, ``worse_than_best``,
        ``is_best``, ``is_recommended``, ``single_feature``, ``torque_only``, ``all_features``,
        ``fit_seconds``.
    subsets : tuple
        Feature tuples in ``table`` row order.
    fold_metrics : dict
        Metric -> array (n_subsets, n_folds) of per-fold scores in ``table`` row order.
    scores : dict
        Subset -> :class:`FoldScores` (out-of-fold predictions kept only for the best,
        recommended, all-feature and torque-only subsets, to keep the cache small).
    search : {"exhaustive", "sffs"}
    trace : DataFrame
        SFFS steps (``step, action, feature, subset, size, score``); empty for exhaustive.
    """

    model: str
    spec: ModelSpec
    metric: str
    higher_is_better: bool
    search: str
    candidates: tuple[str, ...]
    dropped_by_filter: tuple[str, ...]
    table: pd.DataFrame
    subsets: tuple[tuple[str, ...], ...]
    fold_metrics: dict[str, np.ndarray]
    scores: dict[tuple[str, ...], FoldScores]
    best: tuple[str, ...]
    recommended: tuple[str, ...]
    alpha: float
    test_train_ratio: float
    n_folds: int
    trace: pd.DataFrame
    torque_comparison: TorqueComparison | None
    n_fits: int
    seconds: float
    notes: tuple[str, ...]


# --------------------------------------------------------------------------- batched fold fits


@dataclass(frozen=True)
class _Batch:
    """A chunk of folds x a chunk of subsets; ``X`` holds every candidate column once."""

    spec: ModelSpec
    X: np.ndarray
    y_fit: np.ndarray
    n_classes: int
    subsets: tuple[tuple[int, ...], ...]
    folds: tuple[tuple[np.ndarray, np.ndarray, int], ...]
    """(train rows, test rows, seed) per fold."""
    decode: np.ndarray | None = None
    """Sorted class labels when ``y_fit`` holds their integer codes (see :class:`_Evaluator`)."""
    classes: tuple[str, ...] | None = None
    """Declared class order (ZeroR/OneR tie-breaks)."""


def fit_batch(batch: _Batch) -> list[list[tuple[np.ndarray, float, float]]]:
    """Fit and predict every (subset, fold) of ``batch``; ``out[s][f] = (pred, fit_s, predict_s)``.

    Mirrors :func:`workbench.evaluation.cross_validation._run_job` (same estimator factory, seeds
    and row order), so the predictions are those ``cross_validate`` would make.
    """
    out = []
    for cols in batch.subsets:
        Xs = np.ascontiguousarray(batch.X[:, list(cols)])
        per_fold = []
        for train, test, seed in batch.folds:
            est = build_model(batch.spec, n_features=len(cols), n_classes=batch.n_classes, seed=seed,
                              classes=batch.classes)
            t0 = time.perf_counter()
            est.fit(Xs[train], batch.y_fit[train])
            t1 = time.perf_counter()
            pred = np.asarray(est.predict(Xs[test]))
            t2 = time.perf_counter()
            per_fold.append((batch.decode[pred] if batch.decode is not None else pred, t1 - t0, t2 - t1))
        out.append(per_fold)
    return out


class _Replay:
    """An executor that returns precomputed fold outputs: lets ``cross_validate`` do the scoring."""

    n_workers = 1

    def __init__(self, outputs: list, seeds: list[int]):
        self.outputs = outputs
        self.seeds = seeds

    def map(self, fn, items, on_done=None):
        items = list(items)
        got = [getattr(it, "seed", s) for it, s in zip(items, self.seeds, strict=True)]
        if got != self.seeds:  # pragma: no cover - guards against a change in cross_validate's seeding
            raise RuntimeError("wrapper_selection: fold seeds differ from cross_validate's; cannot replay")
        return list(self.outputs)


def _closed_form_nb(spec: ModelSpec) -> bool:
    """Whether ``spec`` is a plain Gaussian NB (on every training row) that :class:`GaussianNBSubsets` reproduces."""
    return (spec.name == "naive_bayes" and spec.max_train_rows is None and set(spec.params) <= {"var_smoothing"}
            and model_input(spec) == "features")


#: The workbench's own classifiers: their tie-breaks may depend on the label values, so they get
#: the labels themselves rather than integer codes.
_OWN_ESTIMATORS = ("zero_r", "one_r", "c45")


class _Evaluator:
    """Scores subsets on the shared folds, batching all new subsets of a call into one executor map."""

    def __init__(self, ctx, spec: ModelSpec, candidates: tuple[str, ...]):
        ds = ctx.dataset
        self.ctx, self.spec, self.candidates = ctx, spec, candidates
        self.label = model_label(spec)
        self.X = ds.frame.loc[:, list(candidates)].to_numpy(dtype=np.float64)
        regressor_on_classes = ds.task == "classification" and spec.task == "regression"
        if regressor_on_classes and (ds.y_continuous is None or ds.class_edges is None):
            raise ConfigError(
                f"wrapper_selection.model: '{self.label}' is a regressor; a classification study needs a "
                "continuous target (data.continuous_target) and class edges (data.labels.edges) to score it"
            )
        self.y_fit = ds.y_continuous if regressor_on_classes else ds.y
        self.decode = None
        if spec.task == "classification" and spec.name not in _OWN_ESTIMATORS:
            # scikit-learn classifiers encode labels with np.unique (sorted) on every fit, which on
            # string labels is ~30% of a tree fit here. Codes of the sorted labels are encoded to the
            # same class indices, so the fitted model and its predictions are identical (checked
            # against direct cross_validate calls in the tests).
            self.decode, self.y_fit = np.unique(self.y_fit, return_inverse=True)
        self.n_classes = len(ds.classes or ())
        self.classes = tuple(ds.classes) if ds.classes else None
        self.seeds = [fold_seed(ctx.seed, model_identity(spec), i) for i in range(len(ctx.splits.folds))]
        self.cache: dict[tuple[str, ...], FoldScores] = {}
        self.n_fits = 0
        self.nb = None
        if _closed_form_nb(spec):
            # Gaussian NB's subset scores follow from per-fold, per-column class statistics: no
            # fit per subset (workbench.selection.naive_bayes_subsets; same predictions).
            self.nb = GaussianNBSubsets(self.X, self.y_fit, [(f.train, f.test) for f in ctx.splits.folds],
                                        var_smoothing=spec.params.get("var_smoothing", 1e-9))

    def _closed_form(self, todo: list[tuple[str, ...]]) -> list[list]:
        col = {f: j for j, f in enumerate(self.candidates)}
        outputs = []
        for subset in todo:
            cols = [col[f] for f in subset]
            per_fold = []
            for i in range(len(self.ctx.splits.folds)):
                t0 = time.perf_counter()
                pred = self.nb.predict(i, cols)
                per_fold.append((self.decode[pred] if self.decode is not None else pred, 0.0,
                                 time.perf_counter() - t0))
            outputs.append(per_fold)
        return outputs

    def evaluate(self, subsets: list[tuple[str, ...]]) -> None:
        todo = list(dict.fromkeys(s for s in subsets if s not in self.cache))
        if not todo:
            return
        ctx, folds = self.ctx, self.ctx.splits.folds
        if self.nb is not None:
            self._score(todo, self._closed_form(todo))
            return
        col = {f: j for j, f in enumerate(self.candidates)}
        n_target = 4 * max(1, int(getattr(ctx.executor, "n_workers", 1)))
        n_fold_chunks = min(len(folds), n_target)
        n_subset_chunks = min(len(todo), math.ceil(n_target / n_fold_chunks))
        fold_chunks = [c for c in np.array_split(np.arange(len(folds)), n_fold_chunks) if len(c)]
        subset_chunks = [c for c in np.array_split(np.arange(len(todo)), n_subset_chunks) if len(c)]
        batches, where = [], []
        for sc in subset_chunks:
            for fc in fold_chunks:
                batches.append(_Batch(
                    self.spec, self.X, self.y_fit, self.n_classes,
                    tuple(tuple(col[f] for f in todo[s]) for s in sc),
                    tuple((folds[i].train, folds[i].test, self.seeds[i]) for i in fc),
                    self.decode, self.classes,
                ))
                where.append((sc, fc))
        # The bar counts batches (several subset x fold fits each): say so, so the count matches its label.
        with ctx.progress.task(f"wrapper: {len(todo)} subsets x {len(folds)} folds, in {len(batches)} batches",
                               total=len(batches)) as advance:
            results = ctx.executor.map(fit_batch, batches, on_done=advance)
        outputs: list[list] = [[None] * len(folds) for _ in todo]
        for (sc, fc), res in zip(where, results, strict=True):
            for s, per_fold in zip(sc, res, strict=True):
                for i, o in zip(fc, per_fold, strict=True):
                    outputs[s][i] = o
        self._score(todo, outputs)

    def _score(self, todo: list[tuple[str, ...]], outputs: list[list]) -> None:
        ctx, folds = self.ctx, self.ctx.splits.folds
        for s, subset in enumerate(todo):
            self.cache[subset] = cross_validate(
                self.spec, ctx.dataset, ctx.splits, executor=_Replay(outputs[s], self.seeds),
                seed=ctx.seed, features=subset,
            )
        self.n_fits += len(todo) * len(folds)


# --------------------------------------------------------------------------- search strategies


def _score(fs: FoldScores, metric: str, sign: float) -> float:
    return sign * fs.mean(metric)


def sffs(evaluate, candidates: tuple[str, ...], score, max_size: int) -> list[dict]:
    """Sequential floating forward selection (Pudil et al. 1994) over ``candidates``.

    ``evaluate(list_of_subsets)`` scores subsets (batched), ``score(subset)`` returns a number to
    maximise. Subsets are kept in ``candidates`` order. After each inclusion the least useful
    feature is conditionally excluded while that beats the best subset of the smaller size found
    so far; an inclusion that lands below the best known subset of its size continues from that
    best subset instead (the usual guard against cycling). Stops at ``max_size`` features.

    Returns the trace: one dict per step (``action, feature, subset, size, score``).
    """
    order = {f: i for i, f in enumerate(candidates)}

    def canon(fs) -> tuple[str, ...]:
        return tuple(sorted(fs, key=order.__getitem__))

    best_of_size: dict[int, tuple[float, tuple[str, ...]]] = {}
    current: tuple[str, ...] = ()
    trace: list[dict] = []
    guard = 0
    while len(current) < max_size and guard < 10_000:
        guard += 1
        adds = [canon(current + (f,)) for f in candidates if f not in current]
        evaluate(adds)
        scored = [(score(s), -i, s) for i, s in enumerate(adds)]
        sc, _, chosen = max(scored)
        added = next(f for f in chosen if f not in current)
        k = len(chosen)
        if k in best_of_size and best_of_size[k][0] >= sc:
            sc, chosen = best_of_size[k]
            trace.append({"action": "jump", "feature": "", "subset": chosen, "size": k, "score": sc})
            added = None
        else:
            best_of_size[k] = (sc, chosen)
            trace.append({"action": "add", "feature": added, "subset": chosen, "size": k, "score": sc})
        current = chosen
        while len(current) > 2:
            removes = [tuple(f for f in current if f != g) for g in current]
            evaluate(removes)
            scored = [(score(s), -i, s) for i, s in enumerate(removes)]
            sc, _, reduced = max(scored)
            removed = next(f for f in current if f not in reduced)
            k = len(reduced)
            if removed == added or (k in best_of_size and best_of_size[k][0] >= sc):
                break
            best_of_size[k] = (sc, reduced)
            trace.append({"action": "remove", "feature": removed, "subset": reduced, "size": k, "score": sc})
            current, added = reduced, None
    return trace


# --------------------------------------------------------------------------- the stage


@stage("wrapper_selection", version=1, params=WrapperSelectionParams)
def wrapper_selection(
    ctx: StageContext, params: WrapperSelectionParams, *, filter_selection: FilterResult | None = None
) -> WrapperResult:
    """Score feature subsets with the study's model on the shared folds (exhaustive or SFFS)."""
    t_start = time.perf_counter()
    ds = ctx.dataset
    spec = params.model
    label = model_label(spec)
    notes: list[str] = []
    if ds.task == "regression" and spec.task != "regression":
        raise ConfigError(
            f"wrapper_selection.model: '{label}' is a classifier; this regression study needs a regressor "
            "(e.g. tree_regressor, random_forest_regressor, gpr)"
        )
    metric = params.metric or ("accuracy" if ds.task == "classification" else "mae")
    if metric not in HIGHER_IS_BETTER:
        raise ConfigError(f"wrapper_selection.metric: unknown metric {metric!r}; known: {', '.join(HIGHER_IS_BETTER)}")
    higher = HIGHER_IS_BETTER[metric]
    sign = 1.0 if higher else -1.0

    candidates = tuple(ds.features)
    dropped: tuple[str, ...] = ()
    if params.use_filter and filter_selection is not None:
        dropped = tuple(f for f in candidates if f in set(filter_selection.irrelevant))
        kept = tuple(f for f in candidates if f not in dropped)
        if not kept:
            notes.append("filter_selection marked every feature irrelevant; the wrapper searched all of them.")
            dropped = ()
        else:
            candidates = kept
            if dropped:
                notes.append(
                    f"Dropped before the search (filter_selection, {filter_selection.threshold_method} < "
                    f"{filter_selection.threshold:g}): {', '.join(dropped)}."
                )

    ev = _Evaluator(ctx, spec, candidates)
    p = len(candidates)
    trace_rows: list[dict] = []
    if p <= params.max_exhaustive:
        search = "exhaustive"
        subsets = [c for k in range(1, p + 1) for c in combinations(candidates, k)]
        ev.evaluate(subsets)
    else:
        search = "sffs"
        max_size = min(p, params.sffs_max_features or p)
        trace_rows = sffs(ev.evaluate, candidates, lambda s: _score(ev.cache[s], metric, sign), max_size)
    fs_all = ev.cache
    if metric not in next(iter(fs_all.values())).metrics:
        have = ", ".join(next(iter(fs_all.values())).metrics)
        raise ConfigError(f"wrapper_selection.metric: {metric!r} is not computed for this study; available: {have}")

    # Order: best first; ties by smaller size, then evaluation order.
    evaluated = list(fs_all)
    rank_key = {s: (-_score(fs_all[s], metric, sign), len(s), i) for i, s in enumerate(evaluated)}
    ordered = sorted(evaluated, key=rank_key.__getitem__)
    best = ordered[0]
    ratio = ctx.splits.test_train_ratio
    best_folds = fs_all[best].metrics[metric]
    tests: dict[tuple[str, ...], TTestResult] = {}
    for s in ordered:
        tests[s] = corrected_ttest(best_folds, fs_all[s].metrics[metric], test_train_ratio=ratio)
    worse = {s: (s != best and is_significant(tests[s].p_value, params.alpha) and sign * tests[s].mean_diff > 0) for s in ordered}
    not_worse = [s for s in ordered if not worse[s]]
    recommended = min(not_worse, key=lambda s: (len(s), rank_key[s]))

    torque_like = tuple(f for f in candidates if "torque" in f.lower())
    all_set = candidates
    keep_oof = {best, recommended, all_set, torque_like}
    metric_names = tuple(fs_all[best].metrics)
    rows = []
    for s in ordered:
        fs = fs_all[s]
        row: dict[str, Any] = {"subset": " + ".join(s), "size": len(s)}
        for m in metric_names:
            row[f"{m}_mean"] = fs.mean(m)
            row[f"{m}_std"] = fs.std(m)
        row.update(
            p_vs_best=tests[s].p_value,
            worse_than_best=worse[s],
            is_best=s == best,
            is_recommended=s == recommended,
            single_feature=len(s) == 1,
            torque_only=bool(torque_like) and all(f in torque_like for f in s),
            all_features=s == all_set,
            fit_seconds=float(np.mean(fs.fit_seconds)),
        )
        rows.append(row)
    table = pd.DataFrame(rows)
    fold_metrics = {m: np.vstack([fs_all[s].metrics[m] for s in ordered]) for m in metric_names}
    scores = {s: (fs_all[s] if s in keep_oof else replace(fs_all[s], oof=None, oof_value=None)) for s in ordered}

    torque_cmp = None
    if torque_like and torque_like != all_set and torque_like in fs_all and all_set in fs_all:
        torque_cmp = TorqueComparison(
            torque=torque_like, all_features=all_set, metric=metric,
            torque_mean=fs_all[torque_like].mean(metric), all_mean=fs_all[all_set].mean(metric),
            test=corrected_ttest(fs_all[all_set].metrics[metric], fs_all[torque_like].metrics[metric],
                                 test_train_ratio=ratio),
        )
    trace = pd.DataFrame(
        [{"step": i + 1, **{**r, "subset": " + ".join(r["subset"]), "score": sign * r["score"]}}
         for i, r in enumerate(trace_rows)],
        columns=["step", "action", "feature", "subset", "size", "score"],
    )
    return WrapperResult(
        model=label, spec=spec, metric=metric, higher_is_better=higher, search=search, candidates=candidates,
        dropped_by_filter=dropped, table=table, subsets=tuple(ordered), fold_metrics=fold_metrics, scores=scores,
        best=best, recommended=recommended, alpha=params.alpha, test_train_ratio=ratio,
        n_folds=len(ctx.splits.folds), trace=trace, torque_comparison=torque_cmp, n_fits=ev.n_fits,
        seconds=time.perf_counter() - t_start, notes=tuple(notes),
    )


STAGE = wrapper_selection
