"""Progress reporting: rich bars on a terminal, heartbeat lines off one, nothing in quiet mode.

The runner announces the study (:meth:`Progress.begin_study`) and each finished stage
(:meth:`Progress.stage_finished`); stages open tasks (:meth:`Progress.task`) for their fit batches.

* :class:`RichProgress` (terminal): an overall bar across the stages with its ETA, one bar per
  task; a bar always ends full (a task without a known total gets one when it finishes).
* :class:`HeartbeatProgress` (a log file, CI, a pipe): one line when a stage starts or ends, and a
  heartbeat line at least every ``interval`` seconds (default 30, or the environment variable
  ``WORKBENCH_HEARTBEAT_SECONDS``) naming what is running, its count and the elapsed time, so a
  long stage is never minutes of silence. The heartbeat is a thread: it also speaks during one
  long fit (a GP's Cholesky factorisation, libsvm) and between stages (loading data).
* :class:`Progress`: nothing (``--quiet``).

A stage that expects to take a while announces its estimate first (:meth:`Progress.estimate`):
``stage regression_vs_classification: estimated ~12 min on 2 cores: 19 GPR fits``.
"""

from __future__ import annotations

import os
import sys
import threading
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import TextIO

#: Environment variable overriding the heartbeat interval in seconds (tests set it low).
HEARTBEAT_ENV = "WORKBENCH_HEARTBEAT_SECONDS"


#: Default seconds between heartbeat lines: 25, so that with a busy machine's scheduling delay no
#: silence off a terminal exceeds 30 s (issue #22; at 30 s one measured silence was 30.5 s).
DEFAULT_HEARTBEAT_S = 25.0


def heartbeat_interval(default: float = DEFAULT_HEARTBEAT_S) -> float:
    """Seconds between heartbeat lines: ``WORKBENCH_HEARTBEAT_SECONDS`` when set to a positive number, else ``default``."""
    raw = os.environ.get(HEARTBEAT_ENV, "").strip()
    try:
        value = float(raw) if raw else default
    except ValueError:
        return default
    return value if value > 0 else default


def estimate_text(stage: str, seconds: float, what: str, workers: int = 1) -> str:
    """``stage NAME: estimated ~12 min on 2 cores: 19 GPR fits`` (rounded: s below 90 s, then min, then h)."""
    if seconds < 90:
        span = f"~{max(1, round(seconds))} s"
    elif seconds < 5400:
        span = f"~{round(seconds / 60)} min"
    else:
        span = f"~{seconds / 3600:.1f} h"
    cores = f" on {workers} core{'s' if workers != 1 else ''}"
    return f"stage {stage}: estimated {span}{cores}: {what}"


class Progress:
    """No-op reporter (quiet mode); the subclasses draw bars or write heartbeat lines."""

    @contextmanager
    def task(self, description: str, total: int | None = None) -> Iterator[Callable[[int], None]]:
        yield lambda n=1: None

    def begin_study(self, study: str, stages: list[str]) -> None:
        """The runner is about to go through ``stages`` (cached ones included) of ``study``."""

    def stage_finished(self, name: str, *, cached: bool, seconds: float) -> None:
        """Stage ``name`` is done (loaded from the cache when ``cached``)."""

    def log(self, message: str) -> None:
        pass

    def estimate(self, stage: str, seconds: float, what: str, workers: int = 1) -> None:
        """Announce that ``stage`` expects to take ``seconds`` (wall) on ``workers`` for ``what``."""
        self.log(estimate_text(stage, seconds, what, workers))

    def close(self) -> None:
        pass


def _clock(seconds: float) -> str:
    seconds = int(round(seconds))
    h, rest = divmod(seconds, 3600)
    m, s = divmod(rest, 60)
    return f"{h}:{m:02d}:{s:02d}" if h else f"{m}:{s:02d}"


class HeartbeatProgress(Progress):
    """Plain lines for a non-terminal: stage start/end and a heartbeat every ``interval`` seconds.

    Parameters
    ----------
    stream : file-like, default sys.stderr
    interval : float or None, default None
        Longest silence, in seconds; None: :func:`heartbeat_interval` (25, or ``WORKBENCH_HEARTBEAT_SECONDS``).
    """

    def __init__(self, stream: TextIO | None = None, interval: float | None = None) -> None:
        self.stream = stream or sys.stderr
        self.interval = float(interval) if interval is not None else heartbeat_interval()
        self._lock = threading.Lock()
        self._tasks: dict[int, list] = {}  # id -> [description, done, total, start]
        self._next = 0
        self._stages: list[str] = []
        self._done = 0
        self._t0 = time.monotonic()
        self._last = time.monotonic()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._beat, name="workbench-heartbeat", daemon=True)
        self._thread.start()

    def _write(self, text: str) -> None:
        with self._lock:
            self._last = time.monotonic()
        try:
            print(f"[{time.strftime('%H:%M:%S')}] {text}", file=self.stream, flush=True)
        except (OSError, ValueError):  # closed pipe or stream: progress must never fail a run
            pass

    def _overall(self) -> str:
        if not self._stages:
            return ""
        elapsed = time.monotonic() - self._t0
        eta = ""
        if 0 < self._done < len(self._stages):
            eta = f", ETA {_clock(elapsed / self._done * (len(self._stages) - self._done))}"
        return f" [overall {self._done}/{len(self._stages)} stages, {_clock(elapsed)} elapsed{eta}]"

    def _beat(self) -> None:
        while not self._stop.wait(min(1.0, self.interval)):
            with self._lock:
                due = time.monotonic() - self._last >= self.interval
                running = [list(v) for v in self._tasks.values()]
            if due and running:
                now = time.monotonic()
                parts = [f"{d} {n}/{t if t is not None else '?'} ({_clock(now - t0)})" for d, n, t, t0 in running]
                self._write("running: " + "; ".join(parts) + self._overall())
            elif due:  # between stages (loading data, rendering): still say the run is alive
                self._write(f"working ({_clock(time.monotonic() - self._t0)} since start){self._overall()}")

    @contextmanager
    def task(self, description, total=None):
        with self._lock:
            tid = self._next
            self._next += 1
            self._tasks[tid] = [description, 0, total, time.monotonic()]
        if description.startswith("stage "):
            self._write(f"{description}: started{self._overall()}")

        def advance(n=1):
            with self._lock:
                if tid in self._tasks:
                    self._tasks[tid][1] += n

        try:
            yield advance
        finally:
            with self._lock:
                self._tasks.pop(tid, None)

    def begin_study(self, study, stages):
        self._stages, self._done, self._t0 = list(stages), 0, time.monotonic()
        self._write(f"study {study}: {len(stages)} stages: {', '.join(stages)}")

    def stage_finished(self, name, *, cached, seconds):
        self._done += 1
        self._write(f"stage {name}: {'cached' if cached else f'done in {seconds:.1f} s'}{self._overall()}")

    def log(self, message):
        self._write(message)

    def close(self):
        self._stop.set()
        self._thread.join(timeout=2)


class RichProgress(Progress):
    """An overall bar across the stages (with ETA) and one bar per task; bars end full."""

    def __init__(self) -> None:
        from rich.console import Console
        from rich.progress import (
            BarColumn,
            MofNCompleteColumn,
            SpinnerColumn,
            TextColumn,
            TimeElapsedColumn,
            TimeRemainingColumn,
        )
        from rich.progress import Progress as _Bars

        self.console = Console(stderr=True)
        self._bars = _Bars(
            SpinnerColumn(),
            TextColumn("[progress.description]{task.description}"),
            BarColumn(),
            MofNCompleteColumn(),
            TimeElapsedColumn(),
            TextColumn("ETA"),
            TimeRemainingColumn(),
            console=self.console,
            transient=False,
        )
        self._overall: int | None = None
        self._bars.start()

    def begin_study(self, study, stages):
        self._overall = self._bars.add_task(f"[bold]{study}: all stages", total=len(stages))

    def stage_finished(self, name, *, cached, seconds):
        if self._overall is not None:
            self._bars.advance(self._overall, 1)

    @contextmanager
    def task(self, description, total=None):
        tid = self._bars.add_task(description, total=total)
        try:
            yield lambda n=1: self._bars.advance(tid, n)
        finally:
            done = next(t for t in self._bars.tasks if t.id == tid)
            final = total if total is not None else max(int(done.completed), 1)
            self._bars.update(tid, total=final, completed=final)
            self._bars.stop_task(tid)

    def log(self, message: str) -> None:
        self._bars.console.print(message)

    def close(self) -> None:
        self._bars.stop()
