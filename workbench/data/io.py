"""Loading user tables (CSV, Parquet, ARFF) with validation once, at entry.

Every problem with the input is one :class:`~workbench.errors.DataError` naming the file, the
column and the first bad row, and saying what was expected. Rows are never dropped here
(``n_dropped`` is always 0 from this module; cleaning steps that drop rows report their own).

Row numbering convention, used in every message: ``row N`` is the N-th *data* row counted from 1
(header or ARFF declarations not counted); where known, the file line follows, e.g.
``row 17 (line 18)``.
"""

from __future__ import annotations

import codecs
import csv
import hashlib
import io
import json
import re
import warnings
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from workbench.data.arff import read_arff_text
from workbench.data.validation import (
    RowLocator,
    check_finite,
    check_magnitude,
    check_time_column,
    check_unique_names,
    closest_names,
    constant_columns,
    describe_columns,
    looks_numeric,
    plain_row_locator,
    to_float_column,
)
from workbench.errors import DataError

__all__ = ["LoadedTable", "load_table", "read_raw_table", "check_time_column", "SUPPORTED_SUFFIXES"]

#: File suffix (lower case) -> format name.
SUPPORTED_SUFFIXES: dict[str, str] = {".csv": "csv", ".parquet": "parquet", ".pq": "parquet", ".arff": "arff"}

Task = Literal["classification", "regression"]

_CSV_MISSING = "an empty cell or a missing-value marker such as 'NA' or 'nan'"
_ARFF_MISSING = "'?' or an empty value"
_PARQUET_MISSING = "a null"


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


@dataclass
class _RawTable:
    """A file as read by one of the format readers, before column-level validation."""

    frame: pd.DataFrame
    locate: RowLocator
    missing_hint: str
    nominal: dict[str, tuple[str, ...]] = field(default_factory=dict)
    text_columns: frozenset[str] = frozenset()


# --------------------------------------------------------------------------------------------
# file-level checks


def _check_path(path: str | Path, allowed: dict[str, str]) -> tuple[Path, str]:
    p = Path(path)
    source = str(path)
    if not p.exists():
        hint = ""
        if p.parent.is_dir():
            near = closest_names(p.name, sorted(x.name for x in p.parent.iterdir()))
            if near:
                hint = f"; did you mean {', '.join(repr(n) for n in near)}?"
        raise DataError(f"file not found{hint}", source=source)
    if p.is_dir():
        raise DataError("is a directory; expected a data file", source=source)
    suffix = p.suffix.lower()
    if suffix not in allowed:
        raise DataError(
            f"unsupported file type {suffix or '(no extension)'!r}; expected one of "
            f"{', '.join(sorted(allowed))}",
            source=source,
        )
    try:
        size = p.stat().st_size
    except OSError as exc:
        raise DataError(f"cannot read file ({exc.strerror})", source=source) from None
    if size == 0:
        raise DataError("file is empty (0 bytes); expected a header line and data rows", source=source)
    return p, allowed[suffix]


def _read_text_bytes(p: Path, source: str) -> tuple[bytes, str]:
    """The file's bytes without a UTF-8 BOM, and the decoded text; raise on invalid UTF-8."""
    try:
        data = p.read_bytes()
    except OSError as exc:
        raise DataError(f"cannot read file ({exc.strerror})", source=source) from None
    offset = 0
    if data.startswith(codecs.BOM_UTF8):
        data = data[len(codecs.BOM_UTF8):]
        offset = len(codecs.BOM_UTF8)
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = data.count(b"\n", 0, exc.start) + 1
        raise DataError(
            f"byte 0x{data[exc.start]:02x} at byte offset {exc.start + offset} is not valid UTF-8; "
            "save the file as UTF-8",
            source=source,
            location=f"line {line}",
        ) from None
    return data, text


# --------------------------------------------------------------------------------------------
# CSV


def _csv_records(text: str):
    """(record, line number of its first line) for every record, as the csv module reads them."""
    reader = csv.reader(io.StringIO(text, newline=""))
    start = 1
    for record in reader:
        yield record, start
        start = reader.line_num + 1


def _first_ragged(text: str, n_fields: int, source: str) -> DataError | None:
    """Error for the first data row whose field count differs from the header's, or None."""
    records = _csv_records(text.rstrip(" \t\r\n"))
    next(records, None)  # header
    for row, (record, line) in enumerate(records, start=1):
        if len(record) != n_fields:
            where = f"row {row} (line {line})"
            if not record or (len(record) == 1 and not record[0].strip()):
                return DataError(f"is blank; expected {n_fields} comma-separated values", source=source,
                                 location=where)
            quote_hint = " (a quoted field runs over a line end: unmatched '\"'?)" if any(
                "\n" in f or "\r" in f for f in record) else ""
            return DataError(
                f"has {len(record)} field{'s' if len(record) != 1 else ''} but the header has "
                f"{n_fields}{quote_hint}; every row needs "
                "one value per column",
                source=source,
                location=where,
            )
    return None


def _content_end(data: bytes) -> int:
    """Length of ``data`` without trailing whitespace (scanned from the end: no copy of the file)."""
    end = len(data)
    while end and data[end - 1] in b" \t\r\n":
        end -= 1
    return end


def _csv_locator(data: bytes, end: int, text: str, n_rows: int) -> RowLocator:
    lone_cr = b"\r" in data and data.count(b"\r", 0, end) != data.count(b"\r\n", 0, end)
    if not lone_cr and data.count(b"\n", 0, end) == n_rows:
        # One physical line per row: line = row + 1 for the header.
        return lambda i: f"row {i + 1} (line {i + 2})"
    lines: list[int] = []

    def locate(i: int) -> str:
        if not lines:
            records = _csv_records(text)
            next(records, None)
            lines.extend(line for _, line in records)
        return f"row {i + 1} (line {lines[i]})" if i < len(lines) else f"row {i + 1}"

    return locate


_PANDAS_LINE = re.compile(r"Expected (\d+) fields in line (\d+), saw (\d+)")


def _read_csv(p: Path, source: str, *, text_columns: Sequence[str] = ()) -> _RawTable:
    data, text = _read_text_bytes(p, source)
    # Trailing blank lines are not rows; blank lines inside the table are reported. Slicing copies
    # the file, so it is done only when there is more than the usual final line end.
    end = _content_end(data)
    if end == 0:
        raise DataError("file has only whitespace; expected a header line and data rows", source=source)
    body = data if data[end:] in (b"", b"\n", b"\r\n") else data[:end]
    first_line = text[: text.find("\n") + 1] if "\n" in text else text
    try:
        # The header alone, unless a quote could make it span lines.
        header = next(csv.reader(io.StringIO(text if '"' in first_line else first_line, newline="")))
    except csv.Error as exc:
        raise DataError(f"cannot read the header ({exc})", source=source, location="line 1") from None
    if not header or all(not h.strip() for h in header):
        raise DataError("line 1 is blank; expected the header (column names)", source=source)
    if len(header) == 1:
        for sep, name in ((";", "semicolon"), ("\t", "tab")):
            if sep in header[0]:
                raise DataError(
                    f"the header is a single column {header[0][:60]!r}; the delimiter looks like a "
                    f"{name}, but this reader expects comma-separated values (re-save as CSV with commas)",
                    source=source,
                    location="line 1",
                )
    for i, name in enumerate(header):
        if not name.strip():
            raise DataError(
                f"column {i + 1} of the header has no name (if it is an index written by pandas, "
                "re-save with index=False)",
                source=source,
                location="line 1",
            )
    check_unique_names(header, source=source, location="line 1")

    dtype = {c: str for c in text_columns if c in header}
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            frame = pd.read_csv(
                io.BytesIO(body), header=0, index_col=False, skip_blank_lines=False, engine="c",
                low_memory=False, dtype=dtype or None,
                # Exact decimal -> float64 on every pandas version (pandas < 3.1's default fast
                # parser can be 1 ulp off, so a CSV would not equal its Parquet copy).
                float_precision="round_trip",
            )
        except pd.errors.ParserError as exc:
            error = _first_ragged(text, len(header), source)
            if error is not None:
                raise error from None
            msg = str(exc).split("C error: ")[-1].strip()
            m = _PANDAS_LINE.search(msg)
            location = f"line {m.group(2)}" if m else None
            raise DataError(f"cannot parse CSV ({msg})", source=source, location=location) from None
        except (pd.errors.EmptyDataError, ValueError, OverflowError) as exc:
            raise DataError(f"cannot parse CSV ({exc})", source=source) from None
    lost = [w for w in caught if issubclass(w.category, pd.errors.ParserWarning)]
    for w in caught:
        if w not in lost:
            warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
    if lost or (len(frame.columns) and frame.iloc[:, -1].isna().any()):
        # A short row is padded with NaN and a long first row truncated by pandas; find it exactly.
        error = _first_ragged(text, len(header), source)
        if error is not None:
            raise error
        if lost:
            raise DataError(f"a row has more fields than the header ({lost[0].message})", source=source)
    if [str(c) for c in frame.columns] != header:
        raise DataError(
            f"the header was read as {describe_columns(list(map(str, frame.columns)))} instead of "
            f"{describe_columns(header)}; check quoting in the header line",
            source=source,
            location="line 1",
        )
    return _RawTable(frame=frame, locate=_csv_locator(data, end, text, len(frame)), missing_hint=_CSV_MISSING)


# --------------------------------------------------------------------------------------------
# Parquet and ARFF


def _read_parquet(p: Path, source: str) -> _RawTable:
    try:
        parquet = pq.ParquetFile(p)
        # Checked before reading: pyarrow keeps repeated names but pandas cannot select them.
        check_unique_names(parquet.schema_arrow.names, source=source, location="schema")
        table = parquet.read()
    except (pa.ArrowException, OSError) as exc:
        raise DataError(f"not a readable Parquet file ({exc})", source=source) from None
    try:
        frame = table.to_pandas()
    except (pa.ArrowException, ValueError, TypeError) as exc:
        raise DataError(f"cannot convert Parquet columns to a table ({exc})", source=source) from None
    frame = frame.reset_index(drop=True)
    frame.columns = [str(c) for c in frame.columns]
    nominal = {
        c: tuple(str(v) for v in frame[c].cat.categories)
        for c in frame.columns
        if isinstance(frame[c].dtype, pd.CategoricalDtype)
    }
    return _RawTable(frame=frame, locate=plain_row_locator, missing_hint=_PARQUET_MISSING, nominal=nominal)


def _read_arff(p: Path, source: str) -> _RawTable:
    _, text = _read_text_bytes(p, source)
    table = read_arff_text(text, source=source)
    text_columns = frozenset(c for c in table.frame.columns if c not in table.numeric)
    frame = table.frame
    for c in table.numeric:
        if not pd.api.types.is_numeric_dtype(frame[c].dtype):
            # liac-arff passes some bad values through as text (e.g. 'nan' in an integer column).
            frame[c] = to_float_column(frame[c], column=c, source=source, locate=table.locate)
    return _RawTable(frame=frame, locate=table.locate, missing_hint=_ARFF_MISSING,
                     nominal=table.nominal, text_columns=text_columns)


def _read_any(path: str | Path, allowed: dict[str, str], *, text_columns: Sequence[str] = ()) -> tuple[str, _RawTable]:
    p, kind = _check_path(path, allowed)
    source = str(path)
    if kind == "csv":
        raw = _read_csv(p, source, text_columns=text_columns)
    elif kind == "parquet":
        raw = _read_parquet(p, source)
    else:
        raw = _read_arff(p, source)
    if len(raw.frame) == 0:
        raise DataError(
            f"has a header ({len(raw.frame.columns)} columns) but no data rows", source=source
        )
    return source, raw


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


def _natural_order(labels: Sequence[str]) -> list[str]:
    """Numeric labels by value ("2" before "10"), otherwise lexicographic."""
    try:
        return sorted(labels, key=float)
    except ValueError:
        return sorted(labels)


def _labels(series: pd.Series) -> np.ndarray:
    """Target values as str labels (integers without a trailing '.0' only if stored as integers)."""
    if pd.api.types.is_integer_dtype(series.dtype) or pd.api.types.is_bool_dtype(series.dtype):
        return np.asarray([str(v) for v in series.tolist()], dtype=object)
    if pd.api.types.is_float_dtype(series.dtype):
        return np.asarray([repr(float(v)) for v in series.tolist()], dtype=object)
    return np.asarray([str(v) for v in series.astype(object).tolist()], dtype=object)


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
    source, raw = _read_any(path, SUPPORTED_SUFFIXES, text_columns=text_hint)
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
    if task == "classification":
        labels = _labels(target_raw)
        classes = _class_order(labels, raw, target, class_order, source, notes)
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
        n_dropped=0,
        fingerprint=_fingerprint(frame, features, target, classes),
        warnings=notes,
    )


def _class_order(labels: np.ndarray, raw: _RawTable, target: str, class_order: Sequence[str] | None,
                 source: str, notes: list[str]) -> tuple[str, ...]:
    present = pd.unique(labels)
    if class_order is not None:
        declared = [str(c) for c in class_order]
        origin = "class_order"
        dup = next((c for i, c in enumerate(declared) if c in declared[:i]), None)
        if dup is not None:
            raise DataError(f"class_order lists {dup!r} twice", source=source, location=f"column {target!r}")
    elif target in raw.nominal:
        declared = list(raw.nominal[target])
        origin = "the declared nominal values"
    else:
        return tuple(_natural_order([str(c) for c in present]))
    allowed = set(declared)
    unknown = np.asarray([lab not in allowed for lab in labels])
    if unknown.any():
        i = int(np.flatnonzero(unknown)[0])
        raise DataError(
            f"label {labels[i]!r} is not in {origin} ({', '.join(map(repr, declared))})",
            source=source, location=f"column {target!r}, {raw.locate(i)}",
        )
    seen = set(present)
    absent = [c for c in declared if c not in seen]
    if absent:
        notes.append(f"class{'es' if len(absent) > 1 else ''} {', '.join(map(repr, absent))} from {origin} "
                     "have no rows; left out of the classes")
    return tuple(c for c in declared if c in seen)


def read_raw_table(path: str | Path, *, columns: Sequence[str] | None = None) -> pd.DataFrame:
    """Read a raw run log (``.csv`` or ``.parquet``) whose columns must all be numeric and filled.

    Parameters
    ----------
    path : str or pathlib.Path
        The file.
    columns : sequence of str, optional
        Only these columns (which must exist); default all.

    Returns
    -------
    pandas.DataFrame
        Numeric columns (integer columns stay integer, text that parses as numbers becomes
        float64), ``RangeIndex``: position ``i`` is data row ``i + 1``.

    Raises
    ------
    DataError
        Same file-level and cell-level checks as :func:`load_table` (missing/empty/undecodable
        file, ragged rows, non-numeric, missing or infinite values), same message format.
    """
    allowed = {k: v for k, v in SUPPORTED_SUFFIXES.items() if v != "arff"}
    source, raw = _read_any(path, allowed)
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
    return frame.reset_index(drop=True)
