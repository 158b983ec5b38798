"""Classification and regression scores used by every stage.

Classes of the slip problem are *ordered* (slip bins: low < medium < high), so ``labels`` is
always passed explicitly and its order is the order the weighted kappas weight by.

Every classification score is derived from one confusion matrix, built with a single
``np.bincount``, instead of calling five :mod:`sklearn.metrics` functions that would each
re-validate and re-tabulate the inputs: wrapper selection and tuning score thousands of folds.
The formulas are exactly scikit-learn's (``accuracy_score``, ``cohen_kappa_score`` with
``weights=None | "linear" | "quadratic"``, ``balanced_accuracy_score``,
``f1_score(average="macro")``), and the tests check agreement with those functions.

References
----------
.. [Cohen1960] J. Cohen, "A coefficient of agreement for nominal scales", Educational and
   Psychological Measurement 20(1):37-46, 1960.
.. [Cohen1968] J. Cohen, "Weighted kappa: nominal scale agreement with provision for scaled
   disagreement or partial credit", Psychological Bulletin 70(4):213-220, 1968.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike

from workbench.errors import UserError

#: Direction of every score key returned by this module (True: higher is better).
HIGHER_IS_BETTER: dict[str, bool] = {
    "accuracy": True,
    "kappa": True,
    "weighted_kappa": True,
    "quadratic_weighted_kappa": True,
    "balanced_accuracy": True,
    "macro_f1": True,
    "mae": False,
    "rmse": False,
    "r2": True,
}

#: The range every score key can take; an interval reaching past it is cut at the bound
#: (:func:`workbench.stats.intervals.within_range`).
METRIC_RANGE: dict[str, tuple[float, float]] = {
    "accuracy": (0.0, 1.0),
    "balanced_accuracy": (0.0, 1.0),
    "macro_f1": (0.0, 1.0),
    "kappa": (-1.0, 1.0),
    "weighted_kappa": (-1.0, 1.0),
    "quadratic_weighted_kappa": (-1.0, 1.0),
    "mae": (0.0, math.inf),
    "rmse": (0.0, math.inf),
    "r2": (-math.inf, 1.0),
}

KappaWeights = Literal["none", "linear", "quadratic"]

#: The workbench's rule for a fold on which kappa is undefined. Kappa's denominator
#: ``sum w_ij E_ij`` is zero only when truth and prediction are one and the same class (a test fold
#: holding a single class, e.g. one run of 7 windows all "high", predicted as that class): chance
#: agreement is already 1, so there is no agreement *beyond chance* to measure. The fold scores 0
#: (no evidence of agreement beyond chance) for every model that predicts that class, so it adds
#: nothing to a paired difference between two such models and never a NaN to a mean or a test.
#: Every stage that scores folds passes this value; the report lists the folds it applied to.
UNDEFINED_KAPPA: float = 0.0


def _check_labels(labels: Sequence) -> tuple[np.ndarray, np.ndarray]:
    lab = np.asarray(labels)
    if lab.ndim != 1 or lab.size == 0:
        raise UserError(
            f"parameter 'labels': expected a non-empty 1-D sequence of class labels, got {labels!r:.80}"
        )
    if lab.dtype.kind == "f" and np.isnan(lab).any():
        raise UserError("parameter 'labels': expected class labels, got NaN")
    try:
        sorter = np.argsort(lab, kind="stable")
    except TypeError as exc:
        raise UserError(f"parameter 'labels': expected labels of one type, got {labels!r:.80}") from exc
    sorted_lab = lab[sorter]
    dup = sorted_lab[1:] == sorted_lab[:-1]
    if dup.any():
        raise UserError(
            f"parameter 'labels': expected distinct labels, {sorted_lab[1:][dup][0]!r} appears twice"
        )
    return sorted_lab, sorter


def _encode(values: ArrayLike, name: str, sorted_lab: np.ndarray, sorter: np.ndarray) -> np.ndarray:
    y = np.asarray(values)
    if y.ndim != 1:
        raise UserError(f"parameter {name!r}: expected a 1-D vector of labels, got shape {y.shape}")
    try:
        pos = np.searchsorted(sorted_lab, y)
    except TypeError as exc:
        raise UserError(
            f"parameter {name!r}: expected values among labels {sorted_lab.tolist()!r:.80}, got dtype {y.dtype}"
        ) from exc
    np.clip(pos, 0, sorted_lab.size - 1, out=pos)
    ok = sorted_lab[pos] == y
    if not np.all(ok):
        first = int(np.flatnonzero(~ok)[0])
        raise UserError(
            f"parameter {name!r}: value {y[first : first + 1].tolist()[0]!r} at position {first} is not one of "
            f"labels {sorted_lab[np.argsort(sorter)].tolist()!r:.120}"
        )
    return sorter[pos]


def confusion_matrix(y_true: ArrayLike, y_pred: ArrayLike, labels: Sequence) -> np.ndarray:
    """Confusion matrix ``C[i, j]`` = number of cases of true class ``labels[i]`` predicted ``labels[j]``.

    Parameters
    ----------
    y_true, y_pred : array-like, shape (n,)
        True and predicted labels; every value must be one of ``labels``.
    labels : sequence
        All classes, in their natural order (it fixes rows, columns and the kappa weights).

    Returns
    -------
    numpy.ndarray of int64, shape (len(labels), len(labels))
        Same as ``sklearn.metrics.confusion_matrix(y_true, y_pred, labels=labels)``.
    """
    sorted_lab, sorter = _check_labels(labels)
    t = _encode(y_true, "y_true", sorted_lab, sorter)
    p = _encode(y_pred, "y_pred", sorted_lab, sorter)
    if t.size != p.size:
        raise UserError(
            f"parameters 'y_true' and 'y_pred': expected one prediction per case, got lengths {t.size} and {p.size}"
        )
    if t.size == 0:
        raise UserError("parameters 'y_true' and 'y_pred': expected at least one case, got none")
    return confusion_from_codes(t, p, sorted_lab.size)


def confusion_from_codes(true_codes: np.ndarray, pred_codes: np.ndarray, k: int) -> np.ndarray:
    """Confusion matrix of class indices in ``range(k)`` (already checked): ``C[i, j]`` = #(true i, predicted j)."""
    t, p = np.asarray(true_codes, np.int64), np.asarray(pred_codes, np.int64)
    return np.bincount(t * k + p, minlength=k * k).reshape(k, k)


def kappa_from_confusion(
    cm: np.ndarray, weights: KappaWeights = "none", undefined: float = math.nan
) -> float:
    r"""Cohen's kappa [Cohen1960]_ or weighted kappa [Cohen1968]_ from a confusion matrix.

    .. math:: \kappa_w = 1 - \frac{\sum_{ij} w_{ij} O_{ij}}{\sum_{ij} w_{ij} E_{ij}},
       \quad E_{ij} = \frac{O_{i\cdot} O_{\cdot j}}{n},

    with ``w_ij = [i != j]`` (unweighted), ``|i - j|`` (linear) or ``(i - j)^2`` (quadratic),
    ``i, j`` being positions in the label order. Equals ``sklearn.metrics.cohen_kappa_score``.

    Parameters
    ----------
    cm : numpy.ndarray, shape (k, k)
    weights : {"none", "linear", "quadratic"}, default "none"
    undefined : float, default nan
        Returned when the denominator is zero, which happens only when truth and prediction
        are both a single, identical class (perfect but uninformative agreement);
        scikit-learn also returns NaN there.
    """
    if weights not in ("none", "linear", "quadratic"):
        raise UserError(f"parameter 'weights': expected 'none', 'linear' or 'quadratic', got {weights!r}")
    cm = np.asarray(cm, dtype=float)
    k = cm.shape[0]
    idx = np.arange(k)
    dist = np.abs(idx[:, None] - idx[None, :]).astype(float)
    w = (dist > 0).astype(float) if weights == "none" else dist if weights == "linear" else dist**2
    n = cm.sum()
    expected = np.outer(cm.sum(axis=1), cm.sum(axis=0)) / n
    denom = float((w * expected).sum())
    if denom == 0.0:
        return float(undefined)
    return 1.0 - float((w * cm).sum()) / denom


def scores_from_confusion(cm: np.ndarray, *, kappa_undefined: float = math.nan) -> dict[str, float]:
    """All classification scores from a confusion matrix; see :func:`classification_scores`."""
    cm = np.asarray(cm)
    n = cm.sum()
    diag = np.diag(cm).astype(float)
    support = cm.sum(axis=1)
    predicted = cm.sum(axis=0)
    has_true = support > 0
    present = has_true | (predicted > 0)
    return {
        "accuracy": float(diag.sum() / n),
        "kappa": kappa_from_confusion(cm, "none", kappa_undefined),
        "weighted_kappa": kappa_from_confusion(cm, "linear", kappa_undefined),
        "quadratic_weighted_kappa": kappa_from_confusion(cm, "quadratic", kappa_undefined),
        "balanced_accuracy": float(np.mean(diag[has_true] / support[has_true])),
        "macro_f1": float(np.mean(2.0 * diag[present] / (support[present] + predicted[present]))),
    }


def classification_scores(
    y_true: ArrayLike, y_pred: ArrayLike, labels: Sequence, *, kappa_undefined: float = math.nan
) -> dict[str, float]:
    """Accuracy, Cohen's kappa, linear and quadratic weighted kappa, balanced accuracy, macro F1.

    Parameters
    ----------
    y_true, y_pred : array-like, shape (n,)
        True and predicted class labels; each value must be one of ``labels``.
    labels : sequence
        Every class, in order (``["low", "medium", "high"]``); the weighted kappas penalise a
        confusion by the distance between positions in this list.
    kappa_undefined : float, default nan
        Value of the three kappas when they are undefined (see :func:`kappa_from_confusion`).

    Returns
    -------
    dict
        ``accuracy``; ``kappa`` (Cohen, unweighted); ``weighted_kappa`` (linear weights);
        ``quadratic_weighted_kappa``; ``balanced_accuracy`` (mean recall over the classes
        present in ``y_true``, as scikit-learn); ``macro_f1`` (mean F1 over the classes present
        in ``y_true`` or ``y_pred``, as ``f1_score(average="macro")`` without ``labels``: a
        class absent from both has no defined F1 and is not counted as 0).
    """
    return scores_from_confusion(confusion_matrix(y_true, y_pred, labels), kappa_undefined=kappa_undefined)


def regression_scores(y_true: ArrayLike, y_pred: ArrayLike) -> dict[str, float]:
    r"""MAE, RMSE and R^2 of a regression.

    ``mae = mean|y - ŷ|``, ``rmse = sqrt(mean (y - ŷ)^2)``,
    ``r2 = 1 - sum (y - ŷ)^2 / sum (y - ȳ)^2``. When ``y_true`` is constant, ``r2`` is 1.0 for a
    perfect prediction and 0.0 otherwise (scikit-learn's ``force_finite`` convention).

    Parameters
    ----------
    y_true, y_pred : array-like of float, shape (n,)

    Returns
    -------
    dict
        Keys ``mae``, ``rmse``, ``r2``.
    """
    arrays = []
    for name, values in (("y_true", y_true), ("y_pred", y_pred)):
        try:
            arr = np.asarray(values, dtype=float)
        except (TypeError, ValueError) as exc:
            raise UserError(f"parameter {name!r}: expected numeric values, got {values!r:.80}") from exc
        if arr.ndim != 1:
            raise UserError(f"parameter {name!r}: expected a 1-D vector, got shape {arr.shape}")
        bad = ~np.isfinite(arr)
        if bad.any():
            first = int(np.flatnonzero(bad)[0])
            raise UserError(
                f"parameter {name!r}: expected finite values, got {arr[first]!r} at position {first}"
            )
        arrays.append(arr)
    t, p = arrays
    if t.size != p.size:
        raise UserError(
            f"parameters 'y_true' and 'y_pred': expected one prediction per case, got lengths {t.size} and {p.size}"
        )
    if t.size == 0:
        raise UserError("parameters 'y_true' and 'y_pred': expected at least one case, got none")
    err = t - p
    ss_res = float(err @ err)
    ss_tot = float(((t - t.mean()) ** 2).sum())
    if ss_tot == 0.0:
        r2 = 1.0 if ss_res == 0.0 else 0.0
    else:
        r2 = 1.0 - ss_res / ss_tot
    return {"mae": float(np.abs(err).mean()), "rmse": math.sqrt(ss_res / t.size), "r2": r2}
