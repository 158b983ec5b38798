"""McNemar's test for two classifiers evaluated on the same held-out test set.

References
----------
.. [McN1947] Q. McNemar, "Note on the sampling error of the difference between correlated
   proportions or percentages", Psychometrika 12(2):153-157, 1947.
.. [Edw1948] A. L. Edwards, "Note on the 'correction for continuity' in testing the
   significance of the difference between correlated proportions", Psychometrika 13:185-187, 1948.
.. [Diet1998] T. G. Dietterich, "Approximate statistical tests for comparing supervised
   classification learning algorithms", Neural Computation 10(7):1895-1923, 1998.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike
from scipy import stats
from statsmodels.stats.contingency_tables import mcnemar as _sm_mcnemar

from workbench.errors import UserError
from workbench.stats.intervals import Interval

McNemarMethod = Literal["exact", "chi2_corrected", "chi2"]


@dataclass(frozen=True)
class McNemarResult:
    """Outcome of McNemar's test.

    Attributes
    ----------
    b : int
        Test cases model A got right and model B got wrong.
    c : int
        Test cases model A got wrong and model B got right.
    statistic : float
        ``min(b, c)`` for the exact test; the chi-square statistic otherwise.
    p_value : float
        Two-sided p-value.
    method : {"exact", "chi2_corrected", "chi2"}
        Exact binomial test, chi-square with Edwards' continuity correction, or plain chi-square.
    n : int
        Number of test cases (``n00 + b + c + n11``).
    """

    b: int
    c: int
    statistic: float
    p_value: float
    method: McNemarMethod
    n: int


def _labels_vector(values: ArrayLike, name: str) -> np.ndarray:
    arr = np.asarray(values)
    if arr.ndim != 1:
        raise UserError(f"parameter {name!r}: expected a 1-D vector of labels, got shape {arr.shape}")
    if arr.dtype.kind == "f" and np.isnan(arr).any():
        first = int(np.flatnonzero(np.isnan(arr))[0])
        raise UserError(f"parameter {name!r}: expected labels, got NaN at position {first}")
    return arr


def mcnemar_from_counts(
    b: int,
    c: int,
    *,
    n: int | None = None,
    exact: bool | None = None,
    exact_below: int = 25,
    correction: bool = True,
) -> McNemarResult:
    r"""McNemar's test from the two discordant counts.

    Exact version: under H0 the ``b + c`` discordant cases split as Binomial(b + c, 1/2);
    ``p = min(1, 2 * P[X <= min(b, c)])``. Asymptotic version [McN1947]_ with Edwards'
    continuity correction [Edw1948]_ (as recommended by [Diet1998]_):

    .. math:: \chi^2 = \frac{(|b - c| - 1)^2}{b + c} \sim \chi^2_1 .

    Computed by :func:`statsmodels.stats.contingency_tables.mcnemar`.

    Parameters
    ----------
    b, c : int
        Discordant counts (A right / B wrong, and A wrong / B right).
    n : int, optional
        Total number of test cases, only reported back; defaults to ``b + c``.
    exact : bool, optional
        Force the exact (True) or chi-square (False) test. Default: exact when
        ``b + c < exact_below``.
    exact_below : int, default 25
        Threshold on ``b + c`` for the automatic choice.
    correction : bool, default True
        Continuity correction for the chi-square version.

    Returns
    -------
    McNemarResult

    Notes
    -----
    Two degenerate cases are answered directly instead of by statsmodels, which divides by zero
    or over-corrects there: with no discordant pairs (``b + c = 0``) there is no evidence of a
    difference, so ``statistic = 0`` and ``p = 1``; with ``b == c`` the corrected chi-square is
    clipped to 0 (``p = 1``) rather than ``1/(b + c)``.
    """
    for name, value in (("b", b), ("c", c)):
        if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < 0:
            raise UserError(f"parameter {name!r}: expected a non-negative integer count, got {value!r}")
    b, c = int(b), int(c)
    total = b + c if n is None else int(n)
    if total < b + c:
        raise UserError(f"parameter 'n': expected at least b + c = {b + c} test cases, got {n!r}")
    use_exact = (b + c < exact_below) if exact is None else bool(exact)
    method: McNemarMethod = "exact" if use_exact else ("chi2_corrected" if correction else "chi2")

    if b + c == 0:
        return McNemarResult(b, c, 0.0, 1.0, method, total)
    if not use_exact and correction and b == c:
        return McNemarResult(b, c, 0.0, 1.0, method, total)
    # statsmodels only reads the off-diagonal cells.
    res = _sm_mcnemar(np.array([[0, b], [c, 0]]), exact=use_exact, correction=correction)
    return McNemarResult(b, c, float(res.statistic), float(min(res.pvalue, 1.0)), method, total)


def mcnemar_test(
    y_true: ArrayLike,
    pred_a: ArrayLike,
    pred_b: ArrayLike,
    *,
    exact: bool | None = None,
    exact_below: int = 25,
    correction: bool = True,
) -> McNemarResult:
    """McNemar's test of two classifiers' predictions on the same test cases.

    Counts ``b`` (A right, B wrong) and ``c`` (A wrong, B right) and applies
    :func:`mcnemar_from_counts`. Use it for a single held-out test set; for cross-validated
    comparisons use :func:`~workbench.stats.corrected_ttest` instead [Diet1998]_.

    Parameters
    ----------
    y_true, pred_a, pred_b : array-like, shape (n,)
        True labels and the two models' predicted labels, aligned case by case.
    exact, exact_below, correction
        See :func:`mcnemar_from_counts`.

    Returns
    -------
    McNemarResult
    """
    truth = _labels_vector(y_true, "y_true")
    a = _labels_vector(pred_a, "pred_a")
    b = _labels_vector(pred_b, "pred_b")
    if not (truth.shape == a.shape == b.shape):
        raise UserError(
            "parameters 'y_true', 'pred_a', 'pred_b': expected one label per test case in each, "
            f"got lengths {truth.size}, {a.size} and {b.size}"
        )
    if truth.size == 0:
        raise UserError("parameter 'y_true': expected at least one test case, got none")
    right_a = a == truth
    right_b = b == truth
    n_b = int(np.count_nonzero(right_a & ~right_b))
    n_c = int(np.count_nonzero(~right_a & right_b))
    return mcnemar_from_counts(
        n_b, n_c, n=truth.size, exact=exact, exact_below=exact_below, correction=correction
    )


def paired_difference_interval(b: int, c: int, n: int, level: float = 0.95) -> Interval:
    r"""Wald interval for the difference of two accuracies on the same ``n`` test cases.

    With ``b`` cases only model A got right and ``c`` only model B got right, the difference of
    accuracies is ``d = (b - c) / n`` and, for matched pairs [Agr2002]_ (section 10.1.1, eq. 10.1),

    .. math:: \widehat{\mathrm{Var}}(d) = \frac{(b + c)/n - ((b - c)/n)^2}{n},
              \qquad d \pm z_{1 - a/2} \sqrt{\widehat{\mathrm{Var}}(d)} .

    Shown beside McNemar's p: the effect size of the same comparison.

    References
    ----------
    .. [Agr2002] A. Agresti, *Categorical Data Analysis*, 2nd ed., Wiley, 2002.
    """
    for name, value in (("b", b), ("c", c), ("n", n)):
        if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < 0:
            raise UserError(f"parameter {name!r}: expected a non-negative integer count, got {value!r}")
    if n == 0 or b + c > n:
        raise UserError(f"parameter 'n': expected n > 0 test cases and b + c <= n, got b={b}, c={c}, n={n}")
    if not 0.0 < level < 1.0:
        raise UserError(f"level: expected a confidence level strictly between 0 and 1, got {level!r}")
    d = (b - c) / n
    se = math.sqrt(max((b + c) / n - d * d, 0.0) / n)
    half = float(stats.norm.ppf(0.5 + level / 2.0)) * se
    return Interval(d, d - half, d + half, level, "Wald, matched pairs (Agresti 2002)", int(n))
