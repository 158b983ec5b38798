"""Benchmark: sliding-variance throughput on one core, and the full feature table build.

Run: ``python tests/bench/bench_features.py``; writes ``reports/bench/features.json``.
Target: >= 20 million raw samples per second for :func:`sliding_variance`.
"""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np

from workbench.data.features import build_feature_table, sliding_variance
from workbench.sim.single_wheel import simulate_runs

ROOT = Path(__file__).resolve().parents[2]


def best_of(fn, repeats=5) -> float:
    best = np.inf
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t)
    return best


def main() -> dict:
    n = 20_000_000
    x = 9.81 + np.random.default_rng(0).standard_normal(n)
    rows = []
    for nw in (10, 30, 100, 1000):
        t = best_of(lambda nw=nw: sliding_variance(x, nw), repeats=3)
        rows.append({"n_window": nw, "seconds": t, "msamples_per_s": n / t / 1e6})
    runs = simulate_runs(10, seed=0)
    t_table = best_of(lambda: build_feature_table(runs), repeats=3)
    print(f"{'n_window':>9}{'seconds':>10}{'Msamples/s':>12}")
    for r in rows:
        print(f"{r['n_window']:>9}{r['seconds']:>10.3f}{r['msamples_per_s']:>12.1f}")
    print(f"feature table (default data, {sum(len(r) for r in runs)} samples): {t_table * 1e3:.1f} ms")
    res = {"n_samples": n, "sliding_variance": rows, "target_msamples_per_s": 20.0,
           "feature_table_s": t_table, "data": "simulated"}
    out = ROOT / "reports" / "bench" / "features.json"
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(res, indent=2))
    return res


if __name__ == "__main__":
    main()
