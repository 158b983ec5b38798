"""Fayyad-Irani MDL supervised discretisation, as Weka's supervised ``Discretize`` filter does it.

References
----------
U. M. Fayyad and K. B. Irani, "Multi-interval discretization of continuous-valued attributes for
classification learning", Proc. IJCAI-93, pp. 1022-1027, 1993.

Procedure (Weka ``weka.filters.supervised.attribute.Discretize``, default options, method
``cutPointsForSubset`` / ``FayyadAndIranisMDL``):

1. Missing values are ignored; the rest is sorted by value.
2. For the set ``S`` (``N`` instances, ``k`` classes present), every midpoint between two adjacent
   *distinct* values is a candidate; the one minimising the class entropy
   ``E(T) = |S1|/N Ent(S1) + |S2|/N Ent(S2)`` wins (first one on ties; it must beat ``Ent(S)``).
3. The cut is accepted when::

       Gain(T) > (log2(N - 1) + Delta) / N,
       Delta   = log2(3^k - 2) - [k Ent(S) - k1 Ent(S1) - k2 Ent(S2)]

   (``N - 1`` becomes the number of candidate cuts with ``better_encoding=True``, Weka's ``-E``).
4. If accepted, both halves are split again recursively; the cut points are returned sorted.

Entropies are in bits. A value ``v`` falls in interval ``i`` when ``cuts[i-1] < v <= cuts[i]``
(Weka's ``(a-b]`` intervals).
"""

from __future__ import annotations

import numpy as np

_LN2 = np.log(2.0)


def _xlnx(counts: np.ndarray) -> np.ndarray:
    # log(0) = -inf and 0 * -inf = nan are computed and then replaced: one mask instead of two
    # (the positive entries see the very same log, so the values are unchanged).
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(counts > 0, counts * np.log(counts), 0.0)


def entropy(counts: np.ndarray) -> np.ndarray:
    """Entropy in bits of class-count vectors along the last axis (0 for an empty vector)."""
    counts = np.asarray(counts, dtype=float)
    total = counts.sum(axis=-1)
    with np.errstate(divide="ignore", invalid="ignore"):
        h = (_xlnx(total) - _xlnx(counts).sum(axis=-1)) / (total * _LN2)
    return np.where(total > 0, h, 0.0)


def _split(xs: np.ndarray, cum: np.ndarray, first: int, stop: int, better_encoding: bool) -> list[float]:
    """Accepted cut points of the sorted slice ``[first, stop)``; ``cum`` are cumulative counts."""
    n = stop - first
    if n < 2:
        return []
    prior = cum[stop] - cum[first]
    prior_entropy = float(entropy(prior))
    # candidate i: left = [first, i], right = (i, stop), allowed where xs[i] < xs[i + 1]
    candidates = first + np.flatnonzero(xs[first : stop - 1] < xs[first + 1 : stop])
    if len(candidates) == 0:
        return []
    left = cum[candidates + 1] - cum[first]
    right = prior - left
    n_left = left.sum(axis=1)
    conditional = (n_left * entropy(left) + (n - n_left) * entropy(right)) / n
    best = int(np.argmin(conditional))
    if not conditional[best] < prior_entropy:
        return []
    gain = prior_entropy - float(conditional[best])
    left_best, right_best = left[best], right[best]
    k = np.count_nonzero(prior)
    k1 = np.count_nonzero(left_best)
    k2 = np.count_nonzero(right_best)
    delta = np.log2(3.0**k - 2) - (
        k * prior_entropy - k1 * float(entropy(left_best)) - k2 * float(entropy(right_best))
    )
    n_cut_points = len(candidates) if better_encoding else n - 1
    if not gain > (np.log2(n_cut_points) + delta) / n:
        return []
    i = int(candidates[best])
    cut = (xs[i] + xs[i + 1]) / 2.0
    return [
        *_split(xs, cum, first, i + 1, better_encoding),
        float(cut),
        *_split(xs, cum, i + 1, stop, better_encoding),
    ]


def mdl_cut_points(x, y, *, better_encoding: bool = False) -> list[float]:
    """Fayyad-Irani MDL cut points of one numeric attribute (Weka supervised ``Discretize``).

    Parameters
    ----------
    x : array-like of shape (n_samples,)
        Attribute values; ``NaN`` values are ignored.
    y : array-like of shape (n_samples,)
        Class labels (no missing values).
    better_encoding : bool, default=False
        Weka's ``-E``: charge ``log2(#candidate cuts)`` instead of ``log2(N - 1)`` for the cut.

    Returns
    -------
    list of float
        Increasing cut points (midpoints between adjacent values); empty if no cut is accepted.
    """
    x = np.asarray(x, dtype=float)
    y = np.asarray(y)
    if x.ndim != 1 or y.shape != x.shape:
        raise ValueError(f"x and y must be 1-D and the same length; received shapes {x.shape} and {y.shape}")
    valid = ~np.isnan(x)
    _, y_index = np.unique(y, return_inverse=True)
    order = np.argsort(x[valid], kind="stable")
    xs = x[valid][order]
    ys = y_index[valid][order]
    n_classes = int(y_index.max()) + 1 if len(y_index) else 1
    cum = np.zeros((len(xs) + 1, n_classes))
    np.cumsum(np.eye(n_classes)[ys], axis=0, out=cum[1:])
    return _split(xs, cum, 0, len(xs), better_encoding)


def discretise_with_cuts(x, cut_points) -> np.ndarray:
    """Interval index of every value: ``i`` when ``cuts[i-1] < v <= cuts[i]``; ``-1`` for ``NaN``."""
    x = np.asarray(x, dtype=float)
    index = np.searchsorted(np.asarray(cut_points, dtype=float), x, side="left")
    return np.where(np.isnan(x), -1, index)
