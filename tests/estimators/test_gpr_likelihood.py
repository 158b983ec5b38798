"""The closed-form squared-exponential + white kernel matrices against scikit-learn's composite kernel."""

import numpy as np
import pytest
from sklearn.gaussian_process import GaussianProcessRegressor
from sklearn.gaussian_process.kernels import RBF, ConstantKernel, Matern, WhiteKernel

from workbench.estimators.gpr import FastGPRegressor
from workbench.estimators.gpr_likelihood import se_white_matrix, se_white_parts


def _kernel(ard: bool = True):
    length = [0.7, 2.5, 1.3] if ard else 1.1
    return ConstantKernel(1.7) * RBF(length) + WhiteKernel(0.05)


@pytest.mark.parametrize("ard", [True, False])
def test_matrix_equals_scikit_learn_symmetric_and_cross(ard):
    rng = np.random.default_rng(0)
    A = rng.normal(5.0, 2.0, size=(60, 3))  # a large mean: the centring keeps the expansion exact
    B = rng.normal(5.0, 2.0, size=(25, 3))
    kern = _kernel(ard)
    parts = se_white_parts(kern)
    np.testing.assert_allclose(se_white_matrix(parts, A), kern(A), rtol=1e-12, atol=1e-13)
    np.testing.assert_allclose(se_white_matrix(parts, B, A), kern(B, A), rtol=1e-12, atol=1e-13)


def test_hand_computed_entry():
    # k(a, b) = 2 exp(-((1 - 0)^2 / 1^2 + (0 - 2)^2 / 2^2) / 2) = 2 exp(-1) ; k(a, a) = 2 + 0.5
    parts = se_white_parts(ConstantKernel(2.0) * RBF([1.0, 2.0]) + WhiteKernel(0.5))
    a, b = np.array([[1.0, 0.0]]), np.array([[0.0, 2.0]])
    assert se_white_matrix(parts, a, b)[0, 0] == pytest.approx(2.0 * np.exp(-1.0), rel=1e-14)
    assert se_white_matrix(parts, np.vstack([a, b]))[0, 0] == pytest.approx(2.5, rel=1e-14)


def test_other_kernels_have_no_parts():
    assert se_white_parts(ConstantKernel() * Matern([1.0, 1.0]) + WhiteKernel()) is None
    assert se_white_parts(RBF(1.0) + WhiteKernel()) is None


def test_posterior_equals_scikit_learn_with_fixed_hyperparameters():
    rng = np.random.default_rng(1)
    X = rng.normal(size=(200, 3))
    y = np.sin(X[:, 0]) + 0.5 * X[:, 1] + 0.1 * rng.normal(size=200)
    Xt = rng.normal(size=(50, 3))
    kern = _kernel()
    ours = FastGPRegressor(kern, fast=False).fit(X, y)
    ours.kernel_ = kern  # the same fixed hyperparameters on both sides
    ours._fit_posterior(X, y)
    ref = GaussianProcessRegressor(kern, optimizer=None, normalize_y=True, alpha=1e-10).fit(X, y)
    mu, sd = ours.predict(Xt, return_std=True)
    mu_ref, sd_ref = ref.predict(Xt, return_std=True)
    np.testing.assert_allclose(mu, mu_ref, rtol=1e-9, atol=1e-10)
    np.testing.assert_allclose(sd, sd_ref, rtol=1e-9, atol=1e-10)
