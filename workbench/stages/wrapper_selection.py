"""Wrapper feature selection (Sarkar 2017, V.B.1 "Wrapper Method"; Gonzalez et al., Fig. 6).

Feature subsets are scored by the study's model (``j48``, the entropy-tree stand-in for paper 001's J48, by default) on the study's
shared folds, so every subset's per-fold scores can be paired with any other model's.

* At most ``max_exhaustive`` candidate features: every non-empty subset (2^p - 1). With the four
  paper features that is 15 subsets, which include paper 000's torque-only vs IMU + torque
  comparison (its Fig. 6).
* More features: sequential floating forward selection (SFFS; P. Pudil, J. Novovicova and
  J. Kittler, "Floating search methods in feature selection", Pattern Recognition Letters 15(11),
  1119-1125, 1994; :func:`workbench.selection.sffs.sffs`) on top of the shared folds. scikit-learn's
  ``SequentialFeatureSelector`` is not floating and makes its own CV splits; mlxtend (which has
  SFFS) is not a dependency of the workbench.

Subsets are scored by :mod:`workbench.stages._subset_scoring` (batched fold fits, scored by
``cross_validate`` itself, so each subset's FoldScores is what a direct call gives); the SFFS
driver is :mod:`workbench.selection.sffs`.

``best`` is the subset with the best mean ``metric``; ``recommended`` the smallest subset that is
not significantly worse than ``best`` by the corrected resampled t-test (Nadeau & Bengio 2003) at
level ``alpha`` -- among equally small ones, the best scoring.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace
from itertools import combinations
from typing import Any

import numpy as np
import pandas as pd
from pydantic import Field, field_validator

from workbench.engine.stage import StageParams, stage
from workbench.errors import ConfigError
from workbench.evaluation import FoldScores, ModelSpec, model_label
from workbench.selection.sffs import sffs
from workbench.stages._subset_scoring import SubsetEvaluator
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


# --------------------------------------------------------------------------- search strategies


def _score(fs: FoldScores, metric: str, sign: float) -> float:
    return sign * fs.mean(metric)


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

    ev = SubsetEvaluator(ctx, spec, candidates)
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
