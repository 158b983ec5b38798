"""Model zoo and the shared fold-evaluation loop every stage uses (one fit per fold, same folds)."""

from workbench.evaluation.cross_validation import (
    CVRequest,
    FoldScores,
    cross_validate,
    cross_validate_many,
    fit_predict_holdout,
)
from workbench.evaluation.fit_store import FitStore
from workbench.evaluation.fold_completion import complete_folds, complete_folds_many
from workbench.evaluation.models import ModelSpec, build_model, model_label

__all__ = ["CVRequest", "FitStore", "FoldScores", "complete_folds", "complete_folds_many", "ModelSpec", "build_model",
           "cross_validate", "cross_validate_many", "fit_predict_holdout", "model_label"]
