"""Multiple-comparison correction and all-pairs model comparison.

References
----------
.. [Holm1979] S. Holm, "A simple sequentially rejective multiple test procedure",
   Scandinavian Journal of Statistics 6(2):65-70, 1979.
.. [BH1995] Y. Benjamini and Y. Hochberg, "Controlling the false discovery rate: a practical
   and powerful approach to multiple testing", JRSS B 57(1):289-300, 1995.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from itertools import combinations
from typing import Any, Literal

import numpy as np
import pandas as pd
from numpy.typing import ArrayLike
from statsmodels.stats.multitest import multipletests

from workbench.errors import UserError
from workbench.stats._checks import as_finite_vector, check_alpha
from workbench.stats.corrected_ttest import corrected_ttest
from workbench.stats.significance_rule import is_significant

Correction = Literal["holm", "bonferroni", "bh", "none"]

# Our names -> statsmodels' method names.
_METHODS: dict[str, str | None] = {"holm": "holm", "bonferroni": "bonferroni", "bh": "fdr_bh", "none": None}

PAIR_COLUMNS = ["model_a", "model_b", "mean_diff", "t", "p", "p_adjusted", "significant", "winner"]


def adjust_pvalues(p_values: ArrayLike, correction: Correction = "holm") -> np.ndarray:
    r"""Adjust a family of p-values for multiple comparisons.

    - ``"holm"`` [Holm1979]_ (step-down, controls the family-wise error rate): with the
      p-values sorted ascending ``p_(1) <= ... <= p_(m)``,
      ``p~_(i) = max_{j <= i} min(1, (m - j + 1) p_(j))``.
    - ``"bonferroni"``: ``min(1, m p_i)``.
    - ``"bh"`` [BH1995]_ (step-up, controls the false discovery rate):
      ``p~_(i) = min_{j >= i} min(1, m p_(j) / j)``.
    - ``"none"``: returned unchanged.

    Computed by :func:`statsmodels.stats.multitest.multipletests`, except Holm, computed here by
    the formula above with statsmodels' own operations (sort, ``(m - j + 1) p_(j)``, running
    maximum, clip at 1; equal to it, tested): statsmodels' Holm branch calls ``gc.collect()`` on
    every call, which in a process holding a study's data cost ~2 s a call (the significance and
    decision stages adjust many families, the nested estimate once per outer fold and step).

    Parameters
    ----------
    p_values : array-like of float, shape (m,)
        Raw p-values in [0, 1].
    correction : {"holm", "bonferroni", "bh", "none"}, default "holm"

    Returns
    -------
    numpy.ndarray
        Adjusted p-values, in the input order.
    """
    if correction not in _METHODS:
        raise UserError(f"parameter 'correction': expected one of {sorted(_METHODS)}, got {correction!r}")
    p = as_finite_vector(p_values, "p_values")
    if np.any((p < 0) | (p > 1)):
        raise UserError(
            f"parameter 'p_values': expected probabilities in [0, 1], got {p[(p < 0) | (p > 1)][0]!r}"
        )
    method = _METHODS[correction]
    if method is None or p.size == 0:
        return p.copy()
    if method == "holm":
        return _holm(p)
    return np.asarray(multipletests(p, alpha=0.05, method=method)[1], dtype=float)


def _holm(p: np.ndarray) -> np.ndarray:
    """Holm-adjusted p-values in the input order (the docstring formula of :func:`adjust_pvalues`)."""
    order = np.argsort(p)
    adjusted = np.maximum.accumulate(p[order] * np.arange(p.size, 0, -1))
    adjusted[adjusted > 1] = 1.0
    out = np.empty_like(adjusted)
    out[order] = adjusted
    return out


def _statistic(result: Any) -> float:
    for attr in ("t", "statistic"):
        if hasattr(result, attr):
            return float(getattr(result, attr))
    raise UserError(
        f"parameter 'test': expected a result with a 't' or 'statistic' attribute, got {type(result).__name__}"
    )


def all_pairs(
    scores: Mapping[str, ArrayLike],
    test: Callable[..., Any] = corrected_ttest,
    alpha: float = 0.05,
    correction: Correction = "holm",
    higher_is_better: bool = True,
    *,
    baseline: str | None = None,
    **test_kwargs: Any,
) -> pd.DataFrame:
    """Test every pair of models (or every model against a baseline) and correct for multiplicity.

    Parameters
    ----------
    scores : mapping of str to array-like
        Per-fold scores for each model, all on the same folds in the same order (same shape).
    test : callable, default :func:`~workbench.stats.corrected_ttest`
        ``test(a, b, **test_kwargs)`` returning a result with ``p_value`` and ``t`` (or
        ``statistic``), e.g. :func:`corrected_ttest` or :func:`five_by_two_f_test`.
    alpha : float, default 0.05
        Significance level applied to the *adjusted* p-values.
    correction : {"holm", "bonferroni", "bh", "none"}, default "holm"
        See :func:`adjust_pvalues`. The family is the set of pairs actually tested.
    higher_is_better : bool, default True
        Direction of the score (False for errors such as RMSE); decides the winner.
    baseline : str, optional
        Test only ``(baseline, other)`` pairs (Weka Experimenter style); the family then has
        ``m - 1`` members instead of ``m (m - 1) / 2``.
    **test_kwargs
        Passed to ``test`` (e.g. ``n_folds=10`` or ``test_train_ratio=...``).

    Returns
    -------
    pandas.DataFrame
        One row per pair, in the order of ``scores`` (``model_a`` before ``model_b``; with a
        baseline, ``model_a`` is the baseline). Columns: ``model_a``, ``model_b``,
        ``mean_diff`` (mean of ``a - b``), ``t`` (the test statistic: t, or F for the 5x2cv
        F-test), ``p``, ``p_adjusted``, ``significant`` (``p_adjusted <= alpha``, Weka's boundary), ``winner``
        (name of the better model when significant, else ``None``).
    """
    level = check_alpha(alpha)
    if not isinstance(scores, Mapping):
        raise UserError(
            f"parameter 'scores': expected a mapping of model name to per-fold scores, got {type(scores).__name__}"
        )
    names = list(scores)
    if len(names) < 2:
        raise UserError(f"parameter 'scores': expected at least 2 models to compare, got {len(names)}")
    if correction not in _METHODS:
        raise UserError(f"parameter 'correction': expected one of {sorted(_METHODS)}, got {correction!r}")
    shapes = {name: np.shape(values) for name, values in scores.items()}
    if len(set(shapes.values())) != 1:
        raise UserError(
            "parameter 'scores': expected every model's scores on the same folds (same shape), got "
            + ", ".join(f"{name!r}: {shape}" for name, shape in shapes.items())
        )
    arrays: dict[str, np.ndarray] = {}
    for name in names:
        as_finite_vector(scores[name], f"scores[{name!r}]")  # raises on NaN / non-numeric
        arrays[name] = np.asarray(scores[name], dtype=float)  # shape kept: 5x2cv tests need (5, 2)

    if baseline is None:
        pairs: Sequence[tuple[str, str]] = list(combinations(names, 2))
    else:
        if baseline not in scores:
            raise UserError(f"parameter 'baseline': expected one of the models {names}, got {baseline!r}")
        pairs = [(baseline, other) for other in names if other != baseline]

    rows = []
    for name_a, name_b in pairs:
        result = test(arrays[name_a], arrays[name_b], **test_kwargs)
        mean_diff = getattr(result, "mean_diff", None)
        if mean_diff is None:
            mean_diff = float(np.mean(arrays[name_a] - arrays[name_b]))
        rows.append([name_a, name_b, float(mean_diff), _statistic(result), float(result.p_value)])

    frame = pd.DataFrame(rows, columns=PAIR_COLUMNS[:5])
    frame["p_adjusted"] = adjust_pvalues(frame["p"].to_numpy(), correction)
    frame["significant"] = is_significant(frame["p_adjusted"].to_numpy(), level)
    a_better = (frame["mean_diff"] > 0) == higher_is_better
    winner = np.where(a_better, frame["model_a"], frame["model_b"]).astype(object)
    winner[~frame["significant"].to_numpy() | (frame["mean_diff"].to_numpy() == 0)] = None
    frame["winner"] = pd.Series(winner, index=frame.index, dtype=object)
    return frame[PAIR_COLUMNS]
