"""Input coercion and the tidy ``feature, score, rank`` table shared by the filter statistics."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pandas as pd


def as_matrix(X, feature_names: Sequence[str] | None = None) -> tuple[np.ndarray, list[str]]:
    """Return ``X`` as a 2-D float array (``NaN`` = missing) and its feature names."""
    if isinstance(X, pd.DataFrame):
        names = [str(c) for c in X.columns] if feature_names is None else list(feature_names)
        values = X.to_numpy(dtype=float, na_value=np.nan)
    else:
        values = np.asarray(X, dtype=float)
        if values.ndim == 1:
            values = values[:, None]
        names = [f"x{j}" for j in range(values.shape[1])] if feature_names is None else list(feature_names)
    if values.ndim != 2:
        raise ValueError(f"X must be 2-D (samples x features); received an array of shape {values.shape}")
    if len(names) != values.shape[1]:
        raise ValueError(
            f"feature_names must have one name per column of X ({values.shape[1]}); received {len(names)}"
        )
    return values, names


def as_labels(y, n_samples: int) -> np.ndarray:
    """Return the class labels as a 1-D array, checked against the number of rows."""
    labels = np.asarray(y)
    if labels.ndim != 1 or len(labels) != n_samples:
        raise ValueError(
            f"y must be 1-D with {n_samples} entries (one per row of X); received shape {labels.shape}"
        )
    if labels.dtype.kind == "f" and np.isnan(labels).any():
        raise ValueError("y must not contain missing values (NaN); drop those rows first")
    if labels.dtype == object and pd.isna(labels).any():
        raise ValueError("y must not contain missing values (None/NaN); drop those rows first")
    return labels


def ranked(names: Sequence[str], scores: np.ndarray, score_name: str = "score") -> pd.DataFrame:
    """Tidy table ``feature, <score_name>, rank`` sorted best first (ties keep column order)."""
    scores = np.asarray(scores, dtype=float)
    order = np.argsort(-scores, kind="stable")
    table = pd.DataFrame({"feature": [names[i] for i in order], score_name: scores[order]})
    table["rank"] = np.arange(1, len(order) + 1)
    return table.reset_index(drop=True)
