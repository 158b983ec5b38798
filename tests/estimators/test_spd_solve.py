"""Mixed-precision SPD solves (workbench.estimators.spd_solve) and the two models that use them.

Oracles: a 2 x 2 system solved by hand, scipy's float64 ``solve(assume_a="pos")`` (what
scikit-learn's KernelRidge calls), scikit-learn's KernelRidge itself, and FastGPRegressor with
float32 factors switched off (the float64 path it had before).
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.linalg import solve as scipy_solve
from sklearn.gaussian_process.kernels import RBF, ConstantKernel, WhiteKernel
from sklearn.kernel_ridge import KernelRidge as SklearnKernelRidge
from sklearn.metrics.pairwise import rbf_kernel

import workbench.estimators.gpr as gpr_module
from workbench.estimators import spd_solve
from workbench.estimators.gpr import FastGPRegressor
from workbench.estimators.kernel_ridge import KernelRidge


def _kernel_system(n: int, ridge: float, seed: int = 0):
    rng = np.random.default_rng(seed)
    X = rng.normal(size=(n, 3))
    K = rbf_kernel(X, gamma=0.5)
    K[np.diag_indices_from(K)] += ridge
    return K, rng.normal(size=n)


def test_condition_bound_is_the_trace_over_the_ridge():
    K = np.array([[3.0, 1.0], [1.0, 3.0]])  # = [[2, 1], [1, 2]] + 1 I: eigenvalues 4 and 2
    assert spd_solve.condition_bound(K, 1.0) == 6.0  # trace 6 / ridge 1 >= cond 2
    assert spd_solve.condition_bound(K, 0.0) == float("inf")


def test_a_hand_solved_system_comes_out_exact_from_a_float32_factor():
    K = np.array([[3.0, 1.0], [1.0, 3.0]])
    factor = spd_solve.factorise(K, 1.0)
    assert factor.precision == "float32" and factor.L.dtype == np.float32
    x, used = spd_solve.solve(K, factor, np.array([4.0, 8.0]))  # 3a + b = 4, a + 3b = 8 -> a = 0.5, b = 2.5
    assert used.precision == "float32"
    np.testing.assert_allclose(x, [0.5, 2.5], rtol=0, atol=1e-14)


def test_refined_solution_equals_the_float64_solve():
    K, b = _kernel_system(800, ridge=0.05)
    factor = spd_solve.factorise(K, 0.05)
    assert factor.precision == "float32"
    x, used = spd_solve.solve(K, factor, b)
    assert used.precision == "float32"
    ref = scipy_solve(K, b, assume_a="pos")
    assert np.max(np.abs(x - ref)) <= 1e-10 * np.max(np.abs(ref))
    assert np.max(np.abs(K @ x - b)) <= 1e-9 * np.max(np.abs(b))
    # the float32 solve alone is not that good: the refinement is what makes it exact
    x32 = np.linalg.solve(K.astype(np.float32), b.astype(np.float32))
    assert np.max(np.abs(x32 - ref)) > 1e-6 * np.max(np.abs(ref))


def test_a_bound_over_the_limit_takes_a_float64_factor():
    K, _ = _kernel_system(300, ridge=1e-4)  # bound ~ 300 / 1e-4 = 3e6: 3e6 * 1.2e-7 = 0.36 > 0.25
    assert spd_solve.factorise(K, 1e-4).precision == "float64"
    K, _ = _kernel_system(300, ridge=1e-3)  # 3e5 * 1.2e-7 = 0.036: a solve may, a variance may too
    assert spd_solve.factorise(K, 1e-3).precision == "float32"
    assert spd_solve.factorise(K, 1e-3, limit=0.01).precision == "float64"


def test_a_refinement_that_does_not_settle_falls_back_to_float64():
    # The caller claims a ridge of 1 (bound 40: float32 allowed), but K's eigenvalues go down to
    # 3e-8 (cond 3e7: cond * eps_32 ~ 4, so refinement diverges). The float32 factor itself exists;
    # the solve sees the refinement not settle and re-factorises in float64.
    rng = np.random.default_rng(3)
    Q, _ = np.linalg.qr(rng.normal(size=(40, 40)))
    K = (Q * np.logspace(0, -7.5, 40)) @ Q.T
    K = (K + K.T) / 2
    b = rng.normal(size=40)
    factor = spd_solve.factorise(K, 1.0)
    assert factor.precision == "float32"
    x, used = spd_solve.solve(K, factor, b)
    assert used.precision == "float64" and used.L.dtype == np.float64
    np.testing.assert_allclose(x, scipy_solve(K, b, assume_a="pos"), rtol=1e-8)


def test_kernel_ridge_equals_scikit_learns():
    rng = np.random.default_rng(1)
    X = rng.normal(size=(1200, 4))
    y = np.sin(X[:, 0]) + 0.1 * rng.normal(size=1200)
    Xt = rng.normal(size=(300, 4))
    for alpha, gamma in [(0.01, 0.5), (0.1, 2.0)]:
        ours = KernelRidge(kernel="rbf", alpha=alpha, gamma=gamma).fit(X, y)
        ref = SklearnKernelRidge(kernel="rbf", alpha=alpha, gamma=gamma).fit(X, y)
        assert ours.factor_precision_ == "float32"
        assert ours.dual_coef_.shape == ref.dual_coef_.shape
        np.testing.assert_allclose(ours.predict(Xt), ref.predict(Xt), rtol=0, atol=1e-9)
    # two targets, and the paths that stay scikit-learn's
    Y = np.column_stack([y, -y])
    np.testing.assert_allclose(KernelRidge(kernel="rbf", alpha=0.1).fit(X, Y).predict(Xt),
                               SklearnKernelRidge(kernel="rbf", alpha=0.1).fit(X, Y).predict(Xt), atol=1e-9)
    weighted = KernelRidge(kernel="rbf", alpha=0.1).fit(X, y, sample_weight=np.ones(len(y)))
    assert weighted.factor_precision_ == "sklearn"


def _gpr_data(n: int = 1500, noise: float = 0.3):
    rng = np.random.default_rng(7)
    X = rng.uniform(-2, 2, size=(n, 3))
    y = np.sin(2 * X[:, 0]) + X[:, 1] ** 2 + noise * rng.normal(size=n)
    return X, y, rng.uniform(-2, 2, size=(400, 3))


def _fixed_gpr(noise: float) -> FastGPRegressor:
    kernel = ConstantKernel(1.0, "fixed") * RBF([1.0, 1.0, 1.0], "fixed") + WhiteKernel(noise, "fixed")
    return FastGPRegressor(kernel, fast=False, n_restarts_optimizer=0)


def test_gpr_float32_posterior_matches_the_float64_one(monkeypatch):
    X, y, Xt = _gpr_data()
    fast = _fixed_gpr(0.05).fit(X, y)
    assert fast.factor_precision_ == "float32" and fast.L_.dtype == np.float32
    mean, std = fast.predict(Xt, return_std=True)
    monkeypatch.setattr(gpr_module, "FACTOR_LIMIT", 0.0)  # the float64 path
    exact = _fixed_gpr(0.05).fit(X, y)
    assert exact.factor_precision_ == "float64"
    mean64, std64 = exact.predict(Xt, return_std=True)
    assert np.max(np.abs(mean - mean64)) <= 1e-9 * np.max(np.abs(mean64))
    assert np.max(np.abs(std - std64) / std64) <= 1e-5


def test_gpr_with_little_noise_keeps_the_float64_factor():
    X, y, _ = _gpr_data(noise=0.0)
    model = _fixed_gpr(1e-5).fit(X, y)  # bound ~ 1500 / 1e-5 = 1.5e8: far over the limit
    assert model.factor_precision_ == "float64" and model.L_.dtype == np.float64
    assert model.condition_bound_ == pytest.approx(1500 * (1 + 1e-5 + 1e-10) / (1e-5 + 1e-10))
