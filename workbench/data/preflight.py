"""The data half of ``workbench validate``: open the study's data cheaply and check it against the file.

Reads a table's header and a sample (:data:`SAMPLE_ROWS` rows), or one file per stream of a
raw-runs folder, never the whole data. A problem that would make ``workbench run`` fail later is
a :class:`~workbench.errors.DataError` naming the file, the key and the column (a misspelt target,
a missing feature or run column, a text target in a regression study, a label outside
``data.classes``); what is merely worth knowing (classes and their counts, runs per class, values
outside ``slip_range``, stream rates) comes back as lines to print.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from workbench.config_errors import did_you_mean
from workbench.data.inspect import class_order, inspect_runs, read_sample
from workbench.data.sources import resolve_path
from workbench.errors import DataError

SAMPLE_ROWS = 20_000
GROUPED = ("group_kfold", "leave_runs_out", "block_kfold")


def _need(column: str, columns: list[str], key: str, source: str) -> None:
    if column not in columns:
        raise DataError(f"{key}: no column {column!r}" + did_you_mean(column, columns)
                        + f" Columns: {', '.join(columns)}", source=source)


def check_table(config) -> list[str]:
    """Check a ``source: table`` study against a sample of its table; return the findings."""
    data = config.data
    path = resolve_path(data.path, config.source_path)
    source = str(path)
    if not path.exists():
        raise DataError("data.path: file not found", source=source)
    frame, nominal = read_sample(path, nrows=SAMPLE_ROWS)
    columns = [str(c) for c in frame.columns]
    _need(data.target, columns, "data.target", source)
    for f in data.features or ():
        _need(f, columns, "data.features", source)
    if isinstance(data.time, str):
        _need(data.time, columns, "data.time", source)
    group = data.group or "run"
    if config.splits.protocol in GROUPED:
        _need(config.splits.group, columns, f"splits.group (protocol {config.splits.protocol})", source)
    y = frame[data.target]
    numeric = pd.api.types.is_numeric_dtype(y) and not pd.api.types.is_bool_dtype(y)
    sampled = f"first {len(frame)} rows" if len(frame) == SAMPLE_ROWS else f"{len(frame)} rows"
    out = [f"data: {path} ({sampled} read, {len(columns)} columns)"]
    continuous = data.task == "regression" or data.labels is not None
    if continuous:
        if not numeric:
            what = "regression" if data.task == "regression" else "data.labels (cut into classes)"
            first = next((v for v in y if not _is_number(v)), y.iloc[0])
            raise DataError(f"data.target {data.target!r} is text (e.g. {first!r}); {what} needs a number. Set "
                            "data.task: classification without data.labels for a class column", source=source)
        values = y.to_numpy(dtype=float)
        lo, hi = data.slip_range
        n_out = int(((values < lo) | (values > hi)).sum())
        out.append(f"target {data.target!r}: {np.nanmin(values):g} .. {np.nanmax(values):g}; {n_out} of {len(values)} "
                   f"sampled rows outside [{lo:g}, {hi:g}] -> out_of_range: {data.range_policy}")
        if n_out and data.range_policy == "error":
            raise DataError(f"data.out_of_range is error and {n_out} sampled rows of {data.target!r} are outside "
                            f"[{lo:g}, {hi:g}]", source=source)
    if data.task == "classification":
        labels = y.astype(str) if data.labels is None else None
        if labels is not None:
            found = sorted(set(labels))
            if numeric and len(found) > 50:
                raise DataError(f"data.target {data.target!r} has {len(found)} distinct numbers in the sample: it looks "
                                "continuous; set data.task: regression, or data.labels to cut it into classes",
                                source=source)
            if data.classes:
                unknown = [c for c in found if c not in data.classes]
                if unknown and data.other_classes == "drop":
                    out.append(f"data.other_classes: drop removes the rows of {', '.join(map(repr, unknown))} "
                               "(not in data.classes)")
                elif unknown:
                    raise DataError(f"data.classes: label {unknown[0]!r} of column {data.target!r} is not listed "
                                    f"({', '.join(data.classes)}); list it, or set data.other_classes: drop to "
                                    "restrict the study to the listed classes", source=source)
                order = tuple(c for c in data.classes if c in found)
            else:
                order, _ = class_order(found, nominal.get(data.target))
            counts = labels.value_counts()
            out.append("classes (in order): " + ", ".join(f"{c} {int(counts.get(c, 0))}" for c in order))
            if group in columns:
                per = frame.groupby(labels, sort=False)[group].nunique()
                out.append(f"runs ('{group}') per class: " + ", ".join(f"{c} {int(per.get(c, 0))}" for c in order))
                few = [c for c in order if int(per.get(c, 0)) < 2]
                if few and config.splits.protocol in GROUPED:
                    out.append(f"warning: class(es) {', '.join(few)} have fewer than 2 runs: grouped folds cannot "
                               "hold every class out and in")
    if group in columns:
        out.append(f"run column {group!r}: {frame[group].nunique()} runs in the sample")
    elif config.splits.protocol not in GROUPED:
        out.append("warning: no run column; row-level folds on time-series rows flatter every model "
                   "(name one with data.group)")
    return out


def _is_number(v) -> bool:
    try:
        float(v)
    except (TypeError, ValueError):
        return False
    return True


def check_raw_runs(config) -> list[str]:
    """Check a ``source: raw_runs`` study against its folder (one file per stream); return the findings."""
    data = config.data
    root = resolve_path(data.path, config.source_path)
    if not root.is_dir():
        raise DataError("data.path: folder not found", source=str(root))
    found = inspect_runs(root, classes=tuple(data.classes) if data.classes else None)
    by_name = {s.name: s for s in found.streams}
    out = [f"data: {root}: " + ", ".join(f"{c} {n} runs" for c, n in found.runs_per_class.items())]
    for name, st in data.streams.items():
        prefix = st.pattern.split("{run}")[0].rstrip("_-")
        seen = by_name.get(prefix)
        if seen is None:
            raise DataError(f"data.streams.{name}.pattern {st.pattern!r}: no such file in any class folder; files "
                            f"found for streams {', '.join(by_name) or 'none'}", source=str(root))
        if seen.time != st.time and st.time not in seen.columns:
            raise DataError(f"data.streams.{name}.time: no column {st.time!r} in {st.pattern}; it has "
                            f"{', '.join((seen.time, *seen.columns))}", source=str(root))
        for c in st.columns:
            if c not in seen.columns:
                raise DataError(f"data.streams.{name}.columns: no column {c!r} in {st.pattern}"
                                + did_you_mean(c, list(seen.columns)), source=str(root))
        rate = f"~{seen.rate_hz:.3g} Hz" if seen.rate_hz else "rate unknown"
        out.append(f"stream {name}: {st.pattern}, {rate}")
    out += [f"note: {n}" for n in found.notes]
    return out


def check_data(config) -> list[str]:
    """Open the data of a study cheaply; raise :class:`DataError` on a problem, else return findings.

    Simulated sources have nothing to open and return one line saying so.
    """
    source = config.data.source
    if source == "table":
        return check_table(config)
    if source == "raw_runs":
        return check_raw_runs(config)
    return [f"data: built-in {source.replace('_', ' ')} (nothing to open)"]

