"""`make bench`: run every benchmark script in tests/bench/ and collect the figures.

Each ``bench_*.py`` is run in its own process (so one benchmark's imports, caches and memory do
not colour another's), writes ``reports/bench/<name>.json`` and prints its own table. This
script then merges them into ``reports/bench.json`` and prints a summary with each script's wall
time and peak resident memory (from ``resource.getrusage`` of the child).

Usage: ``python tests/bench/run_all.py [NAME ...]`` (names without ``bench_``/``.py`` to run a subset).
"""

from __future__ import annotations

import json
import os
import resource
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
OUT = ROOT / "reports" / "bench"


def main(argv: list[str]) -> int:
    scripts = sorted(HERE.glob("bench_*.py"))
    if argv:
        wanted = set(argv)
        scripts = [s for s in scripts if s.stem.removeprefix("bench_") in wanted]
    OUT.mkdir(parents=True, exist_ok=True)
    summary = {}
    failed = []
    for script in scripts:
        name = script.stem.removeprefix("bench_")
        print(f"\n=== {name} ({script.relative_to(ROOT)}) ===", flush=True)
        before = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
        t0 = time.perf_counter()
        proc = subprocess.run([sys.executable, str(script)], cwd=ROOT, env={**os.environ, "PYTHONPATH": str(ROOT)})
        wall = time.perf_counter() - t0
        peak_kb = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
        result_file = OUT / f"{name}.json"
        figures = json.loads(result_file.read_text()) if result_file.exists() and proc.returncode == 0 else None
        summary[name] = {
            "script": str(script.relative_to(ROOT)),
            "returncode": proc.returncode,
            "wall_s": round(wall, 3),
            # ru_maxrss of children is the max over all children so far: exact for the first,
            # an upper bound later; each script also reports its own peak where it matters.
            "peak_rss_mb_upper_bound": round(max(peak_kb, before) / 1024, 1),
            "figures": figures,
        }
        if proc.returncode != 0:
            failed.append(name)
    (ROOT / "reports" / "bench.json").write_text(json.dumps(summary, indent=2, default=str))
    print("\n=== summary (reports/bench.json) ===")
    print(f"{'benchmark':<28}{'status':<8}{'wall s':>10}")
    for name, rec in summary.items():
        print(f"{name:<28}{'ok' if rec['returncode'] == 0 else 'FAILED':<8}{rec['wall_s']:>10.1f}")
    return 1 if failed else 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
