"""Benchmark: FastGPRegressor's fast path vs exact GPR on the same 9,000-point training set.

Run: ``.venv/bin/python tests/bench/bench_gpr.py [--n-train 9000] [--restarts 0] [--threads 1]``.
Prints a table and writes ``reports/bench/gpr.json``. Pass criteria (issue #6): fast-path MAE
within 2 % of exact GPR's, and fast fit + predict at least 5x faster. Four models: ``fast`` (the
default fast path: subsample start + block composite likelihood on all rows, then the exact
posterior), ``fast_study`` (the same with the regression study's settings), ``subsample``
(hyperparameters from the subsample only; shown for comparison) and ``exact``. ``--skip-exact``
runs the three fast models only (for trying block sizes). Data: the built-in
*simulated* single-wheel testbed (default study data), features standardised on the training
rows; both models use the same kernel (squared-exponential ARD + white noise), the same
optimiser restarts and the same seed; only the rows the hyperparameters are fitted on differ.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import time
from pathlib import Path

import numpy as np


def main(argv: list[str] | None = None) -> dict:
    from sklearn.preprocessing import StandardScaler
    from threadpoolctl import threadpool_limits

    from workbench.data.sources import load_dataset
    from workbench.estimators.gpr import FastGPRegressor
    from workbench.study import parse_study

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n-train", type=int, default=9000)
    ap.add_argument("--subsample", type=int, default=1000, help="rows the fast path fits hyperparameters on")
    ap.add_argument("--block-size", type=int, default=2500, help="largest block of the composite likelihood")
    ap.add_argument("--skip-exact", action="store_true", help="fast models only (no pass/fail verdict)")
    ap.add_argument("--restarts", type=int, default=0, help="optimiser restarts (both models)")
    ap.add_argument("--threads", type=int, default=None, help="BLAS threads (default: library default)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", default=str(Path(__file__).resolve().parents[2] / "reports" / "bench" / "gpr.json"))
    args = ap.parse_args(argv)

    config = parse_study({"name": "bench_gpr", "seed": args.seed, "data": {"source": "simulated_single_wheel"}},
                         "bench_gpr", {})
    ds = load_dataset(config)
    perm = np.random.default_rng(args.seed).permutation(ds.n_rows)
    if args.n_train >= ds.n_rows:
        raise SystemExit(f"--n-train must be below the {ds.n_rows} rows of the data")
    train, test = perm[: args.n_train], perm[args.n_train :]
    scaler = StandardScaler().fit(ds.X[train])
    X, y = scaler.transform(ds.X), ds.y_continuous

    rows = {}
    with threadpool_limits(args.threads):
        # (name, fast, method, subsample, block size): "fast_study" = the settings of
        # pipelines/regression_vs_classification.yaml (start on 600 rows, blocks of <= 600).
        models = [("fast", True, "local_blocks", args.subsample, args.block_size),
                  ("fast_study", True, "local_blocks", 600, 600),
                  ("subsample", True, "subsample", args.subsample, args.block_size),
                  ("exact", False, "local_blocks", args.subsample, args.block_size)]
        for name, fast, method, subsample, block_size in models[: 3 if args.skip_exact else 4]:
            model = FastGPRegressor(fast=fast, subsample_size=subsample, n_restarts_optimizer=args.restarts,
                                    hyperparameters=method, block_size=block_size, random_state=args.seed)
            t0 = time.perf_counter()
            model.fit(X[train], y[train])
            t1 = time.perf_counter()
            mu, sd = model.predict(X[test], return_std=True)
            t2 = time.perf_counter()
            err = mu - y[test]
            rows[name] = {
                "path": model.path_, "hyperparameter_method": model.hyperparameter_method_,
                "n_hyperparameter": model.n_hyperparameter_, "n_blocks": model.n_blocks_, "kernel": str(model.kernel_),
                "fit_seconds": t1 - t0, "predict_seconds": t2 - t1, "total_seconds": t2 - t0,
                "mae": float(np.mean(np.abs(err))), "rmse": float(np.sqrt(np.mean(err**2))),
                "coverage_95": float(np.mean(np.abs(err) <= 1.959964 * sd)),
            }
            print(f"{name:>10}: fit {t1 - t0:8.1f} s  predict {t2 - t1:6.1f} s  MAE {rows[name]['mae']:.3f}  "
                  f"RMSE {rows[name]['rmse']:.3f}  95% coverage {rows[name]['coverage_95']:.3f}  {model.kernel_}",
                  flush=True)
    if args.skip_exact:
        return {"results": rows}
    mae_ratio = rows["fast"]["mae"] / rows["exact"]["mae"]
    speedup = rows["exact"]["total_seconds"] / rows["fast"]["total_seconds"]
    ratio_subsample = rows["subsample"]["mae"] / rows["exact"]["mae"]
    ratio_study = rows["fast_study"]["mae"] / rows["exact"]["mae"]
    report = {
        "data": "simulated single-wheel testbed (built-in simulator; not real data)",
        "n_train": len(train), "n_test": len(test), "subsample": args.subsample, "block_size": args.block_size,
        "restarts": args.restarts, "load_average_end": list(os.getloadavg()),
        "threads": args.threads, "seed": args.seed, "machine": platform.platform(), "results": rows,
        "mae_ratio_fast_over_exact": mae_ratio, "speedup": speedup,
        "mae_ratio_subsample_over_exact": ratio_subsample, "mae_ratio_fast_study_over_exact": ratio_study,
        "speedup_fast_study": rows["exact"]["total_seconds"] / rows["fast_study"]["total_seconds"],
        "pass_mae_within_2pct": bool(mae_ratio <= 1.02), "pass_5x_faster": bool(speedup >= 5.0),
    }
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(report, indent=2))
    print(f"MAE fast/exact = {mae_ratio:.4f} (pass: {report['pass_mae_within_2pct']}); "
          f"speed-up = {speedup:.1f}x (pass: {report['pass_5x_faster']}); wrote {out}")
    return report


if __name__ == "__main__":
    main()
