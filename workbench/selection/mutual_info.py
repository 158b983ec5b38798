"""Mutual information (k-NN estimates of Kraskov et al. 2004 / Ross 2014, via scikit-learn)."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Literal

import numpy as np
import pandas as pd
from sklearn.feature_selection import mutual_info_classif, mutual_info_regression

from workbench.selection._tidy import as_matrix, ranked

_TASKS = ("regression", "classification")


def mutual_info_ranking(
    X,
    y,
    feature_names: Sequence[str] | None = None,
    *,
    task: Literal["regression", "classification"] = "regression",
    n_neighbors: int = 3,
    random_state: int = 0,
) -> pd.DataFrame:
    """Rank features by their estimated mutual information (nats) with ``y``.

    Parameters
    ----------
    X : array-like or DataFrame of shape (n_samples, n_features)
        Numeric features without missing values.
    y : array-like of shape (n_samples,)
        Continuous target (``task="regression"``: ``mutual_info_regression``) or class labels
        (``task="classification"``: ``mutual_info_classif``).
    n_neighbors : int, default=3
    random_state : int, default=0
        Fixed so the (noise-jittered) estimate is reproducible.

    Returns
    -------
    DataFrame with columns ``feature, score, rank``.
    """
    if task not in _TASKS:
        raise ValueError(f"task must be one of {_TASKS}; received {task!r}")
    values, names = as_matrix(X, feature_names)
    if np.isnan(values).any():
        raise ValueError(
            "X must not contain missing values (NaN) for mutual information; impute or drop them"
        )
    estimator = mutual_info_regression if task == "regression" else mutual_info_classif
    scores = estimator(values, np.asarray(y), n_neighbors=n_neighbors, random_state=random_state)
    return ranked(names, scores)
