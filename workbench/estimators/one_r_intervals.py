"""OneR's first pass over the distinct values of one attribute, compiled (numba).

Weka 3.6's ``OneR.newNumericRule`` grows intervals left to right (module docstring of
:mod:`workbench.estimators.one_r`, step 3): an interval absorbs values until some class has
``min_bucket_size`` members in it, then keeps absorbing while the next value's majority class is
the interval's. The pass is sequential -- each interval starts where the previous one ended -- so
it does not vectorise; in Python it cost ~15 us per interval, and a continuous attribute of
14,000 rows has ~2,000 intervals: the OneR ranking of BorealTC's 106 window features over 10
folds spent most of the filter stage there. The compiled loop makes the same integer decisions
(:func:`first_pass_python` is the reference it is tested against).

numba is imported here only: :mod:`workbench.estimators.one_r` imports this module on its first
fit, so start-up does not pay for it.
"""

from __future__ import annotations

from bisect import bisect_left

import numba
import numpy as np


@numba.njit(cache=True, nogil=True)
def _first_pass(cum_t: np.ndarray, value_class: np.ndarray, run_last: np.ndarray,
                min_bucket_size: int) -> np.ndarray:  # pragma: no cover - compiled; tested via first_pass
    n_classes, n_cum = cum_t.shape
    n_values = n_cum - 1
    ends = np.empty(n_values, np.int64)
    n_ends = 0
    start = 0
    while start < n_values:
        reach = n_cum
        for k in range(n_classes):
            target = cum_t[k, start] + min_bucket_size
            # bisect_left: the first index i with cum_t[k, i] >= target (n_cum when none)
            lo, hi = start, n_cum
            while lo < hi:
                mid = (lo + hi) // 2
                if cum_t[k, mid] < target:
                    lo = mid + 1
                else:
                    hi = mid
            if lo < reach:
                reach = lo
        last = min(reach - 1, n_values - 1)
        if last < n_values - 1:
            best_k = 0
            best = cum_t[0, last + 1] - cum_t[0, start]
            for k in range(1, n_classes):
                c = cum_t[k, last + 1] - cum_t[k, start]
                if c > best:  # first maximum, as list.index(max(...)) and Utils.maxIndex
                    best, best_k = c, k
            if value_class[last + 1] == best_k:
                last = run_last[last + 1]
        ends[n_ends] = last
        n_ends += 1
        start = last + 1
    return ends[:n_ends]


def first_pass(cum: np.ndarray, value_class: np.ndarray, run_last: np.ndarray, min_bucket_size: int) -> np.ndarray:
    """Last distinct-value index of each first-pass interval.

    Parameters
    ----------
    cum : ndarray of shape (n_values + 1, n_classes)
        Cumulative class counts over the distinct values (row 0 is zeros).
    value_class : ndarray of shape (n_values,)
        Majority class (first maximum) of each distinct value.
    run_last : ndarray of shape (n_values,)
        Last index of the run of equal ``value_class`` each value belongs to.
    min_bucket_size : int
        Weka's ``-B``.

    Returns
    -------
    ndarray of int64, the interval ends in increasing order (the last is ``n_values - 1``).
    """
    return _first_pass(np.ascontiguousarray(np.asarray(cum, np.int64).T), np.asarray(value_class, np.int64),
                       np.asarray(run_last, np.int64), int(min_bucket_size))


def first_pass_python(cum: np.ndarray, value_class: np.ndarray, run_last: np.ndarray,
                      min_bucket_size: int) -> np.ndarray:
    """The same pass in plain Python (the reference :func:`first_pass` is tested against)."""
    n_values, n_classes = len(value_class), cum.shape[1]
    cum_t = [cum[:, k].tolist() for k in range(n_classes)]
    value_class_list, run_last_list = list(value_class), list(run_last)
    classes = range(n_classes)
    ends: list[int] = []
    start = 0
    while start < n_values:
        base = [cum_t[k][start] for k in classes]
        reach = min(bisect_left(cum_t[k], base[k] + min_bucket_size) for k in classes)
        last = min(reach - 1, n_values - 1)
        if last < n_values - 1:
            counts = [cum_t[k][last + 1] - base[k] for k in classes]
            if value_class_list[last + 1] == counts.index(max(counts)):
                last = run_last_list[last + 1]
        ends.append(last)
        start = last + 1
    return np.asarray(ends, np.int64)


__all__ = ["first_pass", "first_pass_python"]
