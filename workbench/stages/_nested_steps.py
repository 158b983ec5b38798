"""The steps of the choosing chain whose picks the nested estimate scores, and the result assembly.

A *step* is one choice of the procedure, in order: the wrapper model on every candidate feature
(``no selection``: nothing chosen yet), its best subset (``feature selection``), the best tuned
configuration (``tuning``: the sweep's best value or an Optuna family's best trial, whichever scores
higher), and the decision's model (``decision``). For each step the nested estimate compares the
pick's inner CV mean -- the figure a paper would report -- with its score on the outer test fold;
the optimism gap ``g = s * (inner - outer)`` (``s = +1`` when higher is better, ``-1`` for errors)
and what each step added, ``g_step - g_previous_step``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd

from workbench.data.splits import make_splits
from workbench.evaluation import FoldScores, ModelSpec, fit_predict_holdout
from workbench.stages.significance import holdout_seed
from workbench.stats import HIGHER_IS_BETTER, classification_scores
from workbench.stats.intervals import Interval, range_cut, t_interval, wilson_interval
from workbench.stats.metrics import METRIC_RANGE

CLASSIFICATION_METRICS = ("accuracy", "kappa")
REGRESSION_METRICS = ("mae", "rmse")
STEP_ORDER = ("no selection", "feature selection", "tuning", "decision")


@dataclass(frozen=True)
class StepPick:
    """What one step of the chain picked and its inner (cross-validated) means."""

    step: str
    label: str
    spec: ModelSpec
    features: tuple[str, ...]
    inner: dict[str, float]


@dataclass(frozen=True)
class OuterFoldResult:
    """One outer fold: what the chain chose on its training rows and how that scored on its test rows."""

    fold: int
    train_rows: int
    test_rows: np.ndarray
    test_groups: tuple[str, ...]
    inner_rows: np.ndarray
    """Every row any inner stage could read (the inner pool = the outer training rows)."""
    chosen: str
    spec: ModelSpec
    features: tuple[str, ...]
    metrics: dict[str, float]
    steps: pd.DataFrame
    """``step, label, features, inner_<metric>, outer_<metric>`` for each step's pick."""
    confusion: np.ndarray | None
    stages: tuple[str, ...]
    seconds: float


@dataclass(frozen=True)
class NestedEstimateResult:
    """The nested estimate of the procedure, its interval, and the optimism gap per step.

    Attributes
    ----------
    estimates
        Metric -> :class:`~workbench.stats.intervals.Interval` over the outer folds.
    optimistic
        Metric -> the study's own (non-nested) CV mean of the chosen model.
    steps
        One row per step: ``step``, ``paper_<m>`` (study's CV mean of that step's pick),
        ``inner_<m>`` and ``outer_<m>`` (means over the outer folds), ``gap`` (inner - outer, in the
        direction "optimism"), ``added`` (gap minus the previous step's gap).
    folds
        The per-outer-fold results.
    protocol
        Plain-text description of the outer and inner protocol (with what was lightened).
    choices
        Label chosen in each outer fold (how stable the procedure is).
    row_level
        Protocol comparison rows (row-level vs grouped test accuracy), or None.
    """

    metric: str
    metrics: tuple[str, ...]
    higher_is_better: bool
    estimates: dict[str, Any]
    optimistic: dict[str, float]
    steps: pd.DataFrame
    folds: tuple[OuterFoldResult, ...]
    protocol: str
    grouped: bool
    group: str | None
    chain: tuple[str, ...]
    choices: tuple[str, ...]
    classes: tuple[str, ...] | None
    cached_folds: int
    row_level: pd.DataFrame | None = None
    notes: tuple[str, ...] = ()


def metrics_for(task: str) -> tuple[str, ...]:
    """Headline metrics of a task: accuracy and kappa, or MAE and RMSE."""
    return CLASSIFICATION_METRICS if task == "classification" else REGRESSION_METRICS


def _means(fs: FoldScores, metrics: tuple[str, ...]) -> dict[str, float]:
    return {m: fs.mean(m) if m in fs.metrics else math.nan for m in metrics}


def step_picks(results: dict[str, Any], dataset: Any) -> list[StepPick]:
    """The picks of each step present in ``results`` (stage name -> result), ending with the decision."""
    metrics = metrics_for(dataset.task)
    primary = metrics[0]
    sign = 1.0 if HIGHER_IS_BETTER[primary] else -1.0
    picks: list[StepPick] = []
    wrapper = results.get("wrapper_selection")
    if wrapper is not None:
        table = wrapper.table
        all_rows = table[table["all_features"]] if "all_features" in table else table.iloc[0:0]
        if len(all_rows):
            subset = wrapper.subsets[int(np.flatnonzero(table["all_features"].to_numpy())[0])]
            if subset in wrapper.scores:
                picks.append(StepPick("no selection", f"{wrapper.model} (all {len(subset)} candidates)", wrapper.spec,
                                      tuple(subset), _means(wrapper.scores[subset], metrics)))
        best = wrapper.scores[wrapper.best]
        picks.append(StepPick("feature selection", f"{wrapper.model} ({' + '.join(wrapper.best)})", wrapper.spec,
                              tuple(wrapper.best), _means(best, metrics)))
    tuning = results.get("tuning")
    if tuning is not None:
        cands: list[FoldScores] = []
        if tuning.sweep is not None and tuning.sweep.best_label in tuning.sweep.scores:
            cands.append(tuning.sweep.scores[tuning.sweep.best_label])
        cands += [f.tuned_scores for f in tuning.families.values() if f.tuned_scores is not None]
        cands = [c for c in cands if primary in c.metrics]
        if cands:
            top = max(cands, key=lambda c: sign * c.mean(primary))
            picks.append(StepPick("tuning", top.label, top.spec, tuple(top.features), _means(top, metrics)))
    dec = results["decision"]
    picks.append(StepPick("decision", dec.chosen, dec.spec, tuple(dec.features), _means(dec.fold_scores, metrics)))
    return picks


def _interval(values: list[float], level: float, metric: str) -> Interval:
    x = np.asarray([v for v in values if np.isfinite(v)], float)
    if x.size == 0:
        return Interval(math.nan, math.nan, math.nan, level, "t over outer folds", 0)
    ci = t_interval(x, level)
    low, high, cut = range_cut(ci.low, ci.high, metric)
    if x.size < 2 or not cut:
        return ci
    bounds = METRIC_RANGE[metric]
    return Interval(ci.estimate, low, high, level, f"{ci.method}, clipped to [{bounds[0]:g}, {bounds[1]:g}]", ci.n)


def _pooled_floor(folds, ci: Interval | None, level: float) -> Interval | None:
    """The Wilson interval of the pooled outer test rows when the t interval over the folds has zero width.

    Every fold scoring the same accuracy (typically 1.0) gives a sample variance of 0 and a t interval
    ``[m, m]``; the pooled rows still bound it: ``wilson_interval(sum correct, sum rows)``. None when the
    t interval has width or the folds carry no confusion matrix.
    """
    if ci is None or not (math.isfinite(ci.low) and math.isfinite(ci.high)) or ci.high > ci.low or ci.n < 2:
        return None
    if any(f.confusion is None for f in folds):
        return None
    pooled = np.sum([np.asarray(f.confusion, float) for f in folds], axis=0)
    n = int(round(pooled.sum()))
    if n == 0:
        return None
    w = wilson_interval(int(round(np.trace(pooled))), n, level)
    return Interval(ci.estimate, min(ci.low, w.low), max(ci.high, w.high), level,
                    f"Wilson over {n} pooled outer test rows (the folds' t interval has zero width)", n)


def _protocol_text(ctx, params, grouped: bool, group: str | None, inner: tuple[int, int],
                   chain: tuple[str, ...]) -> str:
    cfg = ctx.config.splits
    outer = (f"{params.outer_folds} outer folds with whole '{group}' groups out (StratifiedGroupKFold)" if grouped
             else f"{params.outer_folds} stratified outer folds (row-level: the data has no run column)")
    inner_text = (f"{inner[0]} x {inner[1]} {'grouped ' if grouped else ''}inner folds drawn from each outer "
                  f"training part (the study's own folds: {cfg.n_splits} x {cfg.n_repeats})")
    light = []
    if "filter_selection" in chain:
        light.append(f"filter ranks by {ctx.config.stages['filter_selection'].threshold_method} only (the statistic "
                     "whose threshold chooses)")
    if "tuning" in chain and params.max_trials is not None:
        light.append(f"Optuna searches capped at {params.max_trials} trials")
    if "wrapper_selection" in chain and params.wrapper_max_features is not None:
        light.append(f"SFFS capped at {params.wrapper_max_features} features")
    return (f"nested: {outer}; {inner_text}; every choosing step ({', '.join(chain)}) re-run inside each outer fold"
            + (f"; lighter inner protocol: {', '.join(light)}" if light else "") + ".")


def _test_row(ctx, label: str, spec: ModelSpec, features, train, test, what: str) -> dict[str, Any]:
    ds = ctx.dataset
    _, pred, _, _ = fit_predict_holdout(spec, ds, train, test, seed=holdout_seed(ctx, spec), features=features)
    s = classification_scores(ds.y[test], np.asarray(pred, dtype=object), tuple(ds.classes))
    ci = wilson_interval(int(round(s["accuracy"] * len(test))), len(test))
    return {"protocol": what, "test_rows": len(test), "accuracy": float(s["accuracy"]), "ci_low": ci.low,
            "ci_high": ci.high, "kappa": float(s["kappa"])}


def row_level_comparison(ctx, decision: Any) -> pd.DataFrame | None:
    """Row-level (paper 001) vs grouped dev/CV/test: the chosen model refitted and tested on each.

    Both test parts are read once here, after the decision; the row-level one is only a
    comparison with the paper (its test rows have 100 Hz neighbours in training).
    """
    cfg = ctx.config.splits
    ds = ctx.dataset
    if cfg.protocol != "dev_cv_test" or not getattr(cfg, "grouped", False) or ds.task != "classification":
        return None
    rows = [_test_row(ctx, decision.chosen, decision.spec, decision.features, ctx.splits.train, ctx.splits.test,
                      f"grouped dev/CV/test (whole '{cfg.group}' groups; the study's protocol)")]
    flat = make_splits(cfg.model_copy(update={"grouped": False}), ds.y, seed=ctx.seed, task=ds.task)
    rows.append(_test_row(ctx, decision.chosen, decision.spec, decision.features, flat.train, flat.test,
                          "row-level dev/CV/test (paper 001's split; optimistic)"))
    return pd.DataFrame(rows)


def gap_table(frames: pd.DataFrame, paper: dict[str, StepPick], metrics: tuple[str, ...], sign: float) -> pd.DataFrame:
    """The optimism gap per step from the outer folds' step rows (see the module docstring).

    ``frames`` holds one row per (outer fold, step) with ``inner_<m>`` and ``outer_<m>``; each step's
    row averages them over the folds, ``gap = sign * (inner - outer)`` on the first metric and
    ``added`` = this step's gap minus the previous step's (the first step: its whole gap).
    """
    rows, previous = [], None
    for step in [s for s in STEP_ORDER if s in set(frames["step"])]:
        part = frames[frames["step"] == step]
        row: dict[str, Any] = {"step": step, "paper_pick": paper[step].label if step in paper else ""}
        for m in metrics:
            row[f"paper_{m}"] = paper[step].inner.get(m, math.nan) if step in paper else math.nan
            row[f"inner_{m}"] = float(part[f"inner_{m}"].mean())
            row[f"outer_{m}"] = float(part[f"outer_{m}"].mean())
        row["gap"] = sign * (row[f"inner_{metrics[0]}"] - row[f"outer_{metrics[0]}"])
        row["added"] = row["gap"] - previous if previous is not None else row["gap"]
        row["picks"] = ", ".join(dict.fromkeys(part["label"]))
        previous = row["gap"]
        rows.append(row)
    return pd.DataFrame(rows)


def assemble(ctx, params, folds, *, grouped: bool, group: str | None, chain: tuple[str, ...], cached: int,
             decision: Any, wrapper: Any, tuning: Any, baselines: Any, inner: tuple[int, int]):
    """The :class:`~workbench.stages.nested_estimate.NestedEstimateResult` from the outer folds' results."""
    ds = ctx.dataset
    metrics = metrics_for(ds.task)
    higher = HIGHER_IS_BETTER[metrics[0]]
    sign = 1.0 if higher else -1.0
    estimates = {m: _interval([f.metrics.get(m, math.nan) for f in folds], params.level, m) for m in metrics}
    floor = _pooled_floor(folds, estimates.get("accuracy"), params.level)
    if floor is not None:
        estimates["accuracy"] = floor
    optimistic = _means(decision.fold_scores, metrics)
    paper = {p.step: p for p in step_picks({"wrapper_selection": wrapper, "tuning": tuning, "decision": decision}, ds)}
    steps = gap_table(pd.concat([f.steps for f in folds], ignore_index=True), paper, metrics, sign)
    notes = []
    if inner[0] * inner[1] < 10:
        notes.append(f"The inner decision rests on {inner[0] * inner[1]} paired results (< 10): with so little power "
                     "'not significantly worse than the best' holds for most models, so the outer folds may choose a "
                     "simpler model than the study does (see the choices above).")
    if floor is not None:
        notes.append(f"Every outer fold scored accuracy {floor.estimate:.3f}: the t interval over the folds has zero "
                     f"width, which would claim certainty; the interval shown is the Wilson interval of the "
                     f"{floor.n} pooled outer test rows.")
    if cached:
        notes.append(f"{cached} of {len(folds)} outer folds were loaded from the cache (an earlier, interrupted or "
                     "identical run).")
    return NestedEstimateResult(
        metric=metrics[0], metrics=metrics, higher_is_better=higher, estimates=estimates, optimistic=optimistic,
        steps=steps, folds=tuple(folds), protocol=_protocol_text(ctx, params, grouped, group, inner,
                                                                              chain),
        grouped=grouped, group=group, chain=chain, choices=tuple(f.chosen for f in folds),
        classes=tuple(ds.classes) if ds.classes else None, cached_folds=cached,
        row_level=row_level_comparison(ctx, decision) if params.row_level_test else None, notes=tuple(notes),
    )
