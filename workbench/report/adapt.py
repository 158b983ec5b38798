"""Make a report speak about the study's own data: generic wording, ordinal metrics only for ordered classes.

Sections are written once for every study; a few of their sentences cite the papers whose
procedure the built-in studies reproduce ("(paper 001 Table I layout)"). Applied to every section
of a page, :func:`adapt_sections`:

* drops the citations of papers 000-002 (parenthesised ``paper 00N ...`` remarks, ``, paper 00N
  Fig. M:`` prefixes, "(paper 00N)" title suffixes) unless the study reproduces them (a built-in
  simulated source);
* removes the ordinal-metric columns (linear and quadratic weighted kappa) from every table when
  the classes are not ordered -- only slip classes cut by edges (``data.labels``) or the built-in
  slip classes are; terrain names and other labels are not -- and says so once.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from dataclasses import replace

from workbench.report.model import Figure, ReportContext, Section, Table, Text

PAPER_SOURCES = ("simulated_single_wheel", "simulated_rover")
ORDINAL_METRICS = ("quadratic_weighted_kappa", "weighted_kappa")

_PAREN = re.compile(r"\s*\((?:as (?:in )?)?[^()]*?\bpapers? 00\d\b[^()]*(?:\([^()]*\)[^()]*)*\)", re.I)
_INLINE = re.compile(r",\s*papers? 00\d[^:;]*?:", re.I)
_SENTENCE_CITE = re.compile(r"\s*\bpaper 00\d'?s?\b[^.;]*\bconcern\b", re.I)


def is_paper_study(config) -> bool:
    """True when the study reproduces papers 000-002 (a built-in simulated source: their testbed and rover).

    A study on other data -- a user's table, raw runs, BorealTC with its own publication's figures --
    gets no "paper 00N" sentence; its own published figures (``data.published``) are shown as such.
    """
    data = getattr(config, "data", None)
    if data is None:
        return True  # no study to judge by (tests, programmatic use): leave the text alone
    return getattr(data, "source", None) in PAPER_SOURCES


def classes_ordered(rc: ReportContext) -> bool:
    """True when the study's classes have an order (slip classes cut by edges)."""
    ds = rc.dataset
    if ds is None or not getattr(ds, "classes", None):
        return True
    return bool(getattr(ds, "simulated", False) or getattr(ds, "class_edges", None))


def generic_text(text: str) -> str:
    """``text`` without its paper citations (see the module docstring)."""
    if not text:
        return text
    out = _PAREN.sub("", text)
    out = _INLINE.sub(":", out)
    out = _SENTENCE_CITE.sub(" the concern", out)
    return re.sub(r"\s+([.,;:])", r"\1", out).strip() if out != text else text


def _drop_ordinal(frame):
    """``frame`` without ordinal-metric columns (``weighted_kappa_mean``...) and rows (a ``metric`` column)."""
    cols = [c for c in frame.columns if any(str(c).startswith(m) or f" {m}" in str(c) for m in ORDINAL_METRICS)]
    out = frame.drop(columns=cols)
    rows = False
    if "metric" in out.columns:
        keep = ~out["metric"].astype(str).isin(ORDINAL_METRICS)
        rows = not bool(keep.all())
        out = out.loc[keep]
    return out, bool(cols) or rows


def _block(block, generic: bool, ordered: bool):
    if isinstance(block, Text):
        return replace(block, text=generic_text(block.text)) if generic else block
    if isinstance(block, Table):
        frame, dropped = (block.frame, False) if ordered else _drop_ordinal(block.frame)
        caption = generic_text(block.caption) if generic else block.caption
        if dropped:
            caption = (caption + " " if caption else "") + ("Weighted kappas are left out: the classes have no "
                                                             "order.")
        return replace(block, frame=frame, caption=caption,
                       title=generic_text(block.title) if generic else block.title,
                       highlight_max=tuple(h for h in block.highlight_max if h in frame.columns))
    if isinstance(block, Figure) and generic:
        return replace(block, title=generic_text(block.title), caption=generic_text(block.caption))
    return block


def adapt_sections(sections: Sequence[Section], rc: ReportContext) -> list[Section]:
    """Every section with the study-appropriate wording and metrics (module docstring)."""
    generic = not is_paper_study(rc.config)
    ordered = classes_ordered(rc)
    if not generic and ordered:
        return list(sections)
    out = []
    for s in sections:
        blocks = tuple(_block(b, generic, ordered) for b in s.blocks)
        out.append(replace(s, blocks=blocks, title=generic_text(s.title) if generic else s.title,
                           summary=generic_text(s.summary) if generic else s.summary))
    return out
