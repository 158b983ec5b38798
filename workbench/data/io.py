"""Loading user tables (CSV, Parquet, ARFF) with validation once, at entry.

Every problem with the input is one :class:`~workbench.errors.DataError` naming the file, the
column and the first bad row, and saying what was expected. Rows are never dropped here
(``n_dropped`` counts the rows removed by ``other_classes='drop'``; cleaning steps that drop rows report
their own).

Row numbering convention, used in every message: ``row N`` is the N-th *data* row counted from 1
(header or ARFF declarations not counted); where known, the file line follows, e.g.
``row 17 (line 18)``.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

import pandas as pd

from workbench.data.class_labels import class_order_of, drop_other_classes, target_labels
from workbench.data.readers import RawTable, read_any
from workbench.data.validation import (
    check_finite,
    check_magnitude,
    check_time_column,
    closest_names,
    constant_columns,
    describe_columns,
    looks_numeric,
    to_float_column,
)
from workbench.errors import DataError

_read_any = read_any  # the name deploy/commands.py imports
_RawTable = RawTable

__all__ = ["LoadedTable", "load_table", "read_raw_table", "check_time_column", "SUPPORTED_SUFFIXES"]

#: File suffix (lower case) -> format name.
SUPPORTED_SUFFIXES: dict[str, str] = {".csv": "csv", ".parquet": "parquet", ".pq": "parquet", ".arff": "arff"}

Task = Literal["classification", "regression"]



@dataclass(frozen=True)
class LoadedTable:
    """A validated table, ready for splitting and fitting.

    Attributes
    ----------
    frame : pandas.DataFrame
        Columns in this order: the features (float64), the target (a ``category`` of str labels
        in ``classes`` order for classification, float64 for regression), then the kept columns
        (``run``, ``t``, ...) that exist in the file. Index is a ``RangeIndex``; position ``i``
        is data row ``i + 1`` of the file.
    features : list of str
        Feature column names, in the order of ``frame``.
    target : str
        Target column name.
    source : str
        The file the table was read from.
    classes : tuple of str or None
        Class labels in their canonical order (classification), else None.
    n_dropped : int
        Rows dropped while loading: always 0 (loading never drops rows).
    fingerprint : str
        SHA-256 hex of the canonical content (column names, dtypes, classes and every value);
        equal for the same content whatever the file format, stable across processes.
    warnings : list of str
        Non-fatal findings (constant features, columns not used as features, declared classes
        without rows), for the report.
    """

    frame: pd.DataFrame = field(repr=False)
    features: list[str]
    target: str
    source: str
    classes: tuple[str, ...] | None
    n_dropped: int
    fingerprint: str
    warnings: list[str] = field(default_factory=list)

    @property
    def n_rows(self) -> int:
        """Number of rows."""
        return len(self.frame)


def _require_columns(wanted: Sequence[str], available: Sequence[str], *, what: str, source: str) -> None:
    missing = [c for c in wanted if c not in available]
    if not missing:
        return
    hints = []
    for c in missing:
        near = closest_names(c, available)
        if near:
            alternatives = " or ".join(repr(n) for n in near)
            hints.append(alternatives if len(missing) == 1 else f"{alternatives} for {c!r}")
    plural = "s" if len(missing) > 1 else ""
    message = f"no {what} column{plural} {', '.join(repr(c) for c in missing)}"
    if hints:
        message += f" (did you mean {'; '.join(hints)}?)"
    message += f"; columns are {describe_columns(list(available))}"
    raise DataError(message, source=source)


# --------------------------------------------------------------------------------------------
# public API


def _fingerprint(frame: pd.DataFrame, features: Sequence[str], target: str,
                 classes: tuple[str, ...] | None) -> str:
    meta = {
        "columns": [str(c) for c in frame.columns],
        "dtypes": [str(d) for d in frame.dtypes],
        "features": list(features),
        "target": target,
        "classes": list(classes) if classes is not None else None,
    }
    h = hashlib.sha256(json.dumps(meta, sort_keys=True).encode("utf-8"))
    h.update(pd.util.hash_pandas_object(frame, index=True).to_numpy().tobytes())
    return h.hexdigest()


def load_table(
    path: str | Path,
    *,
    target: str,
    features: Sequence[str] | None = None,
    task: Task = "classification",
    n_folds: int | None = None,
    keep: Sequence[str] = ("run", "t"),
    class_order: Sequence[str] | None = None,
    other_classes: str = "error",
) -> LoadedTable:
    """Read and validate a feature table (``.csv``, ``.parquet``/``.pq``, ``.arff``).

    Parameters
    ----------
    path : str or pathlib.Path
        The file. CSV must be UTF-8 (a BOM is ignored), comma-separated, with a header line.
    target : str
        Target column.
    features : sequence of str, optional
        Feature columns. When None: every numeric column other than ``target`` and ``keep``
        (a text column that is mostly numbers is an error, not silently skipped; other text
        columns are skipped with a warning).
    task : {"classification", "regression"}, default "classification"
        Regression needs a numeric, finite target.
    n_folds : int, optional
        If given, every class must have at least this many rows (classification), or the table
        at least this many rows (regression).
    keep : sequence of str, default ("run", "t")
        Extra columns to carry along when present (run id for grouped splits, time).
    class_order : sequence of str, optional
        Canonical class order. Default: the ARFF nominal declaration (or a Parquet categorical's
        categories), else numeric labels by value, else sorted.
    other_classes : {"error", "drop"}, default "error"
        What to do with rows whose label is not in ``class_order``: refuse the table naming the
        first such row, or remove them (restricting a study to some classes; the count per
        removed label is a note and ``n_dropped``). Ignored without ``class_order``.

    Returns
    -------
    LoadedTable

    Raises
    ------
    DataError
        One per problem, formatted ``"<file>: <column>, row N (line L): <what is wrong; what was
        expected>"``: missing/unreadable file, directory, unsupported suffix, empty file, header
        only, invalid UTF-8, wrong delimiter, unnamed or duplicate columns, ragged or blank rows,
        missing target/feature columns (with suggestions), non-numeric or missing or infinite
        values, ARFF syntax or nominal errors, a single class, a class smaller than ``n_folds``,
        a label not in ``class_order``.
    ValueError
        On invalid arguments (``task``, ``n_folds``), which are programming errors.
    """
    if task not in ("classification", "regression"):
        raise ValueError(f"task must be 'classification' or 'regression', got {task!r}")
    if other_classes not in ("error", "drop"):
        raise ValueError(f"other_classes must be 'error' or 'drop', got {other_classes!r}")
    if n_folds is not None and (isinstance(n_folds, bool) or not isinstance(n_folds, int) or n_folds < 2):
        raise ValueError(f"n_folds must be an integer >= 2 or None, got {n_folds!r}")
    source = str(path)
    if features is not None:
        features = list(features)
        dup = next((f for i, f in enumerate(features) if f in features[:i]), None)
        if dup is not None:
            raise DataError(f"feature {dup!r} is listed twice in the feature list", source=source)
        if target in features:
            raise DataError(f"the target {target!r} is also listed as a feature", source=source)

    text_hint = [target] if task == "classification" else []
    source, raw = read_any(path, SUPPORTED_SUFFIXES, text_columns=text_hint)
    columns = [str(c) for c in raw.frame.columns]
    _require_columns([target], columns, what="target", source=source)
    notes: list[str] = []

    kept = [c for c in dict.fromkeys(keep) if c in columns and c != target]
    if features is None:
        features = []
        for c in columns:
            if c == target or c in kept:
                continue
            if c in raw.text_columns or c in raw.nominal or not looks_numeric(raw.frame[c]):
                notes.append(f"column {c!r} is not numeric; not used as a feature")
                continue
            features.append(c)
        if not features:
            raise DataError(
                f"no numeric feature columns besides the target {target!r} and kept columns "
                f"{describe_columns(kept)}; columns are {describe_columns(columns)}",
                source=source,
            )
    else:
        _require_columns(features, columns, what="feature", source=source)
    kept = [c for c in kept if c not in features]

    out: dict[str, object] = {}
    for c in features:
        if c in raw.nominal or (c in raw.text_columns and not looks_numeric(raw.frame[c])):
            raise DataError("is declared non-numeric; a feature must be numeric", source=source,
                            location=f"column {c!r}")
        out[c] = to_float_column(raw.frame[c], column=c, source=source, locate=raw.locate)
    target_raw = raw.frame[target]
    if task == "regression":
        out[target] = to_float_column(target_raw, column=target, source=source, locate=raw.locate,
                                      expected="a number (the task is regression)")
    else:
        out[target] = target_raw
    for c in kept:
        out[c] = raw.frame[c]
    frame = pd.DataFrame(out)
    check_finite(frame, list(frame.columns), source=source, locate=raw.locate, missing_hint=raw.missing_hint)
    check_magnitude(frame, features + ([target] if task == "regression" else []), source=source, locate=raw.locate)
    for c in kept:
        if not pd.api.types.is_numeric_dtype(frame[c].dtype):
            frame[c] = frame[c].astype(str)

    classes: tuple[str, ...] | None = None
    n_dropped = 0
    if task == "classification":
        labels = target_labels(target_raw)
        if class_order is not None and other_classes == "drop":
            frame, labels, n_dropped = drop_other_classes(frame, labels, class_order, target, notes)
        classes = class_order_of(labels, raw, target, class_order, source, notes)
        frame[target] = pd.Categorical(labels, categories=list(classes))
        counts = pd.Series(labels).value_counts()
        if len(classes) < 2:
            raise DataError(
                f"has a single class {classes[0]!r} ({len(labels)} rows); classification needs at "
                "least two classes",
                source=source, location=f"column {target!r}",
            )
        if n_folds is not None:
            small = [(c, int(counts.get(c, 0))) for c in classes if counts.get(c, 0) < n_folds]
            if small:
                listed = ", ".join(f"{c!r} has {n}" for c, n in small)
                raise DataError(
                    f"{n_folds}-fold stratified splitting needs at least {n_folds} rows per class, but "
                    f"{listed} (class counts: {', '.join(f'{c}={int(counts.get(c, 0))}' for c in classes)})",
                    source=source, location=f"column {target!r}",
                )
    elif n_folds is not None and len(frame) < n_folds:
        raise DataError(f"has {len(frame)} rows; {n_folds}-fold splitting needs at least {n_folds}",
                        source=source)

    for c in constant_columns(frame, features):
        notes.append(f"feature {c!r} is constant (every row is {float(frame[c].iloc[0])!r}); "
                     "it carries no information")

    frame = frame.reset_index(drop=True)
    return LoadedTable(
        frame=frame,
        features=list(features),
        target=target,
        source=source,
        classes=classes,
        n_dropped=n_dropped,
        fingerprint=_fingerprint(frame, features, target, classes),
        warnings=notes,
    )


def read_raw_table(path: str | Path, *, columns: Sequence[str] | None = None, time: str | None = None,
                   by: str | None = None) -> pd.DataFrame:
    """Read a raw run log (``.csv`` or ``.parquet``) whose columns must all be numeric and filled.

    Parameters
    ----------
    path : str or pathlib.Path
        The file.
    columns : sequence of str, optional
        Only these columns (which must exist); default all.
    time : str, optional
        A timestamp column that must strictly increase (within each ``by`` group): the one
        timestamp rule of every raw-log reader -- training (:mod:`workbench.data.runs`),
        ``predict --raw`` and ``stream`` (:func:`check_time_column`).
    by : str, optional
        Run column: time may restart at each new run.

    Returns
    -------
    pandas.DataFrame
        Numeric columns (integer columns stay integer, text that parses as numbers becomes
        float64), ``RangeIndex``: position ``i`` is data row ``i + 1``.

    Raises
    ------
    DataError
        Same file-level and cell-level checks as :func:`load_table` (missing/empty/undecodable
        file, ragged rows, non-numeric, missing or infinite values), same message format; with
        ``time``, a repeated or decreasing timestamp (row and line named).
    """
    allowed = {k: v for k, v in SUPPORTED_SUFFIXES.items() if v != "arff"}
    source, raw = read_any(path, allowed)
    available = [str(c) for c in raw.frame.columns]
    wanted = list(columns) if columns is not None else available
    _require_columns(wanted, available, what="requested", source=source)
    out: dict[str, object] = {}
    for c in wanted:
        s = raw.frame[c]
        if pd.api.types.is_integer_dtype(s.dtype) and not s.isna().any():
            out[c] = s.to_numpy()
        else:
            out[c] = to_float_column(s, column=c, source=source, locate=raw.locate)
    frame = pd.DataFrame(out)
    check_finite(frame, wanted, source=source, locate=raw.locate, missing_hint=raw.missing_hint)
    check_magnitude(frame, wanted, source=source, locate=raw.locate)
    if time is not None:
        if time not in frame.columns:
            _require_columns([time], available, what="time", source=source)
            frame[time] = to_float_column(raw.frame[time], column=time, source=source, locate=raw.locate)
        check_time_column(frame, time, source=source, by=by if by in frame.columns else None, locate=raw.locate)
    return frame.reset_index(drop=True)
