"""One end-to-end test per pipeline file, on a reduced configuration of that very file.

Each study in ``pipelines/`` is loaded, shrunk (fewer runs, folds, trials — the same stages and
models), run through the staged runner and rendered; the report must contain a section for every
stage and no error block. Catches a pipeline file that no longer matches the code.
"""

from __future__ import annotations

import copy
from pathlib import Path

import pytest
import yaml

from workbench.study import parse_study, run_study

ROOT = Path(__file__).resolve().parents[2]
STUDIES = sorted((ROOT / "pipelines").glob("*.yaml"))


def reduce_study(raw: dict) -> dict:
    """The same study with small data and few folds/trials."""
    raw = copy.deepcopy(raw)
    data = raw["data"]
    if data["source"] == "simulated_single_wheel":
        # ten shorter runs, not three whole ones: grouped dev / CV / test splits need whole runs in each part
        data.update(runs=10, scale=0.3)
    elif data["source"] == "simulated_rover":
        data.update(drives=4, distance_range=[1.0, 1.5])
    sp = raw.setdefault("splits", {})
    sp["n_splits"] = min(sp.get("n_splits", 10), 3)
    sp["n_repeats"] = 3 if sp.get("protocol") == "repeated_holdout" else 1
    stages = raw.get("stages") or {}
    tuning = stages.get("tuning")
    if tuning:
        for fam in (tuning.get("search") or {}).values():
            fam["n_trials"] = 4
        if tuning.get("sweep"):
            tuning["sweep"]["values"] = tuning["sweep"]["values"][:3]
    rvc = stages.get("regression_vs_classification")
    if rvc is not None:
        rvc.update(gpr_subsample=200, ablation_max_train=500, runs_splits=3)
    for spec in (stages.get("multi_output_regression") or {}).get("models", []):
        if isinstance(spec, dict) and spec.get("name") == "ga_bp":
            spec.setdefault("params", {}).update(population=8, generations=3)
    return raw


@pytest.mark.slow
@pytest.mark.parametrize("study", [s for s in STUDIES if "borealtc" not in s.name], ids=lambda p: p.stem)
def test_pipeline_runs_and_renders_on_a_reduced_configuration(study, tmp_path):
    from workbench.report.build import render_study_report

    raw = reduce_study(yaml.safe_load(study.read_text()))
    config = parse_study(raw, str(study))
    outcome = run_study(config, workdir=tmp_path / "wb")
    assert [r.name for r in outcome.records] and not any(r.cache_hit for r in outcome.records)
    again = run_study(config, workdir=tmp_path / "wb")
    assert all(r.cache_hit for r in again.records)
    page = render_study_report(config, out_root=tmp_path / "reports", workdir=tmp_path / "wb", strict=True)
    html = page.read_text()
    for stage in config.stages:
        assert f'id="sec-{stage}"' in html, stage


@pytest.mark.parametrize("study", STUDIES, ids=lambda p: p.stem)
def test_every_pipeline_file_validates(study):
    from workbench.engine.runner import stage_order
    from workbench.stages import REGISTRY
    from workbench.study import load_study

    config = load_study(study)
    assert stage_order(config, REGISTRY, str(study))
