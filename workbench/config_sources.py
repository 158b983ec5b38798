"""The data sources of a study file (``data:``): the simulators, a feature table, raw logs.

Part of the study schema of :mod:`workbench.config` (which re-exports every name here): each
source is a strict, frozen pydantic model, told apart by its ``source`` key (:data:`DataSource`).
A source declares whether it computes its features by a recipe (:attr:`Source.feature_recipe`).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Annotated, Any, Literal

import pydantic
from pydantic import Field, field_validator, model_validator

from workbench.config_bags import BagStream, LabelTopic
from workbench.config_values import Seed
from workbench.data.labels import LabelSpec
from workbench.data.recipe import FeatureRecipe
from workbench.data.spec_model import SpecModel as Strict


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
    time: str | Literal[False] | None = None
    """Column of the time within a run (kept out of the features; the per-run plots' axis). Default:
    every column named ``t``, ``time``, ``timestamp``, ``stamp`` or ``time_s`` is kept out of the
    features and the first is the time column (a note says so). ``false``: no time column, such
    columns may be features."""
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

    @field_validator("time", mode="before")
    @classmethod
    def _time_column(cls, v: Any) -> Any:
        if v is None or v is False or (isinstance(v, str) and v):
            return v
        raise ValueError(f"expected a column name (the time within a run) or false (no time column), got {v!r}")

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
