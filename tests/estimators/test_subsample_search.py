"""SubsampleGridSearchRegressor: scikit-learn's estimator contract, the subsample, the refit on all rows."""

import numpy as np
import pytest
from sklearn.linear_model import Ridge
from sklearn.model_selection import GridSearchCV, KFold
from sklearn.pipeline import Pipeline
from sklearn.preprocessing import StandardScaler
from sklearn.utils.estimator_checks import parametrize_with_checks

from workbench.estimators.subsample_search import SubsampleGridSearchRegressor


def _ridge_search(**kw):
    pipe = Pipeline([("scale", StandardScaler()), ("model", Ridge())])
    return SubsampleGridSearchRegressor(pipe, {"model__alpha": [0.1, 10.0]}, **{"subsample": 30, "cv": 2, **kw})


@parametrize_with_checks([_ridge_search(random_state=0)])
def test_sklearn_compatible(estimator, check):
    check(estimator)


def test_subsample_search_then_refit_on_all_rows():
    rng = np.random.default_rng(0)
    X = rng.normal(size=(200, 3))
    y = X @ [1.0, -2.0, 0.5] + rng.normal(0, 0.1, 200)
    est = _ridge_search(subsample=50, cv=3, random_state=4).fit(X, y)
    assert est.n_tune_ == 50
    # the same subsample and inner folds by hand: the seeded generator draws the rows, then the fold seed
    g = np.random.default_rng(4)
    rows = g.choice(200, 50, replace=False)
    ref = GridSearchCV(Pipeline([("scale", StandardScaler()), ("model", Ridge())]), {"model__alpha": [0.1, 10.0]},
                       scoring="neg_mean_absolute_error", cv=KFold(3, shuffle=True, random_state=int(g.integers(2**31 - 1))),
                       refit=False).fit(X[rows], y[rows])
    assert est.best_params_ == ref.best_params_ == {"model__alpha": 0.1}
    full = Pipeline([("scale", StandardScaler()), ("model", Ridge(alpha=0.1))]).fit(X, y)
    np.testing.assert_allclose(est.predict(X[:5]), full.predict(X[:5]))


def test_fewer_rows_than_subsample_tunes_on_all():
    X = np.arange(40, dtype=float).reshape(20, 2)
    est = _ridge_search(subsample=100).fit(X, X[:, 0])
    assert est.n_tune_ == 20


@pytest.mark.parametrize("kw, message", [({"subsample": 1}, "subsample must be an integer >= 2"),
                                         ({"cv": 1.5}, "cv must be an integer >= 2")])
def test_bad_params_name_the_parameter(kw, message):
    with pytest.raises(ValueError, match=message):
        _ridge_search(**kw).fit(np.zeros((10, 2)), np.arange(10.0))
