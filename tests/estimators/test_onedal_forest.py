"""The oneDAL-grown forests: scikit-learn forests once fitted, predicting as oneDAL does."""

import numpy as np
import pytest
from sklearn.datasets import make_classification, make_regression
from sklearn.ensemble import RandomForestClassifier, RandomForestRegressor
from sklearn.tree import DecisionTreeClassifier, DecisionTreeRegressor
from sklearn.utils.estimator_checks import parametrize_with_checks
from sklearnex.ensemble import RandomForestClassifier as FastClassifier
from sklearnex.ensemble import RandomForestRegressor as FastRegressor

from workbench.estimators.onedal_forest import OneDALRandomForestClassifier, OneDALRandomForestRegressor


@pytest.fixture(scope="module")
def classes():
    X, y = make_classification(3000, 5, n_informative=4, n_redundant=0, n_classes=3, random_state=0)
    return X[:2500], y[:2500], X[2500:], y[2500:]


def _no_onedal_state(est) -> bool:
    return all("sklearnex" not in type(v).__module__ and "onedal" not in type(v).__module__
               and "daal" not in type(v).__module__ for v in vars(est).values())


def test_classifier_predicts_as_onedal_and_holds_sklearn_trees(classes):
    Xtr, ytr, Xte, _ = classes
    ours = OneDALRandomForestClassifier(n_estimators=30, random_state=4, n_jobs=1).fit(Xtr, ytr)
    theirs = FastClassifier(n_estimators=30, random_state=4, n_jobs=1).fit(Xtr, ytr)
    np.testing.assert_allclose(ours.predict_proba(Xte), theirs.predict_proba(Xte), atol=1e-12)
    np.testing.assert_array_equal(ours.predict(Xte), theirs.predict(Xte))
    assert isinstance(ours, RandomForestClassifier)
    assert len(ours.estimators_) == 30 and all(type(t) is DecisionTreeClassifier for t in ours.estimators_)
    assert _no_onedal_state(ours)
    assert ours.feature_importances_.shape == (5,) and ours.feature_importances_.sum() == pytest.approx(1.0)


def test_classifier_is_seeded(classes):
    Xtr, ytr, Xte, _ = classes
    a = OneDALRandomForestClassifier(n_estimators=20, random_state=1).fit(Xtr, ytr).predict_proba(Xte)
    b = OneDALRandomForestClassifier(n_estimators=20, random_state=1).fit(Xtr, ytr).predict_proba(Xte)
    c = OneDALRandomForestClassifier(n_estimators=20, random_state=2).fit(Xtr, ytr).predict_proba(Xte)
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)


def test_classifier_accuracy_matches_sklearn_forest(classes):
    """Binned splits vs exact ones: the same kind of forest, so accuracy within a couple of points."""
    Xtr, ytr, Xte, yte = classes
    ours = OneDALRandomForestClassifier(n_estimators=100, random_state=0).fit(Xtr, ytr).score(Xte, yte)
    exact = RandomForestClassifier(n_estimators=100, random_state=0).fit(Xtr, ytr).score(Xte, yte)
    assert abs(ours - exact) < 0.02


def test_string_labels_round_trip(classes):
    Xtr, ytr, Xte, _ = classes
    names = np.array(["high", "low", "moderate"])[ytr]
    m = OneDALRandomForestClassifier(n_estimators=10, random_state=0).fit(Xtr, names)
    assert list(m.classes_) == ["high", "low", "moderate"]
    assert set(m.predict(Xte)) <= set(m.classes_)


def test_regressor_predicts_as_onedal():
    X, y = make_regression(2000, 4, noise=5.0, random_state=0)
    ours = OneDALRandomForestRegressor(n_estimators=25, random_state=3).fit(X[:1500], y[:1500])
    theirs = FastRegressor(n_estimators=25, random_state=3).fit(X[:1500], y[:1500])
    np.testing.assert_allclose(ours.predict(X[1500:]), theirs.predict(X[1500:]), rtol=1e-10, atol=1e-9)
    assert isinstance(ours, RandomForestRegressor)
    assert all(type(t) is DecisionTreeRegressor for t in ours.estimators_)
    assert _no_onedal_state(ours)


def test_multi_output_regressor_is_what_sklearnex_falls_back_to():
    # oneDAL has no multi-output forest: sklearnex fits scikit-learn's; ours goes there directly.
    X, Y = make_regression(800, 4, n_targets=2, noise=5.0, random_state=0)
    ours = OneDALRandomForestRegressor(n_estimators=10, random_state=3).fit(X[:600], Y[:600])
    theirs = FastRegressor(n_estimators=10, random_state=3).fit(X[:600], Y[:600])
    plain = RandomForestRegressor(n_estimators=10, random_state=3).fit(X[:600], Y[:600])
    np.testing.assert_array_equal(ours.predict(X[600:]), theirs.predict(X[600:]))
    np.testing.assert_array_equal(ours.predict(X[600:]), plain.predict(X[600:]))
    assert ours.predict(X[600:]).shape == (200, 2) and _no_onedal_state(ours)


#: Bootstrap resampling is not a reweighting; scikit-learn's own forests fail this check too.
_BOOTSTRAP = "bootstrap draws rows, so weights are not repeated rows (scikit-learn's forests fail it as well)"


@parametrize_with_checks([OneDALRandomForestClassifier(n_estimators=5, random_state=0),
                          OneDALRandomForestRegressor(n_estimators=5, random_state=0)],
                         expected_failed_checks=lambda est: {
                             "check_sample_weight_equivalence_on_dense_data": _BOOTSTRAP,
                             "check_sample_weight_equivalence_on_sparse_data": _BOOTSTRAP})
def test_sklearn_compatible(estimator, check):
    check(estimator)
