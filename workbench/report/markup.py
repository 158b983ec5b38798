"""Markup safety of the report pages: escaping, ids and file-name tokens, and script-body guards.

Escaping rules (section code passes plain text; the report's HTML modules make all markup with these):

* every string that reaches markup (titles, captions, column names, cells, study names, file
  names) goes through :func:`esc` (:func:`html.escape` with ``quote=True``, so it is safe inside
  attributes too);
* figure JSON sits inside a ``<script>`` element, where HTML escaping does not apply; plotly's
  encoder writes ``<`` and ``/`` as ``\\u003c``/``\\u002f`` (plotly >= 5.x), and
  :func:`guard_script` additionally rewrites any ``</`` and ``<!--`` left in a script body, so a
  string such as ``</script>`` inside a trace name cannot end the element early whatever the
  plotly version.
"""

from __future__ import annotations

import html
import re
from typing import Any

SCRIPT_OPEN = re.compile(r"<script\b[^>]*>", re.I)
"""The opening tag of a script element."""


def esc(value: Any) -> str:
    """HTML-escape any value's text (quotes too, so the result is safe in attributes)."""
    return html.escape("" if value is None else str(value), quote=True)


def slug(text: str, fallback: str = "item") -> str:
    """A lowercase ``[a-z0-9_-]`` token for ids and file names (never from raw user text in markup)."""
    s = re.sub(r"[^a-z0-9_-]+", "-", str(text).lower()).strip("-")
    return s[:60] or fallback


class ElementIds:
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
    start = SCRIPT_OPEN.search(markup)
    end = markup.lower().rfind("</script")
    if start is None or end < start.end():
        return markup
    body = markup[start.end() : end].replace("</", "<\\/").replace("<!--", "<\\!--")
    return markup[: start.end()] + body + markup[end:]
