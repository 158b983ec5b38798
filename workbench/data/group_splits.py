"""Group-aware fold builders: whole groups (runs) in k folds, and whole groups into dev / CV / test.

100 Hz samples of one run are autocorrelated, so the honest protocols keep every run on one side
of a split (:mod:`workbench.data.splits`, which re-exports both builders).
"""

from __future__ import annotations

import numpy as np
from sklearn.model_selection import GroupKFold, StratifiedGroupKFold

from workbench.data.folds import Fold
from workbench.errors import ConfigError


def group_kfold(
    y: np.ndarray,
    groups: np.ndarray,
    rows: np.ndarray,
    n_splits: int,
    n_repeats: int,
    *,
    seed: int,
    stratify: bool,
    what: str = "the data",
) -> list[Fold]:
    """``n_repeats`` x ``n_splits`` folds of whole groups over ``rows`` (positions into ``y``).

    Stratified by class where possible (``StratifiedGroupKFold(shuffle=True, random_state=seed + r)``);
    without stratification the group ids are permuted per repeat and cut by ``GroupKFold``.
    Returned train/test arrays are row positions into ``y`` (sorted).
    """
    rows = np.asarray(rows)
    g = np.asarray(groups)[rows]
    n_groups = len(np.unique(g))
    if n_groups < n_splits:
        raise ConfigError(
            f"splits.n_splits: {n_splits} grouped folds need at least {n_splits} groups in {what}, found {n_groups}"
        )
    out: list[Fold] = []
    for r in range(n_repeats):
        rs = seed + r
        if stratify:
            it = StratifiedGroupKFold(n_splits=n_splits, shuffle=True, random_state=rs).split(rows, y[rows], g)
        else:
            uniq = np.unique(g)
            perm = np.random.default_rng(rs).permutation(len(uniq))
            it = GroupKFold(n_splits=n_splits).split(rows, None, perm[np.searchsorted(uniq, g)])
        for k, (tr, te) in enumerate(it):
            out.append(Fold(r, k, np.sort(rows[tr]), np.sort(rows[te])))
    return out


def grouped_parts(
    y: np.ndarray | None,
    groups: np.ndarray,
    fractions: tuple[float, float, float],
    *,
    seed: int,
    group: str = "run",
    n_candidates: int = 2000,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Whole groups into dev / CV / test parts: ``(dev, pool, test)`` row positions (sorted).

    Each part gets ``round(fraction * n_groups)`` groups (at least one). Among up to
    ``n_candidates`` seeded random assignments (every assignment when there are fewer), the one
    whose parts best match the overall class shares is kept -- stratified "as far as runs allow":
    cost = sum over parts of the squared differences between the part's and the data's class
    proportions, plus the squared difference between the part's row share and its fraction, plus
    a large penalty per class that a part lacks although the data has it.

    Raises
    ------
    ConfigError
        Fewer than three groups, or fractions that leave a part without a group.
    """
    groups = np.asarray(groups)
    uniq, inverse = np.unique(groups, return_inverse=True)
    inverse = inverse.ravel()
    n_groups = len(uniq)
    if n_groups < 3:
        raise ConfigError(
            f"splits.group: the grouped 'dev_cv_test' protocol needs at least 3 groups in '{group}' (one each for "
            f"dev, CV and test), found {n_groups}"
        )
    n_dev = max(1, int(round(fractions[0] * n_groups)))
    n_test = max(1, int(round(fractions[2] * n_groups)))
    if n_groups - n_dev - n_test < 1:
        raise ConfigError(
            f"splits.fractions: {list(fractions)} of {n_groups} groups in '{group}' leave the CV part without a "
            "group; use more runs or smaller dev/test fractions"
        )
    rows_per_group = np.bincount(inverse, minlength=n_groups).astype(float)
    if y is not None:
        _, codes = np.unique(np.asarray(y), return_inverse=True)
        counts = np.zeros((n_groups, codes.max() + 1))
        np.add.at(counts, (inverse, codes.ravel()), 1.0)
    else:
        counts = rows_per_group[:, None]
    overall = counts.sum(axis=0) / counts.sum()
    present = counts.sum(axis=0) > 0
    target = np.asarray(fractions, float)
    rng = np.random.default_rng(np.random.SeedSequence([seed, 0x6770]))
    part_sizes = (n_dev, n_groups - n_dev - n_test, n_test)

    def cost(perm: np.ndarray) -> float:
        total, start = 0.0, 0
        for p, size in enumerate(part_sizes):
            members = perm[start:start + size]
            start += size
            c = counts[members].sum(axis=0)
            share = c / max(c.sum(), 1.0)
            total += float(((share - overall) ** 2).sum())
            total += float((rows_per_group[members].sum() / rows_per_group.sum() - target[p]) ** 2)
            total += 10.0 * float(np.sum(present & (c == 0)))
        return total

    best, best_cost = None, np.inf
    for _ in range(n_candidates):
        perm = rng.permutation(n_groups)
        c = cost(perm)
        if c < best_cost - 1e-15:
            best, best_cost = perm, c
    assert best is not None
    part_of_group = np.empty(n_groups, np.int64)
    part_of_group[best[:n_dev]] = 0
    part_of_group[best[n_dev:n_groups - n_test]] = 1
    part_of_group[best[n_groups - n_test:]] = 2
    part_of_row = part_of_group[inverse]
    return tuple(np.flatnonzero(part_of_row == p) for p in range(3))  # type: ignore[return-value]
