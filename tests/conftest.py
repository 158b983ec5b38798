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
