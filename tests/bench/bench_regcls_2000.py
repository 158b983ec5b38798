"""Benchmark (issue #22): a generated 2,000-row, 16-feature regression-vs-classification study, default settings.

Run: ``.venv/bin/python tests/bench/bench_regcls_2000.py [--rows 2000] [--features 16] [--runs 20]``.
Generates a table (``--runs`` runs of 100 Hz samples with a ``run`` column, ``--features`` smooth
proprioceptive-like signals, a continuous slip target in [0, 100] %), writes a study file with the
``regression_vs_classification`` stage at its default settings (three protocols, GPR/SVR/KRR vs SVC,
the study's splits as in ``pipelines/regression_vs_classification.yaml``: 70/30 hold-out, 5 x 2 folds
of its training part), runs ``workbench run`` on it cold with stderr a pipe (not a terminal), and
records the wall time, whether the stage's estimate line and a heartbeat appeared, and the longest
silence between two lines. Writes ``reports/bench/regcls_2000.json``.

Pass (issue #22): wall <= 180 s, the estimate line printed before the fits, a heartbeat seen (unless
the whole run is shorter than one heartbeat interval), no silence over 30 s (the
heartbeat comes every 25 s). The machine load (``os.getloadavg``) is recorded before and after and sampled every 5 s
during the run (max and mean): timings on a shared machine are indicative only. The stage's seconds
from the run manifest sit beside its estimate.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import numpy as np
import pandas as pd

ROOT = Path(__file__).resolve().parents[2]
OUT = ROOT / "reports" / "bench"
LIMIT_S, SILENCE_S, HEARTBEAT_S = 180.0, 30.0, 25.0

STUDY = """name: regcls_{rows}
description: generated {rows}-row, {features}-feature regression-vs-classification study (bench_regcls_2000.py)
seed: 0
data: {{source: table, path: {csv}, target: slip, task: regression}}
splits: {{protocol: holdout, test_size: 0.3, n_splits: 5, n_repeats: 2}}
stages:
  regression_vs_classification: {{}}
"""


def generate(rows: int, features: int, runs: int, seed: int = 0) -> pd.DataFrame:
    """``runs`` runs of 100 Hz samples: ``features`` smooth signals (random walks + noise), slip from a few of them."""
    rng = np.random.default_rng(seed)
    per_run = np.diff(np.linspace(0, rows, runs + 1).astype(int))
    frames = []
    for r, n in enumerate(per_run):
        t = np.arange(n) / 100.0
        level = rng.uniform(-1.5, 1.5, features)
        walk = np.cumsum(rng.normal(0, 0.05, (n, features)), axis=0) + level
        X = walk + rng.normal(0, 0.1, (n, features))
        slip = 45 + 18 * X[:, 0] - 12 * X[:, 1] + 8 * np.sin(X[:, 2]) + 4 * X[:, 3] * X[:, 4] + rng.normal(0, 4, n)
        frame = pd.DataFrame(X, columns=[f"x{j:02d}" for j in range(features)])
        frame.insert(0, "t", t)
        frame.insert(0, "run", r)
        frame["slip"] = np.clip(slip, 0, 100)
        frames.append(frame)
    return pd.concat(frames, ignore_index=True)


def run_study(study: Path, home: Path) -> dict:
    """``workbench run`` with stderr a pipe; each line's arrival time is recorded as it comes."""
    env = {**os.environ, "WORKBENCH_HOME": str(home), "PYTHONPATH": str(ROOT)}
    env.pop("WORKBENCH_HEARTBEAT_SECONDS", None)  # the default 30 s interval is what is measured
    t0 = time.monotonic()
    proc = subprocess.Popen([sys.executable, "-m", "workbench", "run", str(study)], cwd=study.parent, env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    lines: list[tuple[float, str]] = []

    def read_stderr():
        for line in proc.stderr:
            lines.append((time.monotonic() - t0, line.rstrip("\n")))

    loads: list[float] = []
    done = threading.Event()

    def sample_load():
        while not done.wait(5.0):
            loads.append(os.getloadavg()[0])

    reader = threading.Thread(target=read_stderr, daemon=True)
    sampler = threading.Thread(target=sample_load, daemon=True)
    reader.start()
    sampler.start()
    stdout = proc.stdout.read()
    proc.wait()
    reader.join(timeout=5)
    done.set()
    wall = time.monotonic() - t0
    stamps = [0.0] + [s for s, _ in lines] + [wall]
    text = [ln for _, ln in lines]
    estimate = next((ln for ln in text if "stage regression_vs_classification: estimated" in ln), None)
    first_fit = next((i for i, ln in enumerate(text) if "regressor fits" in ln), len(text))
    return {
        "returncode": proc.returncode,
        "wall_s": round(wall, 1),
        "estimate_line": estimate,
        "estimate_before_fits": estimate is not None and text.index(estimate) <= first_fit,
        "heartbeat_lines": sum("running:" in ln for ln in text),
        "max_silence_s": round(float(np.max(np.diff(stamps))), 1),
        "gpr_choice": next((ln.strip() for ln in stdout.splitlines() if "GPR" in ln and "est." in ln), None),
        "stage_seconds": _stage_seconds(home, "regression_vs_classification"),
        "load_sampled_max": round(max(loads), 2) if loads else None,
        "load_sampled_mean": round(sum(loads) / len(loads), 2) if loads else None,
        "stderr_tail": text[-5:],
    }


def _stage_seconds(home: Path, stage: str) -> float | None:
    """The stage's seconds in the latest run manifest under ``home`` (None when absent)."""
    for path in (home / "runs").glob("*/latest.json"):
        try:
            manifest = json.loads(path.read_text())
        except (OSError, ValueError):
            continue
        for rec in manifest.get("stages", []):
            if rec.get("name") == stage:
                return round(float(rec["seconds"]), 1)
    return None


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rows", type=int, default=2000)
    ap.add_argument("--features", type=int, default=16)
    ap.add_argument("--runs", type=int, default=20)
    args = ap.parse_args(argv)
    load_before = os.getloadavg()
    with tempfile.TemporaryDirectory(prefix="bench_regcls_") as tmp:
        tmp = Path(tmp)
        generate(args.rows, args.features, args.runs).to_csv(tmp / "table.csv", index=False)
        study = tmp / "study.yaml"
        study.write_text(STUDY.format(rows=args.rows, features=args.features, csv="table.csv"))
        res = run_study(study, tmp / "home")
    res.update(rows=args.rows, features=args.features, runs=args.runs, cpu_count=os.cpu_count(),
               load_before=[round(x, 2) for x in load_before], load_after=[round(x, 2) for x in os.getloadavg()])
    beat_needed = res["wall_s"] > HEARTBEAT_S  # a run shorter than one interval has nothing to beat through
    res["pass"] = bool(res["returncode"] == 0 and res["wall_s"] <= LIMIT_S and res["estimate_before_fits"]
                       and (res["heartbeat_lines"] > 0 or not beat_needed) and res["max_silence_s"] <= SILENCE_S)
    OUT.mkdir(parents=True, exist_ok=True)
    (OUT / "regcls_2000.json").write_text(json.dumps(res, indent=2))
    print(f"{args.rows} rows x {args.features} features, {args.runs} runs: wall {res['wall_s']} s (limit {LIMIT_S:.0f}), "
          f"returncode {res['returncode']}")
    print(f"  estimate: {res['estimate_line']}")
    print(f"  heartbeat lines: {res['heartbeat_lines']}; longest silence {res['max_silence_s']} s (limit 30)")
    print(f"  stage seconds (manifest): {res['stage_seconds']}")
    print(f"  load before/after: {res['load_before']} / {res['load_after']} (sampled max {res['load_sampled_max']}, "
          f"mean {res['load_sampled_mean']}); pass: {res['pass']}")
    return res


if __name__ == "__main__":
    raise SystemExit(0 if main()["pass"] else 1)
