"""Deploying the chosen model, one wing without a circle.

- :mod:`~workbench.deploy.schema`: the input/output schema of a model (its feature recipe is
  :class:`workbench.data.recipe.FeatureRecipe`);
- :mod:`~workbench.deploy.model`: :class:`DeployedModel`, predicting feature tables and raw runs;
- :mod:`~workbench.deploy.artefact`: the ``.wbm`` model file (``export_model`` / ``load_model``);
- :mod:`~workbench.deploy.fast_path`: the per-sample path (:func:`compile_row_predictor`);
- :mod:`~workbench.deploy.online`: :class:`OnlineSlipEstimator`, the streaming estimator;
- ``commands``, ``window_stream``, ``onnx_export``, ``seal``: the CLI side;
- :mod:`~workbench.deploy.decision_export`: ``export_decision``, a study's chosen model as a model
  file (imported by the CLI only, so the runtime side does not load the stages).

Imports point one way: schema <- model <- artefact; model <- fast_path <- online.
"""

from workbench.deploy.artefact import (
    export_model,
    file_sha256,
    load_model,
    read_manifest,
)
from workbench.deploy.fast_path import compile_row_predictor
from workbench.deploy.model import DeployedModel
from workbench.deploy.schema import ModelSchema
from workbench.stats.gaussian import gaussian_class_probabilities

__all__ = [
    "DeployedModel",
    "ModelSchema",
    "compile_row_predictor",
    "export_model",
    "file_sha256",
    "gaussian_class_probabilities",
    "load_model",
    "read_manifest",
]
