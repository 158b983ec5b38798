"""Benchmark: per-sample latency of ``stream`` with a MiniRocket model (ring buffer + one-window transform).

Run: ``python tests/bench/bench_stream_rocket.py`` (``make bench`` runs it); writes
``reports/bench/stream_rocket.json`` and prints a table. Each model is the zoo's ``minirocket``
pipeline (per-channel scaling, MiniRocket with 10,000 features, ridge head), fitted, exported
as a ``.wbm``, loaded back (so the timed path is the deployed one) and fed a held-out run sample
by sample through :class:`workbench.deploy.window_stream.OnlineWindowEstimator`:

- ``single-wheel``: the simulated testbed's 4 raw signals (torque, accel-x, pitch rate, accel-z)
  over the 30-sample window, trained on 3 simulated runs;
- ``borealtc-shaped``: 10 channels x 170 samples (the BorealTC study's IMU + wheel window), on a
  generated signal of that shape (the real logs are not needed to time the arithmetic).

Median and p99 are over the samples that yield an estimate, as wall time and as thread CPU
time (which excludes preemption by other processes). Target: p99 <= 5 ms per sample. The
machine's load average is recorded: on a shared machine the wall p99 reflects other processes
as much as this code.
"""

from __future__ import annotations

import json
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))

from workbench.data.window_tensor import flat_names, trailing_tensor  # noqa: E402
from workbench.deploy import export_model, load_model  # noqa: E402
from workbench.deploy.window_stream import OnlineWindowEstimator  # noqa: E402
from workbench.evaluation.models import build_model  # noqa: E402
from workbench.sim.single_wheel import simulate_runs  # noqa: E402

TARGET_P99_MS = 5.0
CLASSES = ("low", "moderate", "high")


def single_wheel():
    channels, W = ("torque", "accel_x", "gyro_y", "accel_z"), 30
    runs = simulate_runs(4, seed=0)
    tensor = trailing_tensor(runs[:3], channels, W, rate=100.0)
    slip = np.concatenate([r["slip"].to_numpy()[W - 1:] for r in runs[:3]])
    y = np.asarray(CLASSES, object)[np.digitize(slip, (30.0, 60.0))]
    rows = np.arange(0, len(y), 3)
    held_out = runs[3][list(channels)].to_numpy()
    return "single-wheel (4 ch x 30)", channels, W, tensor.flat()[rows], y[rows], held_out


def borealtc_shaped(n_train=600, n_stream=1500):
    channels, W = tuple(f"c{j}" for j in range(10)), 170
    rng = np.random.default_rng(0)
    n = n_train * 10 + W + n_stream
    t = np.arange(n) / 100.0
    signal = np.stack([np.sin(2 * np.pi * (1 + j) * t) + 0.3 * rng.normal(size=n) for j in range(10)], axis=1)
    starts = rng.integers(0, n - W - n_stream, n_train)
    X = np.stack([signal[s:s + W].T.reshape(-1) for s in starts])
    y = np.asarray(CLASSES, object)[rng.integers(0, 3, n_train)]
    return "borealtc-shaped (10 ch x 170)", channels, W, X, y, signal[-n_stream:]


def measure(name, channels, W, X, y, stream, tmp) -> dict:
    est = build_model("minirocket", n_features=X.shape[1], n_classes=3, seed=0, window=(len(channels), W))
    t0 = time.perf_counter()
    est.fit(X, y)
    fit_s = time.perf_counter() - t0
    path = export_model(Path(tmp) / "m.wbm", estimator=est, features=flat_names(channels, W), classes=CLASSES)
    online = OnlineWindowEstimator(load_model(path))
    wall, cpu = [], []
    for row in stream:
        t0, c0 = time.perf_counter(), time.thread_time()
        e = online.update(row)
        dt, dc = time.perf_counter() - t0, time.thread_time() - c0
        if e is not None:
            wall.append(dt * 1e3)
            cpu.append(dc * 1e3)
    wall, cpu = np.asarray(wall[5:]), np.asarray(cpu[5:])  # the first calls warm numba's dispatch
    p99 = float(np.percentile(wall, 99))
    return {"model": name, "n_estimates": len(wall), "fit_s": round(fit_s, 2),
            "wall_median_ms": round(float(np.median(wall)), 3), "wall_p99_ms": round(p99, 3),
            "cpu_median_ms": round(float(np.median(cpu)), 3), "cpu_p99_ms": round(float(np.percentile(cpu, 99)), 3),
            "target_p99_ms": TARGET_P99_MS, "meets_target": p99 <= TARGET_P99_MS}


def main() -> int:
    load = os.getloadavg()
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for case in (single_wheel(), borealtc_shaped()):
            rows.append(measure(*case, tmp))
    out = {"load_average_1_5_15": [round(v, 2) for v in load], "cpu_count": os.cpu_count(), "models": rows}
    dest = ROOT / "reports" / "bench" / "stream_rocket.json"
    dest.parent.mkdir(parents=True, exist_ok=True)
    dest.write_text(json.dumps(out, indent=2))
    print(f"load average {load[0]:.2f} on {os.cpu_count()} cores")
    print(f"{'model':<32}{'n':>6}{'wall p50':>10}{'wall p99':>10}{'cpu p50':>9}{'cpu p99':>9}  target p99 <= 5 ms")
    for r in rows:
        print(f"{r['model']:<32}{r['n_estimates']:>6}{r['wall_median_ms']:>10.3f}{r['wall_p99_ms']:>10.3f}"
              f"{r['cpu_median_ms']:>9.3f}{r['cpu_p99_ms']:>9.3f}  {'ok' if r['meets_target'] else 'MISSED'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
