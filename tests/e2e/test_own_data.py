"""A newcomer's own data, first try: ``init`` -> ``validate`` -> ``run`` with no edit, and the traps on the way.

* a slip-regression table with a run column and slip from -20 % to 130 %: the generated study runs
  unedited, keeps every row and reports the regression ZeroR;
* a run whose windows are all one class makes kappa undefined on its fold: the study finishes and
  the report names the fold;
* a raw-runs study on data that is not BorealTC carries no BorealTC (or paper) wording;
* ``validate`` opens the data: a misspelt target fails there, not in ``run``.
"""

from __future__ import annotations

import html
import json
import re
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml

from workbench.cli import main


def slip_table(path: Path, n_runs: int = 6, n: int = 30, seed: int = 0) -> pd.DataFrame:
    """Continuous slip in [-20, 130] %, one informative feature, a run and a time column."""
    rng = np.random.default_rng(seed)
    rows = []
    for run in range(n_runs):
        slip = np.clip(rng.uniform(-20, 130) + np.cumsum(rng.normal(0, 6, n)), -20, 130)
        if run == 0:
            slip[:2] = [-20.0, 130.0]
        for i in range(n):
            rows.append({"run": f"r{run}", "t": i / 50, "torque": 0.05 * slip[i] + rng.normal(0, 0.5),
                         "vibration": rng.exponential(1.0), "slip": slip[i]})
    frame = pd.DataFrame(rows)
    frame.to_csv(path, index=False)
    return frame


def page_text(path: Path) -> str:
    """The visible text of a report page (scripts and styles removed, entities decoded)."""
    text = path.read_text(encoding="utf-8")
    text = re.sub(r"<(script|style)\b.*?</\1>", " ", text, flags=re.S)
    return re.sub(r"\s+", " ", html.unescape(re.sub(r"<[^>]+>", " ", text)))


@pytest.mark.slow
def test_init_then_run_unedited_keeps_every_row_and_reports_the_regression_zero_r(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    frame = slip_table(tmp_path / "warthog.csv")
    assert main(["init", "warthog.csv", "--out", "pipelines/warthog.yaml"]) == 0
    study = tmp_path / "pipelines" / "warthog.yaml"
    text = study.read_text()
    assert "task: regression" in text and "group: run" in text and "out_of_range: keep" in text
    assert "protocol: group_kfold" in text and "# Run column: 'run' (6 runs)" in text
    assert main(["validate", str(study)]) == 0
    out = capsys.readouterr().out
    assert "outside [0, 100] -> out_of_range: keep" in out
    assert main(["-q", "run", str(study), "--report"]) == 0
    manifest = json.loads((tmp_path / ".workbench" / "runs" / "warthog" / "latest.json").read_text())
    assert manifest["data"]["rows"] == len(frame)  # every row kept, -20 % and 130 % included
    report = page_text(tmp_path / "reports" / "warthog" / "index.html")
    assert "zero_r_regressor" in report and "median_regressor" in report
    assert "Regression baselines and models" in report
    n_out = int(((frame["slip"] < 0) | (frame["slip"] > 100)).sum())
    assert f"{n_out} of {len(frame)} rows have 'slip' outside [0, 100] %" in report


def test_validate_opens_the_data_and_names_a_misspelt_target(tmp_path, capsys):
    slip_table(tmp_path / "t.csv")
    study = tmp_path / "s.yaml"
    study.write_text("name: s\ndata: {source: table, path: t.csv, target: slipp, task: regression}\n"
                     "stages: {eda: {}}\n")
    assert main(["validate", str(study)]) == 2
    err = capsys.readouterr().err
    assert "data.target: no column 'slipp'; did you mean 'slip'?" in err and "t.csv" in err
    study.write_text("name: s\ndata: {source: table, path: t.csv, target: run, task: regression}\n")
    assert main(["validate", str(study)]) == 2
    assert "is text" in capsys.readouterr().err


def one_class_run_table(path: Path) -> None:
    """Six runs of mixed classes and a short run r6 whose 7 windows are all 'high' (the majority class)."""
    rng = np.random.default_rng(3)
    rows = []
    for run in range(6):
        for i in range(24):
            cls = ("low", "moderate", "high", "high")[i % 4]
            rows.append({"run": f"r{run}", "f1": {"low": 0, "moderate": 1, "high": 2}[cls] + rng.normal(0, 0.7),
                         "f2": rng.normal(), "terrain": cls})
    rows += [{"run": "r6", "f1": 2 + rng.normal(0, 0.7), "f2": rng.normal(), "terrain": "high"} for _ in range(7)]
    pd.DataFrame(rows).to_csv(path, index=False)


@pytest.mark.slow
def test_a_one_class_fold_finishes_and_the_report_names_the_fold(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    one_class_run_table(tmp_path / "t.csv")
    study = tmp_path / "s.yaml"
    study.write_text(yaml.safe_dump({
        "name": "one_class", "data": {"source": "table", "path": "t.csv", "target": "terrain", "group": "run",
                                      "classes": ["low", "moderate", "high"]},
        "splits": {"protocol": "leave_runs_out", "group": "run"},
        "executor": {"backend": "joblib", "n_jobs": 1},
        "stages": {"baselines": {"models": ["zero_r", "j48"]}, "significance": {}, "decision": {}},
    }))
    assert main(["-q", "run", str(study), "--report"]) == 0
    report = page_text(tmp_path / "reports" / "one_class" / "index.html")
    assert "Kappa (and the weighted kappas) were undefined on 1 fold(s): repeat 1, fold 7 (run r6)" in report
    assert "all 7 test rows are 'high'; kappa undefined for zero_r" in report
    assert "Rule: such a fold scores 0" in report


BOREAL_WORDS = ("borealtc", "boreal", "husky", "larocque", "iros", "imu files", "published", "5 s blocks",
                "paper 00", "zhurong", "data/borealtc")


def raw_runs_folder(root: Path, seed: int = 0) -> None:
    """Two made-up surfaces, three runs each: a 100 Hz 'acc' stream and a 20 Hz 'motor' stream, 12 s per run."""
    rng = np.random.default_rng(seed)
    for k, surface in enumerate(("grass", "gravel")):
        (root / surface).mkdir(parents=True)
        for run in range(3):
            t = np.arange(0, 12, 0.01)
            pd.DataFrame({"time": t, "az": rng.normal(9.8, 0.2 + 0.3 * k, len(t)),
                          "ax": rng.normal(0, 0.1, len(t))}).to_csv(root / surface / f"acc_{run:02d}.csv", index=False)
            tm = np.arange(0, 12, 0.05)
            pd.DataFrame({"time": tm, "current": rng.normal(2 + k, 0.3, len(tm))}).to_csv(
                root / surface / f"motor_{run:02d}.csv", index=False)


@pytest.mark.slow
def test_raw_runs_study_on_other_data_has_no_borealtc_wording(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    raw_runs_folder(tmp_path / "logs")
    assert main(["-q", "init", "logs", "--out", "s.yaml"]) == 0
    raw = yaml.safe_load((tmp_path / "s.yaml").read_text())
    assert raw["data"]["source"] == "raw_runs" and raw["data"]["align"]["reference"] == "acc"
    assert raw["data"]["align"]["per_stream"] == {"motor": "nearest"}
    # The stages whose sections were written for BorealTC, on a small budget (the data part is init's).
    raw["data"]["features"] = ["mean", "std"]
    raw["data"]["windows"] = {"length_s": 1.0, "stride_s": 1.0, "block_s": 3.0}
    raw["splits"] = {"protocol": "block_kfold", "group": "block", "n_splits": 3, "n_repeats": 1}
    raw["executor"] = {"backend": "joblib", "n_jobs": 1}
    raw["stages"] = {"eda": {}, "baselines": {"models": ["zero_r", "one_r", "naive_bayes"]},
                     "protocol_comparison": {"honest": "group_kfold", "group": "run", "n_splits": 3,
                                             "models": [{"label": "nb", "model": "naive_bayes"}]}}
    (tmp_path / "s.yaml").write_text(yaml.safe_dump(raw))
    assert main(["-q", "run", "s.yaml", "--report"]) == 0
    report = page_text(tmp_path / "reports" / raw["name"] / "index.html").lower()
    found = [w for w in BOREAL_WORDS if w in report]
    assert found == [], found
    assert "runs are not held out" in report  # the block protocol described as what it is
    assert "weighted_kappa" not in report  # terrain names have no order: no ordinal metrics


def test_list_prints_stage_parameters_and_one_stage_in_detail(capsys):
    assert main(["list"]) == 0
    out = capsys.readouterr().out
    assert "params: models=" in out or "params: models" in out
    assert "`workbench list STAGE`" in out
    assert main(["list", "baselines"]) == 0
    out = capsys.readouterr().out
    assert "stages.baselines.KEY" in out and "alpha" in out and "default 0.05" in out
    assert "Significance level applied to the Holm-adjusted p-values." in out
    assert main(["list", "baseline"]) == 2
    assert "did you mean 'baselines'" in capsys.readouterr().err


def test_validate_opens_a_raw_runs_folder(tmp_path, capsys):
    raw_runs_folder(tmp_path / "logs")
    study = tmp_path / "s.yaml"
    assert main(["-q", "init", str(tmp_path / "logs"), "--out", str(study)]) == 0
    assert main(["validate", str(study)]) == 0
    out = capsys.readouterr().out
    assert "grass 3 runs, gravel 3 runs" in out and "stream acc: acc_{run}.csv, ~100 Hz" in out
    study.write_text(study.read_text().replace("columns: [az, ax]", "columns: [az, axx]"))
    assert main(["validate", str(study)]) == 2
    assert "data.streams.acc.columns: no column 'axx' in acc_{run}.csv; did you mean 'ax'?" in capsys.readouterr().err
