"""Model zoo and the shared fold-evaluation loop every stage uses (one fit per fold, same folds)."""

from workbench.evaluation.cross_validation import (
    CVRequest,
    FoldScores,
    complete_folds,
    complete_folds_many,
    cross_validate,
    cross_validate_many,
    fit_predict_holdout,
)
from workbench.evaluation.models import ModelSpec, build_model, model_label

__all__ = ["CVRequest", "FoldScores", "complete_folds", "complete_folds_many", "ModelSpec", "build_model",
           "cross_validate", "cross_validate_many", "fit_predict_holdout", "model_label"]
