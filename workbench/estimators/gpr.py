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
from scipy.optimize import minimize
from sklearn.base import BaseEstimator, RegressorMixin, clone
from sklearn.gaussian_process import GaussianProcessRegressor
from sklearn.gaussian_process.kernels import RBF, ConstantKernel, Kernel, WhiteKernel
from sklearn.utils import check_random_state
from sklearn.utils.validation import check_is_fitted, validate_data

from workbench.estimators.gpr_likelihood import kd_tree_blocks, se_white_matrix, se_white_parts
from workbench.estimators.gpr_likelihood import se_white_objective as _se_white_objective
from workbench.estimators.spd_solve import (
    FACTOR_LIMIT,
    factorise,
    lower_solve,
    solve,
    variance_allows_float32,
)

__all__ = ["FastGPRegressor", "default_kernel", "kd_tree_blocks"]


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
        Lower Cholesky factor of ``K(X, X) + alpha I`` on all training rows: float32 when the
        matrix's condition bound allows it (:mod:`workbench.estimators.spd_solve`), else float64.
    factor_precision_ : {"float32", "float64"}
    condition_bound_ : float
        ``trace(K) / (noise + alpha)``, the bound that chose the factor's precision.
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
        first = negative(start)
        start_value = first[0]

        def negative_reusing_start(theta):  # L-BFGS-B evaluates the start first: one block pass, not two
            return (first[0], first[1].copy()) if np.array_equal(theta, start) else negative(theta)

        result = minimize(negative_reusing_start, start, jac=True, method="L-BFGS-B", bounds=self.kernel_.bounds)
        theta, value = (result.x, result.fun) if result.fun < start_value else (start, start_value)
        self.kernel_ = self.kernel_.clone_with_theta(theta)
        self.hyperparameter_method_ = "local_blocks"
        self.n_hyperparameter_ = X.shape[0]
        self.n_blocks_ = len(blocks)
        self.log_marginal_likelihood_value_ = float(-value)

    def _fit_posterior(self, X: np.ndarray, y: np.ndarray) -> None:
        """Exact posterior with fixed hyperparameters (R&W Alg. 2.1), one factorisation.

        The factor is float32 when ``trace(K) / (noise + alpha) * eps_32 <= 0.05`` and the predictive
        variance's cancellation allows it (``(signal + noise) / noise * eps_32 <= 3e-6``), with ``alpha_``
        refined to float64 accuracy (:mod:`workbench.estimators.spd_solve`): about half the
        factorisation and predictive-variance time at 10^4 rows, the same mean to ~1e-12.

        scikit-learn's ``fit(optimizer=None)`` builds the kernel matrix and factorises it twice
        (once more for ``log_marginal_likelihood_value_``); at n = 9,000 that doubles the cost. The
        default kernel family's matrices are built by :func:`~workbench.estimators.gpr_likelihood.se_white_matrix`.
        """
        if self.normalize_y:
            self._y_mean = float(np.mean(y))
            self._y_scale = float(np.std(y)) or 1.0
        else:
            self._y_mean, self._y_scale = 0.0, 1.0
        y_norm = (y - self._y_mean) / self._y_scale
        # The default kernel family in one buffer (gpr_likelihood.se_white_matrix), any other by scikit-learn.
        self._se_parts = se_white_parts(self.kernel_)
        self._center = X.mean(axis=0)
        K = self.kernel_(X) if self._se_parts is None else se_white_matrix(self._se_parts, X, center=self._center)
        K[np.diag_indices_from(K)] += self.alpha
        # float32 factor + float64 refinement when the condition bound allows (spd_solve): the
        # default family's eigenvalues are >= noise + alpha; any other kernel's only >= alpha
        parts = self._se_parts
        ridge = self.alpha + (parts.noise if parts is not None else 0.0)
        # L_ also gives the predictive variance: the stricter factor limit, and its cancellation bound
        limit = FACTOR_LIMIT if parts is not None and variance_allows_float32(parts.amplitude, ridge) else 0.0
        try:
            factor = factorise(K, ridge, limit=limit)
            self.alpha_, factor = solve(K, factor, y_norm)
        except np.linalg.LinAlgError as exc:
            raise np.linalg.LinAlgError(
                f"the kernel matrix {self.kernel_} is not positive definite; increase alpha (received "
                f"{self.alpha!r}) or the WhiteKernel noise bound"
            ) from exc
        self.L_, self.factor_precision_, self.condition_bound_ = factor.L, factor.precision, factor.cond_bound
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
            K_trans = (self.kernel_(part, self.X_train_) if self._se_parts is None
                       else se_white_matrix(self._se_parts, part, self.X_train_, center=self._center))
            means.append(K_trans @ self.alpha_)
            if return_std:
                V = lower_solve(self.L_, K_trans.T)  # in the factor's precision
                var = self.kernel_.diag(part) - np.einsum("ij,ij->j", V, V)
                stds.append(np.sqrt(np.clip(var, 0.0, None)))
        mean = np.concatenate(means) * self._y_scale + self._y_mean if means else np.zeros(0)
        if return_std:
            return mean, (np.concatenate(stds) if stds else np.zeros(0)) * self._y_scale
        return mean
