"""HTML assembly of a study report: sections -> one page; every user-supplied string escaped.

The page is self-contained except for plotly.js, which is written once per reports folder as
``reports/plotly.min.js`` (from the installed plotly package) and referenced relatively by every
study page (``../plotly.min.js``): the report works offline, from a ``file://`` URL, and never
loads anything from a CDN. The small CSS and JS of the page (``assets/``) are inlined.

Escaping rules (section code passes plain text; this module is the only place HTML is made):

* every string that reaches markup (titles, captions, column names, cells, study names, file
  names) goes through :func:`html.escape` (``quote=True``, so it is safe inside attributes too);
* figure JSON sits inside a ``<script>`` element, where HTML escaping does not apply; plotly's
  encoder writes ``<`` and ``/`` as ``\\u003c``/``\\u002f`` (plotly >= 5.x), and
  :func:`guard_script` additionally rewrites any ``</`` and ``<!--`` left in a script body, so a
  string such as ``</script>`` inside a trace name cannot end the element early whatever the
  plotly version.
"""

from __future__ import annotations

import html
import json
import logging
import math
import numbers
import re
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from importlib import resources
from typing import Any

import pandas as pd

from workbench.report.files import PLOTLY_JS_NAME, write_atomic, write_plotly_js  # noqa: F401 - re-exported
from workbench.report.model import Figure, Section, Table, Text
from workbench.report.numbers import column_kind, format_number

log = logging.getLogger(__name__)

OPEN_SECTIONS = frozenset({"summary", "overview", "header", "decision"})
"""Sections shown open when the page loads (the answer first); the others start folded."""
TABLE_ROWS = 20
"""Rows a table shows before its "show all (N rows)" button (the CSS rule caps at the same number)."""
WIDE_COLUMNS = 10
"""Above this many columns a table says that it scrolls sideways (report.js also flags any overflow)."""
MAX_FIGURE_PX = 1600
"""Tallest figure drawn; a taller one is capped and says so."""
LONG_CELL = 40
"""Text cells longer than this carry their text as a tooltip too (the CSS cuts them to one line)."""
SECTION_BUDGET_PX = 3300
"""Estimated height of an open section's blocks; later blocks fold under "N more tables, figures and notes"."""
MAX_REPORT_BYTES = 10 * 1024 * 1024
"""Above this a report page gets a visible note (and a log warning): it loads slowly."""

PLOTLY_CONFIG: dict[str, Any] = {
    # The toolbar's camera button exports SVG (vector, for papers); the buttons under each figure
    # offer PNG and SVG explicitly.
    "toImageButtonOptions": {"format": "svg", "scale": 2},
    "displaylogo": False,
    "modeBarButtonsToAdd": ["togglespikelines", "hovercompare"],
    "showSendToCloud": False,
}

# Content-Security-Policy of every page: no network at all (connect-src 'none', no remote
# script/style/img/font), inline script and style allowed (the page is self-contained), blob:
# and data: for image/CSV downloads. Defence in depth next to "no CDN URL in the page".
CSP = (
    "default-src 'none'; script-src 'self' file: 'unsafe-inline'; style-src 'self' 'unsafe-inline'; "
    "img-src 'self' data: blob:; font-src data:; connect-src 'none'; base-uri 'none'; form-action 'none'"
)

_SCRIPT_OPEN = re.compile(r"<script\b[^>]*>", re.I)


def esc(value: Any) -> str:
    """HTML-escape any value's text (quotes too, so the result is safe in attributes)."""
    return html.escape("" if value is None else str(value), quote=True)


def slug(text: str, fallback: str = "item") -> str:
    """A lowercase ``[a-z0-9_-]`` token for ids and file names (never from raw user text in markup)."""
    s = re.sub(r"[^a-z0-9_-]+", "-", str(text).lower()).strip("-")
    return s[:60] or fallback


class _Ids:
    """Unique, deterministic element ids within one page."""

    def __init__(self) -> None:
        self.used: set[str] = set()

    def make(self, prefix: str, text: str) -> str:
        base = f"{prefix}-{slug(text)}"
        candidate, n = base, 2
        while candidate in self.used:
            candidate, n = f"{base}-{n}", n + 1
        self.used.add(candidate)
        return candidate


def guard_script(markup: str) -> str:
    """Neutralise ``</`` and ``<!--`` inside the script element of one plotly div.

    ``markup`` holds one script element (as :func:`plotly.io.to_html` with ``full_html=False``
    writes it): its body runs from the first ``<script ...>`` tag to the *last* ``</script``, so
    a ``</script>`` inside the JSON cannot pass for the end. Inside a script element the HTML
    parser ends the element at the first ``</script`` whatever JavaScript string it sits in, and
    ``<!--`` switches it into an escaped state; rewriting ``</`` as ``<\\/`` and ``<!--`` as
    ``<\\!--`` keeps the meaning inside JavaScript string literals (``\\/`` and ``\\!`` are
    identity escapes) and removes both hazards.
    """
    start = _SCRIPT_OPEN.search(markup)
    end = markup.lower().rfind("</script")
    if start is None or end < start.end():
        return markup
    body = markup[start.end() : end].replace("</", "<\\/").replace("<!--", "<\\!--")
    return markup[: start.end()] + body + markup[end:]


# --------------------------------------------------------------------------- blocks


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


def render_figure(block: Figure, fig_id: str, filename: str) -> str:
    """One :class:`Figure` as a plotly div (plotly.js loaded once by the page, not inlined)."""
    import plotly.io as pio

    from workbench.report.figure_json import figure_dict

    fig = block.figure
    height = None
    try:
        height = fig.layout.height
    except AttributeError:
        pass
    caption_extra = ""
    if height and height > MAX_FIGURE_PX:
        caption_extra = f" (drawn {MAX_FIGURE_PX} px tall instead of {int(height)} px; zoom in to read it)"
        height = MAX_FIGURE_PX
        fig = fig.update_layout(height=height) if hasattr(fig, "update_layout") else fig
    fig = legend_outside(fig)
    div = pio.to_html(
        figure_dict(fig),
        full_html=False,
        include_plotlyjs=False,
        div_id=fig_id,
        config=PLOTLY_CONFIG,
        default_width="100%",
        default_height=f"{int(height)}px" if height else "460px",
        validate=False,  # a graph_objects figure was validated as it was built; a plain dict is checked below
    )
    buttons = "".join(
        f'<button type="button" class="wb-img" data-figure="{esc(fig_id)}" data-format="{fmt}" '
        f'data-filename="{esc(filename)}">{fmt.upper()}</button>'
        for fmt in ("png", "svg")
    )
    text = (block.caption or "") + caption_extra
    caption = f'<p class="wb-caption">{esc(text.strip())}</p>' if text.strip() else ""
    return (
        f'<div class="wb-block wb-figure"><h3>{esc(block.title)}</h3>'
        f'<div class="wb-tools">{buttons}</div><div class="wb-plot">{defer_plot(guard_script(div), fig_id)}</div>'
        f"{caption}</div>"
    )


def legend_outside(fig: Any) -> Any:
    """Keep a legend off the data: a figure with a right-hand second y axis gets its legend above the plot.

    Plotly's default legend sits just right of the plot area, where a second y axis (e.g. slip on
    the right of a time series) draws its ticks; a legend placed explicitly by the section is kept.
    """
    layout = getattr(fig, "layout", None)
    if layout is None or getattr(layout.legend, "x", None) is not None or getattr(layout.legend, "y", None) is not None:
        return fig
    right = any(getattr(getattr(layout, name, None), "side", None) == "right"
                for name in ("yaxis2", "yaxis3", "yaxis4"))
    if right:
        fig.update_layout(legend={"orientation": "h", "x": 0, "xanchor": "left", "y": 1.02, "yanchor": "bottom"})
    return fig


def defer_plot(markup: str, fig_id: str) -> str:
    """Queue the figure's ``Plotly.newPlot`` instead of running it while the page is parsed.

    ``report.js`` draws the figures in view at once and the rest one at a time after the page
    has loaded (and any figure as soon as it scrolls into view): a page with dozens of figures
    becomes usable in well under the time it takes to lay all of them out. The figure's own script
    body is kept unchanged inside a function.
    """
    start = _SCRIPT_OPEN.search(markup)
    end = markup.lower().rfind("</script")
    if start is None or end < start.end():
        return markup
    body = markup[start.end() : end]
    queued = f"(window.WB_PLOTS = window.WB_PLOTS || []).push([{json.dumps(fig_id)}, function () {{{body}}}]);"
    return markup[: start.end()] + queued + markup[end:]


_TEXT_KINDS = {"note", "warning", "verdict", "error"}


def render_text(block: Text) -> str:
    """A paragraph styled by its kind (note, warning, verdict)."""
    kind = block.kind if block.kind in _TEXT_KINDS else "note"
    return f'<p class="wb-text {kind}">{esc(block.text)}</p>'


def render_block(block: Any, ids: _Ids, section_id: str, file_prefix: str) -> str:
    """One block's markup (a figure a section built wrongly becomes a visible error, not a crash)."""
    try:
        if isinstance(block, Table):
            tid = ids.make("tbl", f"{section_id}-{block.title}")
            return render_table(block, tid, f"{file_prefix}-{slug(block.title, 'table')}.csv")
        if isinstance(block, Figure):
            fid = ids.make("fig", f"{section_id}-{block.title}")
            return render_figure(block, fid, f"{file_prefix}-{slug(block.title, 'figure')}")
        if isinstance(block, Text):
            return render_text(block)
        raise TypeError(f"unknown block type {type(block).__name__}")
    except Exception as exc:
        log.exception("a block of report section %r could not be rendered", section_id)
        title = getattr(block, "title", "")
        return render_text(Text(f"Block {title!r} could not be shown: {type(exc).__name__}: {exc}", "warning"))


def render_section(section: Section, anchor: str, ids: _Ids, file_prefix: str) -> str:
    """A section: a collapsible ``<details>`` (open for :data:`OPEN_SECTIONS`) with its blocks in order.

    The one-line summary of a closed section stays visible next to its title.
    """
    is_open = " open" if section.id in OPEN_SECTIONS else ""
    line = f'<span class="wb-sum-line">{esc(section.summary)}</span>' if section.summary else ""
    parts = [f'<section class="wb-section" id="{esc(anchor)}"><details class="wb-fold"{is_open}>'
             f'<summary><h2>{esc(section.title)}</h2>{line}</summary>']
    shown, rest = split_blocks(section.blocks)
    parts.extend(render_block(block, ids, section.id, file_prefix) for block in shown)
    if rest:
        titles = "; ".join(getattr(b, "title", "") for b in rest if getattr(b, "title", ""))
        parts.append(f'<details class="wb-rest"><summary>{len(rest)} more tables, figures and notes: {esc(titles)}'
                     "</summary>")
        parts.extend(render_block(block, ids, section.id, file_prefix) for block in rest)
        parts.append("</details>")
    parts.append("</details></section>")
    return "".join(parts)


def estimate_px(block: Any) -> int:
    """Rough rendered height of a block at the page's width (to keep an open section under the budget)."""
    if isinstance(block, Figure):
        height = getattr(getattr(block.figure, "layout", None), "height", None) or 460
        return min(int(height), MAX_FIGURE_PX) + 110
    if isinstance(block, Table):
        return 34 * min(len(block.frame), TABLE_ROWS) + 150 + (40 if len(block.frame) > TABLE_ROWS else 0)
    if isinstance(block, Text):
        return 40 + 24 * (len(block.text) // 140 + block.text.count("\n") + 1)
    return 200


def split_blocks(blocks: Sequence[Any], budget: int = SECTION_BUDGET_PX) -> tuple[list[Any], list[Any]]:
    """The blocks shown open, in order, while their estimated height fits ``budget``; the rest fold under "more".

    The first block (the section's verdict or lead) is always shown.
    """
    total, shown = 0, []
    for i, block in enumerate(blocks):
        total += estimate_px(block)
        if i > 0 and total > budget:
            return shown, list(blocks[i:])
        shown.append(block)
    return shown, []


# --------------------------------------------------------------------------- pages


def _asset(name: str) -> str:
    return resources.files("workbench.report").joinpath("assets", name).read_text(encoding="utf-8")


def render_page(
    sections: Sequence[Section],
    *,
    title: str,
    study: str,
    simulated: bool,
    footer: Iterable[str] = (),
    notes: Iterable[str] = (),
    plotly_src: str = f"../{PLOTLY_JS_NAME}",
    index_href: str | None = "../index.html",
) -> str:
    """A whole study page: sticky navigation (one link per section), sections, footer.

    Parameters
    ----------
    title
        Page heading (the study's ``report.title`` or its name); escaped.
    study
        Study name, used in the download file names (slugged) and shown; escaped.
    simulated
        Shows the "SIMULATED DATA" banner at the top of the page (DESIGN honesty rule).
    footer, notes
        Plain-text lines: the footer (manifest path, generation time), notes shown under the
        banner (e.g. "this page is larger than 10 MB").
    plotly_src
        Relative URL of the shared plotly.js (never a CDN).
    """
    ids = _Ids()
    prefix = slug(study, "study")
    anchors = [ids.make("sec", s.id) for s in sections]
    nav = "".join(f'<li><a href="#{esc(a)}">{esc(s.title)}</a></li>' for s, a in zip(sections, anchors, strict=True))
    home = f'<a class="wb-home" href="{esc(index_href)}">All studies</a>' if index_href else ""
    home = '<button type="button" class="wb-fold-all" data-open="false">unfold all</button>' + home
    body = "".join(render_section(s, a, ids, prefix) for s, a in zip(sections, anchors, strict=True))
    banner = (
        '<div class="wb-banner simulated" role="note">SIMULATED DATA: not measurements (see the overview).</div>'
        if simulated
        else ""
    )
    note_html = "".join(f'<p class="wb-text warning">{esc(n)}</p>' for n in notes)
    foot = "".join(f"<div>{esc(line)}</div>" for line in footer)
    return (
        "<!DOCTYPE html>\n"
        '<html lang="en"><head><meta charset="utf-8">'
        '<meta name="viewport" content="width=device-width, initial-scale=1">'
        f'<meta http-equiv="Content-Security-Policy" content="{esc(CSP)}">'
        '<meta name="generator" content="slip-workbench">'
        f"<title>{esc(title)}</title>"
        f"<style>{_asset('report.css')}</style>"
        f'<script src="{esc(plotly_src)}" charset="utf-8"></script>'
        f"<script>{_asset('report.js')}</script>"
        "</head><body>"
        f'<nav class="wb-nav" aria-label="Sections"><div class="wb-brand">{esc(title)}</div><ul>{nav}</ul>{home}</nav>'
        f'<main><h1>{esc(title)}</h1>{banner}{note_html}{body}</main>'
        f"<footer>{foot}</footer>"
        "</body></html>\n"
    )


@dataclass(frozen=True)
class IndexRow:
    """One line of the study index page."""

    study: str
    href: str
    verdict: str
    simulated: bool = False
    finished: str = ""
    columns: tuple[str, ...] = ()
    """Extra cells (the answers' comparison columns), in the order of ``render_index_page(columns=...)``."""


def render_index_page(rows: Sequence[IndexRow], *, title: str = "Slip workbench reports",
                      footer: Iterable[str] = (), columns: Sequence[str] = ()) -> str:
    """The index page linking every study report with its one-line verdict (and the answers' columns)."""
    if rows:
        body_rows = "".join(
            f'<tr><td><a href="{esc(r.href)}">{esc(r.study)}</a></td>'
            + "".join(f"<td>{esc(c)}</td>" for c in (tuple(r.columns) + ("-",) * len(columns))[:len(columns)])
            + f'<td class="verdict">{esc(r.verdict)}</td>'
            f"<td>{'simulated' if r.simulated else 'real / user data'}</td><td>{esc(r.finished)}</td></tr>"
            for r in rows
        )
        table = (
            '<div class="wb-table-wrap"><table class="wb-table wb-sortable wb-index" id="tbl-studies"><thead><tr>'
            '<th scope="col" aria-sort="none" tabindex="0">Study</th>'
            + "".join(f'<th scope="col" aria-sort="none" tabindex="0">{esc(c)}</th>' for c in columns)
            + '<th scope="col" aria-sort="none" tabindex="0">Verdict</th>'
            '<th scope="col" aria-sort="none" tabindex="0">Data</th>'
            '<th scope="col" aria-sort="none" tabindex="0">Run finished</th>'
            f"</tr></thead><tbody>{body_rows}</tbody></table></div>"
        )
    else:
        table = '<p class="wb-text note">No study reports yet: run <code>workbench run-all pipelines/*.yaml</code>.</p>'
    foot = "".join(f"<div>{esc(line)}</div>" for line in footer)
    return (
        "<!DOCTYPE html>\n"
        '<html lang="en"><head><meta charset="utf-8">'
        '<meta name="viewport" content="width=device-width, initial-scale=1">'
        f'<meta http-equiv="Content-Security-Policy" content="{esc(CSP)}">'
        f"<title>{esc(title)}</title><style>{_asset('report.css')}</style>"
        f"<script>{_asset('report.js')}</script></head><body>"
        f'<nav class="wb-nav"><div class="wb-brand">{esc(title)}</div></nav>'
        f"<main><h1>{esc(title)}</h1>{table}</main><footer>{foot}</footer></body></html>\n"
    )
