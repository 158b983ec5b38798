"""Protocol sets: the same data partitioned three ways, for a side-by-side of evaluation protocols.

Paper 000 (Gonzalez et al.) reports one 70/30 hold-out; 100 Hz samples of a run are strongly
autocorrelated, so random-row splits put near-copies of test rows into training. A protocol set
answers "how much does the protocol flatter the model" by building, for one study:

``holdout``
    one stratified train/test split: the study's hold-out when its splits have a test part,
    else a seeded split with ``holdout_test_size``.
``repeated_cv``
    the study's shared repeated k-fold (over its hold-out pool when the study is ``holdout`` or
    ``dev_cv_test``), else seeded ``repeated_kfold`` folds.
``leave_runs_out``
    whole runs held out: the study's folds when they are grouped, else seeded ``group_kfold``
    with ``runs_splits`` folds (at most one per run), or one fold per run when ``runs_splits`` is
    None. Not available without a group (run) column.

Seeded partitions come from :func:`workbench.data.splits.make_splits` with the study seed, so
they are deterministic but independent of the shared folds.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from workbench.data.splits import Fold, Splits, make_splits

PROTOCOLS = ("holdout", "repeated_cv", "leave_runs_out")
PROTOCOL_TITLES = {
    "holdout": "70/30 hold-out (random rows)",
    "repeated_cv": "repeated k-fold CV (random rows)",
    "leave_runs_out": "leave-runs-out (whole runs held out)",
}
STUDY_SPLITS = "study splits"


@dataclass(frozen=True)
class SplitRecipe:
    """The fields :func:`~workbench.data.splits.make_splits` reads, with the study file's defaults.

    A data-layer stand-in for :class:`workbench.config.SplitConfig` (stratified unless told).
    """

    protocol: str
    n_splits: int = 10
    n_repeats: int = 10
    test_size: float = 0.3
    fractions: tuple[float, float, float] = (0.2, 0.6, 0.2)
    group: str = "run"
    stratify: bool = True
    grouped: bool = False


@dataclass(frozen=True)
class ProtocolOptions:
    """How the seeded partitions are made when the study's own folds do not fit a protocol."""

    holdout_test_size: float = 0.3
    cv_splits: int = 5
    cv_repeats: int = 2
    runs_splits: int | None = 5


def one_fold(train: np.ndarray, test: np.ndarray, n_rows: int) -> Splits:
    """A single train/test partition as :class:`~workbench.data.splits.Splits` (protocol ``holdout``)."""
    return Splits("holdout", (Fold(0, 0, np.asarray(train), np.asarray(test)),), n_rows, 1, 1, np.asarray(train),
                  np.asarray(test))


def protocol_splits(name: str, shared: Splits, y: np.ndarray, groups: np.ndarray | None, seed: int,
                    options: ProtocolOptions) -> tuple[Splits | None, str]:
    """The partitions of protocol ``name`` and where they come from.

    Returns ``(splits, source)``; ``source`` is ``"study splits"`` or ``"in-stage (make_splits,
    seed N)"``; ``splits`` is None (with the reason as ``source``) when the protocol is impossible.
    """
    in_stage = f"in-stage (make_splits, seed {seed})"
    if name == "holdout":
        if shared.test is not None:
            return one_fold(shared.train, shared.test, shared.n_rows), STUDY_SPLITS
        s = make_splits(SplitRecipe("holdout", test_size=options.holdout_test_size, n_splits=2, n_repeats=1),
                        y, seed=seed, groups=groups)
        return one_fold(s.train, s.test, s.n_rows), in_stage
    if name == "repeated_cv":
        if not shared.grouped and shared.protocol in ("repeated_kfold", "holdout", "dev_cv_test") and len(shared.folds) > 1:
            return shared, STUDY_SPLITS
        recipe = SplitRecipe("repeated_kfold", n_splits=options.cv_splits, n_repeats=options.cv_repeats)
        return make_splits(recipe, y, seed=seed, groups=groups), in_stage
    if name != "leave_runs_out":
        raise ValueError(f"protocol must be one of {', '.join(PROTOCOLS)}; received {name!r}")
    if groups is None:
        return None, "no group (run) column in the data"
    if shared.grouped:
        return shared, STUDY_SPLITS
    if options.runs_splits is None:
        recipe = SplitRecipe("leave_runs_out")
    else:
        n_groups = len(np.unique(groups))
        recipe = SplitRecipe("group_kfold", n_splits=min(options.runs_splits, n_groups), n_repeats=1)
    return make_splits(recipe, y, seed=seed, groups=groups), in_stage


def cap_training_rows(splits: Splits, max_rows: int, seed: int) -> Splits:
    """The same partitions with each fold's training rows thinned to at most ``max_rows`` (seeded, sorted).

    Test rows are unchanged, so every model still scores the same test rows; the subsample of fold
    ``i`` is drawn by ``default_rng([seed, i])``, the same for every model (paired tests stay paired).
    Exact GP regression and kernel ridge cost ``O(n^3)`` in the training rows, so a cap of 4,000 of
    paper 000's 9,235 costs a tenth of the factorisations.
    """
    folds = []
    for i, fold in enumerate(splits.folds):
        train = fold.train
        if len(train) > max_rows:
            train = np.sort(np.random.default_rng([seed, i]).choice(train, max_rows, replace=False))
        folds.append(Fold(fold.repeat, fold.fold, train, fold.test))
    return Splits(splits.protocol, tuple(folds), splits.n_rows, splits.n_splits, splits.n_repeats, splits.pool,
                  splits.test, splits.dev, splits.grouped)
