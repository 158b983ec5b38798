"""Multi-rate raw robot logs: discover runs, read their streams, align them on one time grid.

A *run* is one recording made of several *streams* (files) sampled at different rates, each
with its own time column -- e.g. BorealTC's ``imu_NN.csv`` (100 Hz) and ``pro_NN.csv``
(6.5 Hz). A study declares the streams (file pattern with ``{run}``, columns, time column),
where the label comes from (the folder holding the run) and how the streams are aligned.

Layout read here (``label_from: folder``)::

    root/
      CLASS_A/  imu_00.csv  pro_00.csv  imu_01.csv  pro_01.csv ...
      CLASS_B/  ...

Alignment (:func:`align_streams`) puts every stream on the *reference grid*: the reference
stream's own time stamps (or a uniform grid at ``rate`` Hz), restricted to the span that every
stream covers, so nothing is extrapolated. Other streams are resampled with
``scipy.interpolate``: ``nearest`` (the sample closest in time; a tie goes to the earlier
sample), ``linear`` (exact for signals linear in time) or ``cubic`` (a not-a-knot cubic spline,
exact for cubic polynomials in time).

A run whose stream is missing or unreadable (absent file, bad cell, time not strictly
increasing, too little overlap between streams) is *skipped* and reported by name with the
reason (:class:`SkippedRun`); the other runs go on.
"""

from __future__ import annotations

import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd
from scipy.interpolate import CubicSpline, interp1d

from workbench.data.io import read_raw_table
from workbench.errors import DataError

__all__ = [
    "AlignedRun",
    "RunCollection",
    "SkippedRun",
    "StreamSpec",
    "align_streams",
    "discover_runs",
    "interpolate",
    "load_runs",
]

METHODS = ("nearest", "linear", "cubic")


@dataclass(frozen=True)
class StreamSpec:
    """One stream of a run: ``pattern`` is a file name with ``{run}`` (``imu_{run}.csv``)."""

    name: str
    pattern: str
    columns: tuple[str, ...]
    time: str = "time"

    def file_name(self, run_id: str) -> str:
        return self.pattern.replace("{run}", run_id)

    def regex(self) -> re.Pattern[str]:
        head, tail = self.pattern.split("{run}")
        return re.compile(f"^{re.escape(head)}(?P<run>.+?){re.escape(tail)}$")


@dataclass(frozen=True)
class AlignedRun:
    """One run with every stream on the reference grid.

    Attributes
    ----------
    key
        ``"<label>/<run id>"``, unique over the collection (used in reports and as group id).
    label, run_id
        Class (the folder name) and the run id from the file names.
    t
        Reference grid, seconds (strictly increasing).
    data
        One float64 column per channel (all streams' columns), ``len(t)`` rows.
    rates
        Native rate (Hz) of every stream, from its median time step.
    channel_stream
        Channel -> the stream it comes from.
    """

    key: str
    label: str
    run_id: str
    t: np.ndarray
    data: pd.DataFrame
    rates: dict[str, float]
    channel_stream: dict[str, str]

    @property
    def n_samples(self) -> int:
        return len(self.t)

    @property
    def rate(self) -> float:
        """Rate of the grid (Hz, from its median step)."""
        return float(1.0 / np.median(np.diff(self.t))) if len(self.t) > 1 else float("nan")


@dataclass(frozen=True)
class SkippedRun:
    """A run left out, with the reason (shown in the report)."""

    key: str
    reason: str

    def __str__(self) -> str:
        return f"{self.key}: {self.reason}"


@dataclass(frozen=True)
class RunCollection:
    """The runs that could be read and aligned, the ones skipped, and the classes found."""

    runs: tuple[AlignedRun, ...]
    skipped: tuple[SkippedRun, ...]
    classes: tuple[str, ...]
    root: str
    files: tuple[str, ...] = field(default=(), repr=False)
    """Every file read (relative to ``root``), for the dataset's cache key."""

    def runs_per_class(self) -> dict[str, int]:
        counts = {c: 0 for c in self.classes}
        for r in self.runs:
            counts[r.label] += 1
        return counts


def _run_sort_key(run_id: str) -> tuple[int, int | str]:
    # Numeric ids sort as numbers (2 before 10), others after them as text.
    return (0, int(run_id)) if run_id.isdigit() else (1, run_id)


def discover_runs(root: str | Path, streams: Sequence[StreamSpec], classes: Sequence[str] | None = None,
                  ) -> list[tuple[str, str, dict[str, Path | None]]]:
    """Every (label, run id, stream -> file or None) under ``root``, classes sorted, runs by id.

    A run exists when *any* of its streams has a file; a stream without a file maps to None
    (the run is reported as skipped by :func:`load_runs`).
    """
    root = Path(root)
    if not root.is_dir():
        raise DataError("raw-runs folder not found (set data.path, or the environment variable it names)",
                        source=str(root))
    folders = sorted(p.name for p in root.iterdir() if p.is_dir() and not p.name.startswith("."))
    if classes is not None:
        missing = [c for c in classes if c not in folders]
        if missing:
            raise DataError(f"class folder(s) {missing} not found; folders here: {folders}", source=str(root))
        folders = list(classes)
    if not folders:
        raise DataError("no class folders found (expected one sub-folder per class)", source=str(root))
    patterns = [(s, s.regex()) for s in streams]
    found: list[tuple[str, str, dict[str, Path | None]]] = []
    for label in folders:
        files: dict[str, dict[str, Path]] = {}
        for path in sorted((root / label).iterdir()):
            for spec, rx in patterns:
                m = rx.match(path.name)
                if m and path.is_file():
                    files.setdefault(m.group("run"), {})[spec.name] = path
        for run_id in sorted(files, key=_run_sort_key):
            found.append((label, run_id, {s.name: files[run_id].get(s.name) for s in streams}))
    return found


def _read_stream(spec: StreamSpec, path: Path) -> tuple[np.ndarray, pd.DataFrame]:
    frame = read_raw_table(path, columns=[spec.time, *spec.columns], time=spec.time)
    t = frame[spec.time].to_numpy(dtype=np.float64)
    if len(t) < 2:
        raise DataError(f"has {len(t)} sample(s); a stream needs at least 2", source=str(path))
    return t, frame.loc[:, list(spec.columns)].astype(np.float64)


def interpolate(t_src: np.ndarray, values: np.ndarray, t_new: np.ndarray, method: str) -> np.ndarray:
    """Resample ``values`` (n_src,) or (n_src, k) taken at ``t_src`` onto ``t_new`` (inside its span).

    ``nearest``: value of the sample closest in time (ties -> the earlier sample);
    ``linear``: piecewise-linear (``scipy.interpolate.interp1d``);
    ``cubic``: not-a-knot cubic spline (``scipy.interpolate.CubicSpline``), which reproduces
    any cubic polynomial exactly.
    """
    t_src = np.asarray(t_src, np.float64)
    t_new = np.asarray(t_new, np.float64)
    values = np.asarray(values, np.float64)
    if method not in METHODS:
        raise DataError(f"align.method must be one of {', '.join(METHODS)}, got {method!r}")
    if len(t_new) and (t_new[0] < t_src[0] - 1e-12 or t_new[-1] > t_src[-1] + 1e-12):
        raise DataError(
            f"cannot {method}-interpolate onto [{t_new[0]}, {t_new[-1]}] s from samples covering "
            f"[{t_src[0]}, {t_src[-1]}] s (no extrapolation)"
        )
    if method == "nearest":
        # interp1d's 'nearest' rounds half-way points up; take the earlier sample on ties instead.
        right = np.clip(np.searchsorted(t_src, t_new, side="left"), 1, len(t_src) - 1)
        left = right - 1
        pick = np.where(t_new - t_src[left] <= t_src[right] - t_new, left, right)
        return values[pick]
    if method == "linear":
        return interp1d(t_src, values, kind="linear", axis=0, assume_sorted=True, bounds_error=False,
                        fill_value=(values[0], values[-1]))(t_new)
    if len(t_src) < 4:
        raise DataError(f"cubic interpolation needs at least 4 samples, the stream has {len(t_src)}")
    return CubicSpline(t_src, values, axis=0, bc_type="not-a-knot", extrapolate=False)(
        np.clip(t_new, t_src[0], t_src[-1]))


def align_streams(streams: Mapping[str, tuple[np.ndarray, pd.DataFrame]], *, reference: str, method: str = "linear",
                  per_stream: Mapping[str, str] | None = None, rate: float | None = None,
                  ) -> tuple[np.ndarray, pd.DataFrame]:
    """Put every stream on the reference grid; returns (grid, one column per channel).

    The grid is the reference stream's time stamps (``rate`` None) or ``t0 + k / rate``, in both
    cases limited to ``[max of the streams' first times, min of their last times]``. The
    reference stream's own samples are copied when the grid is its time stamps; everything else
    is resampled by ``per_stream.get(name, method)``.
    """
    per_stream = dict(per_stream or {})
    if reference not in streams:
        raise DataError(f"reference stream {reference!r} is not among the streams {list(streams)}")
    t0 = max(float(t[0]) for t, _ in streams.values())
    t1 = min(float(t[-1]) for t, _ in streams.values())
    if t1 <= t0:
        raise DataError(f"the streams share no time span (latest start {t0} s, earliest end {t1} s)")
    t_ref, _ = streams[reference]
    if rate is None:
        keep = (t_ref >= t0) & (t_ref <= t1)
        grid = t_ref[keep]
    else:
        n = int(np.floor((t1 - t0) * rate + 1e-9)) + 1
        grid = t0 + np.arange(n) / rate
        keep = None
    if len(grid) < 2:
        raise DataError(f"the streams overlap on {len(grid)} reference sample(s) only")
    columns: dict[str, np.ndarray] = {}
    for name, (t, frame) in streams.items():
        if name == reference and keep is not None:
            values = frame.to_numpy()[keep]
        else:
            values = interpolate(t, frame.to_numpy(), grid, per_stream.get(name, method))
        for j, c in enumerate(frame.columns):
            if c in columns:
                raise DataError(f"channel {c!r} appears in two streams; channel names must be unique")
            columns[c] = values[:, j]
    return grid, pd.DataFrame(columns)


def load_runs(root: str | Path, streams: Sequence[StreamSpec], *, reference: str, method: str = "linear",
              per_stream: Mapping[str, str] | None = None, rate: float | None = None,
              classes: Sequence[str] | None = None) -> RunCollection:
    """Discover, read and align every run under ``root``; skip (and report) the broken ones.

    Raises
    ------
    DataError
        When the folder is missing, has no class folders, or no run at all could be read (the
        message lists the first skipped runs and why).
    """
    root = Path(root)
    runs: list[AlignedRun] = []
    skipped: list[SkippedRun] = []
    files: list[str] = []
    by_name = {s.name: s for s in streams}
    for label, run_id, paths in discover_runs(root, streams, classes):
        key = f"{label}/{run_id}"
        missing = [name for name, p in paths.items() if p is None]
        if missing:
            reason = "; ".join(
                f"missing stream {name!r} (no file {by_name[name].file_name(run_id)} in {label})" for name in missing
            )
            skipped.append(SkippedRun(key, reason))
            continue
        try:
            loaded = {name: _read_stream(by_name[name], p) for name, p in paths.items()}
            grid, data = align_streams(loaded, reference=reference, method=method, per_stream=per_stream, rate=rate)
        except DataError as exc:
            skipped.append(SkippedRun(key, f"unreadable: {exc}"))
            continue
        files += [str(p.relative_to(root)) for p in paths.values()]
        rates = {name: float(1.0 / np.median(np.diff(t))) for name, (t, _) in loaded.items()}
        channel_stream = {c: name for name in paths for c in by_name[name].columns}
        runs.append(AlignedRun(key, label, run_id, grid, data, rates, channel_stream))
    if not runs:
        detail = "; ".join(str(s) for s in skipped[:3])
        raise DataError(f"no run could be read ({len(skipped)} skipped: {detail})", source=str(root))
    present = []
    for r in runs:
        if r.label not in present:
            present.append(r.label)
    return RunCollection(tuple(runs), tuple(skipped), tuple(present), str(root), tuple(files))
