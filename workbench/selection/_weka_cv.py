"""Weka's cross-validation folds (``Evaluation.crossValidateModel``), reproduced exactly.

Weka shuffles with ``java.util.Random(seed)`` (``Instances.randomize``), stratifies nominal classes
(``Instances.stratify``: group by class with its swap-based scan, then deal rows round-robin into
folds), and takes fold ``i`` as a contiguous block (``Instances.testCV``); the training part is
the rest, reshuffled with the same generator (``Instances.trainCV``). Reproducing this lets
``one_r_ranking(..., mode="cv")`` give Weka's ``OneRAttributeEval`` numbers, not merely similar ones.
"""

from __future__ import annotations

import numpy as np

_MULT = 0x5DEECE66D
_MASK = (1 << 48) - 1


class JavaRandom:
    """The linear congruential generator of ``java.util.Random`` (only what Weka's CV uses)."""

    def __init__(self, seed: int):
        self._seed = (seed ^ _MULT) & _MASK

    def _next(self, bits: int) -> int:
        self._seed = (self._seed * _MULT + 0xB) & _MASK
        return self._seed >> (48 - bits)

    def next_int(self, bound: int) -> int:
        """``Random.nextInt(bound)``, including its rejection of biased draws."""
        if bound & (bound - 1) == 0:
            return (bound * self._next(31)) >> 31
        while True:
            u = self._next(31)
            r = u % bound
            if u - r + (bound - 1) < 2**31:  # Java's int overflow test
                return r


def _randomize(rows: list[int], rng: JavaRandom) -> None:
    for j in range(len(rows) - 1, 0, -1):
        k = rng.next_int(j + 1)
        rows[j], rows[k] = rows[k], rows[j]


def _stratify(rows: list[int], y: np.ndarray, n_folds: int) -> list[int]:
    index = 1
    while index < len(rows):
        leader = y[rows[index - 1]]
        for j in range(index, len(rows)):
            if y[rows[j]] == leader:
                rows[index], rows[j] = rows[j], rows[index]
                index += 1
        index += 1
    dealt: list[int] = []
    start = 0
    while len(dealt) < len(rows):
        dealt.extend(rows[start::n_folds])
        start += 1
    return dealt


def weka_cv_splits(y, n_folds: int = 10, seed: int = 1) -> list[tuple[np.ndarray, np.ndarray]]:
    """``(train_rows, test_rows)`` per fold, in the order and row order Weka uses.

    Parameters
    ----------
    y : array-like of shape (n_samples,)
        Class labels (nominal: the folds are stratified).
    n_folds : int, default=10
    seed : int, default=1
        Seed of ``java.util.Random``.
    """
    y = np.asarray(y)
    n = len(y)
    if n_folds < 2 or n_folds > n:
        raise ValueError(f"n_folds must be between 2 and the number of rows ({n}); received {n_folds}")
    rng = JavaRandom(seed)
    rows = list(range(n))
    _randomize(rows, rng)
    rows = _stratify(rows, y, n_folds)
    splits = []
    for fold in range(n_folds):
        size = n // n_folds
        if fold < n % n_folds:
            size += 1
            offset = fold
        else:
            offset = n % n_folds
        first = fold * (n // n_folds) + offset
        test = rows[first : first + size]
        train = rows[:first] + rows[first + size :]
        _randomize(train, rng)
        splits.append((np.asarray(train, dtype=np.intp), np.asarray(test, dtype=np.intp)))
    return splits
