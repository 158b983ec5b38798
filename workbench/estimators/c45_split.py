"""C4.5's split criteria and error estimate, as Weka 3.6's J48 computes them.

The numerics of :class:`workbench.estimators.c45.C45Classifier`: the entropy terms, the
information gain and gain ratio of a binary numeric split (searched over every cut point of a
sorted column at once), and the pessimistic error estimate of pruning. Each follows the
corresponding Weka class (``weka.classifiers.trees.j48``: ``EntropyBasedSplitCrit``,
``InfoGainSplitCrit``, ``GainRatioSplitCrit``, ``C45Split``, ``Stats``) in its rules *and* its
order of floating-point operations, so that ties resolve as Weka resolves them.

References
----------
J. R. Quinlan, *C4.5: Programs for Machine Learning*, Morgan Kaufmann, 1993 (gain ratio,
section 2.2; the pessimistic error estimate, section 4.2).
J. R. Quinlan, "Improved use of continuous attributes in C4.5", JAIR 4:77-90, 1996 (the MDL
correction of a numeric split's gain: ``gain - log2(N_cuts) / N``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.special import ndtri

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


def gain_ratio(bag_sizes: np.ndarray, gain: float) -> float:
    """Gain ratio of a split with no unknown values (``GainRatioSplitCrit.splitCritValue``).

    ``gain / (split info / N)`` with ``split info = (N ln N - sum_b N_b ln N_b) / ln 2``; 0 when
    the split info is within 1e-6 of 0 (Quinlan 1993, section 2.2).

    Parameters
    ----------
    bag_sizes : ndarray of shape (n_bags,)
        Number of instances in each branch.
    gain : float
        The (MDL-corrected) information gain of the split.
    """
    total = float(np.sum(bag_sizes))
    acc = 0.0
    for value in n_log_n(bag_sizes):
        acc -= float(value)
    acc -= 0.0  # the unknown-value bag: lnFunc(0) = 0
    acc += float(n_log_n(total))
    info = acc / LOG2
    if abs(info) < SMALL:
        return 0.0
    return gain / (info / total)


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


def best_numeric_split(values: np.ndarray, codes: np.ndarray, n_classes: int, min_obj: int) -> NumericSplit | None:
    """Search every cut point of one column at once (``C45Split.handleNumericAttribute``).

    The column is sorted once; cumulative class counts give every cut's two class distributions.
    A cut lies between adjacent sorted values more than 1e-5 apart; it is *valid* when both sides
    hold at least ``max(min_obj, min(25, 0.1 N / n_classes))`` instances. The kept cut is the one
    Weka's left-to-right scan keeps (a later cut replaces the best only when its gain is larger by
    more than 1e-6); its gain is then reduced by ``log2(n_valid) / N`` (MDL correction), and a
    non-positive result means no split.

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
    n = len(values)
    min_split = 0.1 * n / n_classes
    if min_split - min_obj < SMALL or min_split <= min_obj:
        min_split = float(min_obj)
    elif min_split - 25 > SMALL:
        min_split = 25.0
    if 2 * min_split - n > SMALL:
        return None
    order = np.argsort(values, kind="stable")
    v = values[order]
    onehot = np.zeros((n, n_classes))
    onehot[np.arange(n), codes[order]] = 1.0
    cum = np.cumsum(onehot, axis=0)
    total = cum[-1]
    # candidate cut i (1 <= i < n): rows [0, i) left, [i, n) right
    cut = np.flatnonzero(v[:-1] + CUT_GAP < v[1:]) + 1
    n_left = cut.astype(np.float64)
    n_right = n - n_left
    valid = ((min_split - n_left < SMALL) | (n_left >= min_split)) & ((min_split - n_right < SMALL) | (n_right >= min_split))
    cut = cut[valid]
    n_valid = len(cut)
    if n_valid == 0:
        return None
    left = cum[cut - 1]
    bags = np.stack([left, total - left], axis=1)
    gains = info_gain(bags, prior_entropy(total))
    pick = _weka_scan_max(gains)
    if pick < 0:
        best_gain = 0.0
    else:
        best_gain = float(gains[pick])
    corrected = best_gain - math.log2(n_valid) / n
    if corrected - 0.0 < SMALL or pick < 0:
        return None
    s = int(cut[pick]) - 1  # last row of the left branch
    threshold = (v[s + 1] + v[s]) / 2
    if threshold == v[s + 1]:
        threshold = v[s]
    sizes = np.array([s + 1, n - s - 1], dtype=np.float64)
    return NumericSplit(gain=corrected, ratio=gain_ratio(sizes, corrected), threshold=float(threshold), n_left=s + 1)


def _weka_scan_max(gains: np.ndarray) -> int:
    """Index Weka's scan keeps: start at 0, replace the best when ``g > best + 1e-6``; -1 if none.

    Only strict running maxima can be kept, and in an increasing run where every step exceeds
    1e-6 each one is; the Python loop covers only the records after the first smaller step.
    """
    prev_max = np.concatenate(([0.0], np.maximum.accumulate(gains)[:-1]))
    records = np.flatnonzero(gains > np.maximum(prev_max, 0.0))
    if len(records) == 0:
        return -1
    rec = gains[records]
    steps = np.diff(np.concatenate(([0.0], rec)))
    small = np.flatnonzero(steps <= SMALL)
    if len(small) == 0:
        return int(records[-1])
    start = int(small[0])  # records before it are all kept
    best_i, best = (-1, 0.0) if start == 0 else (start - 1, float(rec[start - 1]))
    for i in range(start, len(rec)):
        if rec[i] - best > SMALL:
            best_i, best = i, float(rec[i])
    return -1 if best_i < 0 else int(records[best_i])


def added_errors(n: float, e: float, confidence: float) -> float:
    """Errors to add to ``e`` observed in ``n`` for C4.5's pessimistic estimate (``Stats.addErrs``).

    The upper limit of the binomial's ``confidence`` interval (Quinlan 1993, section 4.2), as
    Weka 3.6 computes it: with ``z = Phi^-1(1 - CF)`` and ``f = (e + 0.5) / n``,

    ``r = (f + z^2 / 2n + z sqrt(f/n - f^2/n + z^2 / 4n^2)) / (1 + z^2 / n)``, returning ``r n - e``;

    for ``e = 0``: ``n (1 - CF^(1/n))``; for ``0 < e < 1``: linear between that and the value at
    ``e = 1``; for ``e + 0.5 >= n``: ``max(n - e, 0)``.

    Parameters
    ----------
    n : float
        Instances at the leaf.
    e : float
        Misclassified instances at the leaf.
    confidence : float
        J48's ``-C`` (the pruning confidence; Weka holds it as a 32-bit float).

    Returns
    -------
    float
    """
    cf = float(np.float32(confidence))
    if cf > 0.5:
        return 0.0
    if e < 1:
        base = n * (1 - cf ** (1 / n))
        if e == 0:
            return base
        return base + e * (added_errors(n, 1, confidence) - base)
    if e + 0.5 >= n:
        return max(n - e, 0.0)
    z = float(ndtri(1 - cf))
    f = (e + 0.5) / n
    r = (f + (z * z) / (2 * n) + z * math.sqrt((f / n) - (f * f / n) + (z * z / (4 * n * n)))) / (1 + (z * z) / n)
    return (r * n) - e
