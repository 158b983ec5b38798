"""What a deployed model reads and writes: its feature recipe and its input/output schema.

The recipe (:class:`FeatureRecipeSpec`) is the model file's record of how raw 100 Hz streams
become the model's features; the schema (:class:`ModelSchema`) names the columns it reads and
the outputs it writes. Both are plain data, read back from the model file's manifest.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from workbench.data.features import TORQUE_ABS, parse_study_features, variance_column
from workbench.errors import ArtefactError


@dataclass(frozen=True)
class FeatureRecipeSpec:
    """How raw 100 Hz streams become the model's features (paper 000 eqs. 23-26).

    Attributes
    ----------
    n_window : int
        Trailing window N_w of the sliding variances, in samples.
    abs_torque : bool
        Whether ``torque_abs = |T|`` is computed.
    variance_signals : tuple of str
        Raw columns whose population variance over the window is computed.
    names : dict
        Batch column name (``accel_x_var``, ``torque_abs``) -> feature name in the model's table
        (``var_accel_x``); names not listed are kept as they are.
    fs : float
        Sampling rate the window was designed for (Hz).
    """

    n_window: int
    abs_torque: bool
    variance_signals: tuple[str, ...]
    names: dict[str, str] = field(default_factory=dict)
    fs: float = 100.0

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> FeatureRecipeSpec:
        try:
            return cls(n_window=int(d["n_window"]), abs_torque=bool(d["abs_torque"]),
                       variance_signals=tuple(str(s) for s in d["variance_signals"]),
                       names={str(k): str(v) for k, v in dict(d.get("names") or {}).items()},
                       fs=float(d.get("fs", 100.0)))
        except (KeyError, TypeError, ValueError) as exc:
            raise ArtefactError(f"feature recipe must have n_window, abs_torque, variance_signals (and optional names, "
                                f"fs); got {dict(d)!r} ({exc})", location="recipe") from None

    def to_dict(self) -> dict[str, Any]:
        return {"n_window": self.n_window, "abs_torque": self.abs_torque,
                "variance_signals": list(self.variance_signals), "names": dict(self.names), "fs": self.fs}

    def batch_names(self) -> list[str]:
        """Column names :func:`~workbench.data.features.build_feature_table` produces, in its order."""
        return ([TORQUE_ABS] if self.abs_torque else []) + [variance_column(c) for c in self.variance_signals]

    def feature_name(self, batch_name: str) -> str:
        return self.names.get(batch_name, batch_name)

    def raw_columns(self) -> tuple[str, ...]:
        """Raw signal columns the recipe reads, in the order the online estimator expects them."""
        return (("torque",) if self.abs_torque else ()) + tuple(self.variance_signals)


def recipe_from_feature_recipe(recipe) -> dict[str, Any]:
    """The artefact recipe dict of a study's ``data.features`` (:class:`workbench.config.FeatureRecipe`).

    Mirrors :func:`workbench.data.sources.simulated_single_wheel`: ``var_<col>`` is the sliding
    variance of raw column ``<col>`` (batch name ``<col>_var``), ``torque_abs`` is ``|T|``.
    """
    parsed = parse_study_features(recipe.features)
    return {"n_window": int(recipe.variance_window), "abs_torque": parsed.abs_torque,
            "variance_signals": list(parsed.variance_signals), "names": dict(parsed.names), "fs": 100.0}


@dataclass(frozen=True)
class ModelSchema:
    """What a deployed model reads and writes.

    Attributes
    ----------
    features : tuple of str
        Feature columns of a feature table, in the estimator's order.
    raw_columns : tuple of str or None
        Raw columns a raw run needs (None when the model was trained on a user's feature table
        without a recipe); the online estimator's array column order.
    n_window : int or None
        Samples before the first estimate of a run.
    outputs : tuple of str
        Columns :meth:`DeployedModel.predict_table` writes.
    """

    features: tuple[str, ...]
    raw_columns: tuple[str, ...] | None
    n_window: int | None
    outputs: tuple[str, ...]
