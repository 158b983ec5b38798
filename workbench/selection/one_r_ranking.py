"""OneR accuracy per attribute, as Weka's ``OneRAttributeEval`` reports it.

Each attribute on its own is given to OneR (Holte 1993; :class:`~workbench.estimators.OneRClassifier`);
its score is the percentage of correctly classified instances (``(1 - errorRate) * 100``):

* ``mode="cv"`` (Weka's default): ``n_folds``-fold cross-validation with ``seed`` — defaults 10 and 1
  as in ``OneRAttributeEval`` (``-F 10 -S 1``). Folds are Weka's own (:mod:`._weka_cv`), the same
  for every attribute.
* ``mode="train"`` (Weka's ``-D``): accuracy on the training data.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Literal

import numpy as np
import pandas as pd

from workbench.estimators.one_r import OneRClassifier
from workbench.selection._tidy import as_labels, as_matrix, ranked
from workbench.selection._weka_cv import weka_cv_splits

_MODES = ("cv", "train")


def one_r_scores(
    X,
    y,
    *,
    mode: Literal["cv", "train"] = "cv",
    n_folds: int = 10,
    seed: int = 1,
    min_bucket_size: int = 6,
    class_order: Sequence | None = None,
) -> np.ndarray:
    """OneR accuracy (percent) of every column of ``X`` used alone.

    Parameters
    ----------
    X : array-like or DataFrame of shape (n_samples, n_features)
    y : array-like of shape (n_samples,)
    mode : {"cv", "train"}, default="cv"
    n_folds, seed : int, default=10, 1
        Weka ``OneRAttributeEval`` defaults; used when ``mode="cv"``.
    min_bucket_size : int, default=6
    class_order : sequence or None
        Tie-break order of the classes (Weka: ARFF declaration order).

    Returns
    -------
    ndarray of shape (n_features,)
    """
    if mode not in _MODES:
        raise ValueError(f"mode must be one of {_MODES}; received {mode!r}")
    values, _ = as_matrix(X)
    labels = as_labels(y, values.shape[0])
    model = OneRClassifier(min_bucket_size=min_bucket_size, class_order=class_order)
    if mode == "train":
        # The rule's training accuracy is what Evaluation.evaluateModel on the training set finds.
        return 100.0 * model.fit(values, labels).attribute_scores_
    correct = np.zeros(values.shape[1])
    for train, test in weka_cv_splits(labels, n_folds=n_folds, seed=seed):
        # One fit per fold: each column's rule depends on that column only, so it is the rule
        # OneR would learn from the column alone (what OneRAttributeEval trains).
        fitted = model.fit(values[train], labels[train])
        correct += np.sum(fitted.predict_each_feature(values[test]) == labels[test][:, None], axis=0)
    return 100.0 * correct / len(labels)


def one_r_ranking(
    X,
    y,
    feature_names: Sequence[str] | None = None,
    *,
    mode: Literal["cv", "train"] = "cv",
    n_folds: int = 10,
    seed: int = 1,
    min_bucket_size: int = 6,
    class_order: Sequence | None = None,
) -> pd.DataFrame:
    """Rank features by :func:`one_r_scores` (Weka ``OneRAttributeEval`` + ``Ranker``).

    Returns
    -------
    DataFrame with columns ``feature, score, rank`` (score = accuracy in percent).
    """
    values, names = as_matrix(X, feature_names)
    scores = one_r_scores(
        values,
        y,
        mode=mode,
        n_folds=n_folds,
        seed=seed,
        min_bucket_size=min_bucket_size,
        class_order=class_order,
    )
    return ranked(names, scores)
