"""What a report section is made of: pure data (tables, plotly figures, text), no HTML.

Each stage has ``workbench/report/sections/<stage>.py`` with ``info(result, rc) -> Section``.
Section functions are pure: they read a stage result (and the :class:`ReportContext`) and
return blocks; they never fit a model or read files. ``workbench/report/html.py`` turns
sections into one HTML page and escapes every user-supplied string there, so section code
passes plain (unescaped) text.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Literal

import pandas as pd


@dataclass(frozen=True)
class Table:
    """A table shown sortable by any column and downloadable as CSV."""

    title: str
    frame: pd.DataFrame
    caption: str = ""
    decimals: int = 4
    highlight_max: tuple[str, ...] = ()
    """Columns whose best (max) value is highlighted."""


@dataclass(frozen=True)
class Figure:
    """A plotly figure (``plotly.graph_objects.Figure``); exportable as PNG/SVG from its toolbar."""

    title: str
    figure: Any
    caption: str = ""


@dataclass(frozen=True)
class Text:
    """A paragraph. ``kind`` styles it: a plain note, a warning, or the stage's verdict."""

    text: str
    kind: Literal["note", "warning", "verdict"] = "note"


Block = Table | Figure | Text


@dataclass(frozen=True)
class Section:
    """One stage's part of a report: an anchor id, a title for the navigation bar, blocks."""

    id: str
    title: str
    blocks: tuple[Block, ...]
    summary: str = ""
    """One line for the study index (e.g. the chosen model and its test accuracy)."""


@dataclass(frozen=True)
class ReportContext:
    """What a section may consult besides its own result: the study, data, folds, other results."""

    config: Any
    dataset: Any
    splits: Any
    manifest: dict
    results: dict[str, Any] = field(default_factory=dict)
