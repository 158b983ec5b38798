"""Export a study's chosen model: the decision stage's result as a verified model file.

The adapter from a study (its decision result, dataset and config) to
:func:`~workbench.deploy.artefact.export_model`: the features, classes and class edges, the
feature recipe the study's source declares, the metrics and the data fingerprint.
"""

from __future__ import annotations

from pathlib import Path

from workbench.config import StudyConfig
from workbench.data.dataset import Dataset
from workbench.deploy.artefact import export_model
from workbench.evaluation.models import model_input
from workbench.stages.decision import DecisionResult


def export_decision(path: str | Path, decision: DecisionResult, dataset: Dataset, *,
                    config: StudyConfig | None = None, key_file: str | Path | None = None) -> Path:
    """Export the decision stage's chosen model (adapter over :class:`workbench.stages.decision.DecisionResult`).

    Reads ``decision.estimator``, ``.features``, ``.spec``, ``.test_metrics`` / ``.cv_summary``;
    classes, edges, task and fingerprint come from the study's ``dataset``, the feature recipe
    from ``config.data.feature_recipe`` when the source declares one (a user's feature table has
    none: the artefact then predicts feature tables only).
    """
    recipe = None
    data = config.data if config is not None else None
    features = tuple(decision.features)
    if model_input(decision.spec) != "features" and dataset.windows is not None:
        # A raw-window model reads [features | window]: its window columns are named <channel>@<k>
        # (workbench.deploy.window_stream reads the layout back); it has no variance recipe.
        features = features + dataset.windows.names()
    elif data is not None and data.feature_recipe is not None:  # the source declares its recipe
        recipe = data.feature_recipe.to_dict()
    metrics = {"cv": dict(decision.cv_summary or {}),
               "test": dict(decision.test_metrics) if decision.test_metrics else None,
               "metric": decision.metric, "chosen": decision.chosen}
    return export_model(
        path, estimator=decision.estimator, features=features,
        classes=tuple(dataset.classes) if dataset.classes else None,
        class_edges=tuple(dataset.class_edges) if dataset.class_edges else None,
        recipe=recipe, task=dataset.task, metrics=metrics, data_fingerprint=dataset.fingerprint,
        study=config.name if config is not None else None, spec=decision.spec, simulated=bool(dataset.simulated),
        key_file=key_file,
    )
