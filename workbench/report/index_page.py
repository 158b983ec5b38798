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
    root = Path(out_root)
    entries = []
    for summary in sorted(root.glob(f"*/{SUMMARY_FILE}")):
        try:
            data = json.loads(summary.read_text())
            entries.append(
                IndexEntry(str(data["study"]), summary.parent / "index.html", str(data.get("verdict", "")),
                           bool(data.get("simulated")), str(data.get("finished", "")), index_columns(data))
            )
        except (OSError, ValueError, KeyError, TypeError):
            log.warning("ignoring unreadable %s", summary)
    return entries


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
