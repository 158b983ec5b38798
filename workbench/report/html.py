"""HTML assembly of a study report: sections -> one page; every user-supplied string escaped.

This module is the page shell (sections, folding, navigation, the study and index pages); one
table is :mod:`workbench.report.html_table`, one figure :mod:`workbench.report.html_figure`, and
the escaping, ids and script guards :mod:`workbench.report.markup`. The names of those modules
that callers used from here are re-exported.

The page is self-contained except for plotly.js, which is written once per reports folder as
``reports/plotly.min.js`` (from the installed plotly package) and referenced relatively by every
study page (``../plotly.min.js``): the report works offline, from a ``file://`` URL, and never
loads anything from a CDN. The small CSS and JS of the page (``assets/``) are inlined.

Escaping rules: :mod:`workbench.report.markup`.
"""

from __future__ import annotations

import logging
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from importlib import resources
from typing import Any

from workbench.report.files import PLOTLY_JS_NAME, write_atomic, write_plotly_js  # noqa: F401 - re-exported
from workbench.report.html_figure import (  # noqa: F401 - re-exported
    MAX_FIGURE_PX,
    PLOTLY_CONFIG,
    defer_plot,
    legend_outside,
    render_figure,
)
from workbench.report.html_table import LONG_CELL, TABLE_ROWS, WIDE_COLUMNS, format_value, render_table  # noqa: F401
from workbench.report.markup import ElementIds, esc, guard_script, slug  # noqa: F401 - re-exported
from workbench.report.model import Figure, Section, Table, Text

log = logging.getLogger(__name__)

_Ids = ElementIds  # the name the page code and its tests use

OPEN_SECTIONS = frozenset({"summary", "overview", "header", "decision"})
"""Sections shown open when the page loads (the answer first); the others start folded."""
SECTION_BUDGET_PX = 3300
"""Estimated height of an open section's blocks; later blocks fold under "N more tables, figures and notes"."""
MAX_REPORT_BYTES = 10 * 1024 * 1024
"""Above this a report page gets a visible note (and a log warning): it loads slowly."""

# Content-Security-Policy of every page: no network at all (connect-src 'none', no remote
# script/style/img/font), inline script and style allowed (the page is self-contained), blob:
# and data: for image/CSV downloads. Defence in depth next to "no CDN URL in the page".
CSP = (
    "default-src 'none'; script-src 'self' file: 'unsafe-inline'; style-src 'self' 'unsafe-inline'; "
    "img-src 'self' data: blob:; font-src data:; connect-src 'none'; base-uri 'none'; form-action 'none'"
)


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
