"""The containers of a study's shared folds: one :class:`Fold` and all of them, :class:`Splits`.

Made by :func:`workbench.data.splits.make_splits` (which re-exports both).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from workbench.engine.fingerprint import hash_arrays


@dataclass(frozen=True)
class Fold:
    """One train/test partition (row positions into the dataset's frame)."""

    repeat: int
    fold: int
    train: np.ndarray
    test: np.ndarray


@dataclass(frozen=True)
class Splits:
    """All partitions of one study."""

    protocol: str
    folds: tuple[Fold, ...]
    n_rows: int
    n_splits: int
    n_repeats: int
    pool: np.ndarray
    """Rows the CV folds are drawn from (all rows minus dev and test)."""
    test: np.ndarray | None = None
    dev: np.ndarray | None = None
    grouped: bool = False

    @property
    def train(self) -> np.ndarray:
        """Training rows of the single final evaluation: everything but the test part."""
        if self.test is None:
            return self.pool
        mask = np.ones(self.n_rows, bool)
        mask[self.test] = False
        return np.flatnonzero(mask)

    @property
    def test_train_ratio(self) -> float:
        """Total test rows / total train rows over the folds (the corrected t-test's correction term).

        Weka's ``PairedCorrectedTTester`` sums both sizes over the paired results before dividing
        (not the mean of per-fold ratios, which differs when folds are unequal).
        """
        return float(sum(len(f.test) for f in self.folds) / sum(len(f.train) for f in self.folds))

    @property
    def fingerprint(self) -> str:
        parts = [np.asarray([self.n_rows])]
        for f in self.folds:
            parts += [f.train, f.test]
        for extra in (self.test, self.dev):
            if extra is not None:
                parts.append(extra)
        return hash_arrays(*parts)
