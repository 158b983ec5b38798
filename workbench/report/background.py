"""Render one study's report in a forked child while ``run_all`` goes on with the next study.

On two cores a warm ``run-all`` (every stage a cache hit) spends about as long reading a study's
results back and checking its cache keys as rendering the previous study's page; the two
overlap when the page is rendered by a child process. The child is forked (POSIX), so it shares
the results already in memory (nothing is pickled to it) and imports nothing again; it writes the
page files and sends back only a small picklable value (the index entry).

At most one child runs at a time (:meth:`BackgroundRenderer.submit` first waits for the previous
one). An exception in the child is sent back and raised by :meth:`~BackgroundRenderer.wait` in
the parent; a child that dies without answering (killed, crashed) has its work done again in the
parent. Where ``os.fork`` does not exist the work runs in the parent at once.
"""

from __future__ import annotations

import logging
import os
import pickle
import sys
from collections.abc import Callable
from typing import Any

log = logging.getLogger(__name__)


def can_fork() -> bool:
    """Whether a child can be forked here (POSIX, not disabled by ``WORKBENCH_RENDER_IN_CHILD=0``)."""
    return hasattr(os, "fork") and os.environ.get("WORKBENCH_RENDER_IN_CHILD", "1") != "0"


def _fresh_streams() -> None:
    """Give the child its own stdout/stderr objects (a parent thread may have held their locks at the fork)."""
    for name, fd in (("stdout", 1), ("stderr", 2)):
        old = getattr(sys, name)
        try:
            new = os.fdopen(os.dup(fd), "w", buffering=1, encoding=getattr(old, "encoding", None) or "utf-8",
                            errors="backslashreplace")
        except OSError:
            continue
        setattr(sys, name, new)
        for handler in logging.root.handlers + [logging.lastResort]:
            if isinstance(handler, logging.StreamHandler) and handler.stream is old:
                handler.setStream(new)


class BackgroundRenderer:
    """Runs one callable at a time in a forked child; :meth:`wait` returns (or raises) its outcome."""

    def __init__(self, enabled: bool | None = None):
        self.enabled = can_fork() if enabled is None else enabled and hasattr(os, "fork")
        self._pending: tuple[int, int, Callable[[], Any], Callable[[Any], None]] | None = None

    def submit(self, fn: Callable[[], Any], done: Callable[[Any], None]) -> None:
        """Start ``fn()`` in a child (after the previous one has finished); ``done(value)`` in the parent."""
        self.wait()
        if not self.enabled:
            done(fn())
            return
        read_fd, write_fd = os.pipe()
        sys.stdout.flush()
        sys.stderr.flush()
        pid = os.fork()
        if pid == 0:  # the child: do the work, send the outcome, leave at once
            status = 0
            try:
                os.close(read_fd)
                _fresh_streams()
                try:
                    outcome = ("ok", fn())
                except BaseException as exc:  # noqa: BLE001 - every failure goes back to the parent
                    outcome = ("error", exc)
                try:
                    data = pickle.dumps(outcome)
                except Exception as exc:  # an unpicklable exception or value: its text instead
                    data = pickle.dumps(("error", RuntimeError(f"{type(outcome[1]).__name__}: {outcome[1]} ({exc})")))
                with os.fdopen(write_fd, "wb") as fh:
                    fh.write(data)
                sys.stdout.flush()
                sys.stderr.flush()
            except BaseException:  # noqa: BLE001 - never return into the parent's code
                status = 1
            finally:
                os._exit(status)
        os.close(write_fd)
        self._pending = (pid, read_fd, fn, done)

    def wait(self) -> None:
        """Wait for the running child, if any, and hand its value to its ``done`` (or raise its error)."""
        if self._pending is None:
            return
        pid, read_fd, fn, done = self._pending
        self._pending = None
        with os.fdopen(read_fd, "rb") as fh:
            data = fh.read()
        os.waitpid(pid, 0)
        try:
            kind, value = pickle.loads(data)
        except Exception:  # the child died without answering: do its work here
            log.warning("the report child process ended without a result; rendering in the main process")
            done(fn())
            return
        if kind == "error":
            raise value
        done(value)
