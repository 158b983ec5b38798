"""run-all: a study whose data is missing is skipped with its error; the others are rendered."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def test_missing_data_skips_that_study_only(tmp_path):
    rows = "\n".join(f"{i % 7}.5,{(i * 3) % 5}.25,{'ab'[i % 2]}" for i in range(40))
    (tmp_path / "ok.csv").write_text("f1,f2,y\n" + rows + "\n")
    common = "splits: {n_splits: 2, n_repeats: 1}\nstages: {eda: {}}\n"
    (tmp_path / "a_missing.yaml").write_text("name: a_missing\ndata: {source: table, path: nope.csv, target: y}\n" + common)
    (tmp_path / "b_ok.yaml").write_text("name: b_ok\ndata: {source: table, path: ok.csv, target: y}\n" + common)
    env = {**os.environ, "WORKBENCH_HOME": str(tmp_path / "wb")}
    out = subprocess.run([sys.executable, "-m", "workbench", "run-all", "a_missing.yaml", "b_ok.yaml", "--out", "rep"],
                         cwd=tmp_path, capture_output=True, text=True, env=env, timeout=300)
    assert out.returncode == 2, out.stderr
    assert "nope.csv" in out.stderr and "study 'a_missing' skipped" in out.stderr
    assert "1 of 2 studies could not run (a_missing)" in out.stderr and "Traceback" not in out.stderr
    assert (tmp_path / "rep" / "b_ok" / "index.html").exists()
    index = (tmp_path / "rep" / "index.html").read_text()
    assert "b_ok" in index and "a_missing" not in index
