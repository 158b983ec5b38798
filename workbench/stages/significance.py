"""Significance: are the candidate models really different? (paper 001, sections V.B.2 and VI).

Every candidate's per-fold scores come from the *shared* folds: the FoldScores of ``baselines``
and ``tuning`` are reused as they are (no refit), extra ``models`` are cross-validated on the
same folds. On those paired scores the stage runs

- the corrected resampled t-test (Nadeau & Bengio 2003) on every pair (``n_test/n_train`` from the shared
  folds), Holm-corrected as one family, tabulated as a win/tie/loss matrix (Weka Experimenter's
  ``v``/``*`` marks against a baseline are kept too) and a ranking with the group of models
  statistically indistinguishable from the best (:func:`~workbench.stats.rank_models`);
- beside every p the effect size: the mean difference with its 95 % corrected interval (pairs)
  and each model's mean with its corrected repeated-CV interval (ranking,
  :func:`~workbench.stats.intervals.corrected_cv_interval`);
- optionally Alpaydin's 5x2cv F-test (1999), which needs its own five repetitions of
  2-fold CV over the pool rows (10 extra fits per model, hence off by default).

The tests, with their references, are :mod:`workbench.stages._test_battery`; collecting the candidates' scores on the
shared folds is :mod:`workbench.stages._candidate_scores`.

The untouched test set is **not** read here: McNemar's test and every per-model test figure come
after the decision (:mod:`workbench.stages._post_decision`), so the choice cannot depend on them.

A regressor in ``models`` is discretised onto the classes by
:func:`~workbench.evaluation.cross_validate`, so classifier-vs-regressor pairs go through the
same tests.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np
import pandas as pd
from pydantic import Field, field_validator, model_validator

from workbench.engine.contracts import ScoredSpecs
from workbench.engine.stage import StageParams, stage
from workbench.errors import ConfigError
from workbench.evaluation import (
    CVRequest,
    FitStore,
    FoldScores,
    ModelSpec,
    complete_folds_many,
    cross_validate_many,
    model_label,
)
from workbench.evaluation.models import coerce_models, model_identity
from workbench.stages._candidate_scores import check_same_folds, reuse_wrapper_scores, upstream_scores
from workbench.stages._test_battery import MetricComparison, compare_metric, five_by_two_splits
from workbench.stages.context import StageContext
from workbench.stages.wrapper_selection import WrapperResult
from workbench.stats import (
    HIGHER_IS_BETTER,
    all_pairs,
    five_by_two_f_test,
)


class SignificanceParams(StageParams):
    """Parameters of the significance stage.

    Attributes
    ----------
    models
        Extra models (zoo names or ``{name, label, params}``) cross-validated on the shared folds
        and added to the candidates from ``baselines``/``tuning``. A regressor is discretised
        onto the classes.
    metric
        Primary metric: decides the "best" model, the ranking and the decision's default metric.
    extra_metrics
        Further metrics the whole all-pairs analysis is repeated on (paper 001 reports kappa
        next to accuracy). A metric some candidate lacks is skipped with a note.
    alpha
        Level applied to the adjusted p-values.
    correction
        Multiple-comparison correction of each family of tests (Holm by default).
    baseline
        Model the Weka-style ``v``/``*`` marks are relative to (default: the first candidate,
        as Weka's first column).
    five_by_two
        Run Alpaydin's 5x2cv F-test on its own 5 x 2-fold CV of the pool rows (10 fits per model).
    """

    models: tuple[ModelSpec, ...] = ()
    metric: str = "accuracy"
    extra_metrics: tuple[str, ...] = ("kappa",)
    alpha: float = Field(0.05, gt=0, lt=1)
    correction: Literal["holm", "bonferroni", "bh", "none"] = "holm"
    baseline: str | None = None
    five_by_two: bool = False

    @field_validator("models", mode="before")
    @classmethod
    def _coerce_models(cls, value: Any) -> Any:
        return coerce_models(value)

    @model_validator(mode="before")
    @classmethod
    def _moved_keys(cls, data: Any) -> Any:
        # McNemar moved to the decision stage (the test set is read once, after the choice). An old
        # ``mcnemar: false`` asks for what is now always so; ``true`` is an error that says where it went.
        if isinstance(data, dict) and "mcnemar" in data:
            if data["mcnemar"] is not False:
                raise ValueError("'mcnemar' moved to the decision stage (decision: {mcnemar: true}): the test set "
                                 "is read once, after the decision; remove significance.mcnemar")
            data = {k: v for k, v in data.items() if k != "mcnemar"}
        return data


@dataclass(frozen=True)
class SignificanceResult:
    """Everything the significance section, decision and error analysis need.

    Attributes
    ----------
    labels
        Candidate labels in comparison order (baselines, then tuning, then extra models).
    scores, specs
        Per-candidate FoldScores on the shared folds and ModelSpecs.
    source
        Where each candidate came from: ``"baselines"``, ``"tuning"`` or ``"models"``.
    metric, alpha, correction, test_train_ratio
        The settings the tests used.
    comparisons
        Metric name -> :class:`MetricComparison` (the primary metric first).
    five_by_two
        Metric -> all-pairs table of the 5x2cv F-test, or empty.
    five_by_two_scores
        Label -> metric -> (5, 2) per-fold scores of the 5x2 CV.
    timings
        Seconds spent per step (``collect``, ``tests``, ``five_by_two``).
    notes
        What was reused, refitted or skipped, and why.
    """

    labels: tuple[str, ...]
    scores: dict[str, FoldScores]
    specs: dict[str, ModelSpec]
    source: dict[str, str]
    metric: str
    alpha: float
    correction: str
    test_train_ratio: float
    comparisons: dict[str, MetricComparison]
    five_by_two: dict[str, pd.DataFrame] = field(default_factory=dict)
    five_by_two_scores: dict[str, dict[str, np.ndarray]] = field(default_factory=dict)
    timings: dict[str, float] = field(default_factory=dict)
    notes: tuple[str, ...] = ()

    @property
    def primary(self) -> MetricComparison:
        """The comparison on the primary metric."""
        return self.comparisons[self.metric]


def holdout_seed(ctx: Any, spec: ModelSpec) -> int:
    """Seed of the single train -> test fit of a model (the decision's refit and its post-decision fits).

    Keyed on the model's identity (its spec hash), not its display label.
    """
    return ctx.seed_for("holdout", model_identity(spec))


@stage("significance", version=3, params=SignificanceParams)
def significance(ctx: StageContext, params: SignificanceParams, *, baselines: ScoredSpecs | None = None,
                 tuning: ScoredSpecs | None = None,
                 wrapper_selection: WrapperResult | None = None) -> SignificanceResult:
    """Corrected resampled t-tests (Holm) with intervals, win/tie/loss, best group and 5x2cv F (no test set)."""
    ds, splits = ctx.dataset, ctx.splits
    notes: list[str] = []
    timings: dict[str, float] = {}
    t0 = time.perf_counter()

    scores: dict[str, FoldScores] = {}
    specs: dict[str, ModelSpec] = {}
    source: dict[str, str] = {}
    for name, upstream in (("baselines", baselines), ("tuning", tuning)):
        up_scores, up_specs = upstream_scores(upstream, name)
        for label, fs in up_scores.items():
            if label in scores:
                notes.append(f"'{label}' appears in both baselines and {name}; the {source[label]} scores are used.")
                continue
            scores[label], specs[label], source[label] = fs, up_specs[label], name
        if up_scores:
            notes.append(f"Reused the {name} stage's scores of {len(up_scores)} model(s) on the shared folds "
                         "(no refit).")
    extra = [s for s in params.models if model_label(s) not in scores]
    for s in params.models:
        if model_label(s) in scores:
            notes.append(f"Model '{model_label(s)}' in significance.models is already a candidate; not refitted.")
    if extra:
        n_fits = len(extra) * len(splits.folds)
        with ctx.progress.task("significance: cross-validating extra models", n_fits) as advance:
            many = cross_validate_many([CVRequest(s) for s in extra], ds, splits, executor=ctx.executor,
                                       seed=ctx.seed, on_done=advance, fits=FitStore.of(ctx.workdir))
        for s, fs in zip(extra, many, strict=True):
            label = model_label(s)
            scores[label], specs[label], source[label] = fs, s, "models"
        notes.append(f"Cross-validated {len(extra)} extra model(s) on the shared folds.")
    if len(scores) < 2:
        raise ConfigError(
            f"stage 'significance': needs at least 2 models to compare, got {len(scores)} "
            "(add the 'baselines' or 'tuning' stage, or list models under significance.models)"
        )
    partial = [label for label, fs in scores.items() if fs.fold_ids and len(fs.fold_ids) < len(splits.folds)]
    reused = reuse_wrapper_scores(scores, specs, partial, wrapper_selection, splits)
    if reused:
        notes.append(f"Reused the wrapper_selection stage's all-feature scores of {', '.join(reused)} on every "
                     "shared fold (same model, features, folds and seeds: no refit).")
        partial = [label for label in partial if label not in reused]
    if partial:
        n_fits = sum(len(splits.folds) - len(scores[label].fold_ids) for label in partial)
        with ctx.progress.task("significance: completing the shared folds", n_fits) as advance:
            done = complete_folds_many([scores[label] for label in partial], ds, splits, executor=ctx.executor,
                                       seed=ctx.seed, on_done=advance, fits=FitStore.of(ctx.workdir))
        scores.update(zip(partial, done, strict=True))
        notes.append(f"Extended {len(partial)} model(s) scored on part of the shared folds to all "
                     f"{len(splits.folds)} folds (the folds already scored were reused).")
    for label, fs in scores.items():
        check_same_folds(label, fs, splits, params.metric)
    missing = [label for label, fs in scores.items() if params.metric not in fs.metrics]
    if missing:
        have = sorted(set.intersection(*(set(fs.metrics) for fs in scores.values())))
        raise ConfigError(
            f"significance.metric: {params.metric!r} is not scored for {missing}; metrics every candidate has: {have}"
        )
    labels = tuple(scores)
    baseline = params.baseline or labels[0]
    if baseline not in scores:
        raise ConfigError(f"significance.baseline: expected one of the candidates {list(labels)}, got {baseline!r}")
    timings["collect"] = time.perf_counter() - t0

    t1 = time.perf_counter()
    ratio = splits.test_train_ratio
    comparisons: dict[str, MetricComparison] = {}
    for metric in dict.fromkeys((params.metric, *params.extra_metrics)):
        lacking = [label for label, fs in scores.items() if metric not in fs.metrics]
        if lacking:
            notes.append(f"Metric '{metric}' skipped: not scored for {lacking}.")
            continue
        comparisons[metric] = compare_metric(scores, metric, alpha=params.alpha, correction=params.correction,
                                             ratio=ratio, baseline=baseline)
    timings["tests"] = time.perf_counter() - t1

    five: dict[str, pd.DataFrame] = {}
    five_scores: dict[str, dict[str, np.ndarray]] = {}
    if params.five_by_two:
        t3 = time.perf_counter()
        s52 = five_by_two_splits(ctx)
        with ctx.progress.task("significance: 5x2cv", len(labels) * 10) as advance:
            many = cross_validate_many([CVRequest(specs[lab], scores[lab].features) for lab in labels], ds, s52,
                                       executor=ctx.executor, seed=ctx.seed_for("five_by_two"), on_done=advance,
                                       fits=FitStore.of(ctx.workdir))
        for lab, fs in zip(labels, many, strict=True):
            five_scores[lab] = {m: np.asarray(v).reshape(5, 2) for m, v in fs.metrics.items()}
        for metric in comparisons:
            per = {lab: five_scores[lab][metric] for lab in labels}
            five[metric] = all_pairs(per, five_by_two_f_test, params.alpha, params.correction,
                                     HIGHER_IS_BETTER.get(metric, True))
        timings["five_by_two"] = time.perf_counter() - t3
        notes.append("5x2cv F-test: 5 repetitions of 2-fold CV over the pool rows"
                     + (" (whole runs kept together)" if s52.grouped else "") + f", {len(labels) * 10} fits.")

    return SignificanceResult(
        labels=labels, scores=scores, specs=specs, source=source, metric=params.metric, alpha=params.alpha,
        correction=params.correction, test_train_ratio=ratio, comparisons=comparisons, five_by_two=five, five_by_two_scores=five_scores, timings=timings, notes=tuple(notes),
    )


STAGE = significance
