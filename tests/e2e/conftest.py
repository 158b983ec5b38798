"""Browser fixtures: Debian's Chromium driven by Playwright (sync API), offline, fresh profile.

No browser is downloaded (``playwright install`` is never run): the tests use
``/usr/bin/chromium`` (``make browser`` installs it) and skip with a reason without it.
Every request that is not ``file:``, ``data:`` or ``blob:`` is aborted and recorded, so a test
can assert the report needs no network.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pytest

CHROMIUM = Path("/usr/bin/chromium")
CHROMIUM_ARGS = [
    "--no-sandbox",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--disable-quic",
    "--no-first-run",
]
LOCAL_SCHEMES = ("file:", "data:", "blob:", "about:")


@dataclass
class Browser:
    context: Any
    blocked: list[str] = field(default_factory=list)


@pytest.fixture
def browser(tmp_path):
    """A persistent Chromium context on an empty profile under ``tmp_path`` with the network cut."""
    if not CHROMIUM.exists():
        pytest.skip(f"{CHROMIUM} not found: install Debian's chromium (`make browser`) to run browser tests")
    sync_api = pytest.importorskip("playwright.sync_api", reason="playwright (Python) is not installed")
    profile = tmp_path / "chromium-profile"
    profile.mkdir()
    with sync_api.sync_playwright() as p:
        context = p.chromium.launch_persistent_context(
            str(profile),
            executable_path=str(CHROMIUM),
            headless=True,
            args=CHROMIUM_ARGS,
            accept_downloads=True,
            viewport={"width": 1280, "height": 800},
        )
        state = Browser(context)

        def gate(route):
            url = route.request.url
            if url.startswith(LOCAL_SCHEMES):
                route.continue_()
            else:
                state.blocked.append(url)
                route.abort()

        context.route("**/*", gate)
        try:
            yield state
        finally:
            context.close()
