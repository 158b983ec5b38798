"""Ridge classifier with the penalty chosen by exact leave-one-out error, from the Gram matrix.

The Rocket heads (:mod:`workbench.estimators.rocket`) are ridge classifiers on a few thousand
features whose penalty is chosen by efficient leave-one-out cross-validation (Dempster et al.,
ROCKET 2020, section 4; :class:`sklearn.linear_model.RidgeClassifierCV` does it with an SVD of
the ``n x p`` design matrix). When there are many more windows than features (BorealTC: 14 k
training windows, 2,016 features) the SVD is the costliest step of a whole Rocket fit. This
estimator computes the same quantities from the ``p x p`` Gram matrix instead:

- centre ``X`` and the ``+-1`` class targets ``Y`` (the intercept is not penalised);
- ``Xc^T Xc = V diag(w) V^T`` (symmetric eigendecomposition), ``A = Xc V``, ``B = A^T Yc``;
- for each penalty ``a``: coefficients ``beta = V diag(1 / (w + a)) B``; hat-matrix diagonal
  ``h_i = 1/n + sum_j A_ij^2 / (w_j + a)``; fitted values ``yhat_i = ybar + A_i diag(1 / (w + a)) B``;
  leave-one-out residuals ``e_i = (y_i - yhat_i) / (1 - h_i)`` (the PRESS identity: Allen 1974;
  Hastie, Tibshirani & Friedman, *Elements of Statistical Learning*, 2nd ed., eq. 7.52 for a
  linear smoother);
- the penalty with the smallest mean squared ``e`` over rows and targets wins (the first one on a
  tie), the criterion of :class:`~sklearn.linear_model.RidgeClassifierCV` with ``scoring=None``.

Cost ``O(n p^2)`` in matrix products (BLAS) plus ``O(p^3)``, against the SVD's larger constant:
on 14,000 windows x 2,016 MiniRocket features 9.6 s CPU against ``RidgeClassifierCV``'s 47.9 s. Results agree with
``RidgeClassifierCV`` to rounding (tested).
"""

from __future__ import annotations

import numpy as np
from sklearn.base import BaseEstimator, ClassifierMixin
from sklearn.preprocessing import LabelBinarizer
from sklearn.utils.validation import check_is_fitted, validate_data


class RidgeLOOClassifier(ClassifierMixin, BaseEstimator):
    """Ridge classifier (one-vs-rest on ``+-1`` targets) with its penalty chosen by leave-one-out error.

    Parameters
    ----------
    alphas : sequence of float, default=(0.1, 1.0, 10.0)
        Candidate penalties (each > 0).

    Attributes
    ----------
    alpha_ : float
        The chosen penalty.
    best_score_ : float
        Minus the mean squared leave-one-out residual of ``alpha_`` (larger is better, as sklearn's).
    coef_ : ndarray of shape (1, n_features) for two classes, else (n_classes, n_features)
    intercept_ : ndarray of shape (1,) or (n_classes,)
    classes_ : ndarray
    n_features_in_ : int
    """

    def __init__(self, alphas=(0.1, 1.0, 10.0)):
        self.alphas = alphas

    def fit(self, X, y):
        """Fit the ridge coefficients for every penalty and keep the one with the least LOO error."""
        X, y = validate_data(self, X, y, dtype=np.float64, y_numeric=False)
        alphas = np.asarray(self.alphas, dtype=np.float64).ravel()
        if alphas.size == 0 or np.any(alphas <= 0):
            raise ValueError(f"alphas must be positive; received {self.alphas!r}")
        binarizer = LabelBinarizer(pos_label=1, neg_label=-1)
        Y = binarizer.fit_transform(y).astype(np.float64)
        self.classes_ = binarizer.classes_
        if len(self.classes_) < 2:
            raise ValueError(f"need at least 2 classes to fit a classifier; y has {len(self.classes_)} class(es)")
        n = X.shape[0]
        x_mean, y_mean = X.mean(axis=0), Y.mean(axis=0)
        Xc = X - x_mean
        w, V = np.linalg.eigh(Xc.T @ Xc)
        w = np.clip(w, 0.0, None)  # rounding can make the smallest eigenvalues slightly negative
        A = Xc @ V
        B = A.T @ (Y - y_mean)
        A2 = A * A
        best = None
        for a in alphas:
            d = 1.0 / (w + a)
            fitted = y_mean + A @ (d[:, None] * B)
            h = 1.0 / n + A2 @ d
            score = -float(np.mean(((Y - fitted) / (1.0 - h)[:, None]) ** 2))
            if best is None or score > best[0]:
                best = (score, float(a), d)
        self.best_score_, self.alpha_, d = best
        coef = (V @ (d[:, None] * B)).T  # (n_targets, n_features)
        self.coef_ = coef
        self.intercept_ = y_mean - coef @ x_mean
        return self

    def decision_function(self, X):
        """``X coef^T + intercept``: one score per class (a single column for two classes)."""
        check_is_fitted(self)
        X = validate_data(self, X, dtype=np.float64, reset=False)
        scores = X @ self.coef_.T + self.intercept_
        return scores.ravel() if scores.shape[1] == 1 else scores

    def predict(self, X):
        """The class of the largest score (for two classes: the second class where the score is > 0)."""
        scores = self.decision_function(X)
        if scores.ndim == 1:
            return self.classes_[(scores > 0).astype(int)]
        return self.classes_[np.argmax(scores, axis=1)]
