"""Win/tie/loss matrices, Weka-style baseline marks, and rankings with "best" groups.

All functions are built on :func:`~workbench.stats.all_pairs`: a "win" is a pair whose
*adjusted* p-value is below ``alpha`` with the row model better; "tie" is no significant
difference. Nothing here re-implements a test.

References
----------
.. [Piepho2004] H.-P. Piepho, "An algorithm for a letter-based representation of all-pairwise
   comparisons", Journal of Computational and Graphical Statistics 13(2):456-466, 2004.
.. [Weka] Weka Experimenter's result matrix: ``v`` marks a result significantly better than the
   baseline, ``*`` significantly worse.
"""

from __future__ import annotations

import string
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd
from numpy.typing import ArrayLike

from workbench.errors import UserError
from workbench.stats._checks import as_finite_vector
from workbench.stats.corrected_ttest import corrected_ttest
from workbench.stats.multiple_comparisons import PAIR_COLUMNS, Correction, all_pairs
from workbench.stats.significance_rule import is_significant

WIN, TIE, LOSS = "win", "tie", "loss"


@dataclass(frozen=True)
class WinTieLoss:
    """Pairwise outcome table.

    Attributes
    ----------
    matrix : pandas.DataFrame
        Square, indexed and columned by model name; ``matrix.loc[r, c]`` is the outcome of row
        model ``r`` against column model ``c``: ``"win"``, ``"tie"`` or ``"loss"``. The diagonal
        and pairs that were not tested (baseline mode) are ``""``. Antisymmetric:
        ``win`` at (r, c) iff ``loss`` at (c, r).
    counts : pandas.DataFrame
        Indexed by model; integer columns ``wins``, ``ties``, ``losses`` over the tested pairs.
    pairs : pandas.DataFrame
        The :func:`~workbench.stats.all_pairs` table the outcomes were read from.
    """

    matrix: pd.DataFrame
    counts: pd.DataFrame
    pairs: pd.DataFrame


def win_tie_loss_from_pairs(pairs: pd.DataFrame, models: Sequence[str] | None = None) -> WinTieLoss:
    """Build the win/tie/loss matrix from an :func:`~workbench.stats.all_pairs` table.

    Parameters
    ----------
    pairs : pandas.DataFrame
        Output of :func:`~workbench.stats.all_pairs` (needs ``model_a``, ``model_b``,
        ``winner``).
    models : sequence of str, optional
        Row/column order; default: order of first appearance in ``pairs``.

    Returns
    -------
    WinTieLoss
    """
    missing = [c for c in ("model_a", "model_b", "winner") if c not in pairs.columns]
    if missing:
        raise UserError(f"parameter 'pairs': expected an all_pairs() table, missing column(s) {missing}")
    if models is None:
        models = list(dict.fromkeys([*pairs["model_a"], *pairs["model_b"]]))
    models = list(models)
    unknown = sorted(set(pairs["model_a"]).union(pairs["model_b"]) - set(models))
    if unknown:
        raise UserError(f"parameter 'models': expected every model in 'pairs', missing {unknown}")

    matrix = pd.DataFrame(
        "", index=pd.Index(models, name="model"), columns=pd.Index(models, name="versus"), dtype=object
    )
    for a, b, winner in zip(pairs["model_a"], pairs["model_b"], pairs["winner"], strict=True):
        if winner is None or (isinstance(winner, float) and np.isnan(winner)):
            matrix.loc[a, b] = matrix.loc[b, a] = TIE
        elif winner == a:
            matrix.loc[a, b], matrix.loc[b, a] = WIN, LOSS
        elif winner == b:
            matrix.loc[a, b], matrix.loc[b, a] = LOSS, WIN
        else:
            raise UserError(f"parameter 'pairs': winner {winner!r} of pair ({a!r}, {b!r}) is neither model")
    counts = pd.DataFrame(
        {
            "wins": (matrix == WIN).sum(axis=1),
            "ties": (matrix == TIE).sum(axis=1),
            "losses": (matrix == LOSS).sum(axis=1),
        }
    ).astype(int)
    return WinTieLoss(matrix=matrix, counts=counts, pairs=pairs)


def win_tie_loss(
    scores: Mapping[str, ArrayLike],
    test: Callable[..., Any] = corrected_ttest,
    alpha: float = 0.05,
    correction: Correction = "holm",
    higher_is_better: bool = True,
    *,
    baseline: str | None = None,
    **test_kwargs: Any,
) -> WinTieLoss:
    """Win/tie/loss matrix of every model against every other (or against a baseline).

    Runs :func:`~workbench.stats.all_pairs` with the same arguments (see there) and tabulates
    the outcomes with :func:`win_tie_loss_from_pairs`.

    Returns
    -------
    WinTieLoss
    """
    pairs = all_pairs(scores, test, alpha, correction, higher_is_better, baseline=baseline, **test_kwargs)
    return win_tie_loss_from_pairs(pairs, list(scores))


def baseline_marks(
    scores: Mapping[str, ArrayLike],
    baseline: str,
    test: Callable[..., Any] = corrected_ttest,
    alpha: float = 0.05,
    correction: Correction = "holm",
    higher_is_better: bool = True,
    **test_kwargs: Any,
) -> pd.Series:
    """Weka Experimenter marks against a baseline: ``"v"`` better, ``"*"`` worse, ``""`` no difference.

    Unlike Weka (which does not correct), the ``m - 1`` comparisons with the baseline are
    corrected with ``correction`` (pass ``"none"`` to reproduce Weka).

    Returns
    -------
    pandas.Series
        Indexed by model (the baseline's own mark is ``""``).
    """
    table = win_tie_loss(scores, test, alpha, correction, higher_is_better, baseline=baseline, **test_kwargs)
    row = table.matrix.loc[baseline]
    # The matrix is from the baseline's view; a model that beats the baseline is a loss there.
    marks = row.map({LOSS: "v", WIN: "*", TIE: "", "": ""}).astype(object).rename("mark")
    marks.index.name = "model"
    return marks


def _letter(i: int) -> str:
    alphabet = string.ascii_lowercase
    name = ""
    i += 1
    while i:
        i, r = divmod(i - 1, len(alphabet))
        name = alphabet[r] + name
    return name


def compact_letter_display(
    models: Sequence[str], significant_pairs: Iterable[tuple[str, str]]
) -> dict[str, str]:
    """Compact letter display by the insert-and-absorb algorithm [Piepho2004]_.

    Two models share a letter iff no chain of letters separates them, i.e. models sharing a
    letter are *not* significantly different; models with no letter in common are.

    Parameters
    ----------
    models : sequence of str
        Models in display order (best first); letters are assigned in this order, so the best
        model always has ``"a"``.
    significant_pairs : iterable of (str, str)
        The pairs that differ significantly.

    Returns
    -------
    dict
        Model name -> its letters (e.g. ``"ab"``).
    """
    order = {m: i for i, m in enumerate(models)}
    columns: list[frozenset[str]] = [frozenset(models)]
    for a, b in significant_pairs:
        if a not in order or b not in order:
            raise UserError(
                f"parameter 'significant_pairs': pair ({a!r}, {b!r}) names a model not in 'models'"
            )
        split: list[frozenset[str]] = []
        for col in columns:
            if a in col and b in col:
                split.extend([col - {a}, col - {b}])
            else:
                split.append(col)
        # Absorb: drop columns contained in another (keeping one copy of duplicates).
        unique = list(dict.fromkeys(split))
        columns = [c for c in unique if c and not any(c < other for other in unique)]
    columns.sort(key=lambda col: sorted(order[m] for m in col))
    letters = {m: "" for m in models}
    for i, col in enumerate(columns):
        for m in col:
            letters[m] += _letter(i)
    return letters


def rank_models(
    scores: Mapping[str, ArrayLike],
    test: Callable[..., Any] = corrected_ttest,
    alpha: float = 0.05,
    correction: Correction = "holm",
    higher_is_better: bool = True,
    *,
    letters: bool = True,
    **test_kwargs: Any,
) -> pd.DataFrame:
    """Rank models by mean score and mark those statistically indistinguishable from the best.

    The *best* model is the one with the highest mean score (lowest if ``higher_is_better`` is
    False; the first in ``scores`` order on an exact tie). Every other model is tested against
    it with ``test``; those ``m - 1`` p-values are adjusted as one family with ``correction``.
    The *best group* is the best model plus every model whose adjusted p-value against it is
    ``> alpha`` (not significant: Weka's ``p <= alpha`` boundary). Being in the group means "no evidence of a difference at this level", not
    "equivalent": with few folds many models land in it.

    With ``letters=True`` a compact letter display [Piepho2004]_ is added, built from
    :func:`~workbench.stats.all_pairs` over *all* pairs (a larger family, so its ``"a"``
    group can be wider than the best group).

    Parameters
    ----------
    scores, test, alpha, correction, higher_is_better, **test_kwargs
        As for :func:`~workbench.stats.all_pairs`.
    letters : bool, default True
        Add the ``letters`` column (costs all ``m (m - 1) / 2`` tests).

    Returns
    -------
    pandas.DataFrame
        One row per model, best first, indexed by model. Columns: ``mean``, ``std`` (ddof=1;
        NaN for a single score), ``rank`` (1 = best, ties share the average rank),
        ``p_vs_best`` (adjusted; NaN for the best), ``in_best_group`` and, optionally,
        ``letters``.
    """
    names = list(scores)
    if len(names) < 2:
        raise UserError(f"parameter 'scores': expected at least 2 models to rank, got {len(names)}")
    for m in names:
        as_finite_vector(scores[m], f"scores[{m!r}]")
    means = pd.Series({m: float(np.mean(np.asarray(scores[m], dtype=float))) for m in names})
    stds = pd.Series(
        {
            m: float(np.std(v, ddof=1)) if (v := np.asarray(scores[m], dtype=float)).size > 1 else np.nan
            for m in names
        }
    )
    sign = 1.0 if higher_is_better else -1.0
    # Stable sort keeps the scores order on exact ties, so "best" is deterministic.
    order = sorted(names, key=lambda m: -sign * means[m])
    best = order[0]

    pairs_to_best = all_pairs(scores, test, alpha, correction, higher_is_better, baseline=best, **test_kwargs)
    p_vs_best = pd.Series(np.nan, index=names)
    p_vs_best[pairs_to_best["model_b"].to_numpy()] = pairs_to_best["p_adjusted"].to_numpy()

    table = pd.DataFrame(
        {
            "mean": means[order],
            "std": stds[order],
            "rank": (-sign * means).rank(method="average")[order],
            "p_vs_best": p_vs_best[order],
        }
    )
    table["in_best_group"] = table["p_vs_best"].isna() | ~is_significant(table["p_vs_best"].to_numpy(), alpha)
    table.loc[best, "in_best_group"] = True
    table["in_best_group"] = table["in_best_group"].astype(bool)
    table.index.name = "model"
    if letters:
        everything = all_pairs(scores, test, alpha, correction, higher_is_better, **test_kwargs)
        significant = everything.loc[everything["significant"], PAIR_COLUMNS[:2]].itertuples(index=False)
        display = compact_letter_display(order, [tuple(p) for p in significant])
        table["letters"] = [display[m] for m in order]
    return table
