"""Error analysis of the final model (paper 001, section V.B.3) on out-of-fold predictions.

Everything here reads the out-of-fold predictions (``FoldScores.oof``) of the shared folds,
pooled over repeats: an *instance* is a (repeat, row) pair, so a confusion matrix of ``r``
repeats over ``n`` rows counts ``n * r`` predictions.

- Confusion matrices (counts, row-normalised) and per-class precision/recall, for the final
  model and every model of the significance stage.
- Error rate against the true slip value, in ``bin_width``-wide bins: are errors concentrated
  at extreme low and extreme high slip, as paper 001 observed?
- Most-misclassified rows: how many (model, repeat) predictions got each row wrong.
- Feature contrast per confusion cell, after LightSide's error-analysis metrics.
- The embedding class: rerun the final model with a fourth class for rows flagged ``embedded``
  on the same folds, and compare with the 3-class run.

The tables and the LightSide contrast definitions: :mod:`workbench.stages._error_tables`; the
embedding class: :mod:`workbench.stages._embedding_class`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import pandas as pd
from pydantic import Field

from workbench.engine.contracts import ScoredModels
from workbench.engine.stage import StageParams, stage
from workbench.errors import ConfigError
from workbench.evaluation import FoldScores
from workbench.stages._embedding_class import EmbeddingComparison, embedding_comparison
from workbench.stages._error_tables import (
    ConfusionInfo,
    class_codes,
    feature_contrast,
    misclassified_rows,
    pooled_confusion,
    slip_analysis,
)
from workbench.stages.context import StageContext
from workbench.stages.decision import DecisionResult


class ErrorAnalysisParams(StageParams):
    """Parameters of the error-analysis stage.

    Attributes
    ----------
    top_n
        Number of most-misclassified rows kept.
    bin_width
        Width of the slip bins (same unit as the continuous target, % slip).
    extreme_bins
        How many populated bins at each end count as "extreme" low/high slip (2 x 5 % = the
        lowest and highest 10 % of the slip range by default).
    concentration_ratio
        An end counts as concentrating errors when its error rate is at least this multiple
        of the middle bins' error rate.
    normalise
        Divide the feature contrasts by the feature's standard deviation (ddof=1) over the
        evaluated rows.
    embedded_column
        Boolean column flagging embedded (stalled) rows; the 4-class rerun needs it.
    embedded_label
        Name of the fourth class.
    """

    top_n: int = Field(50, ge=1)
    bin_width: float = Field(5.0, gt=0)
    extreme_bins: int = Field(2, ge=1)
    concentration_ratio: float = Field(1.5, gt=0)
    normalise: bool = True
    embedded_column: str = "embedded"
    embedded_label: str = "embedded"
    alpha: float = Field(0.05, gt=0, lt=1)
    """Level of the 3- vs 4-class significance verdict."""


@dataclass(frozen=True)
class ErrorAnalysisResult:
    """Everything the error-analysis section shows.

    Attributes
    ----------
    final
        Label of the final model (from the decision stage).
    classes
        Class order.
    confusion
        Label -> ConfusionInfo, the final model first, then the other compared models.
    slip_bins
        Per slip bin: bin_low, bin_high, n_rows, n_predictions, n_errors, error_rate,
        majority_class, zone (``low extreme``/``middle``/``high extreme``); None without a
        continuous target.
    slip_summary
        Error rates of the low extreme, middle and high extreme, and their ratios.
    slip_verdict
        Answer to "are errors concentrated at extreme low and high slip?".
    misclassified
        Top ``top_n`` rows by number of wrong (model, repeat) predictions, with run, t, slip and
        features.
    misclassified_models
        Models whose out-of-fold predictions were counted.
    contrast
        Feature contrast per off-diagonal cell of the final model (LightSide metrics).
    embedding
        The 3- vs 4-class comparison, or None (see ``embedding_note``).
    embedding_note
        Why the embedding comparison was skipped, or what it did.
    """

    final: str
    classes: tuple[str, ...]
    confusion: dict[str, ConfusionInfo]
    slip_bins: pd.DataFrame | None
    slip_summary: dict[str, float]
    slip_verdict: str
    misclassified: pd.DataFrame
    misclassified_models: tuple[str, ...]
    contrast: pd.DataFrame
    embedding: EmbeddingComparison | None
    embedding_note: str
    notes: tuple[str, ...] = field(default=())


@stage("error_analysis", version=1, params=ErrorAnalysisParams)
def error_analysis(ctx: StageContext, params: ErrorAnalysisParams, *, decision: DecisionResult,
                   significance: ScoredModels | None = None,
                   baselines: ScoredModels | None = None) -> ErrorAnalysisResult:
    """Confusions, error vs slip, most-misclassified rows, LightSide feature contrasts, embedding class."""
    ds = ctx.dataset
    if ds.task != "classification" or not ds.classes:
        raise ConfigError("stage 'error_analysis' needs a classification study (data.labels); this one is "
                          f"'{ds.task}'")
    classes = tuple(ds.classes)
    final = decision.chosen
    fs = decision.fold_scores
    y_codes = class_codes(ds.y, classes)
    notes: list[str] = []

    models: dict[str, FoldScores] = {final: fs}
    others = (significance.scores if significance is not None else None) or (
        baselines.scores if baselines is not None else None) or {}
    for lab, other in others.items():
        if lab not in models and other.oof is not None:
            models[lab] = other
    confusion = {lab: pooled_confusion(m, y_codes, classes) for lab, m in models.items()}

    slip = ds.y_continuous
    if slip is not None:
        slip_bins, slip_summary, slip_verdict = slip_analysis(
            fs, y_codes, slip, classes, bin_width=params.bin_width, extreme_bins=params.extreme_bins,
            concentration_ratio=params.concentration_ratio)
    else:
        slip_bins, slip_summary = None, {}
        slip_verdict = "No continuous slip column in the data: error rate against slip cannot be computed."

    misclassified = misclassified_rows(models, y_codes, ds, classes, params.top_n)
    contrast = feature_contrast(fs, y_codes, ds, classes, params.normalise)

    embedding = None
    if params.embedded_column not in ds.frame:
        note = (f"No '{params.embedded_column}' column in the data: the embedding-class comparison (paper 001's "
                "proposed fourth class) is skipped.")
    elif fs.spec.task != "classification":
        note = (f"The final model '{final}' is a regressor discretised by class edges; it cannot predict an "
                "'embedded' class, so the 4-class comparison is skipped.")
    elif not ds.frame[params.embedded_column].fillna(False).astype(bool).any():
        note = f"No row is flagged '{params.embedded_column}': the 4-class comparison is skipped."
    else:
        embedding = embedding_comparison(ctx, fs, embedded_column=params.embedded_column,
                                         embedded_label=params.embedded_label, alpha=params.alpha)
        note = (f"Reran '{final}' with a fourth class '{params.embedded_label}' for the {embedding.n_embedded} rows "
                f"flagged '{params.embedded_column}', on the same shared folds.")
    return ErrorAnalysisResult(final=final, classes=classes, confusion=confusion, slip_bins=slip_bins,
                               slip_summary=slip_summary, slip_verdict=slip_verdict, misclassified=misclassified,
                               misclassified_models=tuple(models), contrast=contrast, embedding=embedding,
                               embedding_note=note, notes=tuple(notes))


STAGE = error_analysis
