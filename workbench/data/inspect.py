"""Look at a user's data before a study exists: columns, types, target, classes, runs, stream rates.

:func:`inspect_path` reads a table (CSV, Parquet, ARFF) or a folder of raw runs (one folder per
class, one file per stream and run: ``imu_{run}.csv``) and returns a :class:`DataSummary` from
which ``workbench init`` writes a study file. Nothing here decides for the user silently: every
guess is a field of the summary, and the writer prints it as a comment.

Guessing rules (the flags of ``workbench init`` override each):

* target: a column named like slip / label / class / terrain / target (in that priority), else
  the last text column, else the last column;
* task: ``classification`` when the target is text or has at most :data:`MAX_CLASSES` distinct
  integer values, else ``regression``;
* class order: the ARFF nominal declaration, else a known ordinal vocabulary (low < moderate <
  high, ...), else numbers by value, else alphabetical -- ``ordered`` is True only for the first
  two kinds of evidence (ordinal metrics need ordered classes);
* run column: a column named run / run_id / group / session / trial / sequence / episode with
  between 2 and n/2 distinct values;
* stream rate: 1 / median time step of a ``t`` / ``time`` / ``timestamp`` column.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from workbench.config_errors import did_you_mean
from workbench.data.arff import read_arff_text
from workbench.data.labels import LabelSpec, slip_classes
from workbench.errors import DataError

MAX_CLASSES = 20
SAMPLE_ROWS = 200_000
TARGET_HINTS = ("slip", "label", "class", "terrain", "target", "y")
RUN_HINTS = ("run", "run_id", "group", "session", "trial", "sequence", "episode", "drive", "experiment")
TIME_HINTS = ("t", "time", "timestamp", "stamp", "time_s")
ORDINAL_VOCABULARIES = (
    ("very_low", "low", "medium", "moderate", "high", "very_high"),
    ("none", "low", "medium", "high"),
    ("small", "medium", "large"),
    ("slow", "medium", "fast"),
)
TABLE_SUFFIXES = (".csv", ".parquet", ".pq", ".arff")


@dataclass(frozen=True)
class StreamSummary:
    """One stream of a raw-runs folder: its file pattern, columns, time column and rate."""

    name: str
    pattern: str
    columns: tuple[str, ...]
    time: str
    rate_hz: float | None
    topic: str | None = None
    """A bag stream's topic (then ``pattern`` is empty and ``fields`` maps channels to field paths)."""
    msgtype: str | None = None
    fields: tuple[tuple[str, str], ...] = ()


@dataclass(frozen=True)
class DataSummary:
    """What :func:`inspect_path` found (every guess is a field, shown by the writer)."""

    kind: str
    """``table`` or ``raw_runs``."""
    path: Path
    n_rows: int | None = None
    columns: dict[str, str] = field(default_factory=dict)
    """Column -> ``numeric`` or ``text``."""
    target: str | None = None
    target_candidates: tuple[str, ...] = ()
    task: str | None = None
    classes: tuple[str, ...] | None = None
    class_counts: dict[str, int] = field(default_factory=dict)
    ordered: bool = False
    target_range: tuple[float, float] | None = None
    group: str | None = None
    n_groups: int | None = None
    time: str | None = None
    rate_hz: float | None = None
    features: tuple[str, ...] = ()
    streams: tuple[StreamSummary, ...] = ()
    runs_per_class: dict[str, int] = field(default_factory=dict)
    notes: tuple[str, ...] = ()
    other_classes: str = "error"
    """``drop`` when ``--classes`` named a subset of a table's classes (``data.other_classes``)."""
    labels: LabelSpec | None = None
    """The slip classes a continuous target is cut into when classification was asked for (``data.labels``)."""


def read_sample(path: Path, nrows: int | None = SAMPLE_ROWS) -> tuple[pd.DataFrame, dict[str, tuple[str, ...]]]:
    """The first ``nrows`` rows of a table and its nominal declarations (ARFF), read with pandas.

    Raises :class:`~workbench.errors.DataError` naming the file when it cannot be read.
    """
    suffix = path.suffix.lower()
    try:
        if suffix == ".csv":
            return pd.read_csv(path, nrows=nrows), {}
        if suffix in (".parquet", ".pq"):
            frame = pd.read_parquet(path)
            return (frame.head(nrows) if nrows else frame), {}
        if suffix == ".arff":
            parsed = read_arff_text(path.read_text(encoding="utf-8-sig"), source=str(path))
            frame, nominal = parsed.frame, {k: tuple(v) for k, v in parsed.nominal.items()}
            return (frame.head(nrows) if nrows else frame), nominal
    except (OSError, ValueError, UnicodeDecodeError) as exc:
        raise DataError(f"cannot read the table ({exc})", source=str(path)) from None
    raise DataError(f"unsupported file type {suffix!r}; expected one of {', '.join(TABLE_SUFFIXES)} or a folder "
                    "of raw runs", source=str(path))


def _kind(s: pd.Series) -> str:
    if pd.api.types.is_bool_dtype(s) or not pd.api.types.is_numeric_dtype(s):
        return "text"
    return "numeric"


def _named(columns: list[str], hints: tuple[str, ...]) -> list[str]:
    """Columns whose lower-case name equals, starts or ends with a hint, in hint priority."""
    out: list[str] = []
    for h in hints:
        for c in columns:
            low = c.lower()
            if c not in out and (low == h or re.match(rf"^{h}[_\W]", low) or re.search(rf"[_\W]{h}$", low)
                                 or (len(h) > 2 and h in low)):
                out.append(c)
    return out


def class_order(values: list[str], declared: tuple[str, ...] | None = None) -> tuple[tuple[str, ...], bool]:
    """Class order and whether it is an order (see the module docstring)."""
    if declared:
        return tuple(v for v in declared if v in set(values)), True
    low = {v.lower(): v for v in values}
    for vocab in ORDINAL_VOCABULARIES:
        if set(low) <= set(vocab) and len(low) >= 2:
            return tuple(low[w] for w in vocab if w in low), True
    try:
        return tuple(sorted(values, key=float)), True
    except ValueError:
        return tuple(sorted(values)), False


def _rate(t: pd.Series) -> float | None:
    values = pd.to_numeric(t, errors="coerce").to_numpy(dtype=float)
    steps = np.diff(values[np.isfinite(values)])
    steps = steps[steps > 0]
    return float(1.0 / np.median(steps)) if len(steps) else None


def inspect_table(path: Path, *, target: str | None = None, task: str | None = None,
                  group: str | None = None) -> DataSummary:
    """Inspect a CSV / Parquet / ARFF table (module docstring for the rules)."""
    frame, nominal = read_sample(path)
    if frame.empty or not len(frame.columns):
        raise DataError("the table has no rows; expected a header line and data rows", source=str(path))
    columns = {str(c): _kind(frame[c]) for c in frame.columns}
    names = list(columns)
    candidates = tuple(_named(names, TARGET_HINTS))
    if target is None:
        texts = [c for c in names if columns[c] == "text"]
        target = candidates[0] if candidates else (texts[-1] if texts else names[-1])
    elif target not in columns:
        raise DataError(f"--target {target!r} is not a column" + did_you_mean(target, names)
                        + f" Columns: {', '.join(names)}", source=str(path))
    y = frame[target]
    distinct = y.dropna().unique()
    integral = columns[target] == "numeric" and np.all(np.mod(y.dropna().to_numpy(dtype=float), 1) == 0)
    if task is None:
        task = "classification" if columns[target] == "text" or (integral and len(distinct) <= MAX_CLASSES) \
            else "regression"
    notes: list[str] = []
    if group is None:
        runs = [c for c in _named(names, RUN_HINTS) if c != target and 2 <= frame[c].nunique() <= len(frame) / 2]
        group = runs[0] if runs else None
    elif group not in columns:
        raise DataError(f"--group {group!r} is not a column; columns: {', '.join(names)}", source=str(path))
    times = [c for c in names if c.lower() in TIME_HINTS and columns[c] == "numeric" and c != target]
    time = times[0] if times else None
    rate = None
    if time is not None:
        rate = _rate(frame.groupby(frame[group], sort=False)[time].head(1000) if group else frame[time])
    classes, ordered, counts, span, bins = None, False, {}, None, None
    if task == "classification" and columns[target] == "numeric" and not (integral and len(distinct) <= MAX_CLASSES):
        # a continuous target asked to be classes: cut into the slip classes (data.labels), not one per value
        bins = LabelSpec()
        values = y.dropna().to_numpy(dtype=float)
        span = (float(values.min()), float(values.max()))
        classes, ordered = tuple(bins.names), True
        cut = slip_classes(values, tuple(bins.edges), tuple(bins.names))
        counts = {c: int(np.sum(cut == c)) for c in classes}
    elif task == "classification":
        labels = [str(v) for v in distinct]
        classes, ordered = class_order(labels, nominal.get(target))
        counts = {c: int(n) for c, n in y.astype(str).value_counts().reindex(list(classes)).fillna(0).items()}
    elif columns[target] == "numeric":
        span = (float(y.min()), float(y.max()))
    else:
        raise DataError(f"column {target!r} is text; a regression target must be numeric (use --task "
                        "classification)", source=str(path))
    skip = {target, group, time}
    features = tuple(c for c in names if c not in skip and columns[c] == "numeric" and c not in nominal)
    for c in names:
        if c not in skip and c not in features:
            notes.append(f"column {c!r} is not numeric; not used as a feature")
    if len(frame) == SAMPLE_ROWS:
        notes.append(f"inspected the first {SAMPLE_ROWS} rows")
    return DataSummary(
        kind="table", path=path, n_rows=len(frame), columns=columns, target=target, target_candidates=candidates,
        task=task, classes=classes, class_counts=counts, ordered=ordered, target_range=span, group=group,
        n_groups=int(frame[group].nunique()) if group else None, time=time, rate_hz=rate, features=features,
        notes=tuple(notes), labels=bins,
    )


_RUN_FILE = re.compile(r"^(?P<stream>[A-Za-z][A-Za-z0-9]*?)[_-](?P<run>[A-Za-z0-9]+)\.(csv|parquet)$")


def inspect_runs(root: Path, *, classes: tuple[str, ...] | None = None) -> DataSummary:
    """Inspect a folder of raw runs: ``root/<class>/<stream>_<run>.csv`` (e.g. ``imu_00.csv``)."""
    folders = sorted(p for p in root.iterdir() if p.is_dir() and not p.name.startswith("."))
    if classes:
        missing = [c for c in classes if not (root / c).is_dir()]
        if missing:
            raise DataError(f"--classes: no folder {missing[0]!r}; folders: {', '.join(p.name for p in folders)}",
                            source=str(root))
        folders = [root / c for c in classes]
    streams: dict[str, dict] = {}
    runs_per_class: dict[str, set[str]] = {}
    for folder in folders:
        for f in sorted(folder.iterdir()):
            m = _RUN_FILE.match(f.name)
            if not m:
                continue
            runs_per_class.setdefault(folder.name, set()).add(m["run"])
            ext = f.suffix
            streams.setdefault(m["stream"], {"example": f, "ext": ext, "sep": f.name[len(m["stream"])]})
    if not streams:
        raise DataError("found no run files: expected one folder per class holding files named "
                        "<stream>_<run>.csv (e.g. ASPHALT/imu_00.csv, ASPHALT/pro_00.csv)", source=str(root))
    summaries = []
    notes = []
    for name, info in streams.items():
        sample, _ = read_sample(info["example"], nrows=2000)
        cols = [str(c) for c in sample.columns]
        times = [c for c in cols if c.lower() in TIME_HINTS]
        if not times:
            notes.append(f"stream {name!r} ({info['example'].name}) has no time column ({', '.join(TIME_HINTS)}); "
                         "left out")
            continue
        signal = tuple(c for c in cols if c != times[0] and pd.api.types.is_numeric_dtype(sample[c]))
        summaries.append(StreamSummary(name, f"{name}{info['sep']}{{run}}{info['ext']}", signal, times[0],
                                       _rate(sample[times[0]])))
    if not summaries:
        raise DataError("no stream has a time column; " + "; ".join(notes), source=str(root))
    summaries.sort(key=lambda s: -(s.rate_hz or 0))
    counts = {c: len(r) for c, r in runs_per_class.items()}
    empty = [p.name for p in folders if p.name not in counts]
    if empty:
        notes.append(f"folder(s) without run files, left out: {', '.join(empty)}")
    names = tuple(c for c in (p.name for p in folders) if c in counts)
    order, ordered = class_order(list(names)) if not classes else (tuple(classes), False)
    return DataSummary(kind="raw_runs", path=root, target="label", task="classification", classes=order,
                       ordered=ordered, class_counts=counts, group="run", n_groups=sum(counts.values()),
                       streams=tuple(summaries), runs_per_class=counts, notes=tuple(notes))
