"""Benchmark: how each stage's time and the peak memory grow with the number of rows (1x, 10x, 100x).

Run: ``.venv/bin/python tests/bench/bench_scaling.py [--sizes 1 10 100]``; writes
``reports/bench/scaling.json`` and prints a table (rows, per-stage seconds, peak RSS).

Every size runs **the large-data study itself**, ``pipelines/large/single_wheel_large.yaml``, with
only ``data.runs`` / ``data.scale`` changed: 10 runs (1x, ~13 k rows), 100 runs (10x) and 100 runs
of 10x the length (100x, ~1.1 M rows after cleaning; the file as written). So the stage settings (5 x 1 CV on
the dev/CV/test protocol, ``max_train_rows`` for the super-linear learners, filter statistics on
at most 200 k rows, 15 Optuna trials, ...) are identical across sizes, and the 100x row is the
large-data mode completing end to end on this machine, report included (``--report``; written to
``reports/single_wheel_large/``).
Each size runs in its own process (``python -m workbench -q run``) with a fresh ``WORKBENCH_HOME``
(cold cache); per-stage seconds come from the run manifest, peak memory is the summed RSS of the
process tree (workers included), sampled every 0.2 s. Load average recorded per size.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(Path(__file__).resolve().parent))

from bench_end_to_end import _TreeSampler  # noqa: E402

LARGE_STUDY = ROOT / "pipelines" / "large" / "single_wheel_large.yaml"
#: size multiplier -> (runs, scale)
SIZES = {1: (10, 1.0), 10: (100, 1.0), 100: (100, 10.0)}
STAGES = ("eda", "baselines", "filter_selection", "wrapper_selection", "tuning", "significance", "decision",
          "error_analysis")


def study(size: int) -> dict:
    """The large-data study with the data size of ``size``; the 100x study is the file unchanged."""
    config = yaml.safe_load(LARGE_STUDY.read_text())
    runs, scale = SIZES[size]
    if (config["data"]["runs"], config["data"]["scale"]) != (runs, scale):
        config["name"] = f"scaling_{size}x"
        config["data"] = {**config["data"], "runs": runs, "scale": scale}
    return config


def run_size(size: int, tmp: Path) -> dict:
    config = study(size)
    name = config["name"]
    if config == yaml.safe_load(LARGE_STUDY.read_text()):
        path = LARGE_STUDY  # the 100x size: run the study file itself (its report names it)
    else:
        path = tmp / f"scaling_{size}x.yaml"
        path.write_text(yaml.safe_dump(config, sort_keys=False))
    home = tmp / f"home_{size}x"
    env = {**os.environ, "WORKBENCH_HOME": str(home), "PYTHONPATH": str(ROOT), "CI": "1"}
    load_before = os.getloadavg()
    t0 = time.perf_counter()
    cmd = [sys.executable, "-m", "workbench", "-q", "run", str(path)]
    if size == 100:
        cmd.append("--report")
    proc = subprocess.Popen(cmd, cwd=ROOT, env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    with _TreeSampler(proc.pid) as sampler:
        out, _ = proc.communicate()
    wall = time.perf_counter() - t0
    if proc.returncode != 0:
        print(out[-4000:], file=sys.stderr)
    rec: dict = {"size": size, "runs": SIZES[size][0], "scale": SIZES[size][1], "returncode": proc.returncode,
                 "wall_s": round(wall, 2), "peak_tree_rss_mb": round(sampler.peak_mb, 1),
                 "load_before": [round(x, 2) for x in load_before],
                 "load_sampled_mean": round(sum(sampler.load) / len(sampler.load), 2) if sampler.load else None,
                 "load_sampled_max": round(max(sampler.load), 2) if sampler.load else None}
    try:
        m = json.loads((home / "runs" / name / "latest.json").read_text())
        rec["rows"] = m["data"]["rows"]
        rec["stages"] = {s["name"]: s["seconds"] for s in m["stages"]}
        rec["total_s"] = m["total_seconds"]
        rec["load_data_s"] = round(m["total_seconds"] - sum(rec["stages"].values()), 2)
    except (OSError, ValueError, KeyError):
        rec["rows"], rec["stages"] = None, {}
    shutil.rmtree(home, ignore_errors=True)
    return rec


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", nargs="*", type=int, default=[1, 10, 100], choices=sorted(SIZES))
    ap.add_argument("--out", type=Path, default=ROOT / "reports" / "bench" / "scaling.json")
    args = ap.parse_args(argv)
    tmp = Path(tempfile.mkdtemp(prefix="wb_scaling_"))
    rows = []
    try:
        for size in args.sizes:
            print(f"{size}x: {SIZES[size][0]} runs x scale {SIZES[size][1]} ...", flush=True)
            rows.append(run_size(size, tmp))
            print(f"  {rows[-1].get('rows')} rows, {rows[-1]['wall_s']:.1f} s, "
                  f"peak {rows[-1]['peak_tree_rss_mb']:.0f} MB; stages {rows[-1]['stages']}", flush=True)
            args.out.parent.mkdir(parents=True, exist_ok=True)
            args.out.write_text(json.dumps({"partial": True, "results": rows}, indent=2))  # survives an interrupt
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    report = {"data": "simulated single-wheel testbed", "settings": study(1)["stages"],
              "splits": study(1)["splits"], "machine": platform.platform(), "cpus": os.cpu_count(),
              "load_average_end": list(os.getloadavg()), "results": rows}
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(report, indent=2))

    short = {"filter_selection": "filter", "wrapper_selection": "wrapper", "significance": "signif",
             "error_analysis": "errors", "baselines": "baseln", "decision": "decide"}
    head = f"{'size':>5}{'rows':>10}{'load':>7}" + "".join(f"{short.get(s, s):>9}" for s in STAGES) + \
        f"{'total':>9}{'RSS MB':>8}"
    print("\n" + head)
    for r in rows:
        cells = "".join(f"{r['stages'].get(s, float('nan')):>9.1f}" for s in STAGES)
        print(f"{str(r['size']) + 'x':>5}{r.get('rows') or 0:>10}{r.get('load_data_s') or 0:>7.1f}{cells}"
              f"{r['wall_s']:>9.1f}{r['peak_tree_rss_mb']:>8.0f}")
    print(f"('load' = data loading/simulation seconds; wall includes start-up.) load average "
          f"{os.getloadavg()[0]:.2f} on {os.cpu_count()} cpus; wrote {args.out}")
    return report


if __name__ == "__main__":
    main()
