"""FastGPRegressor: equals scikit-learn's exact GPR when the subsample is the whole set; estimator contract."""

import numpy as np
import pytest
from sklearn.gaussian_process import GaussianProcessRegressor
from sklearn.gaussian_process.kernels import RBF, ConstantKernel, WhiteKernel
from sklearn.utils.estimator_checks import parametrize_with_checks

from workbench.estimators.gpr import FastGPRegressor, default_kernel


def _data(n=150, seed=0):
    rng = np.random.default_rng(seed)
    X = rng.uniform(-2, 2, size=(n, 2))
    y = 30 + 20 * np.sin(X[:, 0]) + 5 * X[:, 1] + rng.normal(0, 2.0, n)
    return X, y


@pytest.mark.parametrize("fast", [True, False])
def test_whole_subsample_equals_sklearn_exact_gpr(fast):
    X, y = _data()
    Xt, _ = _data(40, seed=1)
    kernel = ConstantKernel(1.0) * RBF([1.0, 1.0]) + WhiteKernel(0.1)
    ref = GaussianProcessRegressor(kernel=kernel, normalize_y=True, n_restarts_optimizer=0).fit(X, y)
    ours = FastGPRegressor(kernel, fast=fast, subsample_size=len(X), n_restarts_optimizer=0).fit(X, y)
    assert ours.path_ == ("fast" if fast else "exact")
    assert ours.n_hyperparameter_ == len(X)
    np.testing.assert_allclose(ours.kernel_.theta, ref.kernel_.theta, rtol=1e-10)
    mu_ref, sd_ref = ref.predict(Xt, return_std=True)
    mu, sd = ours.predict(Xt, return_std=True, chunk_size=7)
    np.testing.assert_allclose(mu, mu_ref, rtol=1e-8, atol=1e-8)
    np.testing.assert_allclose(sd, sd_ref, rtol=1e-6, atol=1e-8)
    np.testing.assert_allclose(ours.log_marginal_likelihood_value_, ref.log_marginal_likelihood_value_)


def test_auto_path_by_threshold_and_subsample_size():
    X, y = _data(120)
    small = FastGPRegressor(exact_threshold=200, random_state=0).fit(X, y)
    assert (small.path_, small.n_hyperparameter_) == ("exact", 120)
    big = FastGPRegressor(exact_threshold=50, subsample_size=60, random_state=0).fit(X, y)
    assert (big.path_, big.n_hyperparameter_) == ("fast", 60)
    # the posterior uses every training row even though the hyperparameters saw 60
    assert big.X_train_.shape[0] == 120
    again = FastGPRegressor(exact_threshold=50, subsample_size=60, random_state=0).fit(X, y)
    np.testing.assert_array_equal(again.predict(X), big.predict(X))


def test_posterior_matches_closed_form_with_fixed_kernel():
    # Hand-written R&W eqs. 2.25-2.26 with the kernel fixed (bounds collapsed -> nothing to optimise).
    X, y = _data(30)
    kernel = ConstantKernel(4.0, "fixed") * RBF(0.7, "fixed") + WhiteKernel(0.3, "fixed")
    model = FastGPRegressor(kernel, normalize_y=False, fast=False).fit(X, y)
    Xs = np.array([[0.1, -0.3], [1.5, 1.0]])
    k = lambda a, b: 4.0 * np.exp(-0.5 * ((a[:, None, :] - b[None, :, :]) ** 2).sum(-1) / 0.49)  # noqa: E731
    K = k(X, X) + 0.3 * np.eye(len(X))
    Ks = k(Xs, X)
    mean = Ks @ np.linalg.solve(K, y)
    var = 4.0 + 0.3 - np.einsum("ij,ji->i", Ks, np.linalg.solve(K, Ks.T))
    mu, sd = model.predict(Xs, return_std=True)
    np.testing.assert_allclose(mu, mean, rtol=1e-8)
    np.testing.assert_allclose(sd, np.sqrt(var), rtol=1e-8)


def test_default_kernel_is_ard_squared_exponential_plus_white():
    kern = default_kernel(3)
    assert np.shape(kern.k1.k2.length_scale) == (3,)
    assert isinstance(kern.k2, WhiteKernel)


@pytest.mark.parametrize(
    ("params", "message"),
    [({"fast": "yes"}, "fast must be 'auto', True or False"), ({"subsample_size": 0}, "subsample_size must be"),
     ({"kernel": "rbf"}, "kernel must be a sklearn")],
)
def test_bad_params_name_the_parameter(params, message):
    X, y = _data(20)
    with pytest.raises(ValueError, match=message):
        FastGPRegressor(**params).fit(X, y)


@parametrize_with_checks([FastGPRegressor(n_restarts_optimizer=0, exact_threshold=30, subsample_size=20, random_state=0)])
def test_sklearn_compatible(estimator, check):
    check(estimator)
