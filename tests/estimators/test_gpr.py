"""FastGPRegressor: equals scikit-learn's exact GPR when the subsample is the whole set; estimator contract."""

import numpy as np
import pytest
from sklearn.gaussian_process import GaussianProcessRegressor
from sklearn.gaussian_process.kernels import RBF, ConstantKernel, Matern, WhiteKernel
from sklearn.utils.estimator_checks import parametrize_with_checks

import workbench.estimators.gpr as gpr_module
from workbench.estimators.gpr import FastGPRegressor, _se_white_objective, default_kernel, kd_tree_blocks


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
    big = FastGPRegressor(exact_threshold=50, subsample_size=60, hyperparameters="subsample", random_state=0).fit(X, y)
    assert (big.path_, big.hyperparameter_method_, big.n_hyperparameter_) == ("fast", "subsample", 60)
    # the posterior uses every training row even though the hyperparameters saw 60
    assert big.X_train_.shape[0] == 120
    again = FastGPRegressor(exact_threshold=50, subsample_size=60, hyperparameters="subsample", random_state=0).fit(X, y)
    np.testing.assert_array_equal(again.predict(X), big.predict(X))
    blocks = FastGPRegressor(exact_threshold=50, subsample_size=60, block_size=50, random_state=0).fit(X, y)
    assert (blocks.path_, blocks.hyperparameter_method_, blocks.n_hyperparameter_) == ("fast", "local_blocks", 120)
    assert blocks.n_blocks_ == len(kd_tree_blocks(X, 50)) > 1


@pytest.mark.parametrize(
    "kernel",
    [ConstantKernel(1.7) * RBF([1.5, 0.5, 4.0]) + WhiteKernel(0.13), ConstantKernel(0.7) * RBF(0.8) + WhiteKernel(0.3)],
    ids=["ard", "isotropic"],
)
def test_hand_written_gradient_equals_sklearn(kernel):
    # Independent reference: scikit-learn's log marginal likelihood and its analytic gradient.
    rng = np.random.default_rng(1)
    X = rng.normal(size=(80, 3)) + 5.0  # off-centre: the objective must not assume centred inputs
    y = np.sin(X).sum(axis=1) + 0.1 * rng.normal(size=80)
    theta = kernel.theta + 0.2
    ref = GaussianProcessRegressor(kernel=kernel, optimizer=None, alpha=1e-10).fit(X, y)
    value_ref, grad_ref = ref.log_marginal_likelihood(theta, eval_gradient=True)
    value, grad = _se_white_objective(kernel)(theta, X, y, 1e-10)
    np.testing.assert_allclose(value, value_ref, rtol=1e-12)
    np.testing.assert_allclose(grad, grad_ref, rtol=1e-8, atol=1e-9)


def test_hand_written_gradient_only_for_the_default_kernel_family():
    assert _se_white_objective(default_kernel(2)) is not None
    assert _se_white_objective(ConstantKernel() * Matern([1.0, 1.0]) + WhiteKernel()) is None
    assert _se_white_objective(ConstantKernel(1.0, "fixed") * RBF(1.0) + WhiteKernel()) is None
    assert _se_white_objective(RBF(1.0) + WhiteKernel()) is None


def test_kd_tree_blocks_partition_the_rows():
    X = np.random.default_rng(0).normal(size=(1000, 3))
    blocks = kd_tree_blocks(X, 300)
    rows = np.concatenate(blocks)
    np.testing.assert_array_equal(np.sort(rows), np.arange(1000))  # each row exactly once
    assert all(150 <= len(b) <= 300 for b in blocks) and len(blocks) == 4
    # spatial: blocks are separated along a split dimension (median splits), not random draws
    first_split = np.argmax(np.ptp(X, axis=0))
    halves = sorted(blocks, key=lambda b: X[b, first_split].mean())
    assert X[halves[0], first_split].max() <= X[halves[-1], first_split].min()
    assert [len(b) for b in kd_tree_blocks(X, 1000)] == [1000]


def test_one_block_is_the_exact_marginal_likelihood():
    # block_size >= n: the composite likelihood is the exact one, so refining the subsample's start
    # must land on scikit-learn's exact optimum (same start, same L-BFGS-B).
    X, y = _data(200)
    kernel = ConstantKernel(1.0) * RBF([1.0, 1.0]) + WhiteKernel(0.1)
    ours = FastGPRegressor(kernel, fast=True, subsample_size=80, block_size=500, n_restarts_optimizer=0,
                           random_state=0).fit(X, y)
    assert (ours.hyperparameter_method_, ours.n_blocks_, ours.n_hyperparameter_) == ("local_blocks", 1, 200)
    start = FastGPRegressor(kernel, fast=True, subsample_size=80, hyperparameters="subsample",
                            n_restarts_optimizer=0, random_state=0).fit(X, y).kernel_
    ref = GaussianProcessRegressor(kernel=start, normalize_y=True, n_restarts_optimizer=0).fit(X, y)
    np.testing.assert_allclose(ours.log_marginal_likelihood_value_, ref.log_marginal_likelihood_value_, rtol=1e-6)
    np.testing.assert_allclose(ours.kernel_.theta, ref.kernel_.theta, atol=1e-3)


def test_blocks_recover_full_data_hyperparameters_better_than_the_subsample():
    # The claim behind the default: on dense data a random subsample's optimum is too smooth; the
    # block composite likelihood of all rows gets a higher *exact* full-data marginal likelihood.
    rng = np.random.default_rng(3)
    X = rng.uniform(-3, 3, size=(1200, 2))
    y = np.sin(2.5 * X[:, 0]) * np.cos(1.5 * X[:, 1]) + 0.1 * rng.normal(size=1200)
    common = dict(fast=True, subsample_size=60, n_restarts_optimizer=0, random_state=0)
    sub = FastGPRegressor(hyperparameters="subsample", **common).fit(X, y)
    blk = FastGPRegressor(hyperparameters="local_blocks", block_size=300, **common).fit(X, y)
    full = GaussianProcessRegressor(kernel=sub.kernel_, normalize_y=True, optimizer=None).fit(X, y)
    assert full.log_marginal_likelihood(blk.kernel_.theta) > full.log_marginal_likelihood(sub.kernel_.theta) + 10


@pytest.mark.parametrize("precision", ["float64", "float32"])
def test_posterior_matches_closed_form_with_fixed_kernel(precision, monkeypatch):
    # Hand-written R&W eqs. 2.25-2.26 with the kernel fixed (bounds collapsed -> nothing to optimise).
    # This kernel allows a float32 factor ((4 + 0.3) / 0.3 * eps_32 = 1.7e-6 <= 3e-6): the mean is
    # refined to float64, the standard deviation is float32's (spd_solve: within ~1e-5 relative).
    if precision == "float64":
        monkeypatch.setattr(gpr_module, "FACTOR_LIMIT", 0.0)
    X, y = _data(30)
    kernel = ConstantKernel(4.0, "fixed") * RBF(0.7, "fixed") + WhiteKernel(0.3, "fixed")
    model = FastGPRegressor(kernel, normalize_y=False, fast=False).fit(X, y)
    assert model.factor_precision_ == precision
    Xs = np.array([[0.1, -0.3], [1.5, 1.0]])
    k = lambda a, b: 4.0 * np.exp(-0.5 * ((a[:, None, :] - b[None, :, :]) ** 2).sum(-1) / 0.49)  # noqa: E731
    K = k(X, X) + 0.3 * np.eye(len(X))
    Ks = k(Xs, X)
    mean = Ks @ np.linalg.solve(K, y)
    var = 4.0 + 0.3 - np.einsum("ij,ji->i", Ks, np.linalg.solve(K, Ks.T))
    mu, sd = model.predict(Xs, return_std=True)
    np.testing.assert_allclose(mu, mean, rtol=1e-8)
    np.testing.assert_allclose(sd, np.sqrt(var), rtol=1e-8 if precision == "float64" else 1e-5)


def test_default_kernel_is_ard_squared_exponential_plus_white():
    kern = default_kernel(3)
    assert np.shape(kern.k1.k2.length_scale) == (3,)
    assert isinstance(kern.k2, WhiteKernel)


@pytest.mark.parametrize(
    ("params", "message"),
    [({"fast": "yes"}, "fast must be 'auto', True or False"), ({"subsample_size": 0}, "subsample_size must be"),
     ({"kernel": "rbf"}, "kernel must be a sklearn"),
     ({"hyperparameters": "vfe"}, "hyperparameters must be 'local_blocks' or 'subsample'"),
     ({"block_size": 1}, "block_size must be")],
)
def test_bad_params_name_the_parameter(params, message):
    X, y = _data(20)
    with pytest.raises(ValueError, match=message):
        FastGPRegressor(**params).fit(X, y)


@parametrize_with_checks([FastGPRegressor(n_restarts_optimizer=0, exact_threshold=30, subsample_size=20, random_state=0)])
def test_sklearn_compatible(estimator, check):
    check(estimator)


def test_subsample_start_with_the_hand_written_gradient_matches_sklearn():
    # Step a on a real subsample uses _se_white_objective; the same search with scikit-learn's
    # generic gradient (the reference) lands on the same optimum.
    X, y = _data(200)
    ours = FastGPRegressor(fast=True, subsample_size=80, hyperparameters="subsample", n_restarts_optimizer=1,
                           random_state=3).fit(X, y)
    seed = int(np.random.RandomState(3).randint(np.iinfo(np.int32).max))
    rows = np.sort(np.random.default_rng(seed).choice(200, 80, replace=False))
    ref = GaussianProcessRegressor(default_kernel(2), normalize_y=True, n_restarts_optimizer=1,
                                   random_state=seed).fit(X[rows], y[rows])
    np.testing.assert_allclose(ours.kernel_.theta, ref.kernel_.theta, rtol=1e-3, atol=1e-3)
    assert ours.log_marginal_likelihood_value_ == pytest.approx(ref.log_marginal_likelihood_value_, rel=1e-6)


def test_cost_model_hand_computed():
    from workbench.estimators.gpr_cost import COST_CONSTANTS as c
    from workbench.estimators.gpr_cost import estimate_fit_seconds

    # exact, n = 100, d = 2, p = 4, one restart: 2 runs x (10 + 3*4 = 22) evaluations of S3 n^3 + S2 n^2 p,
    # then the posterior P3 n^3 + P2 n^2 d and the variance V n^2 t on t = 10 test rows
    exact = 2 * 22 * (c["S3"] * 1e6 + c["S2"] * 1e4 * 4) + c["P3"] * 1e6 + c["P2"] * 1e4 * 2 + c["V"] * 1e4 * 10
    got = estimate_fit_seconds(100, 2, 4, fast=False, restarts=1, subsample_size=50, n_test=10)
    assert got == pytest.approx(exact)
    # fast, n = 1000, m = 100, B = 400 (blocks of 300 rows: 1000/300 of them), no restart, hand-written gradient
    hand = c["H3"] * 100**3 + c["H2"] * 100**2
    blocks = (1000 / 300) * (c["H3"] * 300**3 + c["H2"] * 300**2)
    fast = 22 * hand + 22 * blocks + c["P3"] * 1e9 + c["P2"] * 1e6 * 2
    got = estimate_fit_seconds(1000, 2, 4, fast=True, restarts=0, subsample_size=100, block_size=400)
    assert got == pytest.approx(fast)


def test_choose_path_by_estimated_cost_not_rows():
    from workbench.estimators.gpr_cost import choose_path

    kw = dict(restarts=1, subsample_size=600, hyperparameters="local_blocks", block_size=1250, hand_gradient=True)
    small = choose_path([(300, 100, 4, 6)] * 10, budget_seconds=120, **kw)
    assert small.path == "exact" and small.exact_seconds <= 120 and small.n_fits == 10
    assert small.describe(2).startswith("exact GPR: est. ") and "for 10 fits on 2 workers" in small.describe(2)
    # the user's study of issue #22: ~1,900 rows, 16 features with ARD, 18 fits -> exact far over budget
    user = choose_path([(1550, 400, 16, 18)] * 18, budget_seconds=120, **kw)
    assert user.path == "fast" and user.exact_seconds > 20 * 60 and user.fast_seconds < user.exact_seconds / 5
    assert "exact GPR would take ~" in user.describe(2)
    # the same rows, fewer dimensions and fits: cost, not a row threshold, decides
    assert choose_path([(1550, 400, 2, 4)], budget_seconds=120, **kw).path == "exact"
    forced = choose_path([(300, 100, 4, 6)], budget_seconds=120, path="fast", **kw)
    assert forced.path == "fast" and "as the study asks" in forced.describe()
