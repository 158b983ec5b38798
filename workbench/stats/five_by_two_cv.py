"""5 x 2 cross-validation tests: Alpaydin's combined F-test and Dietterich's paired t-test.

Both take the 5 x 2 matrix of score differences ``p_i^(j)`` (replication ``i = 1..5``, fold
``j = 1, 2``) from five repetitions of 2-fold cross-validation on shared folds.

References
----------
.. [Alp1999] E. Alpaydin, "Combined 5 x 2 cv F test for comparing supervised classification
   learning algorithms", Neural Computation 11(8):1885-1892, 1999.
.. [Diet1998] T. G. Dietterich, "Approximate statistical tests for comparing supervised
   classification learning algorithms", Neural Computation 10(7):1895-1923, 1998.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike
from scipy import stats

from workbench.errors import UserError
from workbench.stats._checks import as_finite_vector, rounding_tolerance


@dataclass(frozen=True)
class FiveByTwoResult:
    """Outcome of a 5 x 2 cv test.

    Attributes
    ----------
    statistic : float
        F (combined F-test) or t (paired t-test).
    df : tuple of int
        ``(10, 5)`` for the F-test, ``(5,)`` for the t-test.
    p_value : float
        p-value (the F-test is one-sided in F, i.e. two-sided in the difference; the t-test is
        two-sided).
    mean_diff : float
        Mean of the ten differences; positive means the first model scored higher.
    method : str
        ``"5x2cv F"`` or ``"5x2cv t"``.
    """

    statistic: float
    df: tuple[int, ...]
    p_value: float
    mean_diff: float
    method: str

    @property
    def t(self) -> float:
        """Alias of :attr:`statistic` (the column name :func:`~workbench.stats.all_pairs` uses)."""
        return self.statistic


def _differences(a: ArrayLike, b: ArrayLike | None) -> tuple[np.ndarray, float]:
    """Return the (5, 2) difference matrix and the rounding tolerance of its entries."""
    names = ("differences", "differences") if b is None else ("a", "b")
    mats = []
    for name, values in zip(names, (a,) if b is None else (a, b), strict=False):
        shape = np.shape(values)
        if shape != (5, 2):
            raise UserError(
                f"parameter {name!r}: expected a 5 x 2 matrix (5 replications x 2 folds), got shape {shape}"
            )
        mats.append(as_finite_vector(values, name).reshape(5, 2))
    if b is None:
        return mats[0], rounding_tolerance(mats[0])
    return mats[0] - mats[1], rounding_tolerance(mats[0], mats[1])


def five_by_two_f_test(a: ArrayLike, b: ArrayLike | None = None) -> FiveByTwoResult:
    r"""Alpaydin's combined 5 x 2 cv F-test [Alp1999]_.

    .. math::

        F = \frac{\sum_{i=1}^{5}\sum_{j=1}^{2} \left(p_i^{(j)}\right)^2}{2\sum_{i=1}^{5} s_i^2},
        \quad s_i^2 = \left(p_i^{(1)} - \bar p_i\right)^2 + \left(p_i^{(2)} - \bar p_i\right)^2,
        \quad \bar p_i = \tfrac12\left(p_i^{(1)} + p_i^{(2)}\right),

    approximately F-distributed with (10, 5) degrees of freedom under H0; ``p = P[F_{10,5} > F]``.

    Parameters
    ----------
    a : array-like, shape (5, 2)
        The difference matrix ``p_i^(j)`` when ``b`` is omitted; otherwise the first model's
        scores.
    b : array-like, shape (5, 2), optional
        The second model's scores on the same folds (differences are ``a - b``).

    Returns
    -------
    FiveByTwoResult

    Notes
    -----
    If every replication has two equal differences (``sum s_i^2 = 0``) the statistic is
    undefined: ``F = 0, p = 1`` when all differences are zero, else ``F = inf, p = 0``.
    """
    p, tol = _differences(a, b)
    mean = float(p.mean())
    s2 = ((p - p.mean(axis=1, keepdims=True)) ** 2).sum(axis=1)
    if np.all(np.ptp(p, axis=1) <= tol):
        if np.all(np.abs(p) <= tol):
            return FiveByTwoResult(0.0, (10, 5), 1.0, 0.0, "5x2cv F")
        return FiveByTwoResult(math.inf, (10, 5), 0.0, mean, "5x2cv F")
    f = float((p**2).sum() / (2.0 * s2.sum()))
    return FiveByTwoResult(f, (10, 5), float(stats.f.sf(f, 10, 5)), mean, "5x2cv F")


def five_by_two_t_test(a: ArrayLike, b: ArrayLike | None = None) -> FiveByTwoResult:
    r"""Dietterich's 5 x 2 cv paired t-test [Diet1998]_.

    .. math:: t = \frac{p_1^{(1)}}{\sqrt{\tfrac15 \sum_{i=1}^{5} s_i^2}} \sim t_5,

    with ``s_i^2`` as in :func:`five_by_two_f_test`; two-sided p-value. Only the first fold of
    the first replication enters the numerator, which makes the test depend on fold order;
    Alpaydin's F-test [Alp1999]_ removes that and is usually preferred.

    Parameters
    ----------
    a, b : array-like, shape (5, 2)
        As for :func:`five_by_two_f_test`.

    Returns
    -------
    FiveByTwoResult
        ``statistic`` is ``t``; zero-variance cases as in :func:`five_by_two_f_test`
        (``t = ±inf`` with the sign of ``p_1^(1)``, or ``t = 0`` when it is zero).
    """
    p, tol = _differences(a, b)
    mean = float(p.mean())
    s2 = ((p - p.mean(axis=1, keepdims=True)) ** 2).sum(axis=1)
    first = float(p[0, 0])
    if np.all(np.ptp(p, axis=1) <= tol):
        if abs(first) <= tol:
            return FiveByTwoResult(0.0, (5,), 1.0, mean, "5x2cv t")
        return FiveByTwoResult(math.copysign(math.inf, first), (5,), 0.0, mean, "5x2cv t")
    t = first / math.sqrt(float(s2.sum()) / 5.0)
    return FiveByTwoResult(t, (5,), float(2.0 * stats.t.sf(abs(t), 5)), mean, "5x2cv t")
