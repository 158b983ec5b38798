"""Decision: choose the final model and evaluate it once on the untouched test set.

The rule (paper 001, section VI, which kept default J48 because tuned-vs-default was not
significant): take the model with the best mean of the primary metric; every model whose
Holm-adjusted corrected t-test against that best is *not* significant at ``alpha`` is "not
significantly worse"; among those, choose the **simplest**. "Simpler" is an explicit order:

1. ``preference``: labels listed there, in the given order, come before all other models
   (a user's own simplicity or deployment order);
2. otherwise the complexity of the zoo model, from ``complexity`` (default
   ``zero_r < one_r < naive_bayes < logistic < j48 < knn < svm < random_forest <
   gradient_boosting < mlp``); zoo names not in the list are treated as more complex than
   every listed one;
3. for the same zoo model, a default configuration (no parameter overrides and no
   ``"(tuned)"`` in its label) is simpler than a tuned/overridden one;
4. remaining ties: better mean first, then candidate order.

The chosen model is refitted on ``splits.train`` (every row but the test part: the CV pool plus,
with the dev/CV/test protocol, the dev rows) and scored once on ``splits.test``. Without a test
set the result says so and only the cross-validated figures are reported.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pandas as pd
from pydantic import Field

from workbench.engine.stage import StageParams, stage
from workbench.errors import ConfigError
from workbench.evaluation import FoldScores, ModelSpec, fit_predict_holdout
from workbench.stages.significance import SignificanceResult, holdout_seed
from workbench.stats import classification_scores, confusion_matrix, regression_scores

DEFAULT_COMPLEXITY = (
    "zero_r", "one_r", "naive_bayes", "logistic", "j48", "knn", "svm", "random_forest", "gradient_boosting", "mlp",
)
TEST_METRICS = ("accuracy", "kappa", "weighted_kappa", "quadratic_weighted_kappa", "balanced_accuracy", "macro_f1")


class DecisionParams(StageParams):
    """Parameters of the decision stage.

    Attributes
    ----------
    metric
        Metric the best model is chosen on (default: the significance stage's primary metric).
    alpha
        Level for "significantly worse than the best" (default: the significance stage's alpha).
        Applied to ``p_vs_best`` of the significance ranking: corrected t-tests of every model
        against the best, adjusted as one family with the significance stage's correction.
    preference
        Labels in order of preference (simplest first); they come before every unlisted model.
    complexity
        Zoo names from simplest to most complex; unlisted zoo names rank after all of them.
    """

    metric: str | None = None
    alpha: float | None = Field(None, gt=0, lt=1)
    preference: tuple[str, ...] = ()
    complexity: tuple[str, ...] = DEFAULT_COMPLEXITY


@dataclass(frozen=True)
class DecisionResult:
    """The chosen model, why, and its one evaluation on the untouched test set.

    Attributes
    ----------
    chosen, best
        Label of the chosen model and of the model with the best mean.
    spec, features
        ModelSpec and feature columns of the chosen model (what a later export needs).
    estimator
        The chosen model fitted on ``splits.train`` (picklable scikit-learn estimator).
    fold_scores
        The chosen model's FoldScores on the shared folds (out-of-fold predictions).
    candidates
        One row per candidate: mean, std, p_vs_best, not_worse, is_default, complexity key, chosen.
    reasoning, rule
        Plain-text explanation of this choice, and the general rule.
    metric, alpha
        What "best" and "significantly worse" were judged on.
    has_test
        Whether the protocol has an untouched test set.
    test_metrics
        Accuracy, kappa, weighted kappas, balanced accuracy, macro F1 on the test set (None without).
    test_confusion
        Counts, true class (rows) x predicted class (columns), or None.
    per_class
        Per-class precision, recall, F1 and support on the test set, or None.
    test_predictions, test_rows
        Predicted labels and their row positions, or None.
    cv_summary
        Mean and std over the shared folds of the chosen model's metrics.
    tuned_vs_default
        Rows of the significance pairs table comparing each tuned model with its default, or None.
    """

    chosen: str
    best: str
    spec: ModelSpec
    features: tuple[str, ...]
    estimator: Any
    fold_scores: FoldScores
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
    cv_summary: dict[str, float] = field(default_factory=dict)
    tuned_vs_default: pd.DataFrame | None = None
    notes: tuple[str, ...] = ()


def is_default_config(label: str, spec: ModelSpec) -> bool:
    """A default configuration: no parameter overrides and not labelled as tuned."""
    return not spec.params and "(tuned)" not in label


def complexity_key(label: str, spec: ModelSpec, params: DecisionParams) -> tuple[int, int, int]:
    """Sort key of "simpler": (preference position, zoo complexity position, default=0/tuned=1)."""
    pref = params.preference.index(label) if label in params.preference else len(params.preference)
    zoo = params.complexity.index(spec.name) if spec.name in params.complexity else len(params.complexity)
    return pref, zoo, 0 if is_default_config(label, spec) else 1


def per_class_table(cm: np.ndarray, classes: tuple[str, ...]) -> pd.DataFrame:
    """Precision (column-wise), recall (row-wise), F1 and support from a confusion matrix (rows = truth)."""
    cm = np.asarray(cm, dtype=float)
    diag = np.diag(cm)
    support = cm.sum(axis=1)
    predicted = cm.sum(axis=0)
    with np.errstate(invalid="ignore", divide="ignore"):
        precision = np.where(predicted > 0, diag / predicted, np.nan)
        recall = np.where(support > 0, diag / support, np.nan)
        f1 = np.where(support + predicted > 0, 2 * diag / (support + predicted), np.nan)
    return pd.DataFrame({"class": list(classes), "precision": precision, "recall": recall, "f1": f1,
                         "support": support.astype(int), "predicted": predicted.astype(int)})


def _tuned_vs_default(sig: SignificanceResult, tuning: Any) -> pd.DataFrame | None:
    tuned = [lab for lab in sig.labels if sig.source.get(lab) == "tuning" or "(tuned)" in lab]
    if tuning is not None:
        tuned = [lab for lab in tuned if lab in (getattr(tuning, "scores", None) or {})] or tuned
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


@dataclass(frozen=True)
class _RefitJob:
    spec: ModelSpec
    dataset: Any
    train: np.ndarray
    test: np.ndarray
    seed: int
    features: tuple[str, ...]


def _refit_job(job: _RefitJob):
    return fit_predict_holdout(job.spec, job.dataset, job.train, job.test, seed=job.seed, features=job.features)


def _refit(ctx, spec: ModelSpec, train, test, seed: int, features: tuple[str, ...]):
    """The final fit, through the executor (a worker's capped thread pool; a Dask worker when scaled out)."""
    job = _RefitJob(spec, ctx.dataset, np.asarray(train), np.asarray(test), seed, tuple(features))
    return ctx.executor.map(_refit_job, [job])[0]


@stage("decision", version=1, params=DecisionParams)
def decision(ctx, params: DecisionParams, *, significance: SignificanceResult, tuning=None) -> DecisionResult:
    """Best model unless a simpler one is not significantly worse; refit on train, score once on test."""
    ds, splits = ctx.dataset, ctx.splits
    sig = significance
    metric = params.metric or sig.metric
    if metric not in sig.comparisons:
        raise ConfigError(f"decision.metric: expected one of the significance stage's metrics "
                          f"{list(sig.comparisons)}, got {metric!r}")
    alpha = params.alpha if params.alpha is not None else sig.alpha
    comp = sig.comparisons[metric]
    ranking = comp.ranking
    best = comp.best
    sign = 1.0 if comp.higher_is_better else -1.0

    rows = []
    for order, lab in enumerate(sig.labels):
        p = float(ranking.loc[lab, "p_vs_best"])
        not_worse = lab == best or (not math.isnan(p) and p >= alpha)
        key = complexity_key(lab, sig.specs[lab], params)
        rows.append({"model": lab, "mean": float(ranking.loc[lab, "mean"]), "std": float(ranking.loc[lab, "std"]),
                     "p_vs_best": p, "not_worse": not_worse, "is_default": is_default_config(lab, sig.specs[lab]),
                     "preference_rank": key[0], "complexity_rank": key[1], "tuned": key[2], "_order": order})
    cand = pd.DataFrame(rows)
    eligible = cand[cand["not_worse"]].copy()
    eligible["_neg_mean"] = -sign * eligible["mean"]
    eligible = eligible.sort_values(["preference_rank", "complexity_rank", "tuned", "_neg_mean", "_order"],
                                    kind="stable")
    chosen = str(eligible["model"].iloc[0])
    cand["chosen"] = cand["model"] == chosen
    cand = cand.drop(columns="_order").sort_values("mean", ascending=not comp.higher_is_better,
                                                   kind="stable").reset_index(drop=True)

    others = [m for m in eligible["model"] if m != chosen]
    b_row = cand.set_index("model").loc[best]
    if chosen == best:
        reasoning = (f"'{best}' has the best mean {metric} ({b_row['mean']:.4f}) and no simpler model is within "
                     f"reach: every simpler candidate is significantly worse (Holm-adjusted corrected t-test, "
                     f"alpha = {alpha:g}).")
        if others:
            reasoning += f" Not significantly worse but more complex: {', '.join(others)}."
    else:
        c_row = cand.set_index("model").loc[chosen]
        reasoning = (f"'{best}' has the best mean {metric} ({b_row['mean']:.4f}), but '{chosen}' "
                     f"({c_row['mean']:.4f}) is not significantly worse (adjusted p = {c_row['p_vs_best']:.4g} "
                     f">= alpha = {alpha:g}, corrected resampled t-test, {sig.correction}) and is simpler, so "
                     f"'{chosen}' is chosen (as paper 001 kept default J48 over its tuned variant).")
    rule = ("Among the models not significantly worse than the best by mean "
            f"{metric} ({sig.correction}-adjusted corrected resampled t-test against the best, alpha = {alpha:g}), "
            "choose the simplest: first by the 'preference' list"
            + (f" ({', '.join(params.preference)})" if params.preference else " (empty)")
            + ", then by zoo complexity " + " < ".join(params.complexity)
            + " (unlisted models last), then a default configuration before its tuned variant, then the better mean.")

    spec = sig.specs[chosen]
    fs = sig.scores[chosen]
    features = tuple(fs.features)
    cv_summary = {f"{m}_{k}": (fs.mean(m) if k == "mean" else fs.std(m)) for m in fs.metrics for k in ("mean", "std")}
    notes = list()
    seed = holdout_seed(ctx, chosen)
    test = splits.test
    has_test = test is not None and len(test) > 0
    if has_test:
        est, pred, value, _ = _refit(ctx, spec, splits.train, test, seed, features)
        pred = np.asarray(pred, dtype=object)
        y_test = ds.y[test]
        if ds.task == "classification":
            classes = tuple(ds.classes)
            scores = classification_scores(y_test, pred, classes)
            test_metrics = {k: float(scores[k]) for k in TEST_METRICS}
            if value is not None:
                test_metrics.update(regression_scores(ds.y_continuous[test], value))
            cm = confusion_matrix(y_test, pred, classes)
            test_confusion = pd.DataFrame(cm, index=pd.Index(classes, name="true"),
                                          columns=pd.Index(classes, name="predicted"))
            per_class = per_class_table(cm, classes)
        else:
            test_metrics = regression_scores(y_test, np.asarray(pred, float))
            test_confusion = per_class = None
        notes.append(f"Refitted '{chosen}' on the {len(splits.train)} training rows and evaluated once on the "
                     f"{len(test)} untouched test rows.")
    else:
        # No test part: fit the deployable model on every CV row; fit_predict_holdout predicts at least one
        # row, which is discarded (it is not a test score).
        train = splits.train
        est, _, _, _ = _refit(ctx, spec, train, train[:1], seed, features)
        pred = test_metrics = test_confusion = per_class = None
        notes.append(f"The '{splits.protocol}' protocol has no untouched test set: the final model is fitted on all "
                     f"{len(train)} CV rows and only cross-validated figures are reported.")

    return DecisionResult(
        chosen=chosen, best=best, spec=spec, features=features, estimator=est, fold_scores=fs, candidates=cand,
        reasoning=reasoning, rule=rule, metric=metric, alpha=alpha, has_test=has_test, test_metrics=test_metrics,
        test_confusion=test_confusion, per_class=per_class, test_predictions=pred,
        test_rows=None if not has_test else np.asarray(test), cv_summary=cv_summary,
        tuned_vs_default=_tuned_vs_default(sig, tuning), notes=tuple(notes),
    )


STAGE = decision
