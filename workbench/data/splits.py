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
    untouched test part, by ``fractions`` (default 20/60/20), all stratified. With ``group:``
    (``grouped: true``) whole runs go to dev, CV and test (:func:`grouped_parts`) and the CV folds
    are grouped too, so no test row has a 100 Hz neighbour in training.
``repeated_holdout``
    paper 002: ``n_repeats`` random hold-outs of ``test_size``; with ``group:`` whole groups
    (drives, runs) are held out in each (``GroupShuffleSplit``; the share is of groups, not rows).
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

import numpy as np
from sklearn.model_selection import (
    GroupShuffleSplit,
    KFold,
    LeaveOneGroupOut,
    RepeatedKFold,
    RepeatedStratifiedKFold,
    StratifiedKFold,
    train_test_split,
)

from workbench.data.folds import Fold, Splits
from workbench.data.group_splits import group_kfold, grouped_parts
from workbench.errors import ConfigError

__all__ = ["Fold", "Splits", "group_kfold", "grouped_parts", "group_labels", "inner_splits", "make_splits",
           "outer_folds", "study_splits"]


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


def group_labels(config, frame) -> np.ndarray | None:
    """The run labels the split config groups by: ``frame[config.group]``, or None when absent.

    The one place the group column of a study's splits is read (runner, validation, report).
    """
    group = getattr(config, "group", None)
    return frame[group].to_numpy() if group and group in frame else None


def study_splits(config, dataset, *, seed: int) -> Splits:
    """The study's shared folds, made once per study from its split config and seed.

    Parameters
    ----------
    config
        The study's :class:`~workbench.config.SplitConfig` (``study.splits``).
    dataset
        The study's :class:`~workbench.data.dataset.Dataset` (labels, task, the group column).
    seed
        The study seed.
    """
    return make_splits(config, dataset.y, seed=seed, groups=group_labels(config, dataset.frame), task=dataset.task)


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
    elif protocol == "dev_cv_test" and getattr(config, "grouped", False):
        if groups is None:
            raise ConfigError(
                f"splits.group: the grouped 'dev_cv_test' protocol needs a group column '{config.group}' in the data; "
                "it has none (drop 'group:' for the row-level paper-001 split)"
            )
        grouped = True
        groups = np.asarray(groups)
        dev, pool, test = grouped_parts(y if stratify else None, groups, config.fractions, seed=seed,
                                        group=config.group)
        folds.extend(group_kfold(y, groups, pool, config.n_splits, config.n_repeats, seed=seed, stratify=stratify,
                                 what=f"the CV part of 'dev_cv_test' (column '{config.group}')"))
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
            folds.extend(group_kfold(y, groups, all_rows, config.n_splits, config.n_repeats, seed=seed,
                                     stratify=stratify, what=f"'{config.group}'"))
    elif protocol == "repeated_holdout" and getattr(config, "grouped", False):
        if groups is None:
            raise ConfigError(f"splits.group: the grouped 'repeated_holdout' protocol needs a group column "
                              f"'{config.group}' in the data; it has none")
        grouped = True
        n_groups = len(np.unique(groups))
        if n_groups < 2:
            raise ConfigError(f"splits.group: a grouped hold-out needs at least 2 groups in '{config.group}', "
                              f"found {n_groups}")
        for r in range(config.n_repeats):
            tr, te = next(GroupShuffleSplit(n_splits=1, test_size=config.test_size, random_state=seed + r).split(
                all_rows, None, np.asarray(groups)))
            folds.append(Fold(r, 0, np.sort(tr), np.sort(te)))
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


def outer_folds(
    y: np.ndarray,
    groups: np.ndarray | None,
    n_splits: int,
    *,
    seed: int,
    task: str = "classification",
    group: str = "run",
) -> tuple[list[Fold], bool]:
    """The outer folds of a nested estimate: whole groups out when ``groups`` is given, else stratified k-fold.

    Returns ``(folds, grouped)``.
    """
    y = np.asarray(y)
    rows = np.arange(len(y))
    stratify = task == "classification"
    if groups is not None:
        return group_kfold(y, groups, rows, n_splits, 1, seed=seed, stratify=stratify,
                           what=f"the data (column '{group}')"), True
    if stratify:
        _check_folds_possible(y, n_splits, "the data")
        it = StratifiedKFold(n_splits=n_splits, shuffle=True, random_state=seed).split(rows, y)
    else:
        it = KFold(n_splits=n_splits, shuffle=True, random_state=seed).split(rows)
    return [Fold(0, k, np.sort(tr), np.sort(te)) for k, (tr, te) in enumerate(it)], False


def inner_splits(
    config,
    y: np.ndarray,
    rows: np.ndarray,
    *,
    seed: int,
    groups: np.ndarray | None = None,
    task: str = "classification",
    n_splits: int | None = None,
    n_repeats: int | None = None,
) -> Splits:
    """Folds drawn from ``rows`` only (one outer fold's training rows), as :class:`Splits` over all rows.

    Grouped (whole groups out) when ``groups`` is given, else stratified repeated k-fold like
    :func:`make_splits`. ``pool`` is ``rows``; there is no dev or test part, so no stage run on
    these splits can read a row outside ``rows``.
    """
    y = np.asarray(y)
    rows = np.sort(np.asarray(rows))
    k = n_splits or config.n_splits
    r = n_repeats or config.n_repeats
    stratify = config.stratify and task == "classification"
    if groups is not None:
        folds = group_kfold(y, groups, rows, k, r, seed=seed, stratify=stratify,
                            what=f"an outer fold's training rows (column '{config.group}')")
    else:
        if stratify:
            _check_folds_possible(y[rows], k, "an outer fold's training rows")
        folds = [Fold(i // k, i % k, rows[tr], rows[te]) for i, (tr, te) in enumerate(_kfold(y[rows], k, r, seed, stratify))]
    return Splits("inner", tuple(folds), len(y), k, r, rows, None, None, groups is not None)
