"""Gaussian process regression that scales to ~10^4 training points: ``FastGPRegressor``.

Exact GP regression (Rasmussen & Williams 2006, Alg. 2.1) costs one Cholesky factorisation of
the ``n x n`` kernel matrix, ``O(n^3 / 3)`` flops, per evaluation of the log marginal
likelihood. Fitting the kernel hyperparameters by maximising the marginal likelihood
(scikit-learn's L-BFGS-B with restarts) evaluates it, and its gradient (``O(n^2 d)`` memory
per hyperparameter), a hundred times or more, which is what makes exact GPR on paper 000's
9,235 training points slow.

The fast path separates the two jobs:

1. fit the hyperparameters by marginal likelihood on a seeded random subsample of
   ``subsample_size`` rows (a few restarts): with a stationary kernel and i.i.d. noise the
   hyperparameters are a property of the function and the noise, not of ``n``, and a
   subsample of a thousand points pins them down well;
2. compute the *exact* posterior on all ``n`` points with those hyperparameters fixed
   (``optimizer=None``): one Cholesky factorisation, so the predictive mean and variance use
   every training point.

It is chosen automatically when ``n > exact_threshold`` (``fast="auto"``), or forced with
``fast=True`` / ``fast=False``. The path taken and the number of points used for the
hyperparameters are kept in ``path_`` and ``n_hyperparameter_``.

References
----------
.. [RW2006] C. E. Rasmussen and C. K. I. Williams, *Gaussian Processes for Machine Learning*,
   MIT Press, 2006, ch. 2 and 5.
.. [Gonzalez] R. Gonzalez et al., "Slippage prediction for off-road mobile robots via machine
   learning regression and proprioceptive sensing" (paper 000): GPR with a squared-exponential
   kernel, hyperparameters by marginal likelihood.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from scipy.linalg import cho_solve, cholesky, solve_triangular
from sklearn.base import BaseEstimator, RegressorMixin, clone
from sklearn.gaussian_process import GaussianProcessRegressor
from sklearn.gaussian_process.kernels import RBF, ConstantKernel, Kernel, WhiteKernel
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
        Rows (drawn without replacement, seeded) on which the hyperparameters are fitted.
    random_state : int, RandomState or None, default=None
        Seeds the subsample and the optimiser's restarts.

    Attributes
    ----------
    kernel_ : Kernel
        The kernel with the fitted hyperparameters.
    path_ : {"exact", "fast"}
    n_hyperparameter_ : int
        Number of rows the hyperparameters were fitted on.
    log_marginal_likelihood_value_ : float
        Log marginal likelihood of the fitted hyperparameters on those rows.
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
        random_state=None,
    ):
        self.kernel = kernel
        self.alpha = alpha
        self.normalize_y = normalize_y
        self.n_restarts_optimizer = n_restarts_optimizer
        self.fast = fast
        self.exact_threshold = exact_threshold
        self.subsample_size = subsample_size
        self.random_state = random_state

    def _check_params(self) -> None:
        if self.fast not in ("auto", True, False):
            raise ValueError(f"fast must be 'auto', True or False; received {self.fast!r}")
        for name in ("exact_threshold", "subsample_size", "n_restarts_optimizer"):
            value = getattr(self, name)
            low = 1 if name == "subsample_size" else 0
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
        hyper = GaussianProcessRegressor(
            kernel=kernel,
            alpha=self.alpha,
            normalize_y=self.normalize_y,
            n_restarts_optimizer=self.n_restarts_optimizer,
            random_state=seed,
        ).fit(X[rows], y[rows])
        self.kernel_ = hyper.kernel_
        self.path_ = "fast" if fast else "exact"
        self.n_hyperparameter_ = len(rows)
        self.log_marginal_likelihood_value_ = float(hyper.log_marginal_likelihood_value_)
        self._fit_posterior(X, y)
        return self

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
