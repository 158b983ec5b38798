"""Benchmark: small hot paths that used to be timed inside unit tests (timings belong in make bench).

Run: ``.venv/bin/python tests/bench/bench_micro.py``; writes ``reports/bench/micro.json``.

* OneR fit on 13,000 rows x 4 features (the wrapper and OneRAttributeEval call it per fold);
* ``classification_scores`` on 2,000 labels (called once per fold and subset by the wrapper);
* loading the BorealTC study's dataset (raw runs -> windows -> features), when the logs are present.
"""

from __future__ import annotations

import json
import os
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]


def best_of(fn, repeats: int = 5) -> float:
    """The fastest of ``repeats`` wall times (seconds): the least disturbed by a shared machine."""
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def main() -> dict:
    from workbench.estimators.one_r import OneRClassifier
    from workbench.stats.metrics import classification_scores

    rng = np.random.default_rng(1)
    X = rng.normal(size=(13_000, 4))
    y = np.digitize(X[:, 0] + rng.normal(size=13_000), [-0.5, 0.5])
    labels = ("a", "b", "c")
    ya, pa = rng.choice(labels, 2000), rng.choice(labels, 2000)
    out = {
        "one_r_fit_13k_rows_s": best_of(lambda: OneRClassifier().fit(X, y)),
        "classification_scores_2k_rows_ms": 1000 * best_of(lambda: classification_scores(ya, pa, labels), 20),
        "load_average": list(os.getloadavg()),
    }
    study = ROOT / "pipelines" / "borealtc_terrain.yaml"
    from workbench.data.sources import load_dataset
    from workbench.study import load_study

    config = load_study(study)
    try:
        t0 = time.perf_counter()
        ds = load_dataset(config)
        out["borealtc_dataset_load_s"] = round(time.perf_counter() - t0, 2)
        out["borealtc_rows"] = int(ds.n_rows)
    except Exception as exc:  # noqa: BLE001 - the logs are optional on a bench machine
        out["borealtc_dataset_load_s"] = None
        out["borealtc_skipped"] = f"{type(exc).__name__}: {exc}"
    dest = ROOT / "reports" / "bench" / "micro.json"
    dest.parent.mkdir(parents=True, exist_ok=True)
    dest.write_text(json.dumps(out, indent=2))
    for k, v in out.items():
        print(f"{k:<36} {v}")
    return out


if __name__ == "__main__":
    main()
