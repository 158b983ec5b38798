"""C4.5's split criteria and numeric split search, as Weka 3.6's J48 computes them.

The growing numerics of :class:`workbench.estimators.c45.C45Classifier`: the entropy terms, the
information gain and gain ratio of a binary numeric split (searched over every cut point of a
sorted column at once), the split point and the routing of a value. Each follows the
corresponding Weka class (``weka.classifiers.trees.j48``: ``EntropyBasedSplitCrit``,
``InfoGainSplitCrit``, ``GainRatioSplitCrit``, ``C45Split``) in its rules *and* its order of
floating-point operations, so that ties resolve as Weka resolves them. The pruning estimate is in
:mod:`workbench.estimators.c45_errors`.

References
----------
J. R. Quinlan, *C4.5: Programs for Machine Learning*, Morgan Kaufmann, 1993 (gain ratio,
section 2.2).
J. R. Quinlan, "Improved use of continuous attributes in C4.5", JAIR 4:77-90, 1996 (the MDL
correction of a numeric split's gain: ``gain - log2(N_cuts) / N``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

#: Weka's ``Utils.SMALL``: the tolerance of ``Utils.eq`` / ``gr`` / ``sm`` / ``grOrEq`` / ``smOrEq``.
SMALL = 1e-6
#: Adjacent sorted values closer than this are not a cut point (``C45Split.handleNumericAttribute``).
CUT_GAP = 1e-5
LOG2 = math.log(2.0)


def n_log_n(x: np.ndarray | float) -> np.ndarray:
    """``x ln x``, and 0 below 1e-6 (``EntropyBasedSplitCrit.lnFunc``).

    Parameters
    ----------
    x : array_like
        Non-negative (weighted) counts.

    Returns
    -------
    ndarray
        ``x * ln(x)`` where ``x >= 1e-6``, else 0.
    """
    x = np.asarray(x, dtype=np.float64)
    ok = x >= 1e-6
    return np.where(ok, x * np.log(np.where(ok, x, 1.0)), 0.0)


def prior_entropy(class_counts: np.ndarray) -> float:
    """Total entropy ``N * H(class)`` in bits (``oldEnt``): ``(N ln N - sum_c n_c ln n_c) / ln 2``.

    Parameters
    ----------
    class_counts : ndarray of shape (n_classes,)
        Class counts of the node.
    """
    acc = 0.0
    for value in n_log_n(class_counts):
        acc += float(value)
    return (float(n_log_n(float(np.sum(class_counts)))) - acc) / LOG2


def split_entropy(bag_class_counts: np.ndarray) -> np.ndarray:
    """``sum_b N_b H(class | bag b)`` in bits (``newEnt``), for one or many candidate splits.

    ``-(sum_b (sum_c n_bc ln n_bc - N_b ln N_b)) / ln 2``, accumulated bag by bag, class by class
    as Weka does.

    Parameters
    ----------
    bag_class_counts : ndarray of shape (..., n_bags, n_classes)
        Class counts per bag of each candidate split.

    Returns
    -------
    ndarray of shape (...)
    """
    counts = np.asarray(bag_class_counts, dtype=np.float64)
    terms = n_log_n(counts)
    bag_terms = n_log_n(counts.sum(axis=-1))
    acc = np.zeros(counts.shape[:-2])
    for b in range(counts.shape[-2]):
        for c in range(counts.shape[-1]):
            acc = acc + terms[..., b, c]
        acc = acc - bag_terms[..., b]
    return -(acc / LOG2)


def info_gain(bag_class_counts: np.ndarray, prior: float | None = None) -> np.ndarray:
    """Information gain per instance, in bits (``InfoGainSplitCrit.splitCritValue``; no unknowns).

    ``(N H(class) - sum_b N_b H(class | b)) / N``, and 0 when the numerator is within 1e-6 of 0.

    Parameters
    ----------
    bag_class_counts : ndarray of shape (..., n_bags, n_classes)
    prior : float, optional
        :func:`prior_entropy` of the node (computed from the counts when omitted).
    """
    counts = np.asarray(bag_class_counts, dtype=np.float64)
    if prior is None:
        prior = prior_entropy(counts.reshape(-1, counts.shape[-2], counts.shape[-1])[0].sum(axis=0))
    numerator = prior - split_entropy(counts)
    total = counts.sum(axis=(-1, -2))
    zero = np.abs(numerator) < SMALL
    return np.where(zero, 0.0, numerator / np.where(total > 0, total, 1.0))


def gain_ratio(bag_sizes: np.ndarray, gain: float, nlogn: np.ndarray | None = None) -> float:
    """Gain ratio of a split with no unknown values (``GainRatioSplitCrit.splitCritValue``).

    ``gain / (split info / N)`` with ``split info = (N ln N - sum_b N_b ln N_b) / ln 2``; 0 when
    the split info is within 1e-6 of 0 (Quinlan 1993, section 2.2).

    Parameters
    ----------
    bag_sizes : ndarray of shape (n_bags,)
        Number of instances in each branch.
    gain : float
        The (MDL-corrected) information gain of the split.
    nlogn : ndarray, optional
        :func:`n_log_n_table` covering the sizes (whole numbers), to look the terms up.
    """
    sizes = np.asarray(bag_sizes)
    total = sizes.sum()
    if nlogn is None:
        terms, total_term = n_log_n(sizes), float(n_log_n(float(total)))
    else:
        terms, total_term = nlogn[sizes.astype(np.intp)], float(nlogn[int(total)])
    acc = 0.0
    for value in terms:
        acc -= float(value)
    acc -= 0.0  # the unknown-value bag: lnFunc(0) = 0
    acc += total_term
    info = acc / LOG2
    if abs(info) < SMALL:
        return 0.0
    return gain / (info / float(total))


@dataclass(frozen=True)
class NumericSplit:
    """The best binary split of one numeric column at one node (``C45Split``, numeric case).

    Attributes
    ----------
    gain : float
        MDL-corrected information gain (bits per instance).
    ratio : float
        Gain ratio.
    threshold : float
        ``x <= threshold`` goes left (before Weka's ``setSplitPoint`` moves it onto a data value).
    n_left : int
        Instances in the left branch.
    """

    gain: float
    ratio: float
    threshold: float
    n_left: int


def n_log_n_table(n: int) -> np.ndarray:
    """``k ln k`` for ``k = 0 .. n`` (Weka caches the same values for whole counts)."""
    k = np.arange(n + 1, dtype=np.float64)
    return n_log_n(k)


def best_numeric_split(values: np.ndarray, codes: np.ndarray, n_classes: int, min_obj: int) -> NumericSplit | None:
    """Search every cut point of one column at once (``C45Split.handleNumericAttribute``).

    A cut lies between adjacent sorted values more than 1e-5 apart; it is *valid* when both sides
    hold at least ``max(min_obj, min(25, 0.1 N / n_classes))`` instances. The kept cut is the one
    Weka's left-to-right scan keeps (a later cut replaces the best only when its gain is larger by
    more than 1e-6); its gain is then reduced by ``log2(n_valid) / N`` (MDL correction), and a
    result below 1e-6 means no split.

    Parameters
    ----------
    values : ndarray of shape (n,)
        The column at the node (no NaN).
    codes : ndarray of shape (n,)
        Class index of each row.
    n_classes : int
        Number of declared classes (Weka's ``numClasses``, including classes absent here).
    min_obj : int
        J48's ``-M``.

    Returns
    -------
    NumericSplit or None
        ``None`` when the column offers no useful split.
    """
    order = np.argsort(values, kind="stable")
    codes = np.asarray(codes, dtype=np.intp)
    total = np.bincount(codes, minlength=n_classes)
    return best_sorted_split(values[order], codes[order], n_classes, min_obj, n_log_n_table(len(values)),
                             total, prior_entropy(total.astype(np.float64)))


def best_sorted_split(v: np.ndarray, codes: np.ndarray, n_classes: int, min_obj: int, nlogn: np.ndarray,
                      total: np.ndarray, prior: float) -> NumericSplit | None:
    """:func:`best_numeric_split` on a column already sorted (``codes`` in the same order).

    ``nlogn`` is :func:`n_log_n_table` of at least ``len(v)``: the entropy terms are looked up,
    not recomputed, at every cut (the cumulative class counts are whole numbers). ``total`` is
    the node's class counts (whole numbers) and ``prior`` their :func:`prior_entropy`.
    """
    n = len(v)
    min_split = 0.1 * n / n_classes
    if min_split - min_obj < SMALL or min_split <= min_obj:
        min_split = float(min_obj)
    elif min_split - 25 > SMALL:
        min_split = 25.0
    if 2 * min_split - n > SMALL:
        return None
    # candidate cut i (1 <= i < n): rows [0, i) left, [i, n) right
    cut = np.flatnonzero(v[:-1] + CUT_GAP < v[1:]) + 1
    lo = int(math.ceil(min_split - SMALL))  # grOrEq(size, min_split) for whole sizes
    cut = cut[(cut >= lo) & (n - cut >= lo)]
    n_valid = len(cut)
    if n_valid == 0:
        return None
    # newEnt, accumulated bag by bag and class by class as Weka does
    # left class counts at each cut; a class absent here adds n ln n = 0 (skipped: the sum is the
    # same), and the last present class is what the others leave
    present = [c for c in range(n_classes) if total[c] > 0]
    left: dict[int, np.ndarray] = {}
    rest = cut.copy()
    for c in present[:-1]:
        left[c] = np.cumsum(codes == c)[cut - 1]
        rest -= left[c]
    left[present[-1]] = rest
    acc = np.zeros(n_valid)
    for c in present:
        acc += nlogn[left[c]]
    acc -= nlogn[cut]
    for c in present:
        acc += nlogn[total[c] - left[c]]
    acc -= nlogn[n - cut]
    numerator = prior - (-(acc / LOG2))
    gains = numerator / n
    gains[np.abs(numerator) < SMALL] = 0.0
    pick = _weka_scan_max(gains)
    if pick < 0:
        return None
    corrected = float(gains[pick]) - math.log2(n_valid) / n
    if corrected - 0.0 < SMALL:
        return None
    s = int(cut[pick]) - 1  # last row of the left branch
    threshold = (v[s + 1] + v[s]) / 2
    if threshold == v[s + 1]:
        threshold = v[s]
    ratio = gain_ratio(np.array([s + 1, n - s - 1]), corrected, nlogn)
    return NumericSplit(gain=corrected, ratio=ratio, threshold=float(threshold), n_left=s + 1)


def goes_left(x: np.ndarray, threshold: float) -> np.ndarray:
    """Rows that take the ``<=`` branch: ``Utils.smOrEq(x, threshold)`` (within 1e-6), as Weka routes them.

    Parameters
    ----------
    x : ndarray
        Values of the split column.
    threshold : float
        The split point.
    """
    return (x - threshold < SMALL) | (x <= threshold)


def weka_split_point(column: np.ndarray, midpoint: float, distinct: np.ndarray | None = None) -> float:
    """The split point Weka 3.6 moves a threshold to (``C45Split.setSplitPoint``).

    The training values ``v`` with ``smOrEq(v, midpoint)`` are scanned in *training order*,
    starting from ``-Double.MAX_VALUE``; a value replaces the current one when ``gr`` it (larger by
    more than 1e-6). For well-separated values this is the largest training value not above the
    midpoint; closer than 1e-6 the scan order decides, as it does in Weka.

    Parameters
    ----------
    column : ndarray of shape (n_train,)
        The whole training column, in the order of the training rows.
    midpoint : float
        The threshold found at the node.
    distinct : ndarray, optional
        ``np.unique(column)``, to settle the usual case (no other value within 2e-6 of the
        largest candidate) without a pass over the column.
    """
    if distinct is not None:
        lo = int(np.searchsorted(distinct, midpoint - 1e-5, side="left"))
        hi = int(np.searchsorted(distinct, midpoint + 1e-5, side="right"))
        window = distinct[lo:hi]
        kept = window[goes_left(window, midpoint)]
        top = float(kept[-1]) if len(kept) else (float(distinct[lo - 1]) if lo > 0 else None)
        if top is not None:
            below = int(np.searchsorted(distinct, top - 2 * SMALL, side="left"))
            if distinct[below] == top:  # no other distinct value within 2e-6 below it
                return top
    values = np.where(goes_left(column, midpoint), column, -np.inf)  # -inf: never kept
    top = float(values.max())
    near = values[values >= top - 2 * SMALL]
    if bool(np.all(near == top)):
        return top
    # The scan, block by block: a block whose maximum cannot replace the current value is
    # skipped whole (a random training order keeps ~ln n values, so few blocks are entered).
    size = 256
    n_blocks = -(-len(values) // size)
    padded = np.full(n_blocks * size, -np.inf)
    padded[:len(values)] = values
    block_max = padded.reshape(n_blocks, size).max(axis=1)
    best = -float(np.finfo(np.float64).max)
    for b in range(n_blocks):
        if block_max[b] - best <= SMALL:
            continue
        block = padded[b * size:(b + 1) * size]
        i = -1
        while True:
            later = np.flatnonzero(block[i + 1:] - best > SMALL)
            if len(later) == 0:
                break
            i += 1 + int(later[0])
            best = float(block[i])
    return best


def _weka_scan_max(gains: np.ndarray, start: float = 0.0) -> int:
    """Index Weka's scan keeps: from ``start``, replace the best when ``g > best + 1e-6``; -1 if none.

    The kept value is within 1e-6 of the maximum (a larger one would have replaced it), so a
    maximum with no other value that close (equal values aside) is the answer. Otherwise: only
    strict running maxima can be kept, and in an increasing run where every step exceeds 1e-6
    each one is; the Python loop covers only the records after the first smaller step.
    """
    if len(gains) == 0:
        return -1
    top = float(gains.max())
    if top - start <= SMALL:
        return -1
    near = np.flatnonzero(gains >= top - 2 * SMALL)
    if len(near) == 1 or bool(np.all(gains[near] == top)):
        return int(near[0])
    prev_max = np.concatenate(([start], np.maximum.accumulate(gains)[:-1]))
    records = np.flatnonzero(gains > np.maximum(prev_max, start))
    rec = gains[records]
    steps = np.diff(np.concatenate(([start], rec)))
    small = np.flatnonzero(steps <= SMALL)
    if len(small) == 0:
        return int(records[-1])
    first = int(small[0])  # records before it are all kept
    best_i, best = (-1, start) if first == 0 else (first - 1, float(rec[first - 1]))
    for i in range(first, len(rec)):
        if rec[i] - best > SMALL:
            best_i, best = i, float(rec[i])
    return -1 if best_i < 0 else int(records[best_i])
