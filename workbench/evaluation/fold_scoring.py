"""Scoring the fold fits of one model: per-fold metrics and out-of-fold predictions.

Classification studies score accuracy, kappa (the :data:`~workbench.stats.metrics.UNDEFINED_KAPPA`
rule on a fold where it is undefined), weighted kappa, balanced accuracy and macro F1; a
regressor on a classification study is scored on its discretised predictions plus MAE/RMSE/R^2 on
the continuous target; regression studies score MAE, RMSE and R^2.
"""

from __future__ import annotations

import numpy as np

from workbench.data.splits import Splits
from workbench.errors import UserError
from workbench.estimators.discretised import class_codes
from workbench.evaluation.fold_fit import FitPlan
from workbench.evaluation.fold_scores import FoldScores
from workbench.stats.metrics import (
    UNDEFINED_KAPPA,
    classification_scores,
    confusion_from_codes,
    regression_scores,
    scores_from_confusion,
)

#: Class code of each continuous value (the workbench's one edge convention).
discretise_codes = class_codes


def _codes(values: np.ndarray, labels: tuple[str, ...]) -> np.ndarray:
    """Index of each value in ``labels`` (-1 for a value that is not one of them).

    One vectorised comparison per class: a study has a handful of classes, and this is ~3x faster
    than a hash lookup (pandas) or a Python loop on a fold's few thousand labels."""
    values = np.asarray(values)
    codes = np.full(len(values), -1, np.int16)
    for i, lab in enumerate(labels):
        codes[values == lab] = i
    return codes


def _finite_predictions(pred: np.ndarray, test: np.ndarray, where: str) -> None:
    """A regressor's predictions on one fold, refused when one is NaN or infinite (naming the fit and the row)."""
    bad = ~np.isfinite(np.asarray(pred, dtype=float))
    if bad.any():
        k = int(np.flatnonzero(bad)[0])
        raise UserError(f"{where}: the model predicted {float(pred[k])!r} for test row {int(test[k])} "
                        f"({int(bad.sum())} of {len(pred)} predictions non-finite), so no metric of this fold is "
                        "defined; the model diverged or its input has extreme values there")


def _finite_scores(scores: dict[str, float], where: str) -> None:
    """One fold's metric values, refused when one is NaN or infinite (naming the fit and the metric).

    A metric with an undefined case has its rule where it is computed (kappa:
    :data:`~workbench.stats.metrics.UNDEFINED_KAPPA`; R^2 on a constant-target fold: scikit-learn's
    ``force_finite`` value, :func:`~workbench.stats.metrics.regression_scores`), so a value that
    is still non-finite has no defined meaning; carried on, it would surface later as an interval's
    or a test's "expected finite scores" without the fold.
    """
    for name, value in scores.items():
        if not np.isfinite(value):
            raise UserError(f"{where}: metric {name!r} is {float(value)!r} on this fold (from finite predictions); "
                            "a mean, an interval or a test over the folds is not defined with it")


def score_folds(plan: FitPlan, outputs: list, dataset, splits: Splits) -> FoldScores:
    """Score each fold's predictions (``outputs`` of ``plan.jobs``) into the model's :class:`FoldScores`.

    Raises
    ------
    UserError
        A non-finite prediction of a regressor, or a non-finite metric value, naming the model, the
        repeat, the fold and its test runs (:func:`~workbench.evaluation.fold_fit.describe_fit`) and
        the metric or the row.
    """
    labels, fold_ids, y_fit = plan.labels, plan.fold_ids, plan.y_fit
    y_true = dataset.y
    n_rep = max(f.repeat for f in splits.folds) + 1
    metrics: dict[str, list[float]] = {}
    oof = np.full((n_rep, splits.n_rows), -1, np.int16) if labels else None
    oof_value = (np.full((n_rep, splits.n_rows), np.nan, np.float32)
                 if (plan.regressor_on_classes or not labels) else None)
    true_codes = None
    for job, i, (pred, _, _) in zip(plan.jobs, fold_ids, outputs, strict=True):
        fold = splits.folds[i]
        if plan.regressor_on_classes or not labels:
            _finite_predictions(pred, fold.test, job.where)
        if labels:
            if plan.regressor_on_classes:
                codes = discretise_codes(pred, dataset.class_edges)
                oof_value[fold.repeat, fold.test] = pred
                scores = classification_scores(y_true[fold.test], np.asarray(labels, object)[codes], labels,
                                               kappa_undefined=UNDEFINED_KAPPA)
                scores.update(regression_scores(y_fit[fold.test], pred))
            else:
                codes = _codes(pred, labels)
                if true_codes is None:
                    true_codes = _codes(y_true, labels)
                t = true_codes[fold.test]
                if (codes < 0).any() or (t < 0).any():  # a value outside the labels: the metric names it
                    scores = classification_scores(y_true[fold.test], pred, labels, kappa_undefined=UNDEFINED_KAPPA)
                else:  # classification_scores without encoding the labels again
                    cm = confusion_from_codes(t, codes, len(labels))
                    scores = scores_from_confusion(cm, kappa_undefined=UNDEFINED_KAPPA)
            oof[fold.repeat, fold.test] = codes
        else:
            oof_value[fold.repeat, fold.test] = pred
            scores = regression_scores(y_true[fold.test], pred)
        _finite_scores(scores, job.where)
        for k, v in scores.items():
            metrics.setdefault(k, []).append(float(v))
    return FoldScores(
        label=plan.label,
        spec=plan.spec,
        metrics={k: np.asarray(v) for k, v in metrics.items()},
        fit_seconds=np.asarray([o[1] for o in outputs]),
        predict_seconds=np.asarray([o[2] for o in outputs]),
        oof=oof,
        oof_value=oof_value,
        labels=labels,
        features=plan.feats,
        n_train=np.asarray([len(splits.folds[i].train) for i in fold_ids]),
        n_test=np.asarray([len(splits.folds[i].test) for i in fold_ids]),
        fold_ids=fold_ids,
    )
