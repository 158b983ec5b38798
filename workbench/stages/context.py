"""What a stage may use: the typed view of the engine's :class:`~workbench.engine.context.RunContext`.

The engine is domain-free (its context holds ``Any``); stages annotate ``ctx`` with
:class:`StageContext`, which names the study's own types.
"""

from __future__ import annotations

from contextlib import AbstractContextManager
from pathlib import Path
from typing import Protocol

import numpy as np

from workbench.config import StudyConfig
from workbench.data.dataset import Dataset
from workbench.data.splits import Splits
from workbench.engine.executor import Executor
from workbench.engine.progress import Progress


class StageContext(Protocol):
    """The context a stage receives: the study, its dataset and shared folds, seeds, executor, progress."""

    config: StudyConfig
    dataset: Dataset
    splits: Splits
    seed: int
    executor: Executor
    progress: Progress
    workdir: Path

    def rng(self, *stream: int | str) -> np.random.Generator:
        """A generator for one named purpose (see :meth:`RunContext.rng`)."""
        ...

    def seed_for(self, *stream: int | str) -> int:
        """A 32-bit seed for one named purpose (see :meth:`RunContext.seed_for`)."""
        ...

    def search_lock(self, name: str) -> AbstractContextManager[None]:
        """An exclusive lock for one named search (see :meth:`RunContext.search_lock`)."""
        ...

    @property
    def optuna_storage(self) -> str:
        """The study's Optuna RDB URL."""
        ...
