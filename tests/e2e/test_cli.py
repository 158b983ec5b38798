"""The command line as a user meets it: help, validation, user errors -> exit 2 without traceback."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def wb(*args: str, cwd: Path = ROOT, env_extra: dict | None = None) -> subprocess.CompletedProcess:
    import os

    env = {**os.environ, "WORKBENCH_HOME": str(cwd / ".wb"), **(env_extra or {})}
    return subprocess.run([sys.executable, "-m", "workbench", *args], cwd=cwd, capture_output=True, text=True, env=env, timeout=300)


def test_help_everywhere():
    for args in ([], ["--help"], ["run", "--help"], ["report", "--help"], ["validate", "--help"], ["list", "--help"],
                 ["data", "simulate", "--help"], ["run-all", "--help"]):
        out = wb(*args)
        assert out.returncode == 0, (args, out.stderr)
        assert "usage: workbench" in out.stdout


def test_list_shows_stages():
    out = wb("list")
    assert out.returncode == 0
    assert "Stages:" in out.stdout


def test_bad_study_file_exits_2_with_one_paragraph(tmp_path):
    study = tmp_path / "bad.yaml"
    study.write_text("name: x\ndata: {source: table, path: t.csv, target: y}\nsplts: {}\n")
    out = wb("validate", str(study), cwd=tmp_path)
    assert out.returncode == 2
    assert "Traceback" not in out.stderr
    assert out.stderr.strip() == (
        f"error: {study}: unknown key 'splts'; did you mean 'splits'? Valid keys here: data, description, "
        "executor, name, optuna, report, seed, splits, stages."
    )


def test_missing_study_file_exits_2(tmp_path):
    out = wb("run", str(tmp_path / "nope.yaml"), cwd=tmp_path)
    assert out.returncode == 2 and "study file not found" in out.stderr and "Traceback" not in out.stderr


def test_bad_table_exits_2_naming_file_column_row(tmp_path):
    (tmp_path / "t.csv").write_text("f1,f2,y\n1,2,a\n3,x,b\n")
    study = tmp_path / "s.yaml"
    study.write_text("name: s\ndata: {source: table, path: t.csv, target: y}\nsplits: {n_splits: 2, n_repeats: 1}\n")
    out = wb("run", str(study), cwd=tmp_path)
    assert out.returncode == 2, out.stderr
    assert "Traceback" not in out.stderr
    assert "t.csv" in out.stderr and "column 'f2'" in out.stderr and "row 2" in out.stderr


def test_unknown_stage_in_study(tmp_path):
    study = tmp_path / "s.yaml"
    study.write_text("name: s\ndata: {source: simulated_single_wheel}\nstages: {baseline: {}}\n")
    out = wb("validate", str(study), cwd=tmp_path)
    assert out.returncode == 2
    assert "unknown stage 'stages.baseline'" in out.stderr


@pytest.mark.slow
def test_simulate_writes_runs(tmp_path):
    out = wb("data", "simulate", "--runs", "2", "--seed", "1", "--out", str(tmp_path / "sim"), cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    files = sorted((tmp_path / "sim").glob("run_*.csv"))
    assert [f.name for f in files] == ["run_00.csv", "run_01.csv"]
    header = files[0].read_text().splitlines()[0].split(",")
    assert {"run", "t", "torque", "slip"} <= set(header)
