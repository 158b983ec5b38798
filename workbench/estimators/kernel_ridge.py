"""Kernel ridge regression whose dual solve is float32 Cholesky + float64 refinement: ``KernelRidge``.

scikit-learn's :class:`sklearn.kernel_ridge.KernelRidge` solves ``(K + alpha I) c = y`` with
float64 ``posv`` (``_solve_cholesky_kernel``); at 10^4 rows that factorisation is ~75 % of a fit.
This subclass solves the same system with :mod:`workbench.estimators.spd_solve` (float32 factor
when ``trace(K + alpha I) / alpha * eps_32 <= 0.25``, refined to float64 accuracy, float64
otherwise), so ``dual_coef_`` -- and every prediction -- equals scikit-learn's to ~1e-12 relative.
Everything else (kernels, parameters, predict) is scikit-learn's. A precomputed kernel, sample
weights or one alpha per target take scikit-learn's own path unchanged.
"""

from __future__ import annotations

import numpy as np
from sklearn.kernel_ridge import KernelRidge as _SklearnKernelRidge
from sklearn.utils.validation import validate_data

from workbench.estimators.spd_solve import factorise, solve


class KernelRidge(_SklearnKernelRidge):
    """:class:`sklearn.kernel_ridge.KernelRidge` with a mixed-precision dual solve (module docstring).

    Attributes (besides scikit-learn's)
    -----------------------------------
    factor_precision_ : {"float32", "float64", "sklearn"}
        The factor's precision, or ``"sklearn"`` when scikit-learn's own solve ran.
    """

    def fit(self, X, y, sample_weight=None):
        """Fit as scikit-learn does, the dual coefficients by :func:`~workbench.estimators.spd_solve.solve`."""
        alpha = np.atleast_1d(self.alpha)
        if self.kernel == "precomputed" or sample_weight is not None or alpha.size != 1 or not alpha[0] > 0:
            super().fit(X, y, sample_weight=sample_weight)
            self.factor_precision_ = "sklearn"
            return self
        X, y = validate_data(self, X, y, accept_sparse=("csr", "csc"), multi_output=True, y_numeric=True)
        K = self._get_kernel(X)
        K[np.diag_indices_from(K)] += float(alpha[0])
        factor = factorise(K, float(alpha[0]))
        self.dual_coef_, factor = solve(K, factor, np.asarray(y, dtype=np.float64))
        self.factor_precision_ = factor.precision
        self.X_fit_ = X
        return self


__all__ = ["KernelRidge"]
