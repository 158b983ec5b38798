"""Ctrl-C (SIGINT) that stops every stage, even inside libraries that catch ``KeyboardInterrupt``.

Python turns SIGINT into a ``KeyboardInterrupt`` wherever the main thread happens to be. Some
libraries catch it: Optuna's trial loop records the trial as failed, logs a traceback and, when
the interrupt lands in its storage commit, may carry on with the next trial; a pool can turn a
worker's interrupt into an ordinary exception that a stage handles. The run would then finish and
exit 0 -- with a half-interrupted result cached.

:class:`InterruptGuard` makes the request sticky: its handler records it (and silences library
logging, so no traceback from a library's error report reaches the user) before raising
``KeyboardInterrupt``; :meth:`InterruptGuard.check` raises again wherever the runner looks --
at every progress tick of every stage (:class:`CheckingProgress`) and after each stage, before
its result is stored. So whatever swallowed the first one, the run stops at the next tick with
the CLI's message and exit 130, and no result computed under an interrupt is ever cached.
"""

from __future__ import annotations

import logging
import signal
import threading
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any

from workbench.engine.progress import Progress


class InterruptGuard:
    """Installs a SIGINT handler for its ``with`` block (main thread only; elsewhere a no-op)."""

    def __init__(self) -> None:
        self.requested = False
        self._previous: Any = None
        self._installed = False

    def _handle(self, signum: int, frame: Any) -> None:
        self.requested = True
        logging.disable(logging.CRITICAL)  # a library's "trial failed" traceback is noise now
        raise KeyboardInterrupt

    def check(self) -> None:
        """Raise ``KeyboardInterrupt`` if an interrupt was requested (even if something swallowed it)."""
        if self.requested:
            raise KeyboardInterrupt

    def __enter__(self) -> InterruptGuard:
        if threading.current_thread() is threading.main_thread():
            self._previous = signal.signal(signal.SIGINT, self._handle)
            self._installed = True
        return self

    def __exit__(self, *exc: object) -> None:
        if self._installed:
            signal.signal(signal.SIGINT, self._previous)
            self._installed = False


class CheckingProgress(Progress):
    """A progress reporter that checks the guard on every task start and every tick."""

    def __init__(self, inner: Progress, guard: InterruptGuard) -> None:
        self.inner = inner
        self.guard = guard

    @contextmanager
    def task(self, description: str, total: int | None = None) -> Iterator[Callable[[int], None]]:
        self.guard.check()
        with self.inner.task(description, total=total) as advance:
            def checked(n: int = 1) -> None:
                self.guard.check()
                advance(n)

            yield checked
        self.guard.check()

    def log(self, message: str) -> None:
        self.inner.log(message)

    # Progress defines these as no-ops, so __getattr__ would never see them: forward explicitly
    # (without this the overall count/ETA and the "stage done" lines were silently dropped).
    def begin_study(self, study: str, stages: list[str]) -> None:
        self.inner.begin_study(study, stages)

    def stage_finished(self, name: str, *, cached: bool, seconds: float) -> None:
        self.inner.stage_finished(name, cached=cached, seconds=seconds)

    def estimate(self, stage: str, seconds: float, what: str, workers: int = 1) -> None:
        self.inner.estimate(stage, seconds, what, workers)

    def close(self) -> None:
        self.inner.close()

    def __getattr__(self, name: str) -> Any:  # other reporter features (heartbeats...) pass through
        return getattr(self.inner, name)
