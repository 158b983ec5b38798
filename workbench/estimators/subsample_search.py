"""Grid search on a seeded subsample, refit on all rows: ``SubsampleGridSearchRegressor``.

Kernel methods cost ``O(n^2)`` (SVR) to ``O(n^3)`` (kernel ridge) per fit, so a full grid search
with inner cross-validation on ~10^4 rows is the dominant cost of a study that tunes them inside
every outer fold. This meta-estimator runs scikit-learn's ``GridSearchCV`` (inner shuffled
K-fold, scored by mean absolute error) on a seeded subsample of the training rows only, then refits
the best setting once on every training row. No test row is ever seen.
"""

from __future__ import annotations

import numpy as np
from sklearn.base import BaseEstimator, RegressorMixin, clone
from sklearn.model_selection import GridSearchCV, KFold
from sklearn.utils.validation import check_is_fitted, validate_data


class SubsampleGridSearchRegressor(RegressorMixin, BaseEstimator):
    """Grid search with inner K-fold CV (MAE) on a seeded subsample, then a refit on all rows.

    Parameters
    ----------
    estimator : regressor
        The model to tune (e.g. a scaler + SVR pipeline); cloned, never fitted in place.
    grid : dict of str -> sequence
        Parameter name (as ``estimator.set_params`` takes it) -> candidate values.
    subsample : int, default=1500
        Rows (drawn without replacement, seeded) the grid search runs on; all rows when fewer.
    cv : int, default=3
        Inner folds of the grid search.
    random_state : int or None, default=None
        Seeds the subsample and the inner folds.

    Attributes
    ----------
    best_params_ : dict
        The grid point with the lowest inner-CV mean absolute error.
    n_tune_ : int
        Rows the grid search ran on.
    best_estimator_ : regressor
        ``estimator`` with ``best_params_``, fitted on all rows.
    n_features_in_ : int
    """

    def __init__(self, estimator, grid, subsample: int = 1500, cv: int = 3, random_state=None):
        self.estimator = estimator
        self.grid = grid
        self.subsample = subsample
        self.cv = cv
        self.random_state = random_state

    def fit(self, X, y):
        """Grid-search ``grid`` on the subsample, then fit the best setting on all of ``X, y``."""
        if isinstance(self.subsample, bool) or not isinstance(self.subsample, int | np.integer) or self.subsample < 2:
            raise ValueError(f"subsample must be an integer >= 2; received {self.subsample!r}")
        if isinstance(self.cv, bool) or not isinstance(self.cv, int | np.integer) or self.cv < 2:
            raise ValueError(f"cv must be an integer >= 2; received {self.cv!r}")
        X, y = validate_data(self, X, y, y_numeric=True)
        rng = np.random.default_rng(self.random_state)
        rows = np.arange(len(y)) if len(y) <= self.subsample else rng.choice(len(y), self.subsample, replace=False)
        search = GridSearchCV(
            clone(self.estimator), {k: list(v) for k, v in self.grid.items()}, scoring="neg_mean_absolute_error",
            cv=KFold(self.cv, shuffle=True, random_state=int(rng.integers(2**31 - 1))), n_jobs=1, refit=False,
        ).fit(X[rows], y[rows])
        self.best_params_ = search.best_params_
        self.n_tune_ = len(rows)
        self.best_estimator_ = clone(self.estimator).set_params(**search.best_params_).fit(X, y)
        return self

    def predict(self, X):
        """Predictions of the refitted best estimator."""
        check_is_fitted(self)
        return self.best_estimator_.predict(validate_data(self, X, reset=False))
