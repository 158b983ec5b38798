"""Gaussian process regression that scales to ~10^4 training points: ``FastGPRegressor``.

Exact GP regression (Rasmussen & Williams 2006, Alg. 2.1) costs one Cholesky factorisation of
the ``n x n`` kernel matrix, ``O(n^3 / 3)`` flops, per evaluation of the log marginal
likelihood. Fitting the kernel hyperparameters by maximising the marginal likelihood
(scikit-learn's L-BFGS-B with restarts) evaluates it, and its gradient (``O(n^2 d)`` memory
per hyperparameter), a hundred times or more, which is what makes exact GPR on paper 000's
9,235 training points slow.

The fast path separates the two jobs:

1. **hyperparameters** without the ``n x n`` factorisation, in two steps:

   a. a start: marginal likelihood on a seeded random subsample of ``subsample_size`` rows
      (scikit-learn's optimiser with restarts);
   b. ``hyperparameters="local_blocks"`` (default): from that start, maximise the *block
      composite likelihood* of **all** rows, ``sum_b log p(y_b | X_b, theta)`` over a partition
      of the training set into spatial blocks of at most ``block_size`` rows (Eidsvik et al.
      2014; the same objective trains the experts of a distributed GP, Deisenroth & Ng 2015).
      The blocks are the leaves of a k-d tree on the inputs (median splits on the widest
      dimension), so every block keeps the full local density of the data; only the
      correlations across block borders are dropped. Cost: ``O(n block_size^2)`` per
      evaluation instead of ``O(n^3)``.

   Why step b: the marginal-likelihood optimum is not a property of the function alone. A
   random subsample is ``n / subsample_size`` times sparser, and on the simulated testbed its
   optimum has length scales 1.3-8x longer than the full-data optimum, which costs ~4 % MAE
   (``tests/bench/bench_gpr.py``); blocks of neighbouring rows see the data as densely as the
   full fit does. ``hyperparameters="subsample"`` stops after step a (cheaper, less accurate).
2. the *exact* posterior on all ``n`` points with those hyperparameters fixed: one Cholesky
   factorisation, so the predictive mean and variance use every training point.

It is chosen automatically when ``n > exact_threshold`` (``fast="auto"``), or forced with
``fast=True`` / ``fast=False``. The path taken, the method, the number of points used for the
hyperparameters and the number of blocks are kept in ``path_``, ``hyperparameter_method_``,
``n_hyperparameter_`` and ``n_blocks_``.

A study does not use the row threshold: :func:`workbench.estimators.gpr_cost.choose_path` picks the
path for all its fits by their estimated cost and passes ``fast=True``/``False``. On the fast path
the start (step a) on a real subsample of the default kernel family uses the hand-written gradient
of :func:`_se_white_objective` (same optimiser protocol as scikit-learn, ~5-10x cheaper at 16
features); a fit on all rows (the exact path) stays scikit-learn's reference implementation.

References
----------
.. [RW2006] C. E. Rasmussen and C. K. I. Williams, *Gaussian Processes for Machine Learning*,
   MIT Press, 2006, ch. 2 and 5.
.. [Eidsvik2014] J. Eidsvik, B. A. Shaby, B. J. Reich, M. Wheeler and J. Niemi, "Estimation and
   prediction in spatial models with block composite likelihoods", *Journal of Computational
   and Graphical Statistics* 23(2), 2014: block composite likelihood, spatial blocks.
.. [Deisenroth2015] M. P. Deisenroth and J. W. Ng, "Distributed Gaussian processes", ICML 2015:
   hyperparameters by the sum of the experts' log marginal likelihoods.
.. [Gonzalez] R. Gonzalez et al., "Slippage prediction for off-road mobile robots via machine
   learning regression and proprioceptive sensing" (paper 000): GPR with a squared-exponential
   kernel, hyperparameters by marginal likelihood.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from scipy.linalg import cho_solve, cholesky, solve_triangular
from scipy.linalg.lapack import dpotri
from scipy.optimize import minimize
from sklearn.base import BaseEstimator, RegressorMixin, clone
from sklearn.gaussian_process import GaussianProcessRegressor
from sklearn.gaussian_process.kernels import RBF, ConstantKernel, Kernel, Product, Sum, WhiteKernel
from sklearn.neighbors import KDTree
from sklearn.utils import check_random_state
from sklearn.utils.validation import check_is_fitted, validate_data


def default_kernel(n_features: int | None = None) -> Kernel:
    """Squared-exponential (ARD when ``n_features`` is given) times an amplitude, plus white noise.

    ``k(q, q') = s_f^2 exp(-|q - q'|^2 / (2 l^2)) + s_n^2 [q == q']`` (paper 000 eq. 4 with
    the noise term of eq. 13); one length scale per feature when ``n_features`` is given.
    """
    length = 1.0 if n_features is None else np.ones(n_features)
    return ConstantKernel(1.0, (1e-3, 1e3)) * RBF(length, (1e-2, 1e3)) + WhiteKernel(0.1, (1e-6, 1e1))


class FastGPRegressor(RegressorMixin, BaseEstimator):
    """GP regression with marginal-likelihood hyperparameters fitted on a subsample above a size.

    Parameters
    ----------
    kernel : sklearn.gaussian_process.kernels.Kernel or None, default=None
        Prior covariance; ``None`` is :func:`default_kernel` with one length scale per feature.
        Its hyperparameters are the starting point of the optimiser.
    alpha : float, default=1e-10
        Jitter added to the kernel diagonal (the noise is the kernel's ``WhiteKernel``).
    normalize_y : bool, default=True
        Standardise the target before fitting (the predictions are scaled back).
    n_restarts_optimizer : int, default=2
        Extra L-BFGS-B runs from log-uniform random starts within the hyperparameter bounds.
    fast : {"auto", True, False}, default="auto"
        ``"auto"``: fast path when ``n_samples > exact_threshold``; ``True``: always (the
        subsample is all rows when ``subsample_size >= n_samples``); ``False``: exact GPR with
        hyperparameters fitted on all rows.
    exact_threshold : int, default=2000
        Largest training set fitted exactly under ``fast="auto"``.
    subsample_size : int, default=1000
        Rows (drawn without replacement, seeded) of the starting hyperparameter fit (step a).
    hyperparameters : {"local_blocks", "subsample"}, default="local_blocks"
        Fast path only: refine the subsample's hyperparameters on the block composite
        likelihood of all rows (``"local_blocks"``), or keep them (``"subsample"``).
    block_size : int, default=2500
        Largest block of the composite likelihood (k-d tree leaves hold ``block_size / 2`` to
        ``block_size`` rows). Larger blocks are closer to the exact likelihood and cost more.
    random_state : int, RandomState or None, default=None
        Seeds the subsample and the optimiser's restarts.

    Attributes
    ----------
    kernel_ : Kernel
        The kernel with the fitted hyperparameters.
    path_ : {"exact", "fast"}
    hyperparameter_method_ : {"exact", "subsample", "local_blocks"}
    n_hyperparameter_ : int
        Number of rows the hyperparameters were fitted on.
    n_blocks_ : int
        Blocks of the composite likelihood (1 unless ``hyperparameter_method_ == "local_blocks"``).
    log_marginal_likelihood_value_ : float
        Log marginal likelihood (the block composite one for ``"local_blocks"``) of the fitted
        hyperparameters on those rows.
    L_ : ndarray of shape (n_samples, n_samples)
        Lower Cholesky factor of ``K(X, X) + alpha I`` on all training rows.
    alpha_ : ndarray of shape (n_samples,)
        ``(K + alpha I)^-1 y`` (normalised ``y``).
    X_train_ : ndarray
    n_features_in_ : int
    """

    def __init__(
        self,
        kernel: Kernel | None = None,
        *,
        alpha: float = 1e-10,
        normalize_y: bool = True,
        n_restarts_optimizer: int = 2,
        fast: Literal["auto"] | bool = "auto",
        exact_threshold: int = 2000,
        subsample_size: int = 1000,
        hyperparameters: Literal["local_blocks", "subsample"] = "local_blocks",
        block_size: int = 2500,
        random_state=None,
    ):
        self.kernel = kernel
        self.alpha = alpha
        self.normalize_y = normalize_y
        self.n_restarts_optimizer = n_restarts_optimizer
        self.fast = fast
        self.exact_threshold = exact_threshold
        self.subsample_size = subsample_size
        self.hyperparameters = hyperparameters
        self.block_size = block_size
        self.random_state = random_state

    def _check_params(self) -> None:
        if self.fast not in ("auto", True, False):
            raise ValueError(f"fast must be 'auto', True or False; received {self.fast!r}")
        if self.hyperparameters not in ("local_blocks", "subsample"):
            raise ValueError(
                f"hyperparameters must be 'local_blocks' or 'subsample'; received {self.hyperparameters!r}"
            )
        for name in ("exact_threshold", "subsample_size", "n_restarts_optimizer", "block_size"):
            value = getattr(self, name)
            low = {"subsample_size": 1, "block_size": 2}.get(name, 0)
            if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < low:
                raise ValueError(f"{name} must be an integer >= {low}; received {value!r}")
        if self.kernel is not None and not isinstance(self.kernel, Kernel):
            raise ValueError(
                f"kernel must be a sklearn.gaussian_process.kernels.Kernel or None; received {type(self.kernel).__name__}"
            )

    def fit(self, X, y):
        """Fit the hyperparameters (all rows or a subsample), then the exact posterior on all rows."""
        self._check_params()
        X, y = validate_data(self, X, y, y_numeric=True, multi_output=False)
        y = np.asarray(y, dtype=float)
        n = X.shape[0]
        kernel = clone(self.kernel) if self.kernel is not None else default_kernel(X.shape[1])
        fast = n > self.exact_threshold if self.fast == "auto" else bool(self.fast)
        # One integer seed drawn up front, so the subsample and the restarts are reproducible.
        seed = int(check_random_state(self.random_state).randint(np.iinfo(np.int32).max))
        if not fast or self.subsample_size >= n:
            rows = np.arange(n)  # the whole set, in order: the fast path then equals the exact fit
        else:
            rows = np.sort(np.random.default_rng(seed).choice(n, self.subsample_size, replace=False))
        objective = _se_white_objective(kernel) if len(rows) < n else None
        if objective is not None:  # a real subsample of the default kernel family: the hand-written gradient
            self.kernel_, lml = self._fit_start(kernel, objective, X[rows], y[rows], seed)
        else:  # all rows (the exact fit) or any other kernel: scikit-learn's reference implementation
            hyper = GaussianProcessRegressor(
                kernel=kernel,
                alpha=self.alpha,
                normalize_y=self.normalize_y,
                n_restarts_optimizer=self.n_restarts_optimizer,
                random_state=seed,
            ).fit(X[rows], y[rows])
            self.kernel_, lml = hyper.kernel_, hyper.log_marginal_likelihood_value_
        self.path_ = "fast" if fast else "exact"
        self.hyperparameter_method_ = "subsample" if fast else "exact"
        self.n_hyperparameter_ = len(rows)
        self.n_blocks_ = 1
        self.log_marginal_likelihood_value_ = float(lml)
        if fast and self.hyperparameters == "local_blocks" and n > len(rows) and self.kernel_.n_dims > 0:
            self._fit_block_hyperparameters(X, y)
        self._fit_posterior(X, y)
        return self

    def _fit_start(self, kernel: Kernel, objective, X: np.ndarray, y: np.ndarray, seed: int) -> tuple[Kernel, float]:
        """Step a on a subsample with :func:`_se_white_objective`: scikit-learn's optimiser protocol, ~10x cheaper.

        The same search as ``GaussianProcessRegressor.fit`` (L-BFGS-B within the kernel's bounds
        from the kernel's start, then ``n_restarts_optimizer`` starts drawn log-uniformly by
        ``RandomState(seed)``; the best log marginal likelihood wins), on the same standardised
        target, without materialising the ``m x m x p`` gradient tensor (at d = 16 and m = 600 an
        evaluation costs ~25 ms instead of ~140 ms).
        """
        y = (y - np.mean(y)) / (np.std(y) or 1.0) if self.normalize_y else y
        Xc = X - X.mean(axis=0)

        def negative(theta):
            value, grad = objective(theta, Xc, y, self.alpha)
            return (np.inf, np.zeros_like(theta)) if not np.isfinite(value) else (-value, -grad)

        bounds = kernel.bounds
        starts = [kernel.theta]
        rng = check_random_state(seed)
        starts += [rng.uniform(bounds[:, 0], bounds[:, 1]) for _ in range(self.n_restarts_optimizer)]
        optima = []
        for start in starts:
            result = minimize(negative, start, jac=True, method="L-BFGS-B", bounds=bounds)
            optima.append((result.x, float(result.fun)))
        theta, value = min(optima, key=lambda o: o[1])
        return kernel.clone_with_theta(theta), -value

    def _fit_block_hyperparameters(self, X: np.ndarray, y: np.ndarray) -> None:
        """Step b: maximise ``sum_b log p(y_b | X_b, theta)`` over k-d tree blocks of all rows.

        Each block's log marginal likelihood and gradient (R&W eq. 2.30 and 5.9) come from
        :func:`_se_white_objective` for the default ``C * RBF + White`` family, otherwise from
        scikit-learn's ``GaussianProcessRegressor.log_marginal_likelihood``; the target is
        standardised once on all rows so every block shares one mean and scale. L-BFGS-B
        within the kernel's bounds, started from the subsample's optimum (step a); the start is
        kept if the optimiser does not improve on it.
        """
        y_norm = (y - np.mean(y)) / (np.std(y) or 1.0) if self.normalize_y else y
        blocks = kd_tree_blocks(X, self.block_size)
        objective = _se_white_objective(self.kernel_)
        if objective is None:  # any other kernel: scikit-learn's generic gradient (slower, m x m x p memory)
            experts = [
                GaussianProcessRegressor(kernel=self.kernel_, alpha=self.alpha, optimizer=None, normalize_y=False).fit(
                    X[b], y_norm[b]
                )
                for b in blocks
            ]

            def block_lml(theta):
                return [e.log_marginal_likelihood(theta, eval_gradient=True, clone_kernel=False) for e in experts]
        else:
            parts = [(X[b] - X[b].mean(axis=0), y_norm[b]) for b in blocks]

            def block_lml(theta):
                return [objective(theta, Xb, yb, self.alpha) for Xb, yb in parts]

        def negative(theta):
            value, grad = 0.0, np.zeros_like(theta)
            for v, g in block_lml(theta):
                if not np.isfinite(v):
                    return np.inf, np.zeros_like(theta)
                value, grad = value + v, grad + g
            return -value, -grad

        start = self.kernel_.theta
        start_value, _ = negative(start)
        result = minimize(negative, start, jac=True, method="L-BFGS-B", bounds=self.kernel_.bounds)
        theta, value = (result.x, result.fun) if result.fun < start_value else (start, start_value)
        self.kernel_ = self.kernel_.clone_with_theta(theta)
        self.hyperparameter_method_ = "local_blocks"
        self.n_hyperparameter_ = X.shape[0]
        self.n_blocks_ = len(blocks)
        self.log_marginal_likelihood_value_ = float(-value)

    def _fit_posterior(self, X: np.ndarray, y: np.ndarray) -> None:
        """Exact posterior with fixed hyperparameters (R&W Alg. 2.1), one factorisation in place.

        scikit-learn's ``fit(optimizer=None)`` builds the kernel matrix and factorises it twice
        (once more for ``log_marginal_likelihood_value_``); at n = 9,000 that doubles the cost.
        """
        if self.normalize_y:
            self._y_mean = float(np.mean(y))
            self._y_scale = float(np.std(y)) or 1.0
        else:
            self._y_mean, self._y_scale = 0.0, 1.0
        y_norm = (y - self._y_mean) / self._y_scale
        K = self.kernel_(X)
        K[np.diag_indices_from(K)] += self.alpha
        try:
            self.L_ = cholesky(K, lower=True, overwrite_a=True, check_finite=False)
        except np.linalg.LinAlgError as exc:
            raise np.linalg.LinAlgError(
                f"the kernel matrix {self.kernel_} is not positive definite; increase alpha (received "
                f"{self.alpha!r}) or the WhiteKernel noise bound"
            ) from exc
        self.alpha_ = cho_solve((self.L_, True), y_norm, check_finite=False)
        self.X_train_ = X

    def predict(self, X, return_std: bool = False, chunk_size: int = 2048):
        """Predictive mean, and with ``return_std`` the predictive standard deviation.

        The standard deviation is that of a new *observation* (latent variance plus the
        ``WhiteKernel`` noise), the quantity interval coverage is checked against. Test rows
        are processed ``chunk_size`` at a time to bound memory (``n_train x chunk_size``).
        """
        check_is_fitted(self)
        X = validate_data(self, X, reset=False)
        means, stds = [], []
        for start in range(0, X.shape[0], max(1, int(chunk_size))):
            part = X[start : start + chunk_size]
            K_trans = self.kernel_(part, self.X_train_)
            means.append(K_trans @ self.alpha_)
            if return_std:
                V = solve_triangular(self.L_, K_trans.T, lower=True, check_finite=False)
                var = self.kernel_.diag(part) - np.einsum("ij,ij->j", V, V)
                stds.append(np.sqrt(np.clip(var, 0.0, None)))
        mean = np.concatenate(means) * self._y_scale + self._y_mean if means else np.zeros(0)
        if return_std:
            return mean, (np.concatenate(stds) if stds else np.zeros(0)) * self._y_scale
        return mean


def kd_tree_blocks(X: np.ndarray, block_size: int) -> list[np.ndarray]:
    """Partition the rows of ``X`` into spatial blocks of ``block_size / 2`` to ``block_size`` rows.

    The leaves of scikit-learn's k-d tree (median splits on the widest dimension; a leaf holds
    ``leaf_size`` to ``2 leaf_size`` points), the kind of spatial blocks of Eidsvik et al. (2014).
    Every row is in exactly one block; a set of at most ``block_size`` rows is one block.
    """
    if len(X) <= block_size:
        return [np.arange(len(X))]
    _, order, nodes, _ = KDTree(X, leaf_size=max(1, block_size // 2)).get_arrays()
    return [np.sort(order[node["idx_start"] : node["idx_end"]]) for node in nodes if node["is_leaf"]]


def _se_white_objective(kernel: Kernel):
    """Log marginal likelihood and gradient for ``C * RBF + WhiteKernel`` without the ``m x m x p`` tensor.

    Returns ``None`` unless ``kernel`` is :func:`default_kernel`'s structure with every
    hyperparameter free (``theta = [log c, log l_1..l_d (or log l), log s_n^2]``). For that
    kernel, ``K = c E + (s_n^2 + alpha) I`` with ``E_ij = exp(-1/2 sum_d (x_id - x_jd)^2 / l_d^2)``
    and (R&W eq. 5.9) ``d log p / d theta_k = 1/2 tr((a a^T - K^-1) dK/dtheta_k)``, ``a = K^-1 y``:

    - ``dK/dlog c = c E``; with ``W = (a a^T - K^-1) o c E`` the gradient is ``sum(W) / 2``;
    - ``dK/dlog l_d = c E o D_d / l_d^2``, ``D_d,ij = (x_id - x_jd)^2``, and
      ``sum_ij W_ij D_d,ij = 2 sum_i x_id^2 (W 1)_i - 2 x_d^T W x_d`` (W symmetric): two matrix
      products instead of ``d`` more ``m x m`` arrays;
    - ``dK/dlog s_n^2 = s_n^2 I``: ``s_n^2 tr(a a^T - K^-1) / 2``.

    Hand-written because scikit-learn's generic ``eval_gradient`` materialises every
    ``dK/dtheta_k`` (``m^2 p`` floats: 240 MB and ~5x the time at ``m = 2250``); the test
    suite checks this against scikit-learn's value and gradient.
    """
    if not (isinstance(kernel, Sum) and isinstance(kernel.k1, Product) and isinstance(kernel.k2, WhiteKernel)):
        return None
    const, rbf = kernel.k1.k1, kernel.k1.k2
    if not (isinstance(const, ConstantKernel) and type(rbf) is RBF):
        return None
    if any(h.fixed for h in kernel.hyperparameters):
        return None
    anisotropic = bool(rbf.anisotropic)

    def objective(theta: np.ndarray, X: np.ndarray, y: np.ndarray, jitter: float):
        c = np.exp(theta[0])
        length = np.exp(theta[1:-1])
        noise = np.exp(theta[-1])
        Xs = X / length
        sq = np.einsum("ij,ij->i", Xs, Xs)
        # exp(-0.5 * max(sq_i + sq_j - 2 x_i.x_j, 0)) in one buffer: the same operations in the same
        # order as the expression, without its five temporaries (~half the time at m = 550).
        E = sq[:, None] + sq[None, :]
        G = Xs @ Xs.T
        G *= 2.0
        E -= G
        del G
        np.maximum(E, 0.0, out=E)
        E *= -0.5
        np.exp(E, out=E)
        Kf = c * E
        K = Kf.copy()
        K[np.diag_indices_from(K)] += noise + jitter
        try:
            L = cholesky(K, lower=True, overwrite_a=True, check_finite=False)
        except np.linalg.LinAlgError:
            return -np.inf, np.zeros_like(theta)
        a = cho_solve((L, True), y, check_finite=False)
        value = -0.5 * y @ a - np.log(np.diag(L)).sum() - 0.5 * len(y) * np.log(2.0 * np.pi)
        # K^-1 from the factor (LAPACK potri: ~n^3/3 flops after the factorisation, a third of
        # solving against the identity); potri fills the lower triangle only.
        K_inv, info = dpotri(L, lower=1, overwrite_c=1)
        if info != 0:
            return -np.inf, np.zeros_like(theta)
        # potri leaves the strict upper triangle as it found it: zero, since L is lower triangular.
        # Symmetrise in place: adding the transpose doubles the diagonal exactly, halving restores it.
        K_inv += K_inv.T
        K_inv[np.diag_indices_from(K_inv)] *= 0.5
        inner = np.outer(a, a)
        inner -= K_inv
        W = inner * Kf
        row = W.sum(axis=1)
        S = 2.0 * (X**2).T @ row - 2.0 * np.einsum("id,id->d", X, W @ X)  # sum_ij W_ij (x_id - x_jd)^2
        grad_length = 0.5 * S / length**2 if anisotropic else np.array([0.5 * S.sum() / length[0] ** 2])
        grad = np.concatenate([[0.5 * row.sum()], grad_length, [0.5 * noise * np.trace(inner)]])
        return value, grad

    return objective

