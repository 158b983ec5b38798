"""Benchmark: the default studies end to end through the CLI — cold cache, warm cache, re-render.

Run: ``.venv/bin/python tests/bench/bench_end_to_end.py [--studies pipelines/a.yaml ...] [--skip-cold]``;
writes ``reports/bench/end_to_end.json`` and prints a table.

What is measured (issue #22's budget on a 2-core machine: ``make report`` cold <= 300 s, warm <= 10 s,
re-render <= 10 s, measured in one run):

* **cold**: ``python -m workbench -q run-all pipelines/*.yaml --out <tmp>/reports`` with a fresh
  ``WORKBENCH_HOME`` (empty cache: data are simulated/loaded, every stage fits). Budget 300 s.
* **warm**: the same command again (every stage is a cache hit; a page whose results, settings
  and code are unchanged is kept, as ``make`` keeps an up-to-date target --
  :mod:`workbench.report.page_stamp` -- and the model file likewise): what a second
  ``make report`` costs. Budget 10 s.
* **re-render**: ``python -m workbench -q report pipelines/*.yaml --out <tmp>/reports``: every
  study's page rendered anew from the cache, in one command (fits nothing). Budget 10 s for all
  studies together.

Per-stage seconds come from the run manifests (``<WORKBENCH_HOME>/runs/<study>/latest.json``).
Peak memory: the largest ``ru_maxrss`` of any process of a phase (``resource.getrusage`` of the
children, which includes the worker processes they reaped), and the peak *sum* of the resident set
of the whole process tree sampled every 0.2 s with psutil (a pool of workers holds memory at the
same time, so the sum is the machine's view). The machine's load average is recorded before and
after each phase and sampled during it: on a shared machine wall times scale with the load.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import shutil
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
BUDGET_S = {"cold": 300.0, "warm": 10.0, "rerender": 10.0}


class _TreeSampler:
    """Peak summed RSS of a process and its descendants, and the load average, sampled in a thread."""

    def __init__(self, pid: int, interval: float = 0.2):
        self.pid, self.interval = pid, interval
        self.peak_mb = 0.0
        self.load: list[float] = []
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)

    def _run(self) -> None:
        import psutil

        try:
            root = psutil.Process(self.pid)
        except psutil.Error:
            return
        n = 0
        while not self._stop.is_set():
            total = 0
            try:
                procs = [root, *root.children(recursive=True)]
            except psutil.Error:
                break
            for p in procs:
                try:
                    total += p.memory_info().rss
                except psutil.Error:
                    pass
            self.peak_mb = max(self.peak_mb, total / 2**20)
            if n % 25 == 0:
                self.load.append(os.getloadavg()[0])
            n += 1
            self._stop.wait(self.interval)

    def __enter__(self) -> _TreeSampler:
        self._thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self._stop.set()
        self._thread.join(timeout=2)


def run_cli(args: list[str], env: dict[str, str]) -> dict:
    """Run ``python -m workbench ARGS``; wall seconds, return code, peak RSS figures, load average."""
    load_before = os.getloadavg()
    cpu_before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    proc = subprocess.Popen([sys.executable, "-m", "workbench", "-q", *args], cwd=ROOT, env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    with _TreeSampler(proc.pid) as sampler:
        out, _ = proc.communicate()
    wall = time.perf_counter() - t0
    # ru_maxrss of RUSAGE_CHILDREN is the max over every reaped descendant so far (KiB on Linux).
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    maxrss = usage.ru_maxrss / 1024
    # CPU seconds of the phase's reaped process tree (the workbench and the workers it reaped):
    # over wall x cores, how much of the machine the phase kept busy
    cpu = (usage.ru_utime - cpu_before.ru_utime) + (usage.ru_stime - cpu_before.ru_stime)
    if proc.returncode != 0:
        print(out[-4000:], file=sys.stderr)
    return {"args": args, "wall_s": round(wall, 2), "returncode": proc.returncode,
            "cpu_s": round(cpu, 1), "cpu_utilisation": round(cpu / (wall * (os.cpu_count() or 1)), 3),
            "peak_tree_rss_mb": round(sampler.peak_mb, 1), "max_process_rss_mb_so_far": round(maxrss, 1),
            "load_before": [round(x, 2) for x in load_before], "load_after": [round(x, 2) for x in os.getloadavg()],
            "load_sampled_max": round(max(sampler.load), 2) if sampler.load else None,
            "load_sampled_mean": round(sum(sampler.load) / len(sampler.load), 2) if sampler.load else None,
            "output_tail": out[-1500:] if proc.returncode != 0 else ""}


def manifest_stages(home: Path, study: str) -> dict:
    path = home / "runs" / study / "latest.json"
    try:
        m = json.loads(path.read_text())
    except (OSError, ValueError):
        return {}
    return {"total_seconds": m.get("total_seconds"), "rows": m.get("data", {}).get("rows"),
            "stages": {s["name"]: {"seconds": s["seconds"], "cache_hit": s["cache_hit"]} for s in m.get("stages", [])}}


#: Issue #17's budget: ``make report`` cold with the nested estimates at most 1.5x the same work
#: without them -- measured side by side in one cold run as the run-all wall time over that wall time
#: minus every study's ``nested_estimate`` seconds. Per study, nested / rest is printed beside it
#: (0.5 there would be the same bound study by study; it is shown, not required).
REPORT_NESTED_BUDGET = 1.5
NESTED_RATIO_BUDGET = REPORT_NESTED_BUDGET - 1.0


def report_nested_ratio(cold: dict) -> dict | None:
    """Cold ``run-all`` wall seconds over the same seconds without the studies' nested estimates."""
    nested = sum(float(r["nested_ratio"]["nested_s"]) for r in cold.get("studies", {}).values()
                 if r.get("nested_ratio"))
    if nested == 0.0:
        return None
    wall = float(cold["wall_s"])
    ratio = wall / (wall - nested) if wall > nested else float("inf")
    return {"wall_s": wall, "nested_s": round(nested, 2), "ratio": round(ratio, 3),
            "budget": REPORT_NESTED_BUDGET, "within_budget": bool(ratio <= REPORT_NESTED_BUDGET)}


def nested_ratio(rec: dict) -> dict | None:
    """``nested_estimate`` seconds over the seconds of every other stage of the same run (None without it)."""
    stages = rec.get("stages") or {}
    if "nested_estimate" not in stages:
        return None
    nested = float(stages["nested_estimate"]["seconds"])
    rest = sum(float(v["seconds"]) for k, v in stages.items() if k != "nested_estimate")
    ratio = nested / rest if rest > 0 else float("inf")
    return {"nested_s": round(nested, 2), "rest_s": round(rest, 2), "ratio": round(ratio, 3),
            "budget": NESTED_RATIO_BUDGET, "within_budget": bool(ratio <= NESTED_RATIO_BUDGET)}


def study_name(path: Path) -> str:
    import yaml

    return str(yaml.safe_load(path.read_text())["name"])


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--studies", nargs="*", type=Path, default=None, help="default: pipelines/*.yaml")
    ap.add_argument("--home", type=Path, default=None, help="WORKBENCH_HOME to use (default: a fresh temp dir)")
    ap.add_argument("--skip-cold", action="store_true", help="reuse --home's cache: measure warm and re-render only")
    ap.add_argument("--keep", action="store_true", help="keep the temp dir")
    ap.add_argument("--out", type=Path, default=ROOT / "reports" / "bench" / "end_to_end.json")
    args = ap.parse_args(argv)

    studies = [p.resolve() for p in (args.studies or sorted((ROOT / "pipelines").glob("*.yaml")))]
    names = {p: study_name(p) for p in studies}
    tmp = Path(tempfile.mkdtemp(prefix="wb_e2e_"))
    home = args.home or tmp / "home"
    reports = tmp / "reports"
    env = {**os.environ, "WORKBENCH_HOME": str(home), "PYTHONPATH": str(ROOT), "CI": "1"}
    rel = [str(p.relative_to(ROOT)) if p.is_relative_to(ROOT) else str(p) for p in studies]
    phases: dict[str, dict] = {}
    # The package's bytecode, as any second run has it: with PYTHONDONTWRITEBYTECODE set (some
    # shells, CI) every process would otherwise compile the workbench's ~170 modules again.
    subprocess.run([sys.executable, "-m", "compileall", "-q", str(ROOT / "workbench")], check=False)
    try:
        if not args.skip_cold:
            if home.exists() and args.home is not None:
                shutil.rmtree(home)
            print(f"cold: run-all {' '.join(rel)} (fresh WORKBENCH_HOME={home}) ...", flush=True)
            phases["cold"] = run_cli(["run-all", *rel, "--out", str(reports)], env)
            phases["cold"]["studies"] = {names[p]: manifest_stages(home, names[p]) for p in studies}
            for rec in phases["cold"]["studies"].values():
                rec["nested_ratio"] = nested_ratio(rec)
            phases["cold"]["report_nested_ratio"] = report_nested_ratio(phases["cold"])
        print("warm: run-all again ...", flush=True)
        phases["warm"] = run_cli(["run-all", *rel, "--out", str(reports)], env)
        phases["warm"]["studies"] = {names[p]: manifest_stages(home, names[p]) for p in studies}
        print("re-render: report of every study in one command ...", flush=True)
        phases["rerender"] = run_cli(["report", *rel, "--out", str(reports)], env)
    finally:
        if not args.keep:
            shutil.rmtree(tmp, ignore_errors=True)

    for name, phase in phases.items():
        phase["budget_s"] = BUDGET_S[name]
        phase["within_budget"] = bool(phase["returncode"] == 0 and phase["wall_s"] <= BUDGET_S[name])
    report = {"studies": rel, "machine": platform.platform(), "cpus": os.cpu_count(),
              "load_average_end": list(os.getloadavg()), "phases": phases,
              "note": "wall times on a shared machine scale with its load; see load_* per phase"}
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(report, indent=2))

    print(f"\n{'phase':<11}{'wall s':>9}{'budget':>8}{'ok':>5}{'tree RSS MB':>13}{'load (mean/max)':>18}"
          f"{'CPU s (use)':>14}")
    for name, ph in phases.items():
        lm = ph.get("load_sampled_mean")
        load = f"{lm}/{ph.get('load_sampled_max')}" if lm is not None else "-"
        print(f"{name:<11}{ph['wall_s']:>9.1f}{ph['budget_s']:>8.0f}{'yes' if ph['within_budget'] else 'NO':>5}"
              f"{ph['peak_tree_rss_mb']:>13.0f}{load:>18}"
              f"{ph.get('cpu_s', 0):>8.0f} ({ph.get('cpu_utilisation', 0):.0%})")
    for phase in ("cold", "warm"):
        if phase not in phases:
            continue
        print(f"\nper-stage seconds ({phase}, from the manifests):")
        for study, rec in phases[phase]["studies"].items():
            stages = rec.get("stages", {})
            cells = "  ".join(f"{s} {v['seconds']:.1f}{'' if not v['cache_hit'] else '(hit)'}" for s, v in stages.items())
            print(f"  {study:<30} total {rec.get('total_seconds') or 0:7.1f}  {cells}")
    if "cold" in phases:
        t = phases["cold"].get("report_nested_ratio")
        if t is not None:
            print(f"\nmake report cold with / without the nested estimates (issue #17 budget <= {REPORT_NESTED_BUDGET}): "
                  f"{t['wall_s']:.1f} s / {t['wall_s'] - t['nested_s']:.1f} s = {t['ratio']:.2f}  "
                  f"{'ok' if t['within_budget'] else 'OVER'}")
        print(f"nested_estimate / rest of the study (cold; shown per study, {NESTED_RATIO_BUDGET} would be the same bound):")
        for study, rec in phases["cold"]["studies"].items():
            r = rec.get("nested_ratio")
            if r is not None:
                print(f"  {study:<30} nested {r['nested_s']:7.1f} s / rest {r['rest_s']:7.1f} s = {r['ratio']:.2f}"
                      f"  {'ok' if r['within_budget'] else 'OVER'}")
    print(f"load average at end {os.getloadavg()[0]:.2f} on {os.cpu_count()} cpus; wrote {args.out}")
    return report


if __name__ == "__main__":
    main()
