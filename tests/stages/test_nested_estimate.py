"""Nested estimate: every choice inside an outer fold sees only its training rows; cached per fold."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from tests.conftest import make_toy_dataset
from workbench.data.dataset import Dataset
from workbench.engine.fingerprint import hash_frame
from workbench.engine.store import ResultStore
from workbench.stages.filter_selection import FilterSelectionParams
from workbench.stages.nested_estimate import NestedEstimateParams, _lighter
from workbench.study import parse_study, run_study


def _config(stages: dict, *, splits: dict | None = None, name: str = "nested_toy"):
    return parse_study({"name": name, "seed": 0, "data": {"source": "table", "path": "x.csv", "target": "slip_class"},
                        "splits": splits or {"protocol": "repeated_kfold", "n_splits": 3, "n_repeats": 1},
                        "executor": {"backend": "joblib", "n_jobs": 1}, "stages": stages}, "toy.yaml")


SMALL = {"baselines": {"models": ["zero_r", "naive_bayes", "j48"]}, "significance": {"mcnemar": False},
         "decision": {}, "nested_estimate": {"outer_folds": 3, "inner_splits": 2}}


@pytest.mark.slow
def test_outer_test_rows_never_reach_the_inner_chain_and_folds_are_cached(tmp_path):
    ds = make_toy_dataset(n_per_class=40, n_runs=6)
    out = run_study(_config(SMALL), dataset=ds, workdir=tmp_path)
    ne = out.results["nested_estimate"]
    assert ne.grouped and ne.group == "run" and len(ne.folds) == 3 and ne.cached_folds == 0
    groups = ds.groups
    seen = np.zeros(ds.n_rows, int)
    for f in ne.folds:
        assert np.intersect1d(f.inner_rows, f.test_rows).size == 0          # no choice saw an outer test row
        assert not set(groups[f.inner_rows]) & set(groups[f.test_rows])     # whole runs out
        seen[f.test_rows] += 1
        assert set(f.metrics) >= {"accuracy", "kappa"}
    assert (seen == 1).all()                                                # outer test folds partition the rows
    acc = [f.metrics["accuracy"] for f in ne.folds]
    est = ne.estimates["accuracy"]
    assert est.estimate == pytest.approx(np.mean(acc)) and est.low < est.estimate < est.high
    assert ne.steps["step"].iloc[-1] == "decision"
    assert "3 outer folds" in ne.protocol and "2 x 1 grouped inner folds" in ne.protocol

    # Resumable: drop one outer fold's cache entry and the nested stage's own entry; only that fold reruns.
    store = ResultStore(tmp_path / "cache")
    fold_keys = sorted(p.parent.name for p in (tmp_path / "cache").glob("*/*/meta.json")
                       if '"nested_estimate.fold"' in p.read_text())
    assert len(fold_keys) == 3
    store._discard(store._dir(fold_keys[0]))
    again = run_study(_config(SMALL), dataset=ds, workdir=tmp_path, only=["nested_estimate"], force=True)
    ne2 = again.results["nested_estimate"]
    assert ne2.cached_folds == 2
    assert [f.metrics for f in ne2.folds] == [f.metrics for f in ne.folds]


@pytest.mark.slow
def test_row_level_outer_folds_without_a_run_column(tmp_path):
    ds = make_toy_dataset(n_per_class=30)
    frame = ds.frame.drop(columns=["run"])
    ds = Dataset(frame=frame, features=ds.features, target=ds.target, task=ds.task, fingerprint=hash_frame(frame),
                 source="toy", classes=ds.classes, continuous="slip", group=None)
    stages = {**SMALL, "nested_estimate": {"outer_folds": 3, "inner_splits": 2}}
    ne = run_study(_config(stages), dataset=ds, workdir=tmp_path).results["nested_estimate"]
    assert not ne.grouped and "stratified outer folds" in ne.protocol
    for f in ne.folds:
        assert np.intersect1d(f.inner_rows, f.test_rows).size == 0


def noise_dataset(seed: int = 0, n: int = 2000, p: int = 20, runs: int = 10) -> Dataset:
    """Pure-noise features, 3 balanced classes, 10 runs: nothing is learnable."""
    rng = np.random.default_rng(seed)
    frame = pd.DataFrame(rng.normal(size=(n, p)), columns=[f"x{i:02d}" for i in range(p)])
    frame["y"] = np.array(["a", "b", "c"])[rng.permutation(n) % 3]
    frame["run"] = np.repeat(np.arange(runs), n // runs)
    return Dataset(frame=frame, features=tuple(frame.columns[:p]), target="y", task="classification",
                   fingerprint=hash_frame(frame), source="noise", classes=("a", "b", "c"), group="run")


@pytest.mark.slow
def test_selection_bias_on_pure_noise_is_removed_by_nesting(tmp_path):
    """Paper-style chain looks above chance on noise; the nested interval contains 1/3 (fails if nesting leaks)."""
    ds = noise_dataset()
    stages = {
        "filter_selection": {"threshold": 0.0, "methods": ["pearson"]},
        "wrapper_selection": {"model": "j48", "sffs_max_features": 3},
        "baselines": {"models": ["zero_r", "j48"]},
        "tuning": {"sweep": {"model": "j48", "parameter": "min_samples_leaf", "values": [1, 10, 50]},
                   "search": {"j48": {"model": "j48", "n_trials": 8}}, "inner_folds": 2},
        "significance": {"mcnemar": False},
        "decision": {"preference": ["j48 (tuned)"]},
        "nested_estimate": {"inner_splits": 3, "max_trials": 8},
    }
    cfg = parse_study({"name": "noise", "seed": 0, "data": {"source": "table", "path": "x.csv", "target": "y"},
                       "splits": {"protocol": "repeated_kfold", "n_splits": 5, "n_repeats": 1},
                       "executor": {"backend": "joblib", "n_jobs": 2}, "stages": stages}, "noise.yaml")
    out = run_study(cfg, dataset=ds, workdir=tmp_path)
    dec, ne = out.results["decision"], out.results["nested_estimate"]
    assert dec.chosen == "j48 (tuned)"
    paper = dec.fold_scores.mean("accuracy")
    est = ne.estimates["accuracy"]
    assert paper > 1 / 3 + 0.01, paper                      # the chain "finds" signal in noise
    assert est.low <= 1 / 3 <= est.high, est                # the procedure's honest estimate: chance
    assert est.estimate < paper
    for f in ne.folds:                                      # and the mechanism: no choice saw its outer test rows
        assert np.intersect1d(f.inner_rows, f.test_rows).size == 0
    steps = ne.steps.set_index("step")
    assert steps.loc["feature selection", "gap"] > 0         # selection added optimism


def test_gap_table_hand_computed():
    from workbench.stages._nested_steps import gap_table

    frames = pd.DataFrame([
        # fold 0 and fold 1: inner (reported) and outer (honest) accuracy of each step's pick
        {"step": "no selection", "label": "j48 (all)", "inner_accuracy": 0.50, "outer_accuracy": 0.50},
        {"step": "feature selection", "label": "j48 (x1)", "inner_accuracy": 0.60, "outer_accuracy": 0.50},
        {"step": "decision", "label": "j48", "inner_accuracy": 0.64, "outer_accuracy": 0.48},
        {"step": "no selection", "label": "j48 (all)", "inner_accuracy": 0.52, "outer_accuracy": 0.48},
        {"step": "feature selection", "label": "j48 (x2)", "inner_accuracy": 0.62, "outer_accuracy": 0.50},
        {"step": "decision", "label": "j48", "inner_accuracy": 0.66, "outer_accuracy": 0.50},
    ])
    t = gap_table(frames, {}, ("accuracy",), 1.0).set_index("step")
    assert list(t.index) == ["no selection", "feature selection", "decision"]
    assert t.loc["no selection", "gap"] == pytest.approx(0.02)         # (0.51 - 0.49)
    assert t.loc["feature selection", "gap"] == pytest.approx(0.11)    # (0.61 - 0.50)
    assert t.loc["feature selection", "added"] == pytest.approx(0.09)  # selection added 9 points
    assert t.loc["decision", "added"] == pytest.approx(0.16 - 0.11)
    assert t.loc["feature selection", "picks"] == "j48 (x1), j48 (x2)"
    err = gap_table(frames.rename(columns={"inner_accuracy": "inner_mae", "outer_accuracy": "outer_mae"}), {},
                    ("mae",), -1.0).set_index("step")
    assert err.loc["feature selection", "gap"] == pytest.approx(-0.11)  # for an error, inner < outer is optimism


def test_inner_filter_computes_only_the_statistic_that_chooses():
    study = FilterSelectionParams(threshold=0.2, threshold_method="info_gain", rows="all")
    inner = _lighter("filter_selection", study, NestedEstimateParams())
    assert inner.methods == ("info_gain",) and inner.rows == "pool"
    assert (inner.threshold, inner.threshold_method) == (study.threshold, study.threshold_method)


def test_inner_decision_skips_the_deployable_fit_the_nested_estimate_never_reads():
    from workbench.stages.decision import DecisionParams

    study = DecisionParams(mcnemar=False)
    inner = _lighter("decision", study, NestedEstimateParams())
    assert inner.refit is False and study.refit is True
    assert inner.model_copy(update={"refit": True}) == study


def test_two_steps_picking_the_same_model_and_features_share_one_outer_refit(tmp_path, monkeypatch):
    from pathlib import Path

    from workbench.data.splits import outer_folds
    from workbench.evaluation import ModelSpec
    from workbench.stages import nested_estimate as ne
    from workbench.stages._nested_steps import StepPick

    ds = make_toy_dataset(n_per_class=20, n_runs=6)
    folds, _ = outer_folds(ds.y, ds.groups, 3, seed=0)
    tree, feats = ModelSpec(name="j48"), tuple(ds.features[:2])
    picks = [StepPick("tuning", "j48", tree, feats, {"accuracy": 0.5, "kappa": 0.0}),
             StepPick("decision", "j48", tree, feats, {"accuracy": 0.5, "kappa": 0.0}),
             StepPick("no selection", "nb", ModelSpec(name="naive_bayes"), feats, {"accuracy": 0.5, "kappa": 0.0})]
    monkeypatch.setattr(ne, "step_picks", lambda results, dataset: picks)
    calls = []
    from workbench.evaluation import cross_validation as cv

    real = cv.fit_predict_holdout
    monkeypatch.setattr(cv, "fit_predict_holdout", lambda spec, *a, **k: calls.append(spec.name) or real(spec, *a, **k))
    job = ne._OuterJob(_config(SMALL), ds, 0, Path(tmp_path), folds[0], NestedEstimateParams(), (), {}, ds.groups, "k")
    out = ne.run_outer_fold(job)
    assert sorted(calls) == ["j48", "naive_bayes"]                      # one j48 refit for two steps
    steps = out.steps.set_index("step")
    assert steps.loc["tuning", "outer_accuracy"] == steps.loc["decision", "outer_accuracy"]


def test_too_few_runs_for_the_default_folds_lower_them_but_never_an_explicit_setting():
    from workbench.data.splits import outer_folds
    from workbench.stages.nested_estimate import (
        NestedEstimateParams,
        _inner_for_runs,
        _outer_for_runs,
        inner_protocol,
    )

    splits = _config(SMALL, splits={"protocol": "group_kfold", "group": "run", "n_splits": 5}).splits
    y = np.tile(["a", "b"], 30)
    groups = np.repeat(np.arange(6), 10)          # 6 runs of 10 rows
    p = _outer_for_runs(NestedEstimateParams(), groups)
    assert p.outer_folds == 5                      # 6 runs: 5 outer folds are possible
    folds, _ = outer_folds(y, groups, p.outer_folds, seed=0, task="classification")
    fewest = min(len(np.unique(groups[f.train])) for f in folds)
    assert fewest == 4                             # a fold of 2 runs leaves 4 for the inner folds
    p = _inner_for_runs(p, groups, splits, folds)
    assert inner_protocol(splits, p)[0] == 4
    three = np.repeat(np.arange(3), 20)
    assert _outer_for_runs(NestedEstimateParams(), three).outer_folds == 3
    explicit = NestedEstimateParams(outer_folds=5, inner_splits=5)
    assert _outer_for_runs(explicit, three).outer_folds == 5
    assert _inner_for_runs(explicit, groups, splits, folds).inner_splits == 5
    assert _outer_for_runs(NestedEstimateParams(), None) == NestedEstimateParams()
    assert _inner_for_runs(NestedEstimateParams(), None, splits, folds) == NestedEstimateParams()


def test_a_zero_width_fold_interval_falls_back_to_the_wilson_interval_of_the_pooled_rows():
    """3 perfect outer folds of 20 rows: t interval [1, 1]; Wilson for 60/60 at 95 %: n / (n + z^2) = 0.93983."""
    from types import SimpleNamespace

    from workbench.stages._nested_steps import _interval, _pooled_floor

    folds = [SimpleNamespace(confusion=np.diag([10, 10])) for _ in range(3)]
    ci = _interval([1.0, 1.0, 1.0], 0.95, "accuracy")
    assert (ci.low, ci.high) == (1.0, 1.0)
    floor = _pooled_floor(folds, ci, 0.95)
    z2 = 1.959963984540054 ** 2
    assert floor.low == pytest.approx(60 / (60 + z2), abs=1e-12) and floor.high == 1.0 and floor.estimate == 1.0
    assert floor.n == 60 and "Wilson" in floor.method
    varied = _interval([0.9, 1.0, 0.95], 0.95, "accuracy")
    assert _pooled_floor(folds, varied, 0.95) is None                      # an interval with width is kept
    assert _pooled_floor([SimpleNamespace(confusion=None)] * 3, ci, 0.95) is None


def test_folds_left_over_from_the_last_round_of_workers_are_split_off():
    from workbench.stages.nested_estimate import _split_for_workers

    jobs = list("abcde")
    assert _split_for_workers(jobs, 2) == (list("abcd"), ["e"])       # 5 on 2: the fifth would run alone
    assert _split_for_workers(jobs[:4], 2) == (list("abcd"), [])      # whole rounds: nothing left over
    assert _split_for_workers(jobs[:3], 2) == (list("ab"), ["c"])
    assert _split_for_workers(jobs[:2], 2) == (list("ab"), [])
    assert _split_for_workers(jobs[:1], 2) == (["a"], [])             # fewer folds than workers: all pooled
    assert _split_for_workers(jobs, 1) == (jobs, [])
    assert _split_for_workers(list("abcdefg"), 3) == (list("abcdef"), ["g"])


@pytest.mark.slow
def test_a_leftover_fold_run_on_the_pool_gives_the_same_result_as_in_a_worker(tmp_path):
    # 3 outer folds on 2 workers: the third runs in this process with its fits on the pool; with
    # one worker every fold runs serially. Fits are seeded by fold and model: the same numbers.
    ds = make_toy_dataset(n_per_class=40, n_runs=6)
    serial = run_study(_config(SMALL), dataset=ds, workdir=tmp_path / "one").results["nested_estimate"]
    cfg = _config(SMALL).model_copy(update={"executor": _config(SMALL).executor.model_copy(update={"n_jobs": 2})})
    pooled = run_study(cfg, dataset=ds, workdir=tmp_path / "two").results["nested_estimate"]
    assert [f.fold for f in pooled.folds] == [f.fold for f in serial.folds]
    assert [f.metrics for f in pooled.folds] == [f.metrics for f in serial.folds]
    assert [(f.chosen, f.features) for f in pooled.folds] == [(f.chosen, f.features) for f in serial.folds]
    pd.testing.assert_frame_equal(pooled.steps, serial.steps)
