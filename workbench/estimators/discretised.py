"""Regression discretised into slip classes (Gonzalez et al.: low < 30 %, moderate 30-60 %, high >= 60 %).

Edge convention (``numpy.digitize`` with ``right=False``): with increasing ``edges`` ``e_1 < ... <
e_m`` and labels ``l_0 .. l_m``, a value ``v`` gets ``l_i`` when ``e_i <= v < e_{i+1}``: the lower
edge is inclusive, the upper exclusive. Default: ``v < 30`` -> low, ``30 <= v < 60`` -> moderate,
``v >= 60`` -> high.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from sklearn.base import BaseEstimator, ClassifierMixin, clone
from sklearn.utils.validation import check_is_fitted, validate_data


def _check_edges(edges: Sequence[float], labels: Sequence) -> tuple[np.ndarray, np.ndarray]:
    edges_array = np.asarray(edges, dtype=float)
    if edges_array.ndim != 1 or len(edges_array) == 0 or not np.all(np.isfinite(edges_array)):
        raise ValueError(f"edges must be a non-empty sequence of finite numbers; received {edges!r}")
    if np.any(np.diff(edges_array) <= 0):
        raise ValueError(f"edges must be strictly increasing; received {list(edges)!r}")
    labels_array = np.asarray(list(labels))
    if len(labels_array) != len(edges_array) + 1:
        raise ValueError(
            f"labels must have len(edges) + 1 = {len(edges_array) + 1} entries; received {len(labels_array)}: "
            f"{list(labels)!r}"
        )
    if len(set(labels_array.tolist())) != len(labels_array):
        raise ValueError(f"labels must be distinct; received {list(labels)!r}")
    return edges_array, labels_array


def class_codes(values, edges: Sequence[float]) -> np.ndarray:
    """Class index of each continuous value: ``i`` when ``edges[i-1] <= v < edges[i]`` (int16).

    The one implementation of the edge convention (``numpy.digitize``, ``right=False``); labels,
    scoring and the discretised regressor all go through it.
    """
    return np.digitize(np.asarray(values, dtype=float), np.asarray(edges, dtype=float), right=False).astype(np.int16)


def discretise(
    values, edges: Sequence[float] = (30, 60), labels: Sequence = ("low", "moderate", "high")
) -> np.ndarray:
    """Map continuous values to class labels: ``labels[i]`` when ``edges[i-1] <= v < edges[i]``.

    Parameters
    ----------
    values : array-like of float
        ``NaN`` is rejected (a missing slip has no class).
    edges : sequence of float, default=(30, 60)
        Strictly increasing inner edges.
    labels : sequence, default=("low", "moderate", "high")
        ``len(edges) + 1`` distinct labels, lowest interval first.

    Returns
    -------
    ndarray of labels, same shape as ``values``.
    """
    edges_array, labels_array = _check_edges(edges, labels)
    values = np.asarray(values, dtype=float)
    if np.isnan(values).any():
        raise ValueError("values must not contain NaN: a missing value has no class")
    return labels_array[class_codes(values, edges_array)]


class DiscretisedRegressor(ClassifierMixin, BaseEstimator):
    """A classifier made of a regressor fitted on the continuous target, cut into classes.

    ``fit(X, y_continuous)`` fits ``regressor`` on the continuous target (e.g. slip in percent);
    ``predict`` returns ``discretise(regressor.predict(X), edges, labels)``, so it can be scored
    against class labels like any classifier; ``predict_value`` returns the regression output.

    Parameters
    ----------
    regressor : scikit-learn regressor
        Cloned in ``fit``.
    edges : sequence of float, default=(30, 60)
    labels : sequence, default=("low", "moderate", "high")
        See :func:`discretise` for the inclusive-lower / exclusive-upper convention.

    Attributes
    ----------
    regressor_ : fitted clone of ``regressor``
    classes_ : ndarray
        ``labels`` in the given order.
    edges_ : ndarray
    n_features_in_ : int
    """

    def __init__(
        self, regressor, edges: Sequence[float] = (30, 60), labels: Sequence = ("low", "moderate", "high")
    ):
        self.regressor = regressor
        self.edges = edges
        self.labels = labels

    def fit(self, X, y, **fit_params):
        """Fit the regressor on the continuous target ``y``."""
        self.edges_, self.classes_ = _check_edges(self.edges, self.labels)
        X, y = validate_data(self, X, y, y_numeric=True, ensure_all_finite="allow-nan")
        self.regressor_ = clone(self.regressor).fit(X, y, **fit_params)
        return self

    def predict_value(self, X) -> np.ndarray:
        """The regressor's continuous prediction."""
        check_is_fitted(self)
        X = validate_data(self, X, reset=False, ensure_all_finite="allow-nan")
        return np.asarray(self.regressor_.predict(X), dtype=float)

    predict_continuous = predict_value

    def predict(self, X) -> np.ndarray:
        """Class labels of the continuous predictions (see :func:`discretise`)."""
        return discretise(self.predict_value(X), self.edges_, self.classes_)

    def score(self, X, y, sample_weight=None) -> float:
        """Accuracy against class labels ``y`` (or against a continuous ``y``, discretised first)."""
        y = np.asarray(y)
        if y.dtype.kind in "fiu":
            y = discretise(y, self.edges_, self.classes_)
        return super().score(X, y, sample_weight=sample_weight)
