"""One report table as HTML: a sortable table, full-precision sort values, capped rows, a CSV button."""

from __future__ import annotations

import math
import numbers
from typing import Any

import pandas as pd

from workbench.report.markup import esc
from workbench.report.model import Table
from workbench.report.numbers import column_kind, format_number

TABLE_ROWS = 20
"""Rows a table shows before its "show all (N rows)" button (the CSS rule caps at the same number)."""
WIDE_COLUMNS = 10
"""Above this many columns a table says that it scrolls sideways (report.js also flags any overflow)."""
LONG_CELL = 40
"""Text cells longer than this carry their text as a tooltip too (the CSS cuts them to one line)."""


def _is_number(v: Any) -> bool:
    return isinstance(v, numbers.Real) and not isinstance(v, bool)


def format_value(v: Any, decimals: int) -> str:
    """The text shown for one cell: floats to ``decimals`` places, tiny values in e-notation."""
    if v is None or (isinstance(v, float) and math.isnan(v)) or v is pd.NA or v is pd.NaT:
        return ""
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, numbers.Integral):
        return str(int(v))
    if isinstance(v, numbers.Real):
        f = float(v)
        if math.isinf(f):
            return "inf" if f > 0 else "-inf"
        # 3e-7 shown as 0.0000 would claim a p-value of zero: switch to e-notation instead.
        if f != 0 and abs(f) < 0.5 * 10.0 ** (-decimals):
            return f"{f:.{max(decimals - 2, 1)}e}"
        return f"{f:.{decimals}f}"
    return str(v)


def _sort_value(v: numbers.Real) -> str:
    """Full-precision text of a number that JavaScript's ``Number()`` reads back exactly."""
    if isinstance(v, numbers.Integral):
        return str(int(v))
    f = float(v)
    if math.isinf(f):
        return "Infinity" if f > 0 else "-Infinity"
    return repr(f)


def _flat_columns(frame: pd.DataFrame) -> list[str]:
    if isinstance(frame.columns, pd.MultiIndex):
        return [" / ".join(str(p) for p in col if str(p) != "") for col in frame.columns]
    return [str(c) for c in frame.columns]


def _table_frame(frame: pd.DataFrame) -> pd.DataFrame:
    """Bring a meaningful index (named, or not a plain range) into the columns."""
    if isinstance(frame.index, pd.RangeIndex) and frame.index.name is None:
        return frame
    if frame.index.name is None and not isinstance(frame.index, pd.MultiIndex):
        frame = frame.rename_axis("")
    return frame.reset_index()


def render_table(table: Table, table_id: str, filename: str) -> str:
    """One :class:`Table` as a sortable HTML table with a client-side "Download CSV" button.

    Numeric cells carry their full-precision value in ``data-value`` (used for sorting and the
    CSV); the text shows it rounded to ``table.decimals``.
    """
    frame = _table_frame(table.frame)
    columns = _flat_columns(frame)
    kinds = [column_kind(c, frame.iloc[:, j]) for j, c in enumerate(columns)]
    capped = len(frame) > TABLE_ROWS
    best: dict[int, float] = {}
    for name in table.highlight_max:
        for j, col in enumerate(columns):
            if col == str(name):
                values = pd.to_numeric(frame.iloc[:, j], errors="coerce")
                if values.notna().any():
                    best[j] = float(values.max())
    out = [f'<div class="wb-block wb-table-block"><h3>{esc(table.title)}</h3>']
    out.append(
        f'<div class="wb-tools"><button type="button" class="wb-csv" data-table="{esc(table_id)}" '
        f'data-filename="{esc(filename)}">Download CSV</button>'
    )
    if capped:
        out.append(f'<button type="button" class="wb-more" data-table="{esc(table_id)}" aria-expanded="false">'
                   f'show all ({len(frame)} rows)</button>')
    out.append("</div>")
    if len(columns) > WIDE_COLUMNS:
        out.append(f'<p class="wb-scroll-note">{len(columns)} columns: scroll the table sideways.</p>')
    cls = "wb-table wb-sortable" + (" wb-capped" if capped else "") + (" wb-oneline" if len(columns) >= 3 else "")
    out.append(f'<div class="wb-table-wrap"><table class="{cls}" id="{esc(table_id)}">')
    out.append("<thead><tr>")
    for col in columns:
        out.append(f'<th scope="col" tabindex="0" aria-sort="none" data-name="{esc(col)}">{esc(col)}</th>')
    out.append("</tr></thead><tbody>")
    for row in frame.itertuples(index=False, name=None):
        out.append("<tr>")
        for j, v in enumerate(row):
            text = format_number(v, kinds[j], table.decimals)
            if text is None:
                text = format_value(v, table.decimals)
            if _is_number(v) and not math.isnan(float(v)):
                cls = "num best" if j in best and float(v) == best[j] else "num"
                out.append(f'<td class="{cls}" data-value="{_sort_value(v)}">{esc(text)}</td>')
            elif text == "":
                out.append('<td class="na" data-value=""></td>')
            elif len(text) > LONG_CELL:
                out.append(f'<td title="{esc(text)}">{esc(text)}</td>')
            else:
                out.append(f"<td>{esc(text)}</td>")
        out.append("</tr>")
    out.append("</tbody></table></div>")
    if frame.empty:
        out.append('<p class="wb-caption">(no rows)</p>')
    elif capped:
        out.append(f'<p class="wb-caption wb-cap-note">First {TABLE_ROWS} of {len(frame)} rows (in the current sort '
                   'order); "show all" lists every row, the CSV always holds all of them.</p>')
    if table.caption:
        out.append(f'<p class="wb-caption">{esc(table.caption)}</p>')
    out.append("</div>")
    return "".join(out)
