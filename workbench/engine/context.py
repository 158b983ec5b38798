"""RunContext: everything a stage may use, passed explicitly. No module-level state."""

from __future__ import annotations

import hashlib
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from filelock import FileLock

from workbench.engine.executor import Executor, SerialExecutor
from workbench.engine.progress import Progress
from workbench.engine.seeds import Seeds


@dataclass(frozen=True)
class RunContext:
    """Frozen bundle: config, dataset, the shared folds, seed source, store root, executor, progress.

    The engine is domain-free: ``config`` is the study's configuration
    (:class:`workbench.config.StudyConfig`), ``dataset`` its
    :class:`~workbench.data.dataset.Dataset` and ``splits`` its
    :class:`~workbench.data.splits.Splits`; stages annotate ``ctx`` with
    :class:`workbench.stages.context.StageContext`, which names those types.
    """

    config: Any
    dataset: Any
    splits: Any
    seed: int
    executor: Executor = field(default_factory=SerialExecutor)
    progress: Progress = field(default_factory=Progress)
    workdir: Path = Path(".workbench")
    extras: dict[str, Any] = field(default_factory=dict)

    @property
    def seeds(self) -> Seeds:
        """The seed service (:mod:`workbench.engine.seeds`): by purpose, and by model identity."""
        return Seeds(self.seed)

    def rng(self, *stream: int | str) -> np.random.Generator:
        """A generator for one named purpose, independent of every other: SeedSequence(seed, stream)."""
        return self.seeds.rng(*stream)

    def seed_for(self, *stream: int | str) -> int:
        """A 32-bit seed derived from the study seed and a stream name (stable across runs)."""
        return self.seeds.stream(*stream)

    @contextmanager
    def search_lock(self, name: str) -> Iterator[None]:
        """Hold an exclusive lock for one named search (an Optuna study) while it runs.

        A lock file under ``<work dir>/optuna/locks/`` (``filelock``: an OS file lock, released by
        the OS if the process dies, so a killed run never leaves it held). It serialises processes
        on one machine that share the work dir; runs on different machines against one server
        database are not serialised.
        """
        folder = self.workdir / "optuna" / "locks"
        folder.mkdir(parents=True, exist_ok=True)
        digest = hashlib.sha256(name.encode()).hexdigest()[:24]
        with FileLock(str(folder / f"{digest}.lock")):
            yield

    @property
    def optuna_storage(self) -> str:
        """The study's Optuna RDB URL (SQLite file under the work dir unless the study names one)."""
        url = self.config.optuna.storage
        if url:
            return url
        path = (self.workdir / "optuna" / f"{self.config.name}.sqlite3").resolve()
        path.parent.mkdir(parents=True, exist_ok=True)
        return f"sqlite:///{path}"
