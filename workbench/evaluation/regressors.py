"""Regressor specs and their factory: GPR, SVR, KRR, any scikit-learn regressor by dotted name, zoo regressors.

A study names its regressors declaratively (``{kind: gpr}``, ``{kind: svr, grid: {...}}``,
``{kind: sklearn, estimator: sklearn.ensemble.ExtraTreesRegressor}``, ``{kind: zoo, estimator:
ridge}``); :func:`build_regressor` turns one spec into a fresh, seeded, unfitted estimator on
standardised inputs. A dotted name is only imported from inside ``sklearn`` (checked when the
spec is parsed), so a study file cannot import arbitrary code.
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
from pydantic import Field, model_validator
from sklearn.base import is_regressor
from sklearn.gaussian_process.kernels import RBF, ConstantKernel, Matern, RationalQuadratic, WhiteKernel
from sklearn.pipeline import Pipeline
from sklearn.preprocessing import StandardScaler
from sklearn.svm import SVR

from workbench.engine.fingerprint import hash_json
from workbench.engine.stage import StageParams
from workbench.errors import ConfigError
from workbench.estimators.gpr import FastGPRegressor
from workbench.estimators.kernel_ridge import KernelRidge
from workbench.estimators.subsample_search import SubsampleGridSearchRegressor
from workbench.evaluation.models import ModelSpec, build_model

#: Where a bad regressor name is reported (the stage's params key).
_KEY = "stages.regression_vs_classification.regressors"


class KernelSpec(StageParams):
    """The GPR prior covariance: ``amplitude * base(length_scale) [+ WhiteKernel(noise_level)]``."""

    base: Literal["squared_exponential", "matern_1.5", "matern_2.5", "rational_quadratic"] = "squared_exponential"
    ard: bool = True
    """One length scale per feature (automatic relevance determination)."""
    white_noise: bool = True
    length_scale: float = Field(1.0, gt=0)
    noise_level: float = Field(0.1, gt=0)
    amplitude: float = Field(1.0, gt=0)

    def build(self, n_features: int):
        """The scikit-learn kernel (starting hyperparameters; bounds wide enough for standardised inputs)."""
        ls = np.full(n_features, self.length_scale) if self.ard and self.base != "rational_quadratic" else self.length_scale
        bounds = (1e-2, 1e3)
        if self.base == "squared_exponential":
            base = RBF(ls, bounds)
        elif self.base == "rational_quadratic":
            base = RationalQuadratic(self.length_scale, 1.0, bounds)
        else:
            base = Matern(ls, bounds, nu=float(self.base.split("_")[1]))
        kern = ConstantKernel(self.amplitude, (1e-3, 1e3)) * base
        return kern + WhiteKernel(self.noise_level, (1e-6, 1e1)) if self.white_noise else kern

    def n_hyperparameters(self, n_features: int) -> int:
        """Free hyperparameters of :meth:`build` (amplitude, length scales, [alpha], [noise])."""
        lengths = n_features if self.ard and self.base != "rational_quadratic" else 1
        return 1 + lengths + (self.base == "rational_quadratic") + self.white_noise


DEFAULT_GRIDS = {
    "svr": {"C": [10.0, 100.0], "epsilon": [1.0, 5.0], "gamma": [0.5, 2.0]},
    "krr": {"alpha": [0.01, 0.1], "gamma": [0.5, 2.0]},
}


class RegressorSpec(StageParams):
    """One regressor of the study.

    ``kind``: ``gpr`` (FastGPRegressor with the stage's ``kernel``), ``svr`` / ``krr`` (RBF kernel,
    ``grid`` tuned per fit; default grids in ``DEFAULT_GRIDS``), ``sklearn`` (``estimator`` is a
    dotted path inside ``sklearn``, e.g. ``sklearn.ensemble.ExtraTreesRegressor``), or ``zoo``
    (``estimator`` is a zoo regressor name, e.g. ``ridge``). ``params`` go to the estimator.
    """

    kind: Literal["gpr", "svr", "krr", "sklearn", "zoo"]
    label: str | None = None
    estimator: str | None = None
    params: dict[str, Any] = Field(default_factory=dict)
    grid: dict[str, tuple[Any, ...]] | None = None

    @model_validator(mode="after")
    def _check(self) -> RegressorSpec:
        if self.kind in ("sklearn", "zoo") and not self.estimator:
            raise ValueError(f"regressors: kind '{self.kind}' needs 'estimator' (a dotted sklearn path or zoo name)")
        if self.kind == "sklearn" and not str(self.estimator).startswith("sklearn."):
            raise ValueError(f"regressors.estimator must be a path inside 'sklearn.', got {self.estimator!r}")
        if self.kind == "zoo":
            spec = ModelSpec(name=self.estimator, params=self.params)  # raises for an unknown name
            if spec.task != "regression":
                raise ValueError(f"regressors.estimator {self.estimator!r} is a zoo classifier, not a regressor")
        return self

    @property
    def identity(self) -> str:
        """SHA-256 of kind, estimator, params and grid -- not the display label (seeds are keyed on it)."""
        return hash_json({"kind": self.kind, "estimator": self.estimator, "params": self.params,
                          "grid": None if self.grid is None else {k: list(v) for k, v in self.grid.items()}})

    @property
    def display(self) -> str:
        if self.label:
            return self.label
        return {"gpr": "GPR", "svr": "SVR", "krr": "KRR"}.get(self.kind, str(self.estimator).rsplit(".", 1)[-1])


#: The regression baselines shown in every protocol's table (``baselines: true``), never in the tests.
BASELINE_REGRESSORS: tuple[RegressorSpec, ...] = (
    RegressorSpec(kind="zoo", estimator="zero_r_regressor", label="ZeroR (mean)"),
    RegressorSpec(kind="zoo", estimator="median_regressor", label="median (baseline)"),
)


@dataclass(frozen=True)
class RegressorSettings:
    """Stage-wide settings of the factory: the GPR kernel and fast path, the SVR/KRR tuning subsample."""

    kernel: KernelSpec = KernelSpec()
    gpr_fast: bool = True
    """Fast path (True) or exact GPR (False), chosen by the stage (:func:`workbench.estimators.gpr.choose_path`)."""
    gpr_subsample: int = 600
    gpr_restarts: int = 1
    gpr_hyperparameters: Literal["local_blocks", "subsample"] = "local_blocks"
    gpr_block_size: int = 1250
    tune_subsample: int = 1500
    tune_folds: int = 3


def build_regressor(spec: RegressorSpec, settings: RegressorSettings, n_features: int, seed: int):
    """A fresh, seeded, unfitted estimator for one regressor spec (standardised inputs).

    Raises
    ------
    ConfigError
        A ``sklearn`` dotted name that does not exist or is not a regressor.
    """
    if spec.kind == "gpr":
        gpr = FastGPRegressor(settings.kernel.build(n_features), fast=settings.gpr_fast,
                              subsample_size=settings.gpr_subsample,
                              n_restarts_optimizer=settings.gpr_restarts, hyperparameters=settings.gpr_hyperparameters,
                              block_size=settings.gpr_block_size, random_state=seed)
        return Pipeline([("scale", StandardScaler()), ("model", gpr.set_params(**spec.params))])
    if spec.kind in ("svr", "krr"):
        base = SVR(kernel="rbf") if spec.kind == "svr" else KernelRidge(kernel="rbf")
        base.set_params(**spec.params)
        grid = spec.grid if spec.grid is not None else DEFAULT_GRIDS[spec.kind]
        pipe = Pipeline([("scale", StandardScaler()), ("model", base)])
        return SubsampleGridSearchRegressor(pipe, {f"model__{k}": v for k, v in grid.items()},
                                            settings.tune_subsample, settings.tune_folds, seed)
    if spec.kind == "zoo":
        return build_model(ModelSpec(name=spec.estimator, params=spec.params), n_features=n_features, seed=seed)
    module, _, name = spec.estimator.rpartition(".")
    try:
        cls = getattr(importlib.import_module(module), name)
    except (ImportError, AttributeError):
        raise ConfigError(f"{_KEY}: no estimator {spec.estimator!r}") from None
    est = cls()
    if not is_regressor(est):
        raise ConfigError(f"{_KEY}: {spec.estimator!r} is not a regressor")
    extra = {"random_state": seed} if "random_state" in est.get_params() and "random_state" not in spec.params else {}
    return Pipeline([("scale", StandardScaler()), ("model", est.set_params(**spec.params, **extra))])
