"""Pearson correlation with a nominal class, as Weka's ``CorrelationAttributeEval`` computes it.

For a numeric attribute ``x`` and classes ``k = 1..K`` with indicator vectors
``I_k = [y == k]`` and class frequencies ``n_k``, the merit is the class-frequency-weighted mean of
the absolute Pearson correlations::

    merit(x) = sum_k (n_k / n) * |r(x, I_k)|

Matched Weka behaviour (``weka.attributeSelection.CorrelationAttributeEval``, Weka >= 3.7,
``buildEvaluator``): rows with a missing class are dropped; a missing attribute value is replaced
by the attribute's mean (``ReplaceMissingValues``); a zero-variance attribute scores 0; a class
with no instance contributes 0 (its weight is 0).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pandas as pd

from workbench.selection._tidy import as_labels, as_matrix, ranked


def pearson_merits(X: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Weka's class-weighted absolute correlation of every column of ``X`` with the classes ``y``.

    Parameters
    ----------
    X : ndarray of shape (n_samples, n_features)
        Numeric features; ``NaN`` is replaced by the column mean first.
    y : ndarray of shape (n_samples,)
        Class labels.

    Returns
    -------
    ndarray of shape (n_features,)
        ``sum_k (n_k / n) * |r(x, [y == k])|`` per feature, in [0, 1].
    """
    X = np.array(X, dtype=float, copy=True)
    column_means = np.nanmean(np.where(np.isnan(X).all(axis=0), 0.0, X), axis=0)
    missing = np.isnan(X)
    X[missing] = np.take(column_means, np.nonzero(missing)[1])
    _, y_index = np.unique(y, return_inverse=True)
    indicators = np.eye(y_index.max() + 1)[y_index]  # (n, K)
    weights = indicators.mean(axis=0)
    xc = X - X.mean(axis=0)
    ic = indicators - weights
    sxx = (xc**2).sum(axis=0)  # (p,)
    sii = (ic**2).sum(axis=0)  # (K,)
    sxi = xc.T @ ic  # (p, K)
    denom = np.sqrt(np.outer(sxx, sii))
    with np.errstate(invalid="ignore", divide="ignore"):
        r = np.where(denom > 0, np.abs(sxi) / denom, 0.0)
    merits = r @ weights
    merits[sxx == 0] = 0.0
    return merits


def pearson_ranking(X, y, feature_names: Sequence[str] | None = None) -> pd.DataFrame:
    """Rank features by :func:`pearson_merits` (Weka ``CorrelationAttributeEval`` + ``Ranker``).

    Returns
    -------
    DataFrame with columns ``feature, score, rank`` (rank 1 = most correlated).
    """
    values, names = as_matrix(X, feature_names)
    labels = as_labels(y, values.shape[0])
    return ranked(names, pearson_merits(values, labels))
