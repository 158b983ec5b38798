"""The wrapper_selection stage: exhaustive search equals direct cross_validate calls; SFFS finds the signal."""

from __future__ import annotations

import time

import numpy as np
import pandas as pd
import pytest

from tests.conftest import make_toy_context
from workbench.data.dataset import Dataset
from workbench.engine.fingerprint import hash_frame
from workbench.evaluation import cross_validate
from workbench.stages.filter_selection import STAGE as FILTER
from workbench.stages.wrapper_selection import STAGE, WrapperSelectionParams, sffs
from workbench.stats import corrected_ttest


def _paper_like(n: int, seed: int = 0, noise: float = 2.0) -> Dataset:
    """Four paper-001-like features: torque carries most of the signal, IMU variances some."""
    rng = np.random.default_rng(seed)
    slip = np.clip(rng.gamma(1.5, 15, n), 0, 100)
    cls = np.where(slip < 20, "low", np.where(slip < 50, "moderate", "high")).astype(object)
    frame = pd.DataFrame({
        "motor_torque": np.abs(20 + 0.3 * slip + rng.normal(0, noise, n)),
        "imu_acc_x": rng.exponential(0.1 + 0.01 * slip),
        "imu_pitch_rate": rng.exponential(0.05 + 0.004 * slip),
        "imu_acc_z": rng.exponential(0.2 + 0.005 * slip),
        "slip_class": cls, "slip": slip,
    })
    return Dataset(frame=frame, features=("motor_torque", "imu_acc_x", "imu_pitch_rate", "imu_acc_z"),
                   target="slip_class", task="classification", fingerprint=hash_frame(frame), source="test",
                   classes=("low", "moderate", "high"), continuous="slip", class_edges=(20.0, 50.0))


def test_exhaustive_equals_direct_cross_validate(tmp_path):
    ctx = make_toy_context(workdir=tmp_path)
    res = STAGE(ctx, WrapperSelectionParams(use_filter=False))
    assert res.search == "exhaustive" and len(res.subsets) == 2**3 - 1 == len(res.table)
    assert res.n_fits == 7 * len(ctx.splits.folds)
    assert set(res.subsets) == {("f1",), ("f2",), ("noise",), ("f1", "f2"), ("f1", "noise"), ("f2", "noise"),
                                ("f1", "f2", "noise")}
    for row, subset in enumerate(res.subsets):
        direct = cross_validate("j48", ctx.dataset, ctx.splits, seed=ctx.seed, features=subset)
        for m, v in direct.metrics.items():
            np.testing.assert_array_equal(res.scores[subset].metrics[m], v)
            np.testing.assert_array_equal(res.fold_metrics[m][row], v)
        assert res.table.loc[row, "accuracy_mean"] == pytest.approx(direct.mean("accuracy"))
        assert res.table.loc[row, "accuracy_std"] == pytest.approx(direct.std("accuracy"))
        assert res.table.loc[row, "kappa_mean"] == pytest.approx(direct.mean("kappa"))
    np.testing.assert_array_equal(res.scores[res.best].oof,
                                  cross_validate("j48", ctx.dataset, ctx.splits, seed=ctx.seed, features=res.best).oof)
    # best first, sorted by mean accuracy
    assert res.subsets[0] == res.best
    assert res.table["accuracy_mean"].is_monotonic_decreasing


def test_recommended_is_smallest_not_significantly_worse(tmp_path):
    ctx = make_toy_context(workdir=tmp_path, n_splits=3, n_repeats=3)
    res = STAGE(ctx, WrapperSelectionParams(use_filter=False))
    best = res.scores[res.best].metrics["accuracy"]
    ok = []
    for s in res.subsets:
        t = corrected_ttest(best, res.scores[s].metrics["accuracy"], test_train_ratio=ctx.splits.test_train_ratio)
        if not (t.p_value < 0.05 and t.mean_diff > 0) or s == res.best:
            ok.append(s)
    smallest = min(len(s) for s in ok)
    expect = max((s for s in ok if len(s) == smallest), key=lambda s: res.scores[s].mean("accuracy"))
    assert res.recommended == expect
    assert res.table.loc[res.table["is_recommended"], "subset"].tolist() == [" + ".join(expect)]
    assert res.table["is_best"].sum() == 1 and res.table.loc[0, "is_best"]
    assert res.table.loc[res.table["single_feature"], "size"].eq(1).all()


def test_paper_four_features_torque_comparison_and_parallel(tmp_path):
    ds = _paper_like(300)
    ctx = make_toy_context(ds, workdir=tmp_path, n_jobs=2)
    res = STAGE(ctx, WrapperSelectionParams(use_filter=False))
    assert len(res.subsets) == 15
    flagged = res.table.loc[res.table["torque_only"], "subset"].tolist()
    assert flagged == ["motor_torque"]
    assert res.table.loc[res.table["all_features"], "size"].tolist() == [4]
    cmp = res.torque_comparison
    assert cmp.torque == ("motor_torque",) and cmp.all_features == ds.features
    assert cmp.test.mean_diff == pytest.approx(cmp.all_mean - cmp.torque_mean)
    # parallel batched fits give the same numbers as serial direct calls
    direct = cross_validate("j48", ds, ctx.splits, seed=ctx.seed, features=("motor_torque", "imu_acc_z"))
    np.testing.assert_array_equal(res.scores[("motor_torque", "imu_acc_z")].metrics["kappa"], direct.metrics["kappa"])


def test_filter_upstream_drops_irrelevant(tmp_path):
    ctx = make_toy_context(workdir=tmp_path)
    flt = FILTER(ctx)
    assert flt.irrelevant == ("noise",)
    res = STAGE(ctx, WrapperSelectionParams(), filter_selection=flt)
    assert res.candidates == ("f1", "f2") and res.dropped_by_filter == ("noise",) and len(res.subsets) == 3
    assert any("noise" in n for n in res.notes)
    res = STAGE(ctx, WrapperSelectionParams(use_filter=False), filter_selection=flt)
    assert len(res.subsets) == 7


def test_sffs_floating_step_removes_a_feature():
    # J(a)=1 leads; {a, b, c} gets a bonus but {b, c} alone beats {a, b}: the floating step must drop a.
    w = {"a": 1.0, "b": 0.6, "c": 0.6, "d": 0.1}

    def score(s):
        return sum(w[f] for f in s) + (1.0 if {"b", "c"} <= set(s) else 0.0)

    seen = []
    trace = sffs(lambda subsets: seen.extend(subsets), ("a", "b", "c", "d"), score, max_size=4)
    actions = [(t["action"], t["feature"], t["subset"]) for t in trace]
    assert actions[:3] == [("add", "a", ("a",)), ("add", "b", ("a", "b")), ("add", "c", ("a", "b", "c"))]
    assert ("remove", "a", ("b", "c")) in actions
    assert trace[-1]["size"] == 4


def test_sffs_finds_the_two_signal_features_among_twelve(tmp_path):
    rng = np.random.default_rng(7)
    n = 360
    cols = {f"x{i:02d}": rng.normal(size=n) for i in range(12)}
    s = cols["x03"] + cols["x08"]
    y = np.where(s < -0.6, "low", np.where(s < 0.6, "moderate", "high")).astype(object)
    frame = pd.DataFrame({**cols, "y": y})
    ds = Dataset(frame=frame, features=tuple(cols), target="y", task="classification",
                 fingerprint=hash_frame(frame), source="test", classes=("low", "moderate", "high"))
    ctx = make_toy_context(ds, workdir=tmp_path, n_splits=3, n_repeats=1)
    res = STAGE(ctx, WrapperSelectionParams(use_filter=False, max_exhaustive=10, sffs_max_features=5))
    assert res.search == "sffs" and len(res.trace) >= 5
    assert res.recommended == ("x03", "x08")
    assert {"x03", "x08"} <= set(res.best)
    assert res.trace["action"].iloc[0] == "add" and res.trace["feature"].iloc[0] in ("x03", "x08")


def test_regression_study_uses_mae(tmp_path):
    rng = np.random.default_rng(2)
    frame = pd.DataFrame({"a": rng.normal(size=150), "b": rng.normal(size=150)})
    frame["slip"] = 5 * frame["a"] + rng.normal(size=150)
    ds = Dataset(frame=frame, features=("a", "b"), target="slip", task="regression", fingerprint=hash_frame(frame),
                 source="test")
    ctx = make_toy_context(ds, stratify=False, workdir=tmp_path)
    from workbench.errors import ConfigError

    with pytest.raises(ConfigError, match="classifier"):
        STAGE(ctx)
    res = STAGE(ctx, WrapperSelectionParams(model="tree_regressor"))
    assert res.metric == "mae" and not res.higher_is_better
    assert res.table["mae_mean"].is_monotonic_increasing and "a" in res.best


@pytest.mark.slow
def test_speed_13k_rows_10x10(tmp_path):
    ds = _paper_like(13_000)
    ctx = make_toy_context(ds, workdir=tmp_path, n_splits=10, n_repeats=10, n_jobs=2)
    t0 = time.perf_counter()
    res = STAGE(ctx, WrapperSelectionParams(use_filter=False))
    assert len(res.subsets) == 15 and res.n_fits == 1500
    assert time.perf_counter() - t0 < 120  # ~40 s on 2 idle cores; generous for loaded CI machines


def test_naive_bayes_closed_form_equals_direct_cross_validate(tmp_path):
    """The NB wrapper scores subsets without fitting (selection.naive_bayes_subsets): same FoldScores as fits."""
    rng = np.random.default_rng(11)
    n = 300
    cols = {f"x{i:02d}": rng.normal(size=n) * (10.0 ** rng.integers(-2, 3)) for i in range(12)}
    s = cols["x02"] / np.std(cols["x02"]) + cols["x09"] / np.std(cols["x09"])
    y = np.where(s < -0.6, "low", np.where(s < 0.6, "moderate", "high")).astype(object)
    frame = pd.DataFrame({**cols, "y": y})
    ds = Dataset(frame=frame, features=tuple(cols), target="y", task="classification",
                 fingerprint=hash_frame(frame), source="test", classes=("low", "moderate", "high"))
    ctx = make_toy_context(ds, workdir=tmp_path, n_splits=3, n_repeats=2)
    res = STAGE(ctx, WrapperSelectionParams(model="naive_bayes", use_filter=False, sffs_max_features=4))
    assert res.search == "sffs" and len(res.subsets) > 30
    for subset in res.subsets[:: max(1, len(res.subsets) // 15)] + (res.best,):
        direct = cross_validate("naive_bayes", ctx.dataset, ctx.splits, seed=ctx.seed, features=subset)
        for m, v in direct.metrics.items():
            np.testing.assert_array_equal(res.scores[subset].metrics[m], v)
    np.testing.assert_array_equal(
        res.scores[res.best].oof, cross_validate("naive_bayes", ctx.dataset, ctx.splits, seed=ctx.seed,
                                                 features=res.best).oof)
