"""Symmetric positive definite kernel systems, factorised in float32 and solved to float64 accuracy.

The exact GPR posterior and kernel ridge regression each solve ``(K + s I) x = b`` with a dense
kernel matrix of ~10^4 rows: the Cholesky factorisation (``n^3 / 3`` flops) is most of their fit,
and the GPR predictive variance's triangular solve (``n^2 m``) most of its prediction. LAPACK runs
both about twice as fast in single precision, so:

* :func:`factorise` takes the Cholesky factor in float32 when the condition number allows it,
  else in float64. The bound used is ``cond(K) <= trace(K) / s``: ``K - s I`` is a kernel matrix
  (positive semi-definite), so ``lambda_min >= s`` and ``lambda_max <= trace(K)``. float32 is
  taken when ``trace(K) / s * eps_32`` is at most :data:`SOLVE_LIMIT` (0.25) for a solve, or
  :data:`FACTOR_LIMIT` (0.05) when the factor also gives a predictive variance unrefined, whose
  cancellation ``k** - |v|^2`` is bounded separately (:func:`variance_allows_float32`).
* :func:`solve` refines the float32 solution in float64 (classical iterative refinement with a
  float64 residual: Wilkinson 1963; Higham, *Accuracy and Stability of Numerical Algorithms*,
  2nd ed., ch. 12). Each step contracts the error by about ``cond * eps_32``, so the result is the
  float64 solution to ~1e-12 relative -- the same numbers as scipy's float64 ``posv`` up to its
  own rounding. A system the refinement does not settle within ``MAX_STEPS`` is re-solved with a
  float64 factor (never a silent loss of accuracy).

Written here because neither scipy nor scikit-learn offers a mixed-precision SPD solve (scipy's
``solve(assume_a="pos")`` is float64 ``posv``; LAPACK's ``dsposv`` is not exposed by scipy).
On the default regression study (10,000 rows, noise ~0.09 of a unit amplitude: bound ~1e5) the
refined means match float64 to 1e-12 and the float32 predictive standard deviations to 3e-6
relative (``tests/estimators/test_spd_solve.py`` holds the checks).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.linalg import cho_solve, cholesky, solve_triangular

#: float32 factor for a solve (refined to float64) only when (condition-number bound) x eps_32 is
#: at most this: the refinement then contracts the error at least 4x a step (in practice far more).
SOLVE_LIMIT = 0.25
#: float32 factor that also serves a predictive variance (``|L^-1 k|^2``, not refined): a stricter
#: bound on the factor, and :data:`VARIANCE_LIMIT` on the variance's cancellation.
FACTOR_LIMIT = 0.05
#: A GP predictive variance ``k** - |v|^2`` (``v = L^-1 k*`` in float32) is at least the noise, and
#: its rounding is about ``eps_32 |v|^2 <= eps_32 k**``: relative error ``<~ eps_32 (signal + noise) /
#: noise``. float32 only when that is at most this (the default study: 1.5e-6 -> measured 2.3e-6 on
#: the standard deviation; the GPR fitted in ``test_gpr.py::test_whole_subsample_equals_sklearn_exact_gpr``,
#: with far more signal than noise, measured 4.2e-5 in float32 and so stays float64).
VARIANCE_LIMIT = 3e-6
#: Refinement steps before the float64 fallback.
MAX_STEPS = 10
#: A refinement step at most this large (relative to the solution) ends the refinement.
STEP_TOL = 1e-10
_EPS32 = float(np.finfo(np.float32).eps)


@dataclass(frozen=True)
class Factor:
    """Lower Cholesky factor of ``K`` (float32 or float64) and why that precision."""

    L: np.ndarray
    precision: str
    """``"float32"`` or ``"float64"``."""
    cond_bound: float
    """``trace(K) / ridge``: an upper bound on ``K``'s condition number."""


def condition_bound(K: np.ndarray, ridge: float) -> float:
    """``trace(K) / ridge``, an upper bound on ``cond(K)`` when ``K - ridge I`` is positive semi-definite."""
    if not ridge > 0:
        return float("inf")
    return float(np.trace(K)) / float(ridge)


def variance_allows_float32(signal: float, noise: float) -> bool:
    """True when a float32 factor keeps a GP predictive variance within ~1e-5 relative (:data:`VARIANCE_LIMIT`).

    ``signal``: the kernel's prior variance ``k(x, x)`` without the noise; ``noise``: the noise
    variance added to every observation (the variance's lower bound).
    """
    return noise > 0 and (signal + noise) / noise * _EPS32 <= VARIANCE_LIMIT


def _cholesky64(K: np.ndarray) -> np.ndarray:
    """Lower float64 factor of ``K`` (``K`` kept: the refinement and the fallback need it)."""
    return cholesky(K, lower=True, check_finite=False)


def factorise(K: np.ndarray, ridge: float, *, limit: float = SOLVE_LIMIT) -> Factor:
    """Cholesky factor of the float64 matrix ``K`` (left unchanged), float32 when the bound allows.

    ``ridge``: the ``s`` of ``K = (kernel matrix) + s I`` (GPR: white noise plus jitter; KRR: its
    alpha), the lower bound on ``K``'s eigenvalues; ``limit``: :data:`SOLVE_LIMIT` when the factor
    only solves, :data:`FACTOR_LIMIT` when it is also used unrefined (a variance). Raises
    ``numpy.linalg.LinAlgError`` when ``K`` is not positive definite in float64.
    """
    bound = condition_bound(K, ridge)
    if bound * _EPS32 <= limit:
        try:
            L = cholesky(K.astype(np.float32), lower=True, overwrite_a=True, check_finite=False)
            return Factor(L, "float32", bound)
        except np.linalg.LinAlgError:
            pass  # lost definiteness in float32 rounding: the float64 factor below decides
    return Factor(_cholesky64(K), "float64", bound)


def solve(K: np.ndarray, factor: Factor, b: np.ndarray) -> tuple[np.ndarray, Factor]:
    """``K^-1 b`` in float64 accuracy; returns the solution and the factor it ended with.

    With a float32 factor the solution is refined against the float64 ``K`` until a step changes
    it by at most :data:`STEP_TOL` relative (the error left is then about ``cond * eps_32`` times
    that, ~1e-12: the float64 solve's own error is ``cond * eps_64``, ~1e-11 at the bound); if that
    does not happen within :data:`MAX_STEPS` steps, ``K`` is factorised again in float64 (returned
    as the new factor) and solved directly.
    """
    b = np.asarray(b, dtype=np.float64)
    if factor.precision == "float64":
        return cho_solve((factor.L, True), b, check_finite=False), factor
    x = cho_solve((factor.L, True), b.astype(np.float32), check_finite=False).astype(np.float64)
    for _ in range(MAX_STEPS):
        r = b - K @ x
        dx = cho_solve((factor.L, True), r.astype(np.float32), check_finite=False).astype(np.float64)
        x += dx
        if np.max(np.abs(dx), initial=0.0) <= STEP_TOL * max(np.max(np.abs(x), initial=0.0), np.finfo(float).tiny):
            return x, factor
    full = Factor(_cholesky64(K), "float64", factor.cond_bound)
    return cho_solve((full.L, True), b, check_finite=False), full


def lower_solve(L: np.ndarray, B: np.ndarray) -> np.ndarray:
    """``L^-1 B`` (forward substitution) in ``L``'s precision (float32 or float64), returned as float64."""
    rhs = np.asarray(B, dtype=L.dtype)
    return solve_triangular(L, rhs, lower=True, check_finite=False).astype(np.float64, copy=False)


__all__ = ["FACTOR_LIMIT", "MAX_STEPS", "SOLVE_LIMIT", "STEP_TOL", "VARIANCE_LIMIT", "Factor", "condition_bound",
           "factorise", "lower_solve", "solve", "variance_allows_float32"]
