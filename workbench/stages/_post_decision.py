"""The decision stage's post-decision step: the one and only read of the untouched test set.

Called by :func:`workbench.stages.decision.decision` after :func:`~workbench.stages.decision.choose_model`
has fixed the choice from cross-validated scores alone. Three models are fitted on ``splits.train``
and predict ``splits.test`` once: the chosen model, the runner-up (the best mean among the other
candidates) and the chosen model's default configuration (when the chosen one is tuned or has
parameter overrides). Reported, all labelled post-decision:

- the chosen model's test metrics, confusion matrix and per-class precision/recall;
- each model's test accuracy with a Wilson 95 % interval (:func:`~workbench.stats.intervals.wilson_interval`)
  beside its cross-validated mean with the corrected interval;
- McNemar's test [Diet1998]_ of the chosen model against each of the other two, with the
  difference of accuracies and its matched-pairs interval
  (:func:`~workbench.stats.mcnemar.paired_difference_interval`); ``p <= alpha`` is significant.

These figures never feed back into the choice. Without a test set only the deployable model is
fitted (on every training row).

References
----------
.. [Diet1998] T. G. Dietterich, "Approximate statistical tests for comparing supervised
   classification learning algorithms", Neural Computation 10(7):1895-1923, 1998.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd

from workbench.evaluation import ModelSpec
from workbench.evaluation.cross_validation import HoldoutJob, run_holdout_job
from workbench.stages.significance import SignificanceResult, holdout_seed
from workbench.stats import (
    adjust_pvalues,
    classification_scores,
    confusion_matrix,
    mcnemar_test,
    regression_scores,
)
from workbench.stats.intervals import corrected_cv_interval, wilson_interval
from workbench.stats.mcnemar import paired_difference_interval
from workbench.stats.significance_rule import is_significant

TEST_METRICS = ("accuracy", "kappa", "weighted_kappa", "quadratic_weighted_kappa", "balanced_accuracy", "macro_f1")
MCNEMAR_COLUMNS = ["model_a", "model_b", "role_b", "accuracy_a", "accuracy_b", "diff", "diff_ci_low", "diff_ci_high",
                   "b", "c", "statistic", "p", "p_adjusted", "significant", "method", "n"]


def is_default_config(label: str, spec: ModelSpec) -> bool:
    """A default configuration: no parameter overrides and not labelled as tuned."""
    return not spec.params and "(tuned)" not in label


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


@dataclass(frozen=True)
class TestSetEvaluation:
    """What the single read of the test set gave, after the decision.

    Attributes
    ----------
    rows
        Row positions of the test set.
    predictions
        The chosen model's predicted labels (or values) on ``rows``.
    test_metrics
        The chosen model's test metrics.
    confusion, per_class
        The chosen model's confusion counts (true x predicted) and per-class table (classification).
    figures
        One row per model (``role``: chosen, runner-up, default configuration): CV mean of the
        decision metric with its corrected interval, test figure(s) with the Wilson interval of
        test accuracy.
    mcnemar
        Chosen vs runner-up and vs default: McNemar's b, c, p (adjusted over these comparisons),
        the accuracy difference with its matched-pairs interval; None for regression or when off.
    alpha
        Level the McNemar p-values are judged at (``p_adjusted <= alpha``).
    """

    rows: np.ndarray
    predictions: np.ndarray
    test_metrics: dict[str, float]
    confusion: pd.DataFrame | None
    per_class: pd.DataFrame | None
    figures: pd.DataFrame
    mcnemar: pd.DataFrame | None
    alpha: float


def comparison_models(sig: SignificanceResult, choice) -> list[tuple[str, str, ModelSpec, tuple[str, ...]]]:
    """``(role, label, spec, features)`` of the chosen model, the runner-up and the default configuration.

    The runner-up is the best mean among the other candidates on the decision metric; the default
    configuration is the candidate of the chosen zoo model without overrides, or that model built
    with its defaults on the chosen features when no candidate is. A model in two roles is fitted once.
    """
    chosen = choice.chosen
    spec, features = sig.specs[chosen], tuple(sig.scores[chosen].features)
    out = [("chosen", chosen, spec, features)]
    others = [str(m) for m in choice.candidates["model"] if m != chosen]  # best mean first
    if others:
        out.append(("runner-up", others[0], sig.specs[others[0]], tuple(sig.scores[others[0]].features)))
    if not is_default_config(chosen, spec):
        default = next((lab for lab in sig.labels if lab != chosen and sig.specs[lab].name == spec.name
                        and is_default_config(lab, sig.specs[lab])), None)
        if default is not None:
            out.append(("default configuration", default, sig.specs[default], tuple(sig.scores[default].features)))
        else:
            label = f"{spec.name} (default)"
            out.append(("default configuration", label, ModelSpec(name=spec.name, label=label, max_train_rows=spec.max_train_rows),
                        features))
    merged: dict[str, list] = {}
    for role, label, s, f in out:
        if label in merged:
            merged[label][0] += " and " + role
        else:
            merged[label] = [role, label, s, f]
    return [tuple(v) for v in merged.values()]


def _figures(sig, choice, models, preds, ds, test) -> pd.DataFrame:
    cand = choice.candidates.set_index("model")
    y = ds.y[test]
    rows = []
    for (role, label, _, _), pred in zip(models, preds, strict=True):
        row: dict[str, Any] = {"role": role, "model": label, "cv_metric": choice.metric}
        if label in cand.index:
            row.update(cv_mean=cand.loc[label, "mean"], cv_ci_low=cand.loc[label, "ci_low"],
                       cv_ci_high=cand.loc[label, "ci_high"])
        elif label in sig.scores and len(sig.scores[label].metrics[choice.metric]) > 1:
            ci = corrected_cv_interval(sig.scores[label].metrics[choice.metric], sig.test_train_ratio)
            row.update(cv_mean=ci.estimate, cv_ci_low=ci.low, cv_ci_high=ci.high)
        else:
            row.update(cv_mean=np.nan, cv_ci_low=np.nan, cv_ci_high=np.nan)
        if ds.task == "classification":
            correct = int(np.sum(np.asarray(pred, dtype=object) == np.asarray(y, dtype=object)))
            w = wilson_interval(correct, len(test))
            scores = classification_scores(y, np.asarray(pred, dtype=object), tuple(ds.classes))
            row.update(test_accuracy=w.estimate, test_ci_low=w.low, test_ci_high=w.high,
                       test_kappa=float(scores["kappa"]))
        else:
            reg = regression_scores(np.asarray(y, float), np.asarray(pred, float))
            row.update({f"test_{k}": float(v) for k, v in reg.items()})
        rows.append(row)
    return pd.DataFrame(rows)


def _mcnemar(models, preds, y, correction: str, alpha: float) -> pd.DataFrame:
    y = np.asarray(y, dtype=object)
    a_pred = np.asarray(preds[0], dtype=object)
    rows = []
    for (role, label, _, _), pred in zip(models[1:], preds[1:], strict=True):
        pred = np.asarray(pred, dtype=object)
        res = mcnemar_test(y, a_pred, pred)
        ci = paired_difference_interval(res.b, res.c, res.n)
        rows.append([models[0][1], label, role, float(np.mean(a_pred == y)), float(np.mean(pred == y)), ci.estimate,
                     ci.low, ci.high, res.b, res.c, res.statistic, res.p_value, np.nan, False, res.method, res.n])
    table = pd.DataFrame(rows, columns=MCNEMAR_COLUMNS)
    if len(table):
        table["p_adjusted"] = adjust_pvalues(table["p"].to_numpy(), correction)
        table["significant"] = is_significant(table["p_adjusted"].to_numpy(), alpha)
    return table


def evaluate_after_decision(ctx, sig: SignificanceResult, choice, *, mcnemar: bool = True):
    """Fit the chosen model on ``splits.train``; with a test set, read it once for the post-decision figures.

    Returns
    -------
    (estimator, TestSetEvaluation or None, notes)
        The chosen model fitted on the training rows (the deployable model), the test-set
        evaluation (None without a test set) and what was done.
    """
    ds, splits = ctx.dataset, ctx.splits
    chosen = choice.chosen
    test = splits.test
    if test is None or len(test) == 0:
        # Fit the deployable model on every CV row; fit_predict_holdout predicts at least one row,
        # which is discarded (it is not a test score).
        train = np.asarray(splits.train)
        job = HoldoutJob(sig.specs[chosen], ds, train, train[:1], holdout_seed(ctx, sig.specs[chosen]),
                        tuple(sig.scores[chosen].features))
        est = ctx.executor.map(run_holdout_job, [job])[0][0]
        return est, None, [f"The '{splits.protocol}' protocol has no untouched test set: the final model is fitted on "
                           f"all {len(train)} CV rows and only cross-validated figures are reported."]
    models = comparison_models(sig, choice)
    jobs = [HoldoutJob(spec, ds, np.asarray(splits.train), np.asarray(test), holdout_seed(ctx, spec), feats)
            for _, label, spec, feats in models]
    with ctx.progress.task("decision: post-decision fits on train, one read of the test set", len(jobs)) as advance:
        outputs = ctx.executor.map(run_holdout_job, jobs, on_done=advance)
    est = outputs[0][0]
    preds = [np.asarray(o[1], dtype=object) if ds.task == "classification" else np.asarray(o[1], float)
             for o in outputs]
    values = [o[2] for o in outputs]
    y_test = ds.y[test]
    confusion = per_class = None
    if ds.task == "classification":
        classes = tuple(ds.classes)
        scores = classification_scores(y_test, preds[0], classes)
        test_metrics = {k: float(scores[k]) for k in TEST_METRICS}
        if values[0] is not None:
            test_metrics.update(regression_scores(ds.y_continuous[test], values[0]))
        cm = confusion_matrix(y_test, preds[0], classes)
        confusion = pd.DataFrame(cm, index=pd.Index(classes, name="true"), columns=pd.Index(classes, name="predicted"))
        per_class = per_class_table(cm, classes)
    else:
        test_metrics = regression_scores(np.asarray(y_test, float), preds[0])
    table = (_mcnemar(models, preds, y_test, sig.correction, choice.alpha)
             if mcnemar and ds.task == "classification" and len(models) > 1 else None)
    notes = [f"Post-decision: '{chosen}'" + "".join(f", the {role} '{label}'" for role, label, _, _ in models[1:])
             + f" refitted on the {len(splits.train)} training rows and evaluated once on the {len(test)} untouched "
             "test rows, after the choice was fixed from cross-validated scores; these figures never feed back "
             "into it."]
    if table is not None:
        notes.append(f"McNemar p-values {sig.correction}-adjusted over the {len(table)} post-decision comparison(s); "
                     f"significant when p_adjusted <= {choice.alpha:g}.")
    if is_default_config(chosen, sig.specs[chosen]):
        notes.append(f"'{chosen}' is itself a default configuration: no separate default to compare with.")
    evaluation = TestSetEvaluation(
        rows=np.asarray(test), predictions=preds[0], test_metrics=test_metrics, confusion=confusion,
        per_class=per_class, figures=_figures(sig, choice, models, preds, ds, test), mcnemar=table,
        alpha=choice.alpha)
    return est, evaluation, notes
