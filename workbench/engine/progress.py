"""Progress reporting: rich bars on a terminal, nothing in quiet mode (CI)."""

from __future__ import annotations

from collections.abc import Callable, Iterator
from contextlib import contextmanager


class Progress:
    """No-op reporter (quiet mode); :class:`RichProgress` draws bars."""

    @contextmanager
    def task(self, description: str, total: int | None = None) -> Iterator[Callable[[int], None]]:
        yield lambda n=1: None

    def log(self, message: str) -> None:
        pass

    def close(self) -> None:
        pass


class RichProgress(Progress):
    """One bar per stage and per fit batch, with elapsed and remaining time."""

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
            TimeRemainingColumn(),
            console=self.console,
            transient=False,
        )
        self._bars.start()

    @contextmanager
    def task(self, description, total=None):
        tid = self._bars.add_task(description, total=total)
        try:
            yield lambda n=1: self._bars.advance(tid, n)
        finally:
            if total is not None:
                self._bars.update(tid, completed=total)
            self._bars.stop_task(tid)

    def log(self, message: str) -> None:
        self._bars.console.print(message)

    def close(self) -> None:
        self._bars.stop()
