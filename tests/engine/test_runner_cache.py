"""Engine: cache hits, selective reruns, manifests, kill-during-write safety, graph validation."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

from tests.conftest import make_toy_dataset
from tests.engine.toy_stages import REGISTRY
from workbench.engine.store import ResultStore
from workbench.errors import ConfigError
from workbench.study import parse_study, run_study

ROOT = Path(__file__).resolve().parents[2]


def toy_config(stages=None, seed=3, **extra):
    raw = {
        "name": "toy",
        "seed": seed,
        "data": {"source": "table", "path": "toy.csv", "target": "slip_class"},
        "splits": {"protocol": "repeated_kfold", "n_splits": 3, "n_repeats": 2},
        "executor": {"backend": "joblib", "n_jobs": 1},
        "stages": stages if stages is not None else {"first": {}, "second": {"factor": 2.0}},
        **extra,
    }
    return parse_study(raw, "toy.yaml", REGISTRY)


def test_second_run_hits_cache_for_every_stage(tmp_path):
    ds = make_toy_dataset()
    cfg = toy_config()
    a = run_study(cfg, registry=REGISTRY, workdir=tmp_path, dataset=ds)
    assert [r.cache_hit for r in a.records] == [False, False]
    b = run_study(cfg, registry=REGISTRY, workdir=tmp_path, dataset=ds)
    assert [r.cache_hit for r in b.records] == [True, True]
    manifest = json.loads(b.manifest_path.read_text())
    assert [s["cache_hit"] for s in manifest["stages"]] == [True, True]
    assert manifest["data"]["fingerprint"] == ds.fingerprint
    assert manifest["seed"] == 3 and "scikit-learn" in manifest["libraries"]
    assert b.results["second"]["value"] == pytest.approx(2 * ds.frame["f1"].sum())


def test_second_run_reads_the_folds_back_instead_of_making_them(tmp_path, monkeypatch):
    import workbench.study as study

    ds = make_toy_dataset()
    cfg = toy_config()
    a = run_study(cfg, registry=REGISTRY, workdir=tmp_path, dataset=ds)
    made = []
    real = study.study_splits
    monkeypatch.setattr(study, "study_splits", lambda *a, **k: made.append(1) or real(*a, **k))
    b = run_study(cfg, registry=REGISTRY, workdir=tmp_path, dataset=ds)
    assert made == [] and b.context.splits.fingerprint == a.context.splits.fingerprint
    assert [r.cache_hit for r in b.records] == [True, True]
    # another split config or seed: the folds are made (and the stages run) again
    c = run_study(toy_config(seed=4), registry=REGISTRY, workdir=tmp_path, dataset=ds)
    assert made == [1] and c.context.splits.fingerprint != a.context.splits.fingerprint
    cfg5 = toy_config(splits={"protocol": "repeated_kfold", "n_splits": 4, "n_repeats": 1})
    d = run_study(cfg5, registry=REGISTRY, workdir=tmp_path, dataset=ds)
    assert made == [1, 1] and len(d.context.splits.folds) == 4


def test_changing_stage2_params_reruns_only_stage2(tmp_path):
    ds = make_toy_dataset()
    run_study(toy_config(), registry=REGISTRY, workdir=tmp_path, dataset=ds)
    out = run_study(
        toy_config({"first": {}, "second": {"factor": 5.0}}), registry=REGISTRY, workdir=tmp_path, dataset=ds
    )
    hits = {r.name: r.cache_hit for r in out.records}
    assert hits == {"first": True, "second": False}
    assert out.results["second"]["value"] == pytest.approx(5 * ds.frame["f1"].sum())


def test_changing_stage1_params_reruns_dependants(tmp_path):
    ds = make_toy_dataset()
    run_study(toy_config(), registry=REGISTRY, workdir=tmp_path, dataset=ds)
    out = run_study(
        toy_config({"first": {"column": "f2"}, "second": {"factor": 2.0}}), registry=REGISTRY, workdir=tmp_path, dataset=ds
    )
    assert {r.name: r.cache_hit for r in out.records} == {"first": False, "second": False}


def test_changing_seed_or_data_changes_keys(tmp_path):
    ds = make_toy_dataset()
    a = run_study(toy_config(), registry=REGISTRY, workdir=tmp_path, dataset=ds)
    b = run_study(toy_config(seed=4), registry=REGISTRY, workdir=tmp_path, dataset=ds)
    assert {r.key for r in a.records}.isdisjoint({r.key for r in b.records})
    c = run_study(toy_config(), registry=REGISTRY, workdir=tmp_path, dataset=make_toy_dataset(seed=9))
    assert not any(r.cache_hit for r in c.records)


def test_force_and_only(tmp_path):
    ds = make_toy_dataset()
    cfg = toy_config()
    run_study(cfg, registry=REGISTRY, workdir=tmp_path, dataset=ds)
    out = run_study(cfg, registry=REGISTRY, workdir=tmp_path, dataset=ds, only=["second"], force=True)
    assert {r.name: r.cache_hit for r in out.records} == {"first": True, "second": False}
    out = run_study(cfg, registry=REGISTRY, workdir=tmp_path, dataset=ds, only=["first"])
    assert [r.name for r in out.records] == ["first"]
    with pytest.raises(ConfigError, match="does not enable; did you mean 'second'"):
        run_study(cfg, registry=REGISTRY, workdir=tmp_path, dataset=ds, only=["secnd"])


def test_missing_required_upstream_is_reported_before_running(tmp_path):
    cfg = toy_config({"second": {}})
    with pytest.raises(ConfigError, match=r"stage 'stages.second' needs stage 'first'"):
        run_study(cfg, registry=REGISTRY, workdir=tmp_path, dataset=make_toy_dataset())
    assert not (tmp_path / "cache").exists() or not any((tmp_path / "cache").rglob("result.joblib"))


def test_optional_input_is_passed_only_when_enabled(tmp_path):
    ds = make_toy_dataset()
    with_first = run_study(toy_config({"first": {}, "second": {}, "third": {}}), registry=REGISTRY, workdir=tmp_path, dataset=ds)
    s = ds.frame["f1"].sum()
    assert with_first.results["third"]["value"] == pytest.approx(3 * s)


def test_cycle_is_reported(tmp_path):
    from workbench.engine.stage import StageParams, stage

    class P(StageParams):
        pass

    @stage("a", version=1, params=P)
    def a(ctx, params, *, b):
        return 1

    @stage("b", version=1, params=P)
    def b(ctx, params, *, a):
        return 2

    reg = {"a": a, "b": b}
    cfg = parse_study(
        {"name": "cyc", "data": {"source": "table", "path": "x.csv", "target": "y"}, "stages": {"a": {}, "b": {}}},
        "cyc.yaml",
        reg,
    )
    with pytest.raises(ConfigError, match="cyc.yaml: stages form a cycle: "):
        run_study(cfg, registry=reg, workdir=tmp_path, dataset=make_toy_dataset())


def test_corrupt_entry_is_a_miss_and_is_recomputed(tmp_path):
    ds = make_toy_dataset()
    cfg = toy_config()
    first = run_study(cfg, registry=REGISTRY, workdir=tmp_path, dataset=ds)
    key = first.records[1].key
    result = tmp_path / "cache" / key[:2] / key / "result.joblib"
    data = bytearray(result.read_bytes())
    data[-3] ^= 0xFF
    result.write_bytes(bytes(data))
    again = run_study(cfg, registry=REGISTRY, workdir=tmp_path, dataset=ds)
    assert {r.name: r.cache_hit for r in again.records} == {"first": True, "second": False}
    assert again.results["second"] == first.results["second"]


KILL_SCRIPT = textwrap.dedent(
    """
    import sys, time, joblib
    sys.path.insert(0, {root!r})
    from pathlib import Path
    from tests.conftest import make_toy_dataset
    from tests.engine.test_runner_cache import toy_config
    from tests.engine.toy_stages import REGISTRY
    from workbench.study import run_study
    import workbench.engine.store as store

    real_dump = joblib.dump
    def slow_dump(value, path, **kw):
        if isinstance(value, dict) and "value" in value:   # the second stage's result
            Path(path).write_bytes(b"half-written")          # a partial file on disk ...
            Path({flag!r}).write_text("writing")
            time.sleep(60)                                   # ... and the killer strikes here
        return real_dump(value, path, **kw)
    store.joblib.dump = slow_dump
    run_study(toy_config(), registry=REGISTRY, workdir=Path({workdir!r}), dataset=make_toy_dataset())
    """
)


def test_sigkill_during_stage_write_leaves_no_corrupt_entry(tmp_path):
    flag = tmp_path / "flag"
    workdir = tmp_path / "wd"
    script = KILL_SCRIPT.format(root=str(ROOT), flag=str(flag), workdir=str(workdir))
    proc = subprocess.Popen([sys.executable, "-c", script], cwd=ROOT)
    deadline = time.time() + 60
    while not flag.exists():
        assert proc.poll() is None, "child exited before reaching the write"
        assert time.time() < deadline
        time.sleep(0.05)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    # The partial file is only in the staging area; no entry under its key.
    store = ResultStore(workdir / "cache")
    entries = [p for p in (workdir / "cache").glob("??/*") if p.is_dir()]
    # only stage 'first' completed (beside the dataset and folds the run stores for its report, and
    # the pointer by which the next run finds those folds)
    assert sorted(store.meta(p.name)["stage"] for p in entries) == ["dataset", "first", "splits", "splits-made"]
    assert list((workdir / "cache" / "tmp").rglob("result.joblib"))  # the half-written file is in staging
    out = run_study(toy_config(), registry=REGISTRY, workdir=workdir, dataset=make_toy_dataset())
    assert {r.name: r.cache_hit for r in out.records} == {"first": True, "second": False}
    ds = make_toy_dataset()
    assert out.results["second"]["value"] == pytest.approx(2 * ds.frame["f1"].sum())
    assert store.has(out.records[1].key)
