"""Study configuration: the typed, strict schema of ``pipelines/*.yaml``.

A study file is parsed once, here, into a frozen :class:`StudyConfig`. Every problem
(unknown key, wrong type, missing required key, bad value) becomes one
:class:`~workbench.errors.ConfigError` naming the file, the key path
(``stages.tuning.n_trials``), what was expected and, for an unknown key, the closest
valid key.

Stage parameters are declared by each stage (its ``Params`` model) and validated here
against the stage registry, so ``stages.<name>`` errors carry the same key paths.

pydantic does the type checking (a well-kept library: no hand-written type validation);
this module only turns its errors into messages a user can act on.
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from pathlib import Path
from typing import Any, Literal

from pydantic import BaseModel, Field, ValidationError, field_validator, model_validator

from workbench.config_errors import _closest, _describe_input, did_you_mean, format_validation_error  # noqa: F401 - re-exported
from workbench.config_sources import (  # noqa: F401 - re-exported: the study schema is workbench.config
    SOURCES,
    STREAM_KINDS,
    AlignConfig,
    AlignMethod,
    AnyStream,
    DataSource,
    RawRunsSource,
    RawStream,
    SimulatedRover,
    SimulatedSingleWheel,
    Source,
    TableSource,
    WindowFeature,
    WindowSpec,
)
from workbench.config_values import Seed, check_dask_address, check_n_jobs, check_optuna_url
from workbench.data.labels import LabelSpec  # noqa: F401 - re-exported
from workbench.data.recipe import FeatureRecipe  # noqa: F401 - re-exported
from workbench.data.spec_model import SpecModel
from workbench.errors import ConfigError
from workbench.study_yaml import read_study_yaml

STUDY_NAME_RE = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.-]{0,79}$")


Strict = SpecModel
"""Base of every config model: unknown keys are errors; instances are immutable (the data layer's
:class:`~workbench.data.spec_model.SpecModel`, the base of the label spec and the feature recipe too)."""


# --------------------------------------------------------------------------- splits, executor


class SplitConfig(Strict):
    """How the shared folds are made (once per study, from the seed)."""

    protocol: Literal[
        "repeated_kfold", "holdout", "repeated_holdout", "dev_cv_test", "group_kfold", "leave_runs_out", "block_kfold"
    ] = "repeated_kfold"
    n_splits: int = Field(10, ge=2, le=100)
    n_repeats: int = Field(10, ge=1, le=100)
    test_size: float = Field(0.3, gt=0, lt=1)
    """Hold-out fraction (``holdout``)."""
    fractions: tuple[float, float, float] = (0.2, 0.6, 0.2)
    """dev / CV / test fractions (``dev_cv_test``, paper 001)."""
    group: str = "run"
    """Column naming the groups for group-aware protocols (``block_kfold``: the block column)."""
    stratify: bool = True
    grouped: bool | None = None
    """``dev_cv_test``: put whole groups (runs) of ``group`` into dev, CV and test, and make the CV folds
    grouped too; ``repeated_holdout``: hold out whole groups in every repetition. Default (None): true
    when the study file names ``group`` explicitly with one of these protocols."""

    @model_validator(mode="before")
    @classmethod
    def _grouped_default(cls, data: Any) -> Any:
        if isinstance(data, Mapping) and data.get("grouped") is None:
            data = {**data, "grouped": data.get("protocol") in ("dev_cv_test", "repeated_holdout")
                    and data.get("group") is not None}
        return data

    @field_validator("fractions")
    @classmethod
    def _fractions_sum_to_one(cls, v: tuple[float, float, float]) -> tuple[float, float, float]:
        if any(f <= 0 for f in v) or abs(sum(v) - 1.0) > 1e-9:
            raise ValueError(f"fractions must be three positive numbers summing to 1, got {list(v)}")
        return v


class ExecutorConfig(Strict):
    """Where fits run: joblib on this machine, or a Dask cluster."""

    backend: Literal["joblib", "dask"] = "joblib"
    n_jobs: int = -1
    address: str | None = None
    """Dask scheduler address ``tcp://host:8786``, or ``local`` to start a LocalCluster."""
    n_workers: int = Field(2, ge=1, le=256)
    """Workers of a ``local`` Dask cluster."""

    @model_validator(mode="after")
    def _dask_needs_address(self) -> ExecutorConfig:
        if self.backend == "dask" and not self.address:
            raise ValueError("executor.address is required when backend is dask ('local' or 'tcp://host:port')")
        return self

    @field_validator("n_jobs", mode="before")
    @classmethod
    def _n_jobs(cls, v: int) -> int:
        return check_n_jobs(v)

    @field_validator("address")
    @classmethod
    def _address(cls, v: str | None) -> str | None:
        return None if v is None else check_dask_address(v)


class OptunaConfig(Strict):
    storage: str | None = None
    """SQLAlchemy URL; default: a SQLite file under ``.workbench/optuna/``."""

    @field_validator("storage")
    @classmethod
    def _url(cls, v: str | None) -> str | None:
        return None if v is None else check_optuna_url(v)


class ReportConfig(Strict):
    title: str | None = None
    max_points: int = Field(5000, ge=100, le=1_000_000)
    """Longest time series drawn in a plot; longer ones are downsampled (and say so)."""


# --------------------------------------------------------------------------- study


class StudyConfig(Strict):
    """One study: data, splits, seed, executor, the stages to run with their params, report options."""

    name: str
    description: str = ""
    seed: Seed = 0
    data: DataSource
    splits: SplitConfig = SplitConfig()
    executor: ExecutorConfig = ExecutorConfig()
    optuna: OptunaConfig = OptunaConfig()
    stages: dict[str, Any] = Field(default_factory=dict)
    report: ReportConfig = ReportConfig()
    source_path: str | None = Field(None, exclude=True)

    @field_validator("name")
    @classmethod
    def _safe_name(cls, v: str) -> str:
        if not STUDY_NAME_RE.fullmatch(v):
            raise ValueError(
                "name must be 1-80 characters of letters, digits, '_', '-' or '.', starting with a letter "
                f"or digit (it names the report folder), got {v!r}"
            )
        return v

    def stage_params(self, name: str) -> BaseModel:
        """The validated params of stage ``name`` (see :func:`load_study`)."""
        return self.stages[name]


# --------------------------------------------------------------------------- loading and errors


def _read_yaml(path: Path) -> Any:
    """The study file's top-level mapping (bounded, strict YAML: :mod:`workbench.study_yaml`)."""
    return read_study_yaml(path)


def parse_study(raw: Any, source: str, registry: Mapping[str, Any]) -> StudyConfig:
    """Validate a parsed study mapping into a :class:`StudyConfig`.

    Parameters
    ----------
    raw
        The mapping read from YAML.
    source
        File name used in error messages.
    registry
        Stage name -> stage spec (anything with a ``Params`` pydantic model). The schema does
        not know the stages; :func:`workbench.study.load_study` passes the built-in ones.
    """
    if not isinstance(raw, Mapping):
        raise ConfigError(f"expected a mapping at the top level, got {type(raw).__name__}", source=source)
    try:
        study = StudyConfig.model_validate({**raw, "source_path": source})
    except ValidationError as exc:
        raise format_validation_error(exc, StudyConfig, raw, source, sources=SOURCES, tags=STREAM_KINDS) from None
    stages_raw = raw.get("stages") or {}
    if not isinstance(stages_raw, Mapping):
        raise ConfigError(
            f"key 'stages' must be a mapping of stage name -> params, got {type(stages_raw).__name__}", source=source
        )
    validated: dict[str, BaseModel] = {}
    for name, params in stages_raw.items():
        if name not in registry:
            hint = _closest(str(name), list(registry))
            msg = f"unknown stage 'stages.{name}'"
            if hint:
                msg += f"; did you mean 'stages.{hint}'?"
            msg += f" Known stages: {', '.join(sorted(registry))}."
            raise ConfigError(msg, source=source)
        spec = registry[name]
        if params is None:
            params = {}
        if not isinstance(params, Mapping):
            raise ConfigError(
                f"key 'stages.{name}' must be a mapping of parameters (or empty), got {_describe_input(params)}",
                source=source,
            )
        try:
            validated[name] = spec.Params.model_validate(params)
        except ValidationError as exc:
            raise format_validation_error(exc, spec.Params, params, source, prefix=("stages", str(name)),
                                          sources=SOURCES) from None
    return study.model_copy(update={"stages": validated})


def load_study(path: str | Path, registry: Mapping[str, Any]) -> StudyConfig:
    """Read and validate a study file against ``registry``. Raises :class:`ConfigError` with a precise message.

    :func:`workbench.study.load_study` is the same with the built-in stages.
    """
    path = Path(path)
    return parse_study(_read_yaml(path), str(path), registry)
