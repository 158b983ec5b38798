"""Running the real CLI in subprocesses for the reliability tests (bounded, isolated, in parallel).

Every call gets its own ``WORKBENCH_HOME`` (unless given) and a generous timeout: the machine
may be shared with other jobs.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
TIMEOUT_S = 240


def env_for(home: Path, **extra: str) -> dict[str, str]:
    """Environment of a CLI subprocess: this checkout importable, its own WORKBENCH_HOME, no colour."""
    env = {k: v for k, v in os.environ.items() if not k.startswith("WORKBENCH_")}
    env.update({"WORKBENCH_HOME": str(home), "PYTHONPATH": str(ROOT), "CI": "1", "PYTHONHASHSEED": "0"})
    env.update(extra)
    return env


def wb(*args: str, cwd: Path, home: Path | None = None, timeout: float = TIMEOUT_S,
       **extra_env: str) -> subprocess.CompletedProcess:
    """``python -m workbench ARGS`` in ``cwd``; returns the completed process (text output)."""
    home = home if home is not None else cwd / ".wb"
    return subprocess.run([sys.executable, "-m", "workbench", *args], cwd=cwd, capture_output=True, text=True,
                          env=env_for(home, **extra_env), timeout=timeout)


def popen(*args: str, cwd: Path, home: Path) -> subprocess.Popen:
    """Start ``python -m workbench ARGS`` without waiting (for kill and concurrency tests)."""
    return subprocess.Popen([sys.executable, "-m", "workbench", *args], cwd=cwd, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, env=env_for(home))


def reduced_study(name: str = "reduced", *, n_jobs: int = 1, runs: int = 3, extra_stages: str = "",
                  seed: int = 0) -> str:
    """A reduced single-wheel study (cheap stages only; a few seconds cold)."""
    return (
        f"name: {name}\nseed: {seed}\n"
        f"data: {{source: simulated_single_wheel, runs: {runs}}}\n"
        "splits: {protocol: repeated_kfold, n_splits: 3, n_repeats: 1}\n"
        f"executor: {{backend: joblib, n_jobs: {n_jobs}}}\n"
        "stages:\n"
        "  eda: {}\n"
        "  baselines: {models: [zero_r, one_r, j48]}\n"
        "  filter_selection: {}\n"
        "  wrapper_selection: {model: j48}\n"
        "  significance: {mcnemar: false}\n"
        "  decision: {}\n"
        "  error_analysis: {}\n"
        f"{extra_stages}"
    )


class ForkServer:
    """Client of :mod:`tests.reliability._forkserver`: ``run(...)`` like :func:`wb`, but forked warm.

    Thread-safe: callers block on their own job while a reader thread collects results.
    """

    def __init__(self, scratch: Path, max_jobs: int = 4):
        import itertools
        import json
        import threading

        self._json = json
        self.scratch = scratch
        self.scratch.mkdir(parents=True, exist_ok=True)
        self._ids = itertools.count()
        self._lock = threading.Lock()
        self._waiting: dict[str, tuple[threading.Event, list]] = {}
        self.proc = subprocess.Popen(
            [sys.executable, str(Path(__file__).with_name("_forkserver.py")), str(max_jobs)], cwd=ROOT,
            stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True, env=env_for(scratch / ".wb"), bufsize=1)
        first = self.proc.stdout.readline()
        if '"ready"' not in first:
            raise RuntimeError(f"fork server did not start: {first!r}")
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()

    def _read(self) -> None:
        for line in self.proc.stdout:
            msg = self._json.loads(line)
            with self._lock:
                event, box = self._waiting.pop(msg["id"])
            box.append(msg["returncode"])
            event.set()

    def run(self, *args: str, cwd: Path, home: Path, timeout: float = TIMEOUT_S, **extra_env: str):
        import threading

        job_id = str(next(self._ids))
        out, err = self.scratch / f"{job_id}.out", self.scratch / f"{job_id}.err"
        event, box = threading.Event(), []
        with self._lock:
            self._waiting[job_id] = (event, box)
            self.proc.stdin.write(self._json.dumps({
                "id": job_id, "argv": list(args), "cwd": str(cwd), "env": env_for(home, **extra_env),
                "stdout": str(out), "stderr": str(err)}) + "\n")
            self.proc.stdin.flush()
        if not event.wait(timeout):
            raise subprocess.TimeoutExpired(args, timeout)
        return subprocess.CompletedProcess(list(args), box[0], out.read_text(), err.read_text())

    def close(self) -> None:
        try:
            self.proc.stdin.close()
            self.proc.wait(timeout=TIMEOUT_S)
        except (OSError, subprocess.TimeoutExpired):
            self.proc.kill()
