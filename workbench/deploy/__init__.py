"""Deploying the chosen model: a verified artefact, batch prediction, and the CLI commands.

``export_model`` / ``load_model`` (:mod:`workbench.deploy.artefact`) write and verify the ``.wbm``
artefact; :class:`DeployedModel` (:mod:`workbench.deploy.predict`) predicts feature tables and raw
runs; the online estimator is :class:`workbench.online.OnlineSlipEstimator`.
"""

from workbench.deploy.artefact import (
    FeatureRecipeSpec,
    ModelSchema,
    export_decision,
    export_model,
    file_sha256,
    load_model,
    read_manifest,
    recipe_from_feature_recipe,
)
from workbench.deploy.predict import DeployedModel, compile_row_predictor, gaussian_class_probabilities

__all__ = [
    "DeployedModel",
    "FeatureRecipeSpec",
    "ModelSchema",
    "compile_row_predictor",
    "export_decision",
    "export_model",
    "file_sha256",
    "gaussian_class_probabilities",
    "load_model",
    "read_manifest",
    "recipe_from_feature_recipe",
]
