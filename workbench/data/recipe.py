"""The feature recipe: how raw 100 Hz streams become a model's features (paper 000 eqs. 23-26).

The one recipe of the workbench: ``data.features`` of a study file, the feature building of
:func:`workbench.data.features.build_feature_table`, the ``recipe`` of a model file's manifest
and the online estimator's arithmetic all read a :class:`FeatureRecipe`.

Naming (the one place it is written): ``torque_abs`` is ``|T|`` under the same name in the
feature table and in a study; the sliding variance of raw column ``<col>`` is the feature-table
column ``<col>_var`` (:func:`variance_column`) and a study's (and a model's) feature
``var_<col>`` (:func:`variance_feature`).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from pydantic import Field, PrivateAttr, field_validator, model_validator

from workbench.data.spec_model import SpecModel
from workbench.errors import ArtefactError

#: The |T| feature (paper 000 eq. 23); its name is the same in the table and in a study.
TORQUE_ABS = "torque_abs"

#: Default sliding-variance signals (paper 000 eq. 24-26: accel-x, pitch rate, accel-z).
PAPER_VARIANCE_SIGNALS: tuple[str, ...] = ("accel_x", "gyro_y", "accel_z")


def variance_column(signal: str) -> str:
    """The feature table's column of the sliding variance of raw column ``signal``: ``<signal>_var``."""
    return f"{signal}_var"


def variance_feature(signal: str) -> str:
    """A study's (and a model's) name for the sliding variance of ``signal``: ``var_<signal>``."""
    return f"var_{signal}"


def _variance_signal(feature: str) -> str:
    """The raw column of study feature ``var_<col>``; ValueError for any other name but ``torque_abs``."""
    if not feature.startswith("var_") or feature == "var_":
        raise ValueError(f"unknown feature {feature!r}; expected {TORQUE_ABS!r} or 'var_<raw column>' "
                         "(e.g. var_accel_x, var_gyro_y, var_accel_z)")
    return feature.removeprefix("var_")


class FeatureRecipe(SpecModel):
    """How raw single-wheel streams become the modelling table (paper 000 eqs. 23-26).

    Built from a study file's ``data.features`` (``variance_window``, ``features``: ``torque_abs``
    and ``var_<raw column>`` names), or read back from a model file (:meth:`from_dict`), whose
    recipe may name its features freely (``names``).

    Attributes
    ----------
    variance_window : int
        N_w, the trailing window of the sliding variances, in samples (also :attr:`n_window`).
    features : tuple of str
        The model's feature names, in the study's order.
    """

    variance_window: int = Field(30, ge=2, le=10_000, description="N_w, samples in the sliding variance")
    features: tuple[str, ...] = ("torque_abs", "var_accel_x", "var_gyro_y", "var_accel_z")

    # The recipe the features name (derived from ``features``, or read from a model file).
    _abs_torque: bool = PrivateAttr(True)
    _variance_signals: tuple[str, ...] = PrivateAttr(PAPER_VARIANCE_SIGNALS)
    _names: dict[str, str] = PrivateAttr(default_factory=dict)
    _fs: float = PrivateAttr(100.0)

    @field_validator("features")
    @classmethod
    def _known_names(cls, features: tuple[str, ...]) -> tuple[str, ...]:
        for feat in features:
            if feat != TORQUE_ABS:
                _variance_signal(feat)
        return features

    @model_validator(mode="after")
    def _derive(self) -> FeatureRecipe:
        signals = tuple(_variance_signal(f) for f in self.features if f != TORQUE_ABS)
        self._abs_torque = TORQUE_ABS in self.features
        self._variance_signals = signals
        self._names = {variance_column(s): variance_feature(s) for s in signals}
        return self

    # ------------------------------------------------------------------ the recipe

    @property
    def n_window(self) -> int:
        """Trailing window N_w in samples (the study file's ``variance_window``)."""
        return int(self.variance_window)

    @property
    def abs_torque(self) -> bool:
        """Whether ``torque_abs = |T|`` is computed."""
        return self._abs_torque

    @property
    def variance_signals(self) -> tuple[str, ...]:
        """Raw columns whose population variance over the window is computed, in order."""
        return self._variance_signals

    @property
    def names(self) -> dict[str, str]:
        """Feature-table column (``accel_x_var``) -> model feature name (``var_accel_x``); others kept."""
        return dict(self._names)

    @property
    def fs(self) -> float:
        """Sampling rate (Hz) the window was designed for."""
        return self._fs

    def batch_names(self) -> list[str]:
        """Column names :func:`~workbench.data.features.build_feature_table` produces, in its order."""
        return ([TORQUE_ABS] if self.abs_torque else []) + [variance_column(c) for c in self.variance_signals]

    def feature_name(self, batch_name: str) -> str:
        """The model's name of feature-table column ``batch_name``."""
        return self._names.get(batch_name, batch_name)

    def raw_columns(self) -> tuple[str, ...]:
        """Raw signal columns the recipe reads, in the order the online estimator expects them."""
        return (("torque",) if self.abs_torque else ()) + tuple(self.variance_signals)

    # ------------------------------------------------------------------ the model file

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> FeatureRecipe:
        """Read a model file's ``recipe`` (format version 1: ``n_window``, ``abs_torque``,
        ``variance_signals``, optional ``names`` and ``fs``).

        Raises
        ------
        ArtefactError
            A key missing or of the wrong type.
        """
        try:
            n_window = int(d["n_window"])
            abs_torque = bool(d["abs_torque"])
            signals = tuple(str(s) for s in d["variance_signals"])
            names = {str(k): str(v) for k, v in dict(d.get("names") or {}).items()}
            fs = float(d.get("fs", 100.0))
            if n_window < 1:
                raise ValueError(f"n_window must be >= 1, got {n_window}")
        except (KeyError, TypeError, ValueError) as exc:
            raise ArtefactError(f"feature recipe must have n_window, abs_torque, variance_signals (and optional names, "
                                f"fs); got {dict(d)!r} ({exc})", location="recipe") from None
        batch = ([TORQUE_ABS] if abs_torque else []) + [variance_column(c) for c in signals]
        recipe = cls.model_construct(variance_window=n_window, features=tuple(names.get(b, b) for b in batch))
        recipe._abs_torque, recipe._variance_signals, recipe._names, recipe._fs = abs_torque, signals, names, fs
        return recipe

    def to_dict(self) -> dict[str, Any]:
        """The model file's ``recipe`` (format version 1; :meth:`from_dict` reads it back)."""
        return {"n_window": self.n_window, "abs_torque": self.abs_torque,
                "variance_signals": list(self.variance_signals), "names": dict(self._names), "fs": self.fs}
