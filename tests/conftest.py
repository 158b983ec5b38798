"""Shared test fixtures: tiny datasets and study configs built in memory."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from workbench.data.dataset import Dataset
from workbench.engine.fingerprint import hash_frame


def make_toy_dataset(n_per_class: int = 40, n_runs: int = 6, seed: int = 0) -> Dataset:
    """Three ordered classes, two informative features, one noise feature, runs and time."""
    rng = np.random.default_rng(seed)
    rows = []
    for k, name in enumerate(("low", "moderate", "high")):
        x1 = rng.normal(k, 0.6, n_per_class)
        x2 = rng.exponential(1 + k, n_per_class)
        x3 = rng.normal(0, 1, n_per_class)
        slip = np.clip(rng.normal(15 + 30 * k, 8, n_per_class), 0, 100)
        for i in range(n_per_class):
            rows.append((x1[i], x2[i], x3[i], name, slip[i]))
    frame = pd.DataFrame(rows, columns=["f1", "f2", "noise", "slip_class", "slip"])
    frame = frame.sample(frac=1.0, random_state=seed).reset_index(drop=True)
    frame["run"] = np.arange(len(frame)) % n_runs
    frame["t"] = np.arange(len(frame)) * 0.01
    return Dataset(
        frame=frame,
        features=("f1", "f2", "noise"),
        target="slip_class",
        task="classification",
        fingerprint=hash_frame(frame),
        source="toy",
        classes=("low", "moderate", "high"),
        continuous="slip",
        group="run",
        time="t",
        class_edges=(30.0, 60.0),
    )


@pytest.fixture
def toy_dataset() -> Dataset:
    return make_toy_dataset()


def make_toy_context(dataset: Dataset | None = None, *, protocol: str = "repeated_kfold", n_splits: int = 3,
                     n_repeats: int = 2, seed: int = 0, workdir=None, n_jobs: int = 1, **split_kw):
    """A RunContext over a toy dataset, for calling one stage directly in a test."""
    from pathlib import Path

    from workbench.config import SplitConfig
    from workbench.data.splits import make_splits
    from workbench.engine.context import RunContext
    from workbench.engine.executor import JoblibExecutor
    from workbench.study import parse_study

    dataset = dataset or make_toy_dataset()
    split_cfg = SplitConfig(protocol=protocol, n_splits=n_splits, n_repeats=n_repeats, **split_kw)
    config = parse_study(
        {"name": "toy", "seed": seed, "data": {"source": "table", "path": "toy.csv", "target": dataset.target},
         "splits": split_cfg.model_dump()},
        "toy.yaml",
        {},
    )
    splits = make_splits(split_cfg, dataset.y, seed=seed, groups=dataset.groups, task=dataset.task)
    return RunContext(config=config, dataset=dataset, splits=splits, seed=seed, executor=JoblibExecutor(n_jobs),
                      workdir=Path(workdir) if workdir else Path(".workbench-test"))


@pytest.fixture
def toy_context(tmp_path):
    return make_toy_context(workdir=tmp_path)
