"""scikit-learn's estimator contract (DiscretisedRegressor is left out: it needs a continuous y)."""

from sklearn.utils.estimator_checks import parametrize_with_checks

from workbench.estimators import OneRClassifier, PairwiseLinearSVC, ZeroRClassifier
from workbench.estimators.ridge_loo import RidgeLOOClassifier


@parametrize_with_checks([ZeroRClassifier(), OneRClassifier(), OneRClassifier(min_bucket_size=1),
                          PairwiseLinearSVC(random_state=0), RidgeLOOClassifier()])
def test_sklearn_compatible(estimator, check):
    check(estimator)
