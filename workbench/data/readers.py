"""Format readers for user tables (CSV, Parquet, ARFF): the file-level checks and bounds.

:func:`read_any` reads one file into a :class:`RawTable` -- the frame as the format gives it, a
row locator for messages and the format's missing-value wording -- before any column-level
validation (:mod:`workbench.data.io`). Every problem is one :class:`~workbench.errors.DataError`
naming the file (and the line where there is one).

Bounds, checked before a byte is parsed: the path must be a regular file (a directory, a FIFO
with no writer, ``/dev/zero``, a symlink loop are refused by ``stat``, never opened), at most
:data:`workbench.limits.TABLE_BYTES` long, with at most :data:`workbench.limits.TABLE_COLUMNS`
columns (CSV header, ARFF attributes, Parquet schema).

Missing values: for CSV, ``missing_markers`` columns (the classification target) are read with
only an empty cell as missing -- ``NA``, ``None``, ``null`` are real class labels there -- while
every other column keeps pandas' default markers (``NA``, ``nan``, ...).
"""

from __future__ import annotations

import codecs
import csv
import errno
import io
import os
import re
import stat
import warnings
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq
from pandas._libs.parsers import STR_NA_VALUES

from workbench import limits
from workbench.data.arff import read_arff_text
from workbench.data.validation import (
    RowLocator,
    check_unique_names,
    closest_names,
    describe_columns,
    plain_row_locator,
    to_float_column,
)
from workbench.errors import DataError
from workbench.file_kind import non_regular_kind

_CSV_MISSING = "an empty cell or a missing-value marker such as 'NA' or 'nan'"
_ARFF_MISSING = "'?' or an empty value"
_PARQUET_MISSING = "a null"


@dataclass
class RawTable:
    """A file as read by one of the format readers, before column-level validation."""

    frame: pd.DataFrame
    locate: RowLocator
    missing_hint: str
    nominal: dict[str, tuple[str, ...]] = field(default_factory=dict)
    text_columns: frozenset[str] = frozenset()




# --------------------------------------------------------------------------------------------
# file-level checks


def _stat_regular(p: Path, source: str) -> os.stat_result:
    """``stat`` of a path that must be a regular data file; DataError otherwise (nothing is opened)."""
    try:
        st = os.stat(p)
    except OSError as exc:
        if exc.errno == errno.ELOOP:
            raise DataError("is a symbolic link loop (too many levels of symbolic links); expected a data file",
                            source=source) from None
        if exc.errno in (errno.ENOENT, errno.ENOTDIR):
            hint = ""
            if p.parent.is_dir():
                near = closest_names(p.name, sorted(x.name for x in p.parent.iterdir()))
                if near:
                    hint = f"; did you mean {', '.join(repr(n) for n in near)}?"
            raise DataError(f"file not found{hint}", source=source) from None
        raise DataError(f"cannot read file ({exc.strerror})", source=source) from None
    if stat.S_ISDIR(st.st_mode):
        raise DataError("is a directory; expected a data file", source=source)
    if not stat.S_ISREG(st.st_mode):
        kind = non_regular_kind(st.st_mode)
        raise DataError(f"is {kind}; expected a regular data file", source=source)
    return st


def _check_path(path: str | Path, allowed: dict[str, str]) -> tuple[Path, str]:
    p = Path(path)
    source = str(path)
    st = _stat_regular(p, source)
    suffix = p.suffix.lower()
    if suffix not in allowed:
        raise DataError(
            f"unsupported file type {suffix or '(no extension)'!r}; expected one of "
            f"{', '.join(sorted(allowed))}",
            source=source,
        )
    if st.st_size == 0:
        raise DataError("file is empty (0 bytes); expected a header line and data rows", source=source)
    if st.st_size > limits.TABLE_BYTES.value:
        raise DataError(limits.exceeded(limits.TABLE_BYTES, st.st_size), source=source)
    return p, allowed[suffix]


def _check_columns(n: int, source: str, location: str) -> None:
    if n > limits.TABLE_COLUMNS.value:
        raise DataError(limits.exceeded(limits.TABLE_COLUMNS, n), source=source, location=location)


def _read_text_bytes(p: Path, source: str) -> tuple[bytes, str]:
    """The file's bytes without a UTF-8 BOM, and the decoded text; raise on invalid UTF-8."""
    cap = limits.TABLE_BYTES.value
    try:
        with open(p, "rb") as fh:
            size = os.fstat(fh.fileno()).st_size
            # read(n) allocates n bytes up front: ask for the file's size (+1 to see growth), not the cap.
            data = fh.read(min(cap, size) + 1)
    except OSError as exc:
        raise DataError(f"cannot read file ({exc.strerror})", source=source) from None
    if len(data) > cap:
        raise DataError(limits.exceeded(limits.TABLE_BYTES, len(data), at_least=True), source=source)
    if len(data) > size:
        raise DataError("the file grew while it was being read; read it again when it is complete", source=source)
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


def _read_csv(p: Path, source: str, *, text_columns: Sequence[str] = ()) -> RawTable:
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
    _check_columns(len(header), source, "line 1")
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
    # Text (target) columns: only an empty cell is missing -- 'NA', 'None', 'null' are real labels there.
    na_values = {c: ([""] if c in dtype else sorted(STR_NA_VALUES)) for c in header}
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            frame = pd.read_csv(
                io.BytesIO(body), header=0, index_col=False, skip_blank_lines=False, engine="c",
                low_memory=False, dtype=dtype or None, keep_default_na=False, na_values=na_values,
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
    return RawTable(frame=frame, locate=_csv_locator(data, end, text, len(frame)), missing_hint=_CSV_MISSING)


# --------------------------------------------------------------------------------------------
# Parquet and ARFF


def _read_parquet(p: Path, source: str) -> RawTable:
    try:
        parquet = pq.ParquetFile(p)
        _check_columns(len(parquet.schema_arrow.names), source, "schema")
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
    return RawTable(frame=frame, locate=plain_row_locator, missing_hint=_PARQUET_MISSING, nominal=nominal)


def _read_arff(p: Path, source: str) -> RawTable:
    _, text = _read_text_bytes(p, source)
    table = read_arff_text(text, source=source)
    text_columns = frozenset(c for c in table.frame.columns if c not in table.numeric)
    frame = table.frame
    for c in table.numeric:
        if not pd.api.types.is_numeric_dtype(frame[c].dtype):
            # liac-arff passes some bad values through as text (e.g. 'nan' in an integer column).
            frame[c] = to_float_column(frame[c], column=c, source=source, locate=table.locate)
    return RawTable(frame=frame, locate=table.locate, missing_hint=_ARFF_MISSING,
                     nominal=table.nominal, text_columns=text_columns)


def read_any(path: str | Path, allowed: dict[str, str], *, text_columns: Sequence[str] = ()) -> tuple[str, RawTable]:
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


