"""Column-level checks shared by the table readers in :mod:`workbench.data.io`.

Every check is vectorised; only once a check has failed do we look for the first bad row, so
a clean 1M-row table costs a few array passes.

Row numbering convention (used in every message): ``row N`` is the N-th *data* row counted
from 1, the header (or the ARFF declarations) not counted. Where the reader knows it, the
physical line of the file is given as well, e.g. ``row 17 (line 18)``.
"""

from __future__ import annotations

import difflib
from collections.abc import Callable, Sequence

import numpy as np
import pandas as pd

from workbench.errors import DataError

#: Maps a 0-based row position of a raw frame to the text a user needs to find it.
RowLocator = Callable[[int], str]


def plain_row_locator(position: int) -> str:
    """Locate a row of a table that has no line structure (Parquet, an in-memory frame)."""
    return f"row {position + 1}"


def closest_names(name: str, candidates: Sequence[str], n: int = 3) -> list[str]:
    """Names in ``candidates`` that look like ``name``: case-insensitive equals first, then difflib.

    Parameters
    ----------
    name : str
        The name the user asked for.
    candidates : sequence of str
        The names that exist.
    n : int, default 3
        How many suggestions at most.

    Returns
    -------
    list of str
        Up to ``n`` suggestions, best first (possibly empty).
    """
    folded = [c for c in candidates if c.strip().lower() == name.strip().lower()]
    fuzzy = difflib.get_close_matches(name, list(candidates), n=n, cutoff=0.6)
    out: list[str] = []
    for c in folded + fuzzy:
        if c not in out:
            out.append(c)
    return out[:n]


def describe_columns(columns: Sequence[str], limit: int = 20) -> str:
    """Render a column list for a message, truncated so a 500-column table stays readable."""
    shown = ", ".join(repr(c) for c in columns[:limit])
    if len(columns) > limit:
        shown += f", ... ({len(columns) - limit} more)"
    return shown


def check_unique_names(names: Sequence[str], *, source: str, what: str = "column", location: str | None = None) -> None:
    """Raise on a repeated column name.

    pandas silently renames a second ``x`` to ``x.1``; a user then trains on a column that does
    not exist in their file, so the raw header is checked before pandas sees it.

    Raises
    ------
    DataError
        Naming the repeated name and both 1-based column positions.
    """
    seen: dict[str, int] = {}
    for i, name in enumerate(names):
        if name in seen:
            raise DataError(
                f"{what} name {name!r} appears twice (columns {seen[name] + 1} and {i + 1}); "
                "every column needs a unique name",
                source=source,
                location=location,
            )
        seen[name] = i


def _first_true(mask: np.ndarray) -> int:
    return int(np.flatnonzero(mask)[0])


def to_float_column(
    series: pd.Series, *, column: str, source: str, locate: RowLocator, expected: str = "a number"
) -> np.ndarray:
    """Convert a raw column to float64, raising on the first value that is not a number.

    Missing cells are left as NaN here; :func:`check_finite` reports them, so that one message
    wording covers every reader.

    Parameters
    ----------
    series : pandas.Series
        The column as read (numeric, string or object dtype).
    column, source : str
        For the message.
    locate : RowLocator
        Maps a 0-based position to the user-facing row text.
    expected : str
        What a value should be, for the message.

    Returns
    -------
    numpy.ndarray
        float64 values, NaN where the cell was missing.

    Raises
    ------
    DataError
        ``"<source>: column 'x', row 17 (line 18): value 'abc' is not <expected>"``.
    """
    if pd.api.types.is_bool_dtype(series.dtype) or pd.api.types.is_numeric_dtype(series.dtype):
        if isinstance(series.dtype, pd.CategoricalDtype):
            series = series.astype(object)
        else:
            return series.to_numpy(dtype="float64", na_value=np.nan)
    converted = pd.to_numeric(series.astype(object), errors="coerce")
    values = np.asarray(converted, dtype="float64")
    bad = np.isnan(values) & series.notna().to_numpy()
    if bad.any():
        i = _first_true(bad)
        raise DataError(
            f"value {series.iloc[i]!r} is not {expected}",
            source=source,
            location=f"column {column!r}, {locate(i)}",
        )
    return values


def looks_numeric(series: pd.Series) -> bool:
    """True when a text column is mostly numbers, i.e. probably a numeric column with a typo.

    Used when features are inferred: a column that is numeric apart from a stray ``"abc"`` must
    raise rather than silently drop out of the feature set.
    """
    if pd.api.types.is_numeric_dtype(series.dtype) or pd.api.types.is_bool_dtype(series.dtype):
        return True
    present = series.dropna()
    if present.empty:
        return False
    parsed = pd.to_numeric(present.astype(object), errors="coerce")
    return bool(parsed.notna().mean() >= 0.5)


def check_finite(frame: pd.DataFrame, columns: Sequence[str], *, source: str, locate: RowLocator,
                 missing_hint: str = "an empty cell or a missing-value marker such as 'NA'") -> None:
    """Raise on the first (lowest row, then leftmost column) missing or infinite value.

    Parameters
    ----------
    frame : pandas.DataFrame
        Numeric columns (float64) plus possibly object columns; only ``columns`` are checked,
        and infinity only in numeric ones.
    columns : sequence of str
        Columns to check.
    source : str
        For the message.
    locate : RowLocator
        Maps a 0-based position to the user-facing row text.
    missing_hint : str
        How a missing value is spelt in this format, for the message.

    Raises
    ------
    DataError
        ``"<source>: column 'x', row 17 (line 18): missing value (...); every used cell must be
        filled"`` or ``"...: value inf is not finite; ..."``.
    """
    best: tuple[int, int, str] | None = None
    for order, col in enumerate(columns):
        s = frame[col]
        missing = s.isna().to_numpy()
        infinite = np.zeros(len(s), dtype=bool)
        if pd.api.types.is_float_dtype(s.dtype):
            infinite = np.isinf(s.to_numpy(dtype="float64", na_value=np.nan))
        bad = missing | infinite
        if bad.any():
            i = _first_true(bad)
            kind = "missing" if missing[i] else "infinite"
            if best is None or (i, order) < best[:2]:
                best = (i, order, kind)
    if best is None:
        return
    i, order, kind = best
    col = columns[order]
    if kind == "missing":
        message = f"missing value ({missing_hint}); every used cell must be filled"
    else:
        message = f"value {frame[col].iloc[i]} is not finite; expected a finite number"
    raise DataError(message, source=source, location=f"column {col!r}, {locate(i)}")


#: Largest magnitude accepted in a numeric column. Variances, Pearson correlations and scaling sum
#: squares: above ~1.3e154 a single square overflows float64 to inf and every statistic of the
#: column becomes inf/NaN without an error (1e308 is finite, its square is not). 1e150 leaves
#: room for sums over ~1e8 rows.
MAX_MAGNITUDE = 1e150


def check_magnitude(frame: pd.DataFrame, columns: Sequence[str], *, source: str, locate: RowLocator,
                    limit: float = MAX_MAGNITUDE) -> None:
    """Raise on the first (lowest row, then leftmost column) value with ``|x| > limit``.

    Raises
    ------
    DataError
        ``"<source>: column 'x', row 3 (line 4): value 1e+308 is too large (|x| > 1e+150): its
        square overflows float64, so variances and correlations would be inf; rescale the column"``.
    """
    best: tuple[int, int] | None = None
    for order, col in enumerate(columns):
        s = frame[col]
        if not pd.api.types.is_numeric_dtype(s.dtype) or pd.api.types.is_bool_dtype(s.dtype):
            continue
        values = s.to_numpy(dtype="float64", na_value=np.nan)
        with np.errstate(invalid="ignore"):
            bad = np.abs(values) > limit
        if bad.any():
            i = _first_true(bad)
            if best is None or (i, order) < best:
                best = (i, order)
    if best is None:
        return
    i, order = best
    col = columns[order]
    raise DataError(
        f"value {float(frame[col].iloc[i]):g} is too large (|x| > {limit:g}): its square overflows float64, "
        "so variances and correlations would be inf; rescale the column (e.g. change its units)",
        source=source, location=f"column {col!r}, {locate(i)}",
    )


def constant_columns(frame: pd.DataFrame, columns: Sequence[str]) -> list[str]:
    """Columns in ``columns`` whose every value is equal (a feature that carries no information)."""
    out = []
    for col in columns:
        values = frame[col].to_numpy()
        if len(values) and (values == values[0]).all():
            out.append(col)
    return out


def check_time_column(
    frame: pd.DataFrame,
    column: str = "t",
    *,
    source: str | None = None,
    by: str | None = None,
    locate: RowLocator = plain_row_locator,
) -> None:
    """Raise unless timestamps strictly increase (within each ``by`` group, if given).

    Parameters
    ----------
    frame : pandas.DataFrame
        The table; positions are counted as rows (row 1 is ``frame.iloc[0]``).
    column : str, default "t"
        The timestamp column; must be numeric.
    source : str, optional
        File the frame came from, for the message.
    by : str, optional
        A run/group column: when given, time may restart at each new group and is checked
        within every group in order of appearance.
    locate : RowLocator, optional
        Maps a 0-based position to the user-facing row text; default ``"row N"``.

    Raises
    ------
    DataError
        ``"<source>: column 't', row 17: timestamp 1.5 repeats row 16"`` or
        ``"<source>: column 't', row 17: timestamp 1.2 is earlier than row 16 (1.5); timestamps
        must strictly increase"``; also when the column (or ``by``) is missing, non-numeric or
        has missing values.
    """
    for needed in [column] + ([by] if by is not None else []):
        if needed not in frame.columns:
            hint = closest_names(needed, [str(c) for c in frame.columns])
            suffix = f"; did you mean {', '.join(repr(h) for h in hint)}?" if hint else ""
            raise DataError(
                f"no column {needed!r} (columns are {describe_columns([str(c) for c in frame.columns])}){suffix}",
                source=source,
            )
    t = to_float_column(frame[column], column=column, source=source or "", locate=locate,
                        expected="a timestamp (a number)")
    check_finite(pd.DataFrame({column: t}), [column], source=source or "", locate=locate)
    positions = np.arange(len(t))
    if by is None:
        previous = np.concatenate([[-1], positions[:-1]]) if len(t) else positions
        has_previous = positions > 0
    else:
        # Position of the previous row of the same group (groups need not be contiguous).
        prev = pd.Series(positions).groupby(frame[by].to_numpy(), sort=False).shift(1)
        has_previous = prev.notna().to_numpy()
        previous = prev.fillna(-1).to_numpy(dtype=np.int64)
    step = np.full(len(t), np.inf)
    step[has_previous] = t[has_previous] - t[previous[has_previous]]
    bad = step <= 0
    if not bad.any():
        return
    i = _first_true(bad)
    j = int(previous[i])
    now, before = float(t[i]), float(t[j])
    group = f" within {by} {frame[by].iloc[i]!r}" if by is not None else ""
    if step[i] == 0:
        message = f"timestamp {now!r} repeats {locate(j)}{group}; timestamps must strictly increase"
    else:
        message = (f"timestamp {now!r} is earlier than {locate(j)} ({before!r}){group}; "
                   "timestamps must strictly increase")
    raise DataError(message, source=source, location=f"column {column!r}, {locate(i)}")
