"""Off a terminal a long stage is never silent: its estimate first, then heartbeat lines (interval from the env)."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd

ROOT = Path(__file__).resolve().parents[2]


def _table(path: Path, n: int = 160, seed: int = 0) -> None:
    rng = np.random.default_rng(seed)
    X = rng.normal(size=(n, 3))
    slip = np.clip(45 + 20 * X[:, 0] - 10 * X[:, 1] + rng.normal(0, 5, n), 0, 100)
    pd.DataFrame({"a": X[:, 0], "b": X[:, 1], "c": X[:, 2], "run": np.arange(n) % 5, "slip": slip}).to_csv(path, index=False)


def test_non_tty_run_prints_estimate_and_heartbeat(tmp_path):
    _table(tmp_path / "t.csv")
    (tmp_path / "s.yaml").write_text(
        "name: s\nseed: 0\ndata: {source: table, path: t.csv, target: slip, task: regression}\n"
        "splits: {protocol: holdout, test_size: 0.3, n_splits: 3, n_repeats: 1}\n"
        "stages:\n  regression_vs_classification:\n"
        "    regressors: [{kind: gpr}]\n    protocols: [holdout, leave_runs_out]\n    runs_splits: 3\n"
        "    ablation: false\n    gpr_restarts: 3\n    estimate_announce_seconds: 0\n")
    env = {**os.environ, "WORKBENCH_HOME": str(tmp_path / ".wb"), "WORKBENCH_HEARTBEAT_SECONDS": "0.3"}
    out = subprocess.run([sys.executable, "-m", "workbench", "run", "s.yaml"], cwd=tmp_path, capture_output=True,
                         text=True, env=env, timeout=300)  # capture_output: stderr is a pipe, not a terminal
    assert out.returncode == 0, out.stderr
    lines = out.stderr.splitlines()
    estimate = [ln for ln in lines if "stage regression_vs_classification: estimated" in ln]
    assert estimate and "GPR fits (exact path)" in estimate[0], out.stderr
    start = next(i for i, ln in enumerate(lines) if "stage regression_vs_classification: started" in ln)
    end = next(i for i, ln in enumerate(lines) if "stage regression_vs_classification: done in" in ln)
    assert start < lines.index(estimate[0]) < end
    beats = [ln for ln in lines[start:end] if "running: stage regression_vs_classification" in ln]
    assert beats, out.stderr
