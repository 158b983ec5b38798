"""Benchmark: calibration of the simulator against papers 000/001 (paper vs simulator table).

Run: ``python tests/bench/bench_calibration.py``. Writes ``reports/bench/calibration.json`` and the
measured table ``data/calibration/calibration_table.csv`` (all simulator numbers computed here).
"""

from __future__ import annotations

import json
import time
from pathlib import Path

import pandas as pd

from workbench.data.cleaning import drop_out_of_range_slip
from workbench.data.features import build_feature_table
from workbench.evaluation.calibration import calibration_table
from workbench.sim.single_wheel import simulate_runs

ROOT = Path(__file__).resolve().parents[2]


def main(seed: int = 0) -> pd.DataFrame:
    t0 = time.perf_counter()
    runs = simulate_runs(10, seed=seed)
    table, n_dropped = drop_out_of_range_slip(build_feature_table(runs))
    cal = calibration_table(table, seed=seed)
    elapsed = time.perf_counter() - t0
    print(f"SIMULATED data (default simulator, 10 runs, seed {seed}); {n_dropped} samples dropped by cleaning")
    with pd.option_context("display.width", 200, "display.max_colwidth", 60):
        print(cal[["quantity", "paper", "simulator", "source"]].to_string(index=False, float_format=lambda v: f"{v:.3f}"))
    print(f"elapsed {elapsed:.1f} s")
    out_csv = ROOT / "data" / "calibration" / "calibration_table.csv"
    cal.to_csv(out_csv, index=False, float_format="%.6g", lineterminator="\n")
    out = ROOT / "reports" / "bench" / "calibration.json"
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps({"data": "simulated", "seed": seed, "n_dropped_cleaning": n_dropped,
                               "elapsed_s": elapsed, "table": cal.to_dict("records")}, indent=2, default=float))
    return cal


if __name__ == "__main__":
    main()
