"""scikit-learn-compatible estimators: Weka-style baselines and the discretised regressor."""

from workbench.estimators.batched_mlp import BatchedMLPClassifier
from workbench.estimators.discretised import DiscretisedRegressor, discretise
from workbench.estimators.one_r import OneRClassifier, OneRRule
from workbench.estimators.pairwise_svm import PairwiseLinearSVC
from workbench.estimators.zero_r import ZeroRClassifier

__all__ = ["BatchedMLPClassifier", "DiscretisedRegressor", "OneRClassifier", "OneRRule", "PairwiseLinearSVC", "ZeroRClassifier", "discretise"]
