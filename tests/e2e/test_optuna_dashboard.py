"""optuna-dashboard opens a study's Optuna storage as the workbench writes it: its HTTP server on
loopback lists the tuning stage's Optuna study with its trials (bounded in time)."""

from __future__ import annotations

import json
import socket
import subprocess
import sys
import time
import urllib.error
import urllib.request
from pathlib import Path

import optuna
import pytest
import yaml

from workbench.cli import main

STARTUP_S = 60


def _free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _get(url: str) -> dict:
    with urllib.request.urlopen(url, timeout=10) as response:
        return json.loads(response.read())


@pytest.mark.slow
@pytest.mark.timeout(240)
def test_optuna_dashboard_lists_the_tuning_study_of_a_workbench_study(tmp_path, monkeypatch):
    home = tmp_path / ".workbench"
    monkeypatch.setenv("WORKBENCH_HOME", str(home))
    monkeypatch.chdir(tmp_path)
    study = {
        "name": "dash", "data": {"source": "simulated_single_wheel", "runs": 2},
        "splits": {"protocol": "holdout", "test_size": 0.3},
        "stages": {"tuning": {"sweep": None, "search": {"j48": {"model": "j48", "n_trials": 3}}, "inner_folds": 2,
                              "evaluate_best": False}},
    }
    path = tmp_path / "dash.yaml"
    path.write_text(yaml.safe_dump(study))
    assert main(["run", str(path), "-q"]) == 0
    storage = f"sqlite:///{(home / 'optuna' / 'dash.sqlite3').resolve()}"
    expected = optuna.get_all_study_names(storage)
    assert len(expected) == 1 and expected[0].startswith("dash.tuning.j48.")

    port = _free_port()
    exe = Path(sys.executable).with_name("optuna-dashboard")
    proc = subprocess.Popen([str(exe), storage, "--host", "127.0.0.1", "--port", str(port), "--quiet"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + STARTUP_S
        while True:
            try:
                listing = _get(f"http://127.0.0.1:{port}/api/studies")
                break
            except (urllib.error.URLError, ConnectionError):
                if proc.poll() is not None:
                    pytest.fail(f"optuna-dashboard exited with {proc.returncode}: {proc.stderr.read()[-2000:]}")
                if time.monotonic() > deadline:
                    pytest.fail(f"optuna-dashboard did not answer on 127.0.0.1:{port} within {STARTUP_S} s")
                time.sleep(0.25)
        studies = listing["study_summaries"]
        assert [s["study_name"] for s in studies] == expected
        detail = _get(f"http://127.0.0.1:{port}/api/studies/{studies[0]['study_id']}")
        assert len(detail["trials"]) == 3 and all(t["state"] == "Complete" for t in detail["trials"])
    finally:
        proc.terminate()
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait(timeout=10)
