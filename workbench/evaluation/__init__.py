"""Model zoo and the shared fold-evaluation loop every stage uses (one fit per fold, same folds)."""

from workbench.evaluation.cross_validation import FoldScores, complete_folds, cross_validate, fit_predict_holdout
from workbench.evaluation.models import ModelSpec, build_model, model_label

__all__ = ["FoldScores", "complete_folds", "ModelSpec", "build_model", "cross_validate", "fit_predict_holdout", "model_label"]
