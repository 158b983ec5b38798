"""The shared folds of a study, made once from the seed and used by every stage.

Paired significance tests are only valid when every model saw the same folds, so no stage
makes its own. Protocols (``splits.protocol`` in the study file):

``repeated_kfold``
    r x k stratified folds over all rows (``n_repeats`` x ``n_splits``).
``holdout``
    a stratified test part (``test_size``) kept out; r x k folds over the rest for CV-based
    selection; ``train``/``test`` give the single hold-out evaluation (paper 000: 70/30).
``dev_cv_test``
    paper 001: a development part (qualitative analysis), a CV part (r x k folds) and an
    untouched test part, by ``fractions`` (default 20/60/20), all stratified.
``group_kfold``
    k folds of whole groups (runs), repeated r times with a different group assignment;
    stratified by class where possible (StratifiedGroupKFold).
``leave_runs_out``
    one fold per group: train on every other run, test on this one.
``block_kfold``
    LaRocque et al. (IROS 2024)'s protocol: stratified k-fold over *blocks* (``group``
    names the block column; each block has one class), ``StratifiedKFold(shuffle=True,
    random_state=seed + repeat)`` on the blocks' labels in order of first appearance; every
    row inherits its block's fold. Blocks never straddle folds, but blocks of one run do, so
    this protocol still leaks run-level information (report it beside ``group_kfold``).

100 Hz samples of one run are strongly autocorrelated: random row-level folds put neighbours
of a test sample in the training set and flatter every model. The group protocols are the
honest estimate; studies report both.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from sklearn.model_selection import (
    GroupKFold,
    KFold,
    LeaveOneGroupOut,
    RepeatedKFold,
    RepeatedStratifiedKFold,
    StratifiedGroupKFold,
    StratifiedKFold,
    train_test_split,
)

from workbench.engine.fingerprint import hash_arrays
from workbench.errors import ConfigError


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


def _kfold(y, n_splits, n_repeats, seed, stratify):
    if stratify:
        return RepeatedStratifiedKFold(n_splits=n_splits, n_repeats=n_repeats, random_state=seed).split(
            np.zeros(len(y)), y
        )
    return RepeatedKFold(n_splits=n_splits, n_repeats=n_repeats, random_state=seed).split(np.zeros(len(y)))


def _check_folds_possible(y: np.ndarray, n_splits: int, what: str) -> None:
    _, counts = np.unique(y, return_counts=True)
    if counts.min() < n_splits:
        labels, counts = np.unique(y, return_counts=True)
        small = ", ".join(f"{lab!s} ({c})" for lab, c in zip(labels, counts, strict=True) if c < n_splits)
        raise ConfigError(
            f"splits.n_splits: {n_splits} stratified folds need at least {n_splits} rows per class in {what}; "
            f"too few: {small}"
        )


def _block_kfold(y: np.ndarray, groups: np.ndarray, config, seed: int, stratify: bool) -> list[Fold]:
    """(Stratified) k-fold over blocks (one label each); rows inherit their block's fold."""
    uniq, first, inverse = np.unique(groups, return_index=True, return_inverse=True)
    order = np.argsort(first, kind="stable")  # blocks in order of first appearance
    rank = np.empty(len(order), np.int64)
    rank[order] = np.arange(len(order))
    block_of_row = rank[inverse.ravel()]
    block_label = y[first[order]]
    mixed = np.flatnonzero(np.bincount(block_of_row, weights=(y != block_label[block_of_row]).astype(float)) > 0)
    if stratify and mixed.size:
        raise ConfigError(
            f"splits.protocol 'block_kfold': block {uniq[order[mixed[0]]]!r} of column '{config.group}' holds rows of "
            "more than one class; a block must have a single label"
        )
    if stratify:
        _check_folds_possible(block_label, config.n_splits, f"the blocks of '{config.group}'")
    elif len(block_label) < config.n_splits:
        raise ConfigError(f"splits.n_splits: {config.n_splits} folds need at least as many blocks; found {len(block_label)}")
    out: list[Fold] = []
    for r in range(config.n_repeats):
        if stratify:
            it = StratifiedKFold(n_splits=config.n_splits, shuffle=True, random_state=seed + r).split(
                np.zeros(len(block_label)), block_label)
        else:
            it = KFold(n_splits=config.n_splits, shuffle=True, random_state=seed + r).split(np.zeros(len(block_label)))
        for k, (_, test_blocks) in enumerate(it):
            in_test = np.zeros(len(block_label), bool)
            in_test[test_blocks] = True
            rows_test = in_test[block_of_row]
            out.append(Fold(r, k, np.flatnonzero(~rows_test), np.flatnonzero(rows_test)))
    return out


def make_splits(
    config,
    y: np.ndarray,
    *,
    seed: int,
    groups: np.ndarray | None = None,
    task: str = "classification",
) -> Splits:
    """Make the study's folds from ``config`` (a :class:`~workbench.config.SplitConfig`).

    Deterministic: the same seed, labels and groups give identical folds.
    """
    y = np.asarray(y)
    n = len(y)
    stratify = config.stratify and task == "classification"
    strat = y if stratify else None
    protocol = config.protocol
    all_rows = np.arange(n)
    test = dev = None
    pool = all_rows
    folds: list[Fold] = []
    grouped = False

    def add_kfold(rows: np.ndarray, what: str) -> None:
        if stratify:
            _check_folds_possible(y[rows], config.n_splits, what)
        elif len(rows) < config.n_splits:
            raise ConfigError(f"splits.n_splits: {config.n_splits} folds need at least as many rows; {what} has {len(rows)}")
        for i, (tr, te) in enumerate(_kfold(y[rows], config.n_splits, config.n_repeats, seed, stratify)):
            folds.append(Fold(i // config.n_splits, i % config.n_splits, rows[tr], rows[te]))

    if protocol == "repeated_kfold":
        add_kfold(all_rows, "the data")
    elif protocol == "holdout":
        pool, test = train_test_split(all_rows, test_size=config.test_size, random_state=seed, stratify=strat)
        pool, test = np.sort(pool), np.sort(test)
        add_kfold(pool, "the training part")
    elif protocol == "dev_cv_test":
        f_dev, f_cv, f_test = config.fractions
        rest, test = train_test_split(all_rows, test_size=f_test, random_state=seed, stratify=strat)
        strat_rest = y[rest] if stratify else None
        pool, dev = train_test_split(rest, test_size=f_dev / (f_dev + f_cv), random_state=seed + 1, stratify=strat_rest)
        pool, dev, test = np.sort(pool), np.sort(dev), np.sort(test)
        add_kfold(pool, "the CV part")
    elif protocol in ("group_kfold", "leave_runs_out"):
        if groups is None:
            raise ConfigError(
                f"splits.protocol '{protocol}' needs a group column '{config.group}' in the data; it has none"
            )
        grouped = True
        groups = np.asarray(groups)
        n_groups = len(np.unique(groups))
        if protocol == "leave_runs_out":
            if n_groups < 2:
                raise ConfigError(f"splits.protocol 'leave_runs_out' needs at least 2 groups in '{config.group}', found {n_groups}")
            for i, (tr, te) in enumerate(LeaveOneGroupOut().split(all_rows, y, groups)):
                folds.append(Fold(0, i, tr, te))
        else:
            if n_groups < config.n_splits:
                raise ConfigError(
                    f"splits.n_splits: {config.n_splits} grouped folds need at least {config.n_splits} groups in "
                    f"'{config.group}', found {n_groups}"
                )
            for r in range(config.n_repeats):
                rs = seed + r
                if stratify:
                    splitter = StratifiedGroupKFold(n_splits=config.n_splits, shuffle=True, random_state=rs)
                    it = splitter.split(all_rows, y, groups)
                else:
                    # GroupKFold has no seeded shuffle of its own: permute group ids for each repeat.
                    uniq = np.unique(groups)
                    perm = np.random.default_rng(rs).permutation(len(uniq))
                    relabel = perm[np.searchsorted(uniq, groups)]
                    it = GroupKFold(n_splits=config.n_splits).split(all_rows, y, relabel)
                for k, (tr, te) in enumerate(it):
                    folds.append(Fold(r, k, tr, te))
    elif protocol == "repeated_holdout":
        # paper 002: n_repeats independent random hold-outs of test_size (66.7/33.3)
        for r in range(config.n_repeats):
            tr, te = train_test_split(all_rows, test_size=config.test_size, random_state=seed + r, stratify=strat)
            folds.append(Fold(r, 0, np.sort(tr), np.sort(te)))
    elif protocol == "block_kfold":
        if groups is None:
            raise ConfigError(
                f"splits.protocol 'block_kfold' needs a block column '{config.group}' in the data; it has none"
            )
        grouped = True
        folds.extend(_block_kfold(y, np.asarray(groups), config, seed, stratify))
    else:  # pragma: no cover - the config schema forbids other values
        raise ConfigError(f"splits.protocol: unknown protocol {protocol!r}")
    n_repeats = 1 if protocol == "leave_runs_out" else config.n_repeats
    n_splits = len(folds) if protocol == "leave_runs_out" else 1 if protocol == "repeated_holdout" else config.n_splits
    return Splits(protocol, tuple(folds), n, n_splits, n_repeats, np.asarray(pool), test, dev, grouped)
