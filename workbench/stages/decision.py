"""Decision: choose the final model by practical equivalence, then read the test set once.

The rule (``rule: rope``, the default) takes the model with the best mean of the primary metric
and, for every other candidate, the posterior probability that it is **not practically worse**
than that best: the Bayesian correlated t-test for repeated cross-validation [CB2015]_
(:func:`~workbench.stats.probability_not_worse`) on the shared folds, with a region of practical
equivalence (ROPE) of ``rope[metric]`` (default one accuracy point, 0.01). Among the best and
every model with ``P(not worse by more than the ROPE) >= min_probability`` (default 0.95), choose
the **simplest**; with none, the best. A model 4 points worse on 5 folds is *not* equivalent even
when no test can call it significantly worse: absence of evidence is not evidence of absence.

The frequentist rule of paper 001 (section VI: default J48 kept because tuned-vs-default was not
significant) is computed beside it (``rule: holm`` makes it the choice): a model is "not
significantly worse" when its Holm-adjusted corrected resampled t-test [NB2003]_ against the best
has ``p > alpha`` (Weka's boundary: ``p <= alpha`` is significant). When the two rules choose
differently the result says which and why (typically "not significant, but probably worse: low
power with 5 folds").

"Simpler" is an explicit order:

1. ``preference``: labels listed there, in the given order, come before all other models;
2. the zoo model's place in ``complexity`` (default ``zero_r < one_r < naive_bayes < logistic <
   j48 < knn < svm < random_forest < gradient_boosting < mlp``; unlisted names come last);
3. for the same zoo model, a default configuration (no parameter overrides, no ``"(tuned)"``
   in its label) before a tuned/overridden one;
4. remaining ties: better mean first, then candidate order.

:func:`choose_model` is the rule as a pure function of per-model fold scores (no data, no test
set, no context): the nested estimate re-runs it inside every outer fold.

After the choice, the chosen model is refitted on ``splits.train`` (every row but the test part)
and, only then and only here, the untouched test set is read (:mod:`workbench.stages._post_decision`):
the chosen model's test metrics with a Wilson interval, and McNemar's test of the chosen model
against the runner-up and against its default configuration, each fitted on the same rows.

References
----------
.. [CB2015] G. Corani and A. Benavoli, "A Bayesian approach for comparing cross-validated
   algorithms on multiple data sets", Machine Learning 100(2):285-304, 2015.
.. [NB2003] C. Nadeau and Y. Bengio, "Inference for the generalization error", Machine Learning
   52(3):239-281, 2003.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np
import pandas as pd
from numpy.typing import ArrayLike
from pydantic import Field, field_validator

from workbench.engine.contracts import ScoredModels
from workbench.engine.stage import StageParams, stage
from workbench.errors import ConfigError
from workbench.evaluation import FoldScores, ModelSpec
from workbench.stages._decision_text import disagreement_text, reasoning_text, rule_text
from workbench.stages._post_decision import (
    TestSetEvaluation,
    evaluate_after_decision,
    is_default_config,
    per_class_table,  # noqa: F401  (re-exported for error_analysis)
)
from workbench.stages.context import StageContext
from workbench.stages.significance import SignificanceResult
from workbench.stats import HIGHER_IS_BETTER, adjust_pvalues, corrected_ttest, probability_not_worse
from workbench.stats.intervals import corrected_cv_interval
from workbench.stats.significance_rule import is_significant

DEFAULT_COMPLEXITY = (
    "zero_r", "one_r", "naive_bayes", "logistic", "j48", "knn", "svm", "random_forest", "gradient_boosting", "mlp",
)
#: ROPE half-widths used when the study sets none: one point (0.01) on the 0-1 scale of the
#: proportion-like metrics. Error metrics (MAE, RMSE) are in the target's units and have no default.
DEFAULT_ROPE: dict[str, float] = {
    "accuracy": 0.01, "balanced_accuracy": 0.01, "macro_f1": 0.01, "kappa": 0.01, "weighted_kappa": 0.01,
    "quadratic_weighted_kappa": 0.01, "r2": 0.01,
}


class DecisionParams(StageParams):
    """Parameters of the decision stage.

    Attributes
    ----------
    rule
        ``rope`` (default): simplest model practically equivalent to the best (Bayesian correlated
        t-test with a ROPE); ``holm``: simplest model not significantly worse (paper 001). Both are
        always computed and compared; this says which one chooses.
    rope
        Metric -> half-width of the region of practical equivalence, in the metric's units
        (``{accuracy: 0.01}`` = one accuracy point). Merged over the defaults (0.01 for accuracy,
        balanced accuracy, macro F1, the kappas and R^2); MAE/RMSE need a value when they decide.
    min_probability
        Posterior probability of "not practically worse than the best" a simpler model needs.
    metric
        Metric the best model is chosen on (default: the significance stage's primary metric).
    alpha
        Level of the Holm rule (default: the significance stage's alpha); ``p <= alpha`` is
        significantly worse, as Weka's tester decides.
    preference
        Labels in order of preference (simplest first); they come before every unlisted model.
    complexity
        Zoo names from simplest to most complex; unlisted zoo names rank after all of them.
    mcnemar
        After the choice, McNemar's test on the test set of the chosen model against the
        runner-up and against its default configuration (classification with a test set).
    refit
        Fit the deployable model (the chosen one on ``splits.train``); off in the nested
        estimate's inner chain, which refits each pick itself (``estimator`` is then None).
    """

    rule: Literal["rope", "holm"] = "rope"
    rope: dict[str, float] = Field(default_factory=dict)
    min_probability: float = Field(0.95, gt=0.5, lt=1)
    metric: str | None = None
    alpha: float | None = Field(None, gt=0, lt=1)
    preference: tuple[str, ...] = ()
    complexity: tuple[str, ...] = DEFAULT_COMPLEXITY
    mcnemar: bool = True
    refit: bool = True

    @field_validator("rope")
    @classmethod
    def _check_rope(cls, value: dict[str, float]) -> dict[str, float]:
        for metric, width in value.items():
            if metric not in HIGHER_IS_BETTER:
                raise ValueError(f"rope: unknown metric {metric!r}; expected one of {sorted(HIGHER_IS_BETTER)}")
            if not (math.isfinite(width) and width >= 0):
                raise ValueError(f"rope.{metric}: expected a finite half-width >= 0, got {width!r}")
        return value

    def rope_for(self, metric: str) -> float:
        """The ROPE half-width of ``metric`` (study setting, else the default); ConfigError when neither."""
        if metric in self.rope:
            return float(self.rope[metric])
        if metric in DEFAULT_ROPE:
            return DEFAULT_ROPE[metric]
        raise ConfigError(f"decision.rope.{metric}: no default region of practical equivalence for {metric!r} "
                          f"(it is in the target's units); set e.g. decision: {{rope: {{{metric}: 1.0}}}}, "
                          f"or decision: {{rule: holm}}")


@dataclass(frozen=True)
class Choice:
    """The outcome of :func:`choose_model`: the chosen model, the two rules' choices and why.

    Attributes
    ----------
    chosen, best
        The chosen label (by ``rule``) and the label with the best mean.
    rope_choice, holm_choice
        What each rule chooses.
    rule, metric, higher_is_better, rope, min_probability, alpha, correction, n_folds
        The settings the choice used (``n_folds`` = paired results per model).
    candidates
        One row per model, best mean first: ``mean`` with its corrected 95 % interval
        (``ci_low``/``ci_high``), ``diff_vs_best`` (mean of model - best) with its interval,
        ``p_vs_best`` (adjusted corrected t-test), ``significantly_worse``,
        ``p_practically_worse`` (posterior mass beyond the ROPE), ``p_not_worse``, ``equivalent``,
        ``is_default``, the simplicity keys and ``chosen``/``holm_choice``.
    reasoning, agreement, rule_text
        Why this model; whether and why the two rules disagree; the general rule.
    """

    chosen: str
    best: str
    rope_choice: str
    holm_choice: str
    rule: str
    metric: str
    higher_is_better: bool
    rope: float
    min_probability: float
    alpha: float
    correction: str
    n_folds: int
    candidates: pd.DataFrame
    reasoning: str
    agreement: str
    rule_text: str

    @property
    def disagree(self) -> bool:
        """True when the ROPE rule and the Holm rule choose different models."""
        return self.rope_choice != self.holm_choice


def complexity_key(label: str, spec: ModelSpec, params: DecisionParams) -> tuple[int, int, int]:
    """Sort key of "simpler": (preference position, zoo complexity position, default=0/tuned=1)."""
    pref = params.preference.index(label) if label in params.preference else len(params.preference)
    zoo = params.complexity.index(spec.name) if spec.name in params.complexity else len(params.complexity)
    return pref, zoo, 0 if is_default_config(label, spec) else 1


def choose_model(scores: Mapping[str, ArrayLike], specs: Mapping[str, ModelSpec], params: DecisionParams, *,
                 metric: str, test_train_ratio: float, correction: str = "holm",
                 alpha: float | None = None) -> Choice:
    """The decision rule as a pure function: per-model fold scores + specs + params -> the choice.

    Parameters
    ----------
    scores
        Label -> per-fold scores of ``metric`` on the same folds, in candidate order.
    specs
        Label -> ModelSpec (its zoo name and parameter overrides decide "simpler").
    params
        The decision parameters (rule, ROPE, minimum probability, simplicity order).
    metric
        Name of the scored metric (direction from :data:`~workbench.stats.HIGHER_IS_BETTER`).
    test_train_ratio
        ``n_test / n_train`` of the folds (both tests' Nadeau-Bengio correction).
    correction, alpha
        Multiple-comparison correction and level of the Holm rule; ``params.alpha`` wins when set.

    Returns
    -------
    Choice
    """
    labels = list(scores)
    if not labels:
        raise ConfigError("stage 'decision': no candidate models to choose from")
    missing = [lab for lab in labels if lab not in specs]
    if missing:
        raise ConfigError(f"stage 'decision': no ModelSpec for candidates {missing}")
    level = params.alpha if params.alpha is not None else (alpha if alpha is not None else 0.05)
    hib = HIGHER_IS_BETTER.get(metric, True)
    sign = 1.0 if hib else -1.0
    # The Holm rule needs no ROPE: without one for this metric the Bayesian side is left out.
    rope = params.rope_for(metric) if params.rule == "rope" or metric in params.rope or metric in DEFAULT_ROPE \
        else math.nan
    arrays = {lab: np.asarray(scores[lab], dtype=float).ravel() for lab in labels}
    means = {lab: float(arrays[lab].mean()) for lab in labels}
    best = sorted(labels, key=lambda lab: -sign * means[lab])[0]  # stable: candidate order on ties
    others = [lab for lab in labels if lab != best]
    tests = {lab: corrected_ttest(arrays[lab], arrays[best], test_train_ratio=test_train_ratio) for lab in others}
    p_adj = dict(zip(others, adjust_pvalues([tests[lab].p_value for lab in others], correction), strict=True)) \
        if others else {}
    bayes = {lab: probability_not_worse(arrays[best], arrays[lab], rope=rope, test_train_ratio=test_train_ratio,
                                        higher_is_better=hib) for lab in others} if not math.isnan(rope) else {}
    rows = []
    for order, lab in enumerate(labels):
        ci = corrected_cv_interval(arrays[lab], test_train_ratio)
        t = tests.get(lab)
        p_worse = bayes[lab].p_a_better if lab in bayes else (0.0 if lab == best else math.nan)
        key = complexity_key(lab, specs[lab], params)
        rows.append({
            "model": lab, "mean": means[lab], "ci_low": ci.low, "ci_high": ci.high,
            "diff_vs_best": t.mean_diff if t else 0.0, "diff_ci_low": t.ci_low if t else 0.0,
            "diff_ci_high": t.ci_high if t else 0.0, "p_vs_best": p_adj.get(lab, math.nan),
            "significantly_worse": bool(lab in p_adj and is_significant(p_adj[lab], level)),
            "p_practically_worse": p_worse, "p_not_worse": 1.0 - p_worse,
            "equivalent": bool(lab == best or (not math.isnan(p_worse) and 1.0 - p_worse >= params.min_probability)),
            "is_default": is_default_config(lab, specs[lab]), "preference_rank": key[0], "complexity_rank": key[1],
            "tuned": key[2], "_order": order,
        })
    cand = pd.DataFrame(rows)

    def simplest(mask: pd.Series) -> str:
        pool = cand[mask].assign(_neg_mean=lambda f: -sign * f["mean"])
        pool = pool.sort_values(["preference_rank", "complexity_rank", "tuned", "_neg_mean", "_order"], kind="stable")
        return str(pool["model"].iloc[0])

    holm_choice = simplest(~cand["significantly_worse"])
    rope_choice = simplest(cand["equivalent"]) if not math.isnan(rope) else holm_choice
    chosen = rope_choice if params.rule == "rope" else holm_choice
    cand["chosen"] = cand["model"] == chosen
    cand["holm_choice"] = cand["model"] == holm_choice
    cand["rope_choice"] = cand["model"] == rope_choice
    cand = cand.drop(columns="_order").sort_values("mean", ascending=not hib, kind="stable").reset_index(drop=True)
    n = int(arrays[best].size)
    settings = dict(metric=metric, rope=rope, min_probability=params.min_probability, alpha=level,
                    correction=correction, n_folds=n)
    table = cand.set_index("model")
    return Choice(
        chosen=chosen, best=best, rope_choice=rope_choice, holm_choice=holm_choice, rule=params.rule,
        higher_is_better=hib, candidates=cand,
        reasoning=reasoning_text(table, chosen, best, params.rule, **settings),
        agreement=disagreement_text(table, rope_choice, holm_choice, best, params.rule, **settings),
        rule_text=rule_text(params.rule, params.preference, params.complexity, **settings), **settings,
    )


@dataclass(frozen=True)
class DecisionResult:
    """The chosen model, why, and its one evaluation on the untouched test set (after the choice).

    Attributes
    ----------
    chosen, best
        Label of the chosen model and of the model with the best mean.
    spec, features
        ModelSpec and feature columns of the chosen model (what a later export needs).
    estimator
        The chosen model fitted on ``splits.train`` (None when ``refit`` was off).
    fold_scores
        The chosen model's FoldScores on the shared folds (out-of-fold predictions).
    choice
        The full :class:`Choice` (both rules, posterior probabilities, intervals, reasons).
    candidates, reasoning, rule
        ``choice.candidates``, ``choice.reasoning`` and ``choice.rule_text``.
    metric, alpha
        What "best" and "significantly worse" were judged on.
    has_test
        Whether the protocol has an untouched test set.
    test_metrics, test_confusion, per_class, test_predictions, test_rows
        The chosen model on the test set (None without one): metrics, counts (true x predicted),
        per-class precision/recall/F1, predicted labels and their row positions.
    post_decision
        The post-decision test-set step: per-model test figures with Wilson intervals (chosen,
        runner-up, default configuration) and McNemar's tests (None without a test set).
    cv_summary
        Mean and std over the shared folds of the chosen model's metrics.
    cv_intervals
        Metric -> ``[low, high]`` corrected 95 % interval of the chosen model's CV mean.
    tuned_vs_default
        Rows of the significance pairs table comparing each tuned model with its default, or None.
    """

    chosen: str
    best: str
    spec: ModelSpec
    features: tuple[str, ...]
    estimator: Any
    fold_scores: FoldScores
    choice: Choice
    candidates: pd.DataFrame
    reasoning: str
    rule: str
    metric: str
    alpha: float
    has_test: bool
    test_metrics: dict[str, float] | None = None
    test_confusion: pd.DataFrame | None = None
    per_class: pd.DataFrame | None = None
    test_predictions: np.ndarray | None = None
    test_rows: np.ndarray | None = None
    post_decision: TestSetEvaluation | None = None
    cv_summary: dict[str, float] = field(default_factory=dict)
    cv_intervals: dict[str, list[float]] = field(default_factory=dict)
    tuned_vs_default: pd.DataFrame | None = None
    notes: tuple[str, ...] = ()


def _tuned_vs_default(sig: SignificanceResult, tuning: Any) -> pd.DataFrame | None:
    tuned = [lab for lab in sig.labels if sig.source.get(lab) == "tuning" or "(tuned)" in lab]
    if tuning is not None:
        tuned = [lab for lab in tuned if lab in tuning.scores] or tuned
    pairs = sig.primary.pairs
    rows = []
    for lab in tuned:
        spec = sig.specs[lab]
        base = lab.replace("(tuned)", "").strip()
        default = base if base in sig.scores and base != lab else next(
            (o for o in sig.labels if o != lab and sig.specs[o].name == spec.name and is_default_config(o, sig.specs[o])),
            None)
        if default is None:
            continue
        hit = pairs[((pairs.model_a == lab) & (pairs.model_b == default)) |
                    ((pairs.model_a == default) & (pairs.model_b == lab))]
        rows.append(hit.assign(tuned=lab, default=default))
    return pd.concat(rows, ignore_index=True) if rows else None


@stage("decision", version=2, params=DecisionParams)
def decision(ctx: StageContext, params: DecisionParams, *, significance: SignificanceResult,
             tuning: ScoredModels | None = None) -> DecisionResult:
    """Simplest model practically equivalent to the best (ROPE; Holm beside it); then the test set, once."""
    sig = significance
    metric = params.metric or sig.metric
    if metric not in sig.comparisons:
        raise ConfigError(f"decision.metric: expected one of the significance stage's metrics "
                          f"{list(sig.comparisons)}, got {metric!r}")
    choice = choose_model({lab: sig.scores[lab].metrics[metric] for lab in sig.labels}, sig.specs, params,
                          metric=metric, test_train_ratio=sig.test_train_ratio, correction=sig.correction,
                          alpha=sig.alpha)
    # Only now, with the choice fixed, is the test set read.
    if params.refit or (ctx.splits.test is not None and len(ctx.splits.test) > 0):
        estimator, post, notes = evaluate_after_decision(ctx, sig, choice, mcnemar=params.mcnemar)
    else:
        estimator, post, notes = None, None, ["The deployable model was not fitted (refit: false)."]
    fs = sig.scores[choice.chosen]
    cv_summary = {f"{m}_{k}": (fs.mean(m) if k == "mean" else fs.std(m)) for m in fs.metrics for k in ("mean", "std")}
    cv_intervals = {m: corrected_cv_interval(v, sig.test_train_ratio).as_list() for m, v in fs.metrics.items()
                    if len(v) > 1}
    return DecisionResult(
        chosen=choice.chosen, best=choice.best, spec=sig.specs[choice.chosen], features=tuple(fs.features),
        estimator=estimator, fold_scores=fs, choice=choice, candidates=choice.candidates, reasoning=choice.reasoning,
        rule=choice.rule_text, metric=metric, alpha=choice.alpha, has_test=post is not None,
        test_metrics=post.test_metrics if post else None, test_confusion=post.confusion if post else None,
        per_class=post.per_class if post else None, test_predictions=post.predictions if post else None,
        test_rows=post.rows if post else None, post_decision=post, cv_summary=cv_summary, cv_intervals=cv_intervals,
        tuned_vs_default=_tuned_vs_default(sig, tuning), notes=tuple(notes),
    )


STAGE = decision
