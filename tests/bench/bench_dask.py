"""Benchmark: the same 100-fit experiment on a Dask LocalCluster with 1 worker and with 2 workers.

Run: ``.venv/bin/python tests/bench/bench_dask.py [--trees 50] [--workers 1 2]``; writes
``reports/bench/dask.json`` and prints a table. Target (issue #11): >= 1.6x speed-up from 1 to 2
workers on a 2-core machine.

Experiment: a random forest (``--trees`` trees, default 50 to keep the bench short; the zoo's
default is 100) cross-validated with :func:`workbench.evaluation.cross_validate` on 10 x 10
stratified repeated k-fold of the built-in *simulated* single-wheel data (10 runs, ~13 k rows):
100 fits, each fold carrying its own seed, so the fold scores must be identical for every worker
count (checked). The cluster start-up is timed separately from the fits (it is paid once per
run, not per fit). The machine's load average is recorded: with other jobs on the cores the
second worker competes with them and the speed-up falls below what an idle machine gives.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]


def main(argv: list[str] | None = None) -> dict:
    from workbench.data.sources import load_dataset
    from workbench.data.splits import make_splits
    from workbench.engine.executor import DaskExecutor
    from workbench.evaluation import ModelSpec, cross_validate
    from workbench.study import parse_study

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trees", type=int, default=50)
    ap.add_argument("--workers", nargs="*", type=int, default=[1, 2])
    ap.add_argument("--out", type=Path, default=ROOT / "reports" / "bench" / "dask.json")
    args = ap.parse_args(argv)

    config = parse_study({"name": "bench_dask", "seed": 0, "data": {"source": "simulated_single_wheel"},
                          "splits": {"protocol": "repeated_kfold", "n_splits": 10, "n_repeats": 10}}, "bench_dask", {})
    ds = load_dataset(config)
    splits = make_splits(config.splits, ds.y, seed=0, groups=None, task=ds.task)
    spec = ModelSpec(name="random_forest", params={"n_estimators": args.trees})
    rows, reference = [], None
    for n in args.workers:
        load_before = os.getloadavg()
        t0 = time.perf_counter()
        ex = DaskExecutor("local", n_workers=n)
        t1 = time.perf_counter()
        try:
            ex.client.run(lambda: __import__("workbench.evaluation.cross_validation"))  # warm imports
            t2 = time.perf_counter()
            fs = cross_validate(spec, ds, splits, executor=ex, seed=0)
            t3 = time.perf_counter()
        finally:
            ex.close()
        acc = fs.metrics["accuracy"]
        same = True if reference is None else bool(np.array_equal(acc, reference))
        reference = acc if reference is None else reference
        rows.append({"workers": n, "fits": len(acc), "startup_s": round(t1 - t0, 2), "warm_s": round(t2 - t1, 2),
                     "fit_wall_s": round(t3 - t2, 2), "fits_per_s": round(len(acc) / (t3 - t2), 3),
                     "cpu_fit_s": round(float(np.sum(fs.fit_seconds) + np.sum(fs.predict_seconds)), 2),
                     "mean_accuracy": float(np.mean(acc)), "same_fold_scores_as_first": same,
                     "load_before": [round(x, 2) for x in load_before],
                     "load_after": [round(x, 2) for x in os.getloadavg()]})
        print(f"{n} worker(s): start-up {t1 - t0:.1f} s, {len(acc)} fits in {t3 - t2:.1f} s "
              f"({len(acc) / (t3 - t2):.2f} fits/s), load {load_before[0]:.1f}", flush=True)
    base = next((r for r in rows if r["workers"] == 1), rows[0])
    for r in rows:
        r["speedup_vs_1"] = round(base["fit_wall_s"] / r["fit_wall_s"], 3)
    best = max(rows, key=lambda r: r["workers"])
    report = {"experiment": f"random_forest ({args.trees} trees) 10x10 CV, simulated single-wheel data "
                            f"({ds.n_rows} rows)", "rows": rows, "speedup": best["speedup_vs_1"],
              "target_speedup": 1.6, "meets_target": bool(best["speedup_vs_1"] >= 1.6),
              "identical_scores": all(r["same_fold_scores_as_first"] for r in rows),
              "machine": platform.platform(), "cpus": os.cpu_count(), "load_average_end": list(os.getloadavg())}
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(report, indent=2))
    print(f"\n{'workers':>8}{'fits':>6}{'start s':>9}{'fit wall s':>12}{'fits/s':>8}{'speed-up':>10}{'load':>7}")
    for r in rows:
        print(f"{r['workers']:>8}{r['fits']:>6}{r['startup_s']:>9.1f}{r['fit_wall_s']:>12.1f}{r['fits_per_s']:>8.2f}"
              f"{r['speedup_vs_1']:>10.2f}{r['load_before'][0]:>7.1f}")
    print(f"speed-up {report['speedup']:.2f}x (target >= 1.6: {report['meets_target']}); identical fold scores: "
          f"{report['identical_scores']}; load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} cpus")
    return report


if __name__ == "__main__":
    main()
