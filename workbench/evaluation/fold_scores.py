"""The result of cross-validating one model: per-fold scores and out-of-fold predictions."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from workbench.evaluation.models import ModelSpec


@dataclass(frozen=True)
class FoldScores:
    """Per-fold results of one model on the shared folds.

    ``oof[r, i]`` is the class code (index into ``labels``) predicted for row ``i`` in repeat
    ``r`` when row ``i`` was in a test fold of that repeat, else -1. ``oof_value`` holds the
    continuous prediction of regressors (NaN elsewhere).
    """

    label: str
    spec: ModelSpec
    metrics: dict[str, np.ndarray]
    fit_seconds: np.ndarray
    predict_seconds: np.ndarray
    oof: np.ndarray | None
    oof_value: np.ndarray | None
    labels: tuple[str, ...] | None
    features: tuple[str, ...]
    n_train: np.ndarray = field(repr=False, default=None)
    n_test: np.ndarray = field(repr=False, default=None)
    fold_ids: tuple[int, ...] = ()
    """Indices into ``splits.folds`` of the folds scored, in the order of the per-fold arrays."""

    def mean(self, metric: str) -> float:
        return float(np.mean(self.metrics[metric]))

    def std(self, metric: str) -> float:
        return float(np.std(self.metrics[metric], ddof=1)) if len(self.metrics[metric]) > 1 else 0.0

    def summary(self, metrics: tuple[str, ...] | None = None) -> dict[str, Any]:
        names = metrics or tuple(self.metrics)
        out: dict[str, Any] = {"model": self.label}
        for m in names:
            out[f"{m}_mean"] = self.mean(m)
            out[f"{m}_std"] = self.std(m)
        out["fit_seconds"] = float(np.mean(self.fit_seconds))
        out["predict_seconds"] = float(np.mean(self.predict_seconds))
        return out
