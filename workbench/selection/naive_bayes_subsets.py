"""Gaussian naive Bayes on many feature subsets of the same folds, without refitting per subset.

Gaussian naive Bayes (scikit-learn's :class:`~sklearn.naive_bayes.GaussianNB`) scores a row ``x``
for class ``c`` by its joint log-likelihood over the subset ``S`` of columns::

    jll_c(x) = log(pi_c) - 1/2 sum_{j in S} log(2 pi v_cj) - 1/2 sum_{j in S} (x_j - m_cj)^2 / v_cj
    v_cj     = var_c(x_j) + eps_S,    eps_S = var_smoothing * max_{j in S} var(x_j)

(``pi_c`` the class frequency of the training rows, ``m_cj`` and ``var_c(x_j)`` the class mean and
population variance of column ``j``, ``var(x_j)`` the variance of column ``j`` over all training
rows; ``GaussianNB._partial_fit`` and ``_joint_log_likelihood``). Every term is a per-column
quantity of the fold's training rows except ``eps_S``, a maximum over the subset's columns. So the
class means and variances are computed once per fold for every candidate column, and a subset's
predictions cost one pass over its columns of the test rows -- the wrapper's SFFS evaluates
thousands of subsets on the same folds.

Exactness: the per-column statistics are those ``GaussianNB.fit`` computes, but numpy may sum them
in another order on a sub-matrix than on the full one (a few units in the last place). A prediction
could only differ where two classes' log-likelihoods are that close, so a (subset, fold) with any
test row whose two best classes lie within ``1e-8 * (1 + |jll|)`` of each other is predicted by a
real ``GaussianNB`` fit instead (``n_refits`` counts them). The predictions are therefore those of
``GaussianNB().fit(X[train][:, S], y[train]).predict(X[test][:, S])`` (tested on random subsets).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from sklearn.naive_bayes import GaussianNB

#: Relative margin under which two classes' log-likelihoods count as tied (see the module docstring).
TIE_MARGIN = 1e-8


@dataclass(frozen=True)
class _FoldStats:
    classes: np.ndarray
    """Class codes present in the fold's training rows (sorted, as ``GaussianNB.classes_``)."""
    log_prior: np.ndarray
    theta: np.ndarray
    """(n_classes, n_columns) class means."""
    var: np.ndarray
    """(n_classes, n_columns) class population variances (without smoothing)."""
    total_var: np.ndarray
    """(n_columns,) variance of each column over the training rows (for ``eps_S``)."""
    X_test: np.ndarray


class GaussianNBSubsets:
    """Predictions of ``GaussianNB(var_smoothing=...)`` for any column subset on fixed folds.

    Parameters
    ----------
    X : ndarray of shape (n_samples, n_columns)
        Every candidate column.
    y : ndarray of shape (n_samples,)
        Class labels (any sortable labels; predictions are returned as these labels).
    folds : sequence of (train_rows, test_rows)
        The folds; statistics are computed once per fold from its training rows.
    var_smoothing : float, default=1e-9
        ``GaussianNB``'s parameter of the same name.
    """

    def __init__(self, X: np.ndarray, y: np.ndarray, folds: Sequence[tuple[np.ndarray, np.ndarray]],
                 var_smoothing: float = 1e-9):
        self.X = np.asarray(X, dtype=np.float64)
        self.y = np.asarray(y)
        self.folds = [(np.asarray(tr), np.asarray(te)) for tr, te in folds]
        self.var_smoothing = float(var_smoothing)
        self.n_refits = 0
        self._stats = [self._fold_stats(tr, te) for tr, te in self.folds]

    def _fold_stats(self, train: np.ndarray, test: np.ndarray) -> _FoldStats:
        Xtr, ytr = self.X[train], self.y[train]
        classes, counts = np.unique(ytr, return_counts=True)
        theta = np.empty((len(classes), self.X.shape[1]))
        var = np.empty_like(theta)
        for i, c in enumerate(classes):
            Xc = Xtr[ytr == c]
            var[i] = np.var(Xc, axis=0)
            theta[i] = np.mean(Xc, axis=0)
        prior = counts / counts.sum()
        return _FoldStats(classes, np.log(prior), theta, var, np.var(Xtr, axis=0), self.X[test])

    def predict(self, fold: int, columns: Sequence[int]) -> np.ndarray:
        """Test-row predictions of fold ``fold`` from the columns ``columns`` (indices into ``X``)."""
        cols = np.asarray(columns, dtype=np.intp)
        s = self._stats[fold]
        eps = self.var_smoothing * np.max(s.total_var[cols])
        v = s.var[:, cols] + eps
        Xt = s.X_test[:, cols]
        jll = np.empty((Xt.shape[0], len(s.classes)))
        for i in range(len(s.classes)):
            jll[:, i] = (s.log_prior[i] - 0.5 * np.sum(np.log(2.0 * np.pi * v[i]))
                         - 0.5 * np.sum((Xt - s.theta[i, cols]) ** 2 / v[i], axis=1))
        if not np.all(np.isfinite(jll)):  # a zero variance: leave the edge cases to GaussianNB itself
            return self._refit(fold, cols)
        if jll.shape[1] > 1:
            top2 = np.partition(jll, jll.shape[1] - 2, axis=1)[:, -2:]
            if np.any(top2[:, 1] - top2[:, 0] <= TIE_MARGIN * (1.0 + np.abs(top2[:, 1]))):
                return self._refit(fold, cols)
        return s.classes[np.argmax(jll, axis=1)]

    def _refit(self, fold: int, cols: np.ndarray) -> np.ndarray:
        self.n_refits += 1
        train, test = self.folds[fold]
        Xs = np.ascontiguousarray(self.X[:, cols])
        est = GaussianNB(var_smoothing=self.var_smoothing).fit(Xs[train], self.y[train])
        return est.predict(Xs[test])


__all__ = ["GaussianNBSubsets", "TIE_MARGIN"]
