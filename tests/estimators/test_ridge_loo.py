"""RidgeLOOClassifier: the PRESS leave-one-out criterion, checked against explicit refits and sklearn."""

from __future__ import annotations

import numpy as np
import pytest
from sklearn.linear_model import Ridge, RidgeClassifierCV

from workbench.estimators.ridge_loo import RidgeLOOClassifier


def _problem(n=60, p=6, k=3, seed=0):
    rng = np.random.default_rng(seed)
    y = rng.integers(0, k, n)
    X = rng.normal(size=(n, p))
    X[:, 0] += y
    return X, y


def test_loo_score_equals_explicit_leave_one_out_refits():
    # Hand check of e_i = (y_i - yhat_i) / (1 - h_ii): refit the ridge (unpenalised intercept) on the
    # other n - 1 rows for every i and average the squared errors on the +-1 targets.
    X, y = _problem(n=25, p=3, k=3)
    Y = np.where(y[:, None] == np.arange(3)[None, :], 1.0, -1.0)
    for a in (0.01, 1.0, 30.0):
        sq = []
        for i in range(len(y)):
            keep = np.arange(len(y)) != i
            r = Ridge(alpha=a).fit(X[keep], Y[keep])
            sq.append((Y[i] - r.predict(X[i:i + 1])[0]) ** 2)
        brute = -float(np.mean(sq))
        got = RidgeLOOClassifier(alphas=(a,)).fit(X, y)
        assert got.best_score_ == pytest.approx(brute, rel=1e-10)
        np.testing.assert_allclose(got.coef_, Ridge(alpha=a).fit(X, Y).coef_, rtol=1e-9, atol=1e-12)


@pytest.mark.parametrize("k", [2, 5])
def test_same_choice_and_coefficients_as_ridge_classifier_cv(k):
    X, y = _problem(n=300, p=40, k=k, seed=k)
    alphas = np.logspace(-3, 3, 10)
    ref = RidgeClassifierCV(alphas=alphas).fit(X, y)
    got = RidgeLOOClassifier(alphas=alphas).fit(X, y)
    assert got.alpha_ == ref.alpha_
    assert got.best_score_ == pytest.approx(ref.best_score_, rel=1e-9)
    assert got.coef_.shape == (1 if k == 2 else k, X.shape[1])  # RidgeClassifier's shape (RidgeClassifierCV ravels k=2)
    np.testing.assert_allclose(got.coef_.ravel(), np.ravel(ref.coef_), atol=1e-10)
    np.testing.assert_allclose(np.ravel(got.intercept_), np.ravel(ref.intercept_), atol=1e-10)
    np.testing.assert_allclose(got.decision_function(X), ref.decision_function(X), atol=1e-9)
    np.testing.assert_array_equal(got.predict(X), ref.predict(X))


def test_string_labels_and_bad_alphas():
    X, y = _problem(n=40, p=4, k=2)
    labels = np.array(["ice", "snow"], object)[y]
    est = RidgeLOOClassifier().fit(X, labels)
    assert set(est.predict(X)) <= {"ice", "snow"}
    with pytest.raises(ValueError, match="alphas must be positive"):
        RidgeLOOClassifier(alphas=(0.0, 1.0)).fit(X, y)
    with pytest.raises(ValueError, match="at least 2 classes"):
        RidgeLOOClassifier().fit(X, np.zeros(len(y)))
