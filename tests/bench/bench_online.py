"""Benchmark: per-sample latency of the online slip estimator (update + prediction).

Run: ``python tests/bench/bench_online.py``; writes ``reports/bench/online.json`` and prints a table.
Each model is trained on 10 simulated runs (default recipe: |T| and the variances of accel-x,
pitch rate, accel-z over 30 samples), exported, loaded back (so the timed path is the deployed
one), and a full held-out simulated run is replayed sample by sample through
:class:`workbench.deploy.online.OnlineSlipEstimator`. Median and p99 are over the samples that yield an
estimate. Targets: trees median <= 0.2 ms, p99 <= 1 ms; GPR p99 <= 2 ms. The GP's per-sample
cost grows with its training-set size n (k(x*, X) is O(n), the triangular solve for the std
O(n^2)), so GPR is measured at several n. The machine's load average is recorded: on a shared
machine p99 reflects other processes as much as this code.
"""

from __future__ import annotations

import json
import os
import sys
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))

from workbench.data.features import build_feature_table  # noqa: E402
from workbench.data.recipe import FeatureRecipe  # noqa: E402
from workbench.deploy import export_model, load_model  # noqa: E402
from workbench.deploy.online import OnlineSlipEstimator  # noqa: E402
from workbench.sim.single_wheel import simulate_runs  # noqa: E402

FEATURES = ["torque_abs", "var_accel_x", "var_gyro_y", "var_accel_z"]
CLASSES, EDGES = ("low", "moderate", "high"), (30.0, 60.0)
TARGETS = {"tree": {"median_ms": 0.2, "p99_ms": 1.0}, "gpr": {"p99_ms": 2.0}}


def models(X, slip, cls):
    from sklearn.gaussian_process import GaussianProcessRegressor
    from sklearn.pipeline import Pipeline
    from sklearn.preprocessing import StandardScaler

    from workbench.estimators.gpr import default_kernel
    from workbench.evaluation.models import build_model

    yield "j48", "tree", build_model("j48", n_features=4, n_classes=3, seed=0).fit(X, cls)
    yield "random_forest (100 trees)", "tree", build_model("random_forest", n_features=4, n_classes=3, seed=0).fit(X, cls)
    yield "random_forest_regressor (100 trees)", "tree", build_model("random_forest_regressor", n_features=4,
                                                                     seed=0).fit(X, slip)
    rng = np.random.default_rng(0)
    # Hyperparameters by marginal likelihood once on 500 rows; the posterior at each n reuses them.
    sub = rng.choice(len(X), 500, replace=False)
    hyper = Pipeline([("scale", StandardScaler()),
                      ("model", GaussianProcessRegressor(default_kernel(4), normalize_y=True, random_state=0))])
    hyper.fit(X[sub], slip[sub])
    kernel = hyper.named_steps["model"].kernel_
    for n in (500, 1000, 2000):
        rows = rng.choice(len(X), n, replace=False)
        gp = Pipeline([("scale", StandardScaler()),
                       ("model", GaussianProcessRegressor(kernel, normalize_y=True, optimizer=None))])
        yield f"gpr (n_train={n})", "gpr", gp.fit(X[rows], slip[rows])


def replay_latency(model, run) -> tuple[np.ndarray, np.ndarray]:
    """Wall-clock and thread-CPU milliseconds per estimate (CPU time excludes preemption by other processes)."""
    est = OnlineSlipEstimator(model)
    values = run[list(est.columns)].to_numpy()
    clock, cpu = time.perf_counter, time.thread_time
    wall, used = [], []
    for row in values:
        t0, c0 = clock(), cpu()
        e = est.update(row)
        dt, dc = clock() - t0, cpu() - c0
        if e is not None:
            wall.append(dt)
            used.append(dc)
    return np.asarray(wall) * 1e3, np.asarray(used) * 1e3


def main() -> dict:
    warnings.filterwarnings("ignore")
    recipe = FeatureRecipe().to_dict()
    table = build_feature_table(simulate_runs(10, seed=0)).rename(columns=recipe["names"])
    X, slip = table[FEATURES].to_numpy(), table["slip"].to_numpy()
    cls = np.asarray(CLASSES, object)[np.digitize(slip, EDGES)]
    run = simulate_runs(1, seed=777)[0]
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for label, family, est in models(X, slip, cls):
            path = export_model(Path(tmp) / "m.wbm", estimator=est, features=FEATURES, classes=CLASSES,
                                class_edges=EDGES, recipe=recipe, task="classification", simulated=True)
            model = load_model(path)
            replay_latency(model, run.iloc[:200])  # warm-up
            lat, cpu = replay_latency(model, run)
            target = TARGETS[family]
            median, p99 = float(np.median(lat)), float(np.percentile(lat, 99))
            ok = median <= target.get("median_ms", np.inf) and p99 <= target["p99_ms"]
            rows.append({"model": label, "family": family, "n_samples": int(len(lat)), "median_ms": median,
                         "p99_ms": p99, "max_ms": float(lat.max()),
                         "cpu_median_ms": float(np.median(cpu)), "cpu_p99_ms": float(np.percentile(cpu, 99)), "target": target, "meets_target": bool(ok)})
    print(f"{'model':<38}{'samples':>8}{'median ms':>11}{'p99 ms':>9}{'max ms':>9}{'cpu p99':>9}  target (wall)")
    for r in rows:
        t = r["target"]
        tgt = (f"median<={t['median_ms']} " if "median_ms" in t else "") + f"p99<={t['p99_ms']}"
        print(f"{r['model']:<38}{r['n_samples']:>8}{r['median_ms']:>11.3f}{r['p99_ms']:>9.3f}{r['max_ms']:>9.2f}{r['cpu_p99_ms']:>9.3f}  "
              f"{tgt} {'ok' if r['meets_target'] else 'MISSED'}")
    load = os.getloadavg()
    print(f"load average {load[0]:.2f} on {os.cpu_count()} cpus; simulated data")
    res = {"rows": rows, "load_average": load, "cpus": os.cpu_count(), "data": "simulated",
           "run_samples": int(len(run)), "train_rows": int(len(X))}
    out = ROOT / "reports" / "bench" / "online.json"
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(res, indent=2))
    return res


if __name__ == "__main__":
    main()
