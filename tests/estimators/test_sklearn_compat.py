"""scikit-learn's estimator contract (DiscretisedRegressor is left out: it needs a continuous y)."""

from sklearn.utils.estimator_checks import parametrize_with_checks

from workbench.estimators import OneRClassifier, PairwiseLinearSVC, ZeroRClassifier


@parametrize_with_checks([ZeroRClassifier(), OneRClassifier(), OneRClassifier(min_bucket_size=1),
                          PairwiseLinearSVC(random_state=0)])
def test_sklearn_compatible(estimator, check):
    check(estimator)
