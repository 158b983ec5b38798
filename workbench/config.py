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
from typing import Annotated, Any, Literal

import pydantic
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator

from workbench.config_bags import BagStream, LabelTopic
from workbench.config_errors import _closest, _describe_input, did_you_mean, format_validation_error  # noqa: F401 - re-exported
from workbench.config_values import Seed, check_dask_address, check_n_jobs, check_optuna_url
from workbench.data.labels import LabelSpec
from workbench.data.recipe import FeatureRecipe
from workbench.errors import ConfigError
from workbench.study_yaml import read_study_yaml

STUDY_NAME_RE = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.-]{0,79}$")


class Strict(BaseModel):
    """Base of every config model: unknown keys are errors; instances are immutable."""

    model_config = ConfigDict(extra="forbid", frozen=True, protected_namespaces=())


# --------------------------------------------------------------------------- data sources


class Source(Strict):
    """Base of the data sources: each declares whether it computes features by a recipe."""

    @property
    def feature_recipe(self) -> FeatureRecipe | None:
        """The recipe by which this source turns raw streams into features; None for a feature table."""
        return None


class SimulatedSingleWheel(Source):
    """The built-in terramechanics simulator of the MIT single-wheel testbed (simulated data)."""

    source: Literal["simulated_single_wheel"]
    runs: int = Field(10, ge=1, le=10_000)
    seed: Seed | None = None
    """Simulator seed; defaults to the study seed."""
    scale: float = Field(1.0, gt=0, le=1000)
    """Multiply the run length (large-data mode)."""
    soil: str = "jlu_mars2"
    features: FeatureRecipe = FeatureRecipe()
    labels: LabelSpec = LabelSpec()

    @model_validator(mode="after")
    def _embedded_is_reserved(self) -> SimulatedSingleWheel:
        # The simulator always derives the embedded class (the ``embedded`` column), whether or not
        # it is a target class, so the name is never free here.
        if "embedded" in self.labels.names:
            raise ValueError("labels.names: 'embedded' is reserved for the embedding class")
        return self

    @property
    def feature_recipe(self) -> FeatureRecipe | None:
        return self.features


class TableSource(Source):
    """A feature table supplied by the user: CSV, Parquet or ARFF."""

    source: Literal["table"]
    path: str
    target: str
    features: tuple[str, ...] | None = None
    task: Literal["classification", "regression"] = "classification"
    labels: LabelSpec | None = None
    """When the target is continuous slip (percent), discretise it by these edges."""
    continuous_target: str | None = None
    """Optional continuous column kept beside a class target (error-vs-slip plots)."""
    drop_out_of_range: bool = False
    """Old spelling of ``out_of_range: drop`` (kept for existing study files)."""
    out_of_range: Literal["keep", "clip", "drop", "error"] | None = None
    """What to do with target values outside ``slip_range`` (real slip is often negative or above 100 %:
    skid, braking, reversal). ``keep`` (the default): keep every row; the class bins are open-ended, so a
    value below the first edge is the first class and one at or above the last edge the last class.
    ``clip``: clamp the values to ``slip_range``. ``drop``: remove the rows (paper 001's cleaning; counted
    in the report). ``error``: refuse the table, naming the first such row. Every choice is reported."""
    slip_range: tuple[float, float] = (0.0, 100.0)
    """The range ``out_of_range`` refers to, in the target's unit (percent)."""
    group: str | None = None
    """Column naming the runs (kept out of the features; the column of group-aware splits). Default:
    ``run`` when the table has it."""
    classes: tuple[str, ...] | None = None
    """Class order of a class target (e.g. ``[low, moderate, high]``); a label not listed is an error.
    Default: the ARFF/Parquet declaration, else numbers by value, else alphabetical."""
    other_classes: Literal["error", "drop"] = "error"
    """Rows whose label is not in ``classes``: ``error`` (default) refuses the table naming the first
    such row; ``drop`` removes them, restricting the study to the listed classes (counted in the report)."""

    @model_validator(mode="after")
    def _range_policy(self) -> TableSource:
        lo, hi = self.slip_range
        if not lo < hi:
            raise ValueError(f"slip_range must be [low, high] with low < high, got [{lo:g}, {hi:g}]")
        if self.drop_out_of_range and self.out_of_range not in (None, "drop"):
            raise ValueError(f"drop_out_of_range: true contradicts out_of_range: {self.out_of_range}; keep one")
        return self

    @property
    def range_policy(self) -> str:
        """The effective ``out_of_range`` policy (``drop_out_of_range: true`` means ``drop``)."""
        return self.out_of_range or ("drop" if self.drop_out_of_range else "keep")

    @field_validator("features")
    @classmethod
    def _some_features(cls, v: tuple[str, ...] | None) -> tuple[str, ...] | None:
        if v is not None and not v:
            raise ValueError("features is an empty list; list the feature columns, or leave the key out "
                             "(or null) to use every numeric column")
        return v


class RawStream(Strict):
    """One stream (file) of a raw run: which file, which columns, which time column."""

    pattern: str
    """File name inside a class folder, with ``{run}`` standing for the run id (``imu_{run}.csv``)."""
    columns: tuple[str, ...]
    """Signal columns kept (feature channels); names must be unique across the streams."""
    time: str = "time"
    """Time column in seconds; must strictly increase."""

    @field_validator("pattern")
    @classmethod
    def _has_run(cls, v: str) -> str:
        if v.count("{run}") != 1 or "/" in v or "\\" in v:
            raise ValueError(f"pattern must be a file name containing '{{run}}' exactly once (e.g. 'imu_{{run}}.csv'), got {v!r}")
        return v

    @field_validator("columns")
    @classmethod
    def _some_columns(cls, v: tuple[str, ...]) -> tuple[str, ...]:
        if not v or len(set(v)) != len(v):
            raise ValueError(f"columns must be a non-empty list of distinct names, got {list(v)}")
        return v


def _stream_kind(value: Any) -> str:
    if isinstance(value, Mapping):
        return "bag_stream" if "topic" in value else "file_stream"
    return "bag_stream" if isinstance(value, BagStream) else "file_stream"


#: Discriminator tags of a raw-runs stream (dropped from error locations).
STREAM_KINDS = ("bag_stream", "file_stream")
AnyStream = Annotated[
    Annotated[RawStream, pydantic.Tag("file_stream")] | Annotated[BagStream, pydantic.Tag("bag_stream")],
    pydantic.Discriminator(_stream_kind),
]


AlignMethod = Literal["nearest", "linear", "cubic"]


class AlignConfig(Strict):
    """How the streams of one run are put on one time grid (``scipy.interpolate``)."""

    reference: str
    """Stream whose time stamps form the grid (or whose span it covers when ``rate`` is set)."""
    method: AlignMethod = "linear"
    """Nearest sample, linear or cubic-spline interpolation of the other streams onto the grid."""
    per_stream: dict[str, AlignMethod] = Field(default_factory=dict)
    """Method overrides by stream name (e.g. ``{pro: nearest}``: hold a 6.5 Hz stream's samples)."""
    rate: float | None = Field(None, gt=0, le=100_000)
    """Grid rate in Hz; default: the reference stream's own samples."""


class WindowSpec(Strict):
    """Moving windows cut from the aligned runs (optionally inside fixed blocks)."""

    length_s: float = Field(1.7, gt=0)
    stride_s: float = Field(0.1, gt=0)
    per_class_stride: bool = False
    """Widen the stride per class so that every class gets about as many windows as the smallest."""
    block_s: float | None = Field(None, gt=0)
    """Cut each run into non-overlapping blocks of this length (tail dropped); windows stay inside one block."""

    @model_validator(mode="after")
    def _window_fits_block(self) -> WindowSpec:
        if self.block_s is not None and self.length_s > self.block_s:
            raise ValueError(f"windows.length_s ({self.length_s}) must not exceed windows.block_s ({self.block_s})")
        return self


#: Per-channel window features (workbench.data.window_features.ALL_FEATURES).
WindowFeature = Literal["mean", "std", "min", "max", "skew", "kurtosis", "rms", "welch_bands", "spectral_centroid"]


class RawRunsSource(Source):
    """Multi-rate raw robot logs: one folder per class, several streams per run (e.g. BorealTC)."""

    source: Literal["raw_runs"]
    path: str
    """Root folder; ``${VAR:-default}`` is expanded (the default applies when VAR is unset or empty)."""
    streams: dict[str, AnyStream]
    """File streams (``pattern``/``columns``/``time``) or, when every run is a ROS bag, bag streams
    (``topic``/``type``/``fields``/``time``; see :class:`BagStream`)."""
    label_from: Literal["folder", "topic"] = "folder"
    """Where the class label comes from: the name of the run's folder under ``path``, or (bags only)
    the topic named by ``label_topic``."""
    label_topic: LabelTopic | None = None
    """With ``label_from: topic``: the topic and field holding each bag's class label."""
    classes: tuple[str, ...] | None = None
    """Folders (classes) to use, in this order; default every folder, sorted."""
    align: AlignConfig
    windows: WindowSpec = WindowSpec()
    features: tuple[WindowFeature, ...] = (
        "mean", "std", "skew", "kurtosis", "rms", "min", "max", "welch_bands", "spectral_centroid",
    )
    """Per-channel window features (see :mod:`workbench.data.window_features`)."""
    spectral_streams: tuple[str, ...] | None = None
    """Streams whose channels get the spectral features; default the reference stream."""
    bands: tuple[tuple[float, float], ...] = ((0.0, 2.0), (2.0, 5.0), (5.0, 10.0), (10.0, 20.0), (20.0, 50.0))
    """Frequency bands (Hz, [low, high)) of ``welch_bands``."""
    published: str | None = None
    """Optional CSV of published figures to show beside the results (``model``, ``accuracy_pct``, ``source``...)."""

    @model_validator(mode="after")
    def _consistent(self) -> RawRunsSource:
        if not self.streams:
            raise ValueError("streams: expected at least one stream")
        names = list(self.streams)
        kinds = {name: isinstance(st, BagStream) for name, st in self.streams.items()}
        if len(set(kinds.values())) > 1:
            raise ValueError("streams: mixes bag topics (topic/type/fields) and file streams (pattern/columns); "
                             "a run is either one ROS bag or a set of files")
        is_bag = any(kinds.values())
        if self.label_from == "topic" and (not is_bag or self.label_topic is None):
            raise ValueError("label_from: topic needs bag streams and label_topic: {topic: /TOPIC, field: data}")
        if self.label_topic is not None and self.label_from != "topic":
            raise ValueError("label_topic is only read with label_from: topic")
        for key, value in [("align.reference", self.align.reference), *((f"align.per_stream.{k}", k) for k in self.align.per_stream)]:
            if value not in self.streams:
                raise ValueError(f"{key}: unknown stream {value!r}; streams are {', '.join(names)}")
        for s in self.spectral_streams or ():
            if s not in self.streams:
                raise ValueError(f"spectral_streams: unknown stream {s!r}; streams are {', '.join(names)}")
        seen: dict[str, str] = {}
        for name, st in self.streams.items():
            for c in st.columns:
                if c in seen:
                    raise ValueError(f"streams: column {c!r} appears in streams {seen[c]!r} and {name!r}; channel names must be unique")
                seen[c] = name
        for lo, hi in self.bands:
            if not 0 <= lo < hi:
                raise ValueError(f"bands: each band must be [low, high) with 0 <= low < high, got [{lo}, {hi}]")
        return self


class SimulatedRover(Source):
    """The built-in six-wheel rover simulator of paper 002's ground tests (simulated data)."""

    source: Literal["simulated_rover"]
    drives: int = Field(12, ge=2, le=10_000)
    seed: Seed | None = None
    """Simulator seed; defaults to the study seed."""
    distance_range: tuple[float, float] = (1.5, 4.0)
    """Planned drive length, m (uniform)."""
    curvature_range: tuple[float, float] = (-0.1, 0.1)
    """Planned curvature, 1/m (uniform; positive = right turn)."""
    align: Literal["nearest", "linear", "cubic"] = "linear"
    """How the 1 Hz motor streams are interpolated onto the 0.05 s pose grid."""
    max_relative_change: float = Field(0.15, gt=0)
    """Drop grid rows where a 1 Hz channel changes by more than this fraction between samples."""
    redrives: bool = True
    """Also simulate re-drives of the five published Zhurong sols for the path validation."""
    options: dict[str, float] = Field(default_factory=dict)
    """Overrides of the simulator's knobs (workbench.sim.rover.RoverOptions)."""


SOURCES = ("simulated_single_wheel", "table", "raw_runs", "simulated_rover")

DataSource = Annotated[
    SimulatedSingleWheel | TableSource | RawRunsSource | SimulatedRover, Field(discriminator="source")
]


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
