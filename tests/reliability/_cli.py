"""Running the real CLI in subprocesses for the reliability tests (bounded, isolated, in parallel).

Every call gets its own ``WORKBENCH_HOME`` (unless given), a generous timeout (the machine may be
shared with other jobs) and a memory cap: the child's address space is limited with
``resource.setrlimit(RLIMIT_AS)`` (:data:`MEM_CAP_BYTES`, ``RELIABILITY_MEM_CAP_MB`` to change),
set in the child before it runs (``preexec_fn``; in the fork server right after the fork, with an
``alarm`` as the fork server's timeout). So a bad input that would hang or exhaust memory fails
its test instead of the machine.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
TIMEOUT_S = 240
#: Address-space cap of every CLI child (imports alone reserve ~0.65 GB of address space).
MEM_CAP_BYTES = int(os.environ.get("RELIABILITY_MEM_CAP_MB", "3072")) * 1024**2


def cap_resources() -> None:
    """In the child, before exec: cap its address space (and so its memory) at :data:`MEM_CAP_BYTES`."""
    import resource

    resource.setrlimit(resource.RLIMIT_AS, (MEM_CAP_BYTES, MEM_CAP_BYTES))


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
                          env=env_for(home, **extra_env), timeout=timeout, preexec_fn=cap_resources)


def popen(*args: str, cwd: Path, home: Path, new_session: bool = False, **extra_env: str) -> subprocess.Popen:
    """Start ``python -m workbench ARGS`` without waiting (for kill, interrupt and concurrency tests).

    ``new_session``: the child leads its own process group, so ``os.killpg`` reaches it and its
    workers together, as Ctrl-C in a terminal does.
    """
    return subprocess.Popen([sys.executable, "-m", "workbench", *args], cwd=cwd, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, env=env_for(home, **extra_env),
                            preexec_fn=cap_resources, start_new_session=new_session)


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
                "stdout": str(out), "stderr": str(err), "timeout": int(timeout), "mem_cap": MEM_CAP_BYTES}) + "\n")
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
