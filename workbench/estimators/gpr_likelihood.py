"""The squared-exponential + white-noise kernel in closed form, and the k-d tree blocks of the fast GPR path.

:class:`~workbench.estimators.gpr.FastGPRegressor` uses three pieces that need no estimator state:

- :func:`kd_tree_blocks`: the spatial blocks of the block composite likelihood (Eidsvik et al. 2014);
- :func:`se_white_objective`: the log marginal likelihood and its gradient for the default kernel
  family ``C * RBF + WhiteKernel`` (R&W eq. 2.30 and 5.9) without the ``m x m x p`` gradient tensor;
- :func:`se_white_matrix`: that kernel's matrix ``K(A, B)`` built in one ``n x m`` buffer (one
  matrix product plus in-place updates), for the exact posterior and its predictions.

Why :func:`se_white_matrix`: scikit-learn's composite kernel evaluates
``ConstantKernel(A) * RBF(A) + WhiteKernel(A)`` as three full ``n x n`` arrays (``np.full``, the
RBF from ``pdist`` + ``squareform``, ``np.eye``) plus their sums, four ``n x n`` temporaries; at
``n = 8,800`` that is ~2.5 GB of memory traffic and ~10 % of a fast-path fit (profile, session 6).
The values agree with scikit-learn's to rounding (``tests/estimators/test_gpr_likelihood.py``).

References
----------
.. [RW2006] C. E. Rasmussen and C. K. I. Williams, *Gaussian Processes for Machine Learning*,
   MIT Press, 2006, eq. 2.30 (log marginal likelihood), 4.9 (squared exponential), 5.9 (gradient).
.. [Eidsvik2014] J. Eidsvik, B. A. Shaby, B. J. Reich, M. Wheeler and J. Niemi, "Estimation and
   prediction in spatial models with block composite likelihoods", *Journal of Computational
   and Graphical Statistics* 23(2), 2014.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.linalg import cho_solve, cholesky
from scipy.linalg.lapack import dpotri
from sklearn.gaussian_process.kernels import RBF, ConstantKernel, Kernel, Product, Sum, WhiteKernel
from sklearn.neighbors import KDTree

__all__ = ["SEWhiteParts", "kd_tree_blocks", "se_white_matrix", "se_white_objective", "se_white_parts"]


@dataclass(frozen=True)
class SEWhiteParts:
    """``k(a, b) = amplitude * exp(-|a - b|^2_L / 2) + noise [a == b]`` with ``L = diag(length^2)``."""

    amplitude: float
    length: np.ndarray
    noise: float


def _se_white_structure(kernel: Kernel) -> tuple[ConstantKernel, RBF, WhiteKernel] | None:
    if not (isinstance(kernel, Sum) and isinstance(kernel.k1, Product) and isinstance(kernel.k2, WhiteKernel)):
        return None
    const, rbf = kernel.k1.k1, kernel.k1.k2
    if not (isinstance(const, ConstantKernel) and type(rbf) is RBF):
        return None
    return const, rbf, kernel.k2


def se_white_parts(kernel: Kernel) -> SEWhiteParts | None:
    """The amplitude, length scales and noise of a ``C * RBF + WhiteKernel`` kernel; None for any other."""
    parts = _se_white_structure(kernel)
    if parts is None:
        return None
    const, rbf, white = parts
    return SEWhiteParts(float(const.constant_value), np.atleast_1d(np.asarray(rbf.length_scale, float)),
                        float(white.noise_level))


def se_white_matrix(parts: SEWhiteParts, A: np.ndarray, B: np.ndarray | None = None, *,
                    center: np.ndarray | None = None) -> np.ndarray:
    r"""``K(A, B)`` of the ``C * RBF + WhiteKernel`` kernel in one buffer.

    ``K_ij = c exp(-1/2 \sum_d (a_id - b_jd)^2 / l_d^2)`` (R&W eq. 4.9), plus ``noise`` on the
    diagonal when ``B`` is None (scikit-learn's ``WhiteKernel`` adds noise only to ``K(A)``, not to
    ``K(A, B)``). The squared distance is expanded as ``|a|^2 + |b|^2 - 2 a.b`` (one matrix
    product) and clipped at 0; the inputs are centred first (``center``, default the mean of
    ``B``, or of ``A`` when ``B`` is None) so the expansion loses no precision to large means.

    Parameters
    ----------
    parts : SEWhiteParts
    A : ndarray of shape (n, d)
    B : ndarray of shape (m, d) or None
        None: the symmetric ``K(A)`` with the noise on its diagonal.
    center : ndarray of shape (d,) or None

    Returns
    -------
    ndarray of shape (n, m) (``(n, n)`` when ``B`` is None), float64
    """
    ref = A if B is None else B
    mu = ref.mean(axis=0) if center is None else center
    # C order whatever the callers' layout, so the matrix product (and its rounding) is the same
    # for a feature table read from a file and for the array the model was fitted on
    As = np.ascontiguousarray((A - mu) / parts.length)
    Bs = As if B is None else np.ascontiguousarray((B - mu) / parts.length)
    K = As @ Bs.T
    K *= -2.0
    K += np.einsum("ij,ij->i", As, As)[:, None]
    K += np.einsum("ij,ij->i", Bs, Bs)[None, :]
    np.maximum(K, 0.0, out=K)
    K *= -0.5
    np.exp(K, out=K)
    K *= parts.amplitude
    if B is None:
        K[np.diag_indices_from(K)] += parts.noise
    return K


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


def se_white_objective(kernel: Kernel):
    """Log marginal likelihood and gradient for ``C * RBF + WhiteKernel`` without the ``m x m x p`` tensor.

    Returns ``None`` unless ``kernel`` is :func:`workbench.estimators.gpr.default_kernel`'s structure with every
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
    structure = _se_white_structure(kernel)
    if structure is None:
        return None
    rbf = structure[1]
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

