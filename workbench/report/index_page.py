"""The study index, ``reports/index.html``: one row per study folder's ``summary.json``."""

from __future__ import annotations

import json
import logging
import os
import time
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path

from workbench.report import html as page
from workbench.report.summary import INDEX_COLUMNS, index_columns

log = logging.getLogger(__name__)

SUMMARY_FILE = "summary.json"
"""Written beside each study page: what the index shows for it (so the index can be rebuilt)."""


@dataclass(frozen=True)
class IndexEntry:
    """One study in ``reports/index.html``."""

    study: str
    path: Path
    verdict: str
    simulated: bool = False
    finished: str = ""
    columns: tuple[str, ...] = ()
    """The answer's comparison columns (:data:`INDEX_COLUMNS`), formatted."""



def index_entries(out_root: str | Path) -> list[IndexEntry]:
    """The entries of every study folder under ``out_root`` that has a readable ``summary.json``."""
    entries = []
    for summary in sorted(Path(out_root).glob(f"*/{SUMMARY_FILE}")):
        entry = read_index_entry(summary)
        if entry is None:
            log.warning("ignoring unreadable %s", summary)
        else:
            entries.append(entry)
    return entries


def read_index_entry(summary: Path) -> IndexEntry | None:
    """The index entry a study folder's ``summary.json`` holds, or None when it cannot be read."""
    try:
        data = json.loads(summary.read_text())
        return IndexEntry(str(data["study"]), summary.parent / "index.html", str(data.get("verdict", "")),
                          bool(data.get("simulated")), str(data.get("finished", "")), index_columns(data))
    except (OSError, ValueError, KeyError, TypeError):
        return None


def render_index(entries: Iterable[IndexEntry], out_root: str | Path) -> Path:
    """Write ``out_root/index.html`` linking every study report with its one-line verdict."""
    root = Path(out_root)
    root.mkdir(parents=True, exist_ok=True)
    rows = []
    for e in sorted(entries, key=lambda e: e.study):
        href = Path(os.path.relpath(Path(e.path).resolve(), root.resolve())).as_posix()
        rows.append(page.IndexRow(e.study, href, e.verdict, e.simulated, e.finished, e.columns))
    text = page.render_index_page(rows, footer=[f"Generated {time.strftime('%Y-%m-%dT%H:%M:%S%z')}"],
                                  columns=INDEX_COLUMNS)
    path = root / "index.html"
    page.write_atomic(path, text)
    return path
