"""Benchmark: time to simulate and write the default dataset (10 runs, seed 0).

Run: ``python tests/bench/bench_simulate.py``; writes ``reports/bench/simulate.json``.
"""

from __future__ import annotations

import json
import tempfile
import time
from pathlib import Path

from workbench.sim.single_wheel import simulate_runs, write_runs

ROOT = Path(__file__).resolve().parents[2]


def main() -> dict:
    t0 = time.perf_counter()
    runs = simulate_runs(10, seed=0)
    t1 = time.perf_counter()
    with tempfile.TemporaryDirectory() as d:
        write_runs(runs, d)
    t2 = time.perf_counter()
    res = {"data": "simulated", "n_runs": 10, "n_samples": int(sum(len(r) for r in runs)),
           "simulate_s": t1 - t0, "write_s": t2 - t1, "total_s": t2 - t0, "budget_s": 30.0}
    print(f"{'quantity':<12}{'value':>12}")
    for k in ("n_samples", "simulate_s", "write_s", "total_s", "budget_s"):
        print(f"{k:<12}{res[k]:>12.3f}" if isinstance(res[k], float) else f"{k:<12}{res[k]:>12}")
    out = ROOT / "reports" / "bench" / "simulate.json"
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(res, indent=2))
    return res


if __name__ == "__main__":
    main()
