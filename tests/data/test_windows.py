"""Windowing (counts, per-class stride, block boundaries), window features, block and run splits."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from workbench.config import SplitConfig
from workbench.data.features import window_statistics
from workbench.data.runs import AlignedRun
from workbench.data.splits import make_splits
from workbench.data.window_features import feature_names, window_feature_table
from workbench.data.windows import RunExtent, make_windows
from workbench.errors import ConfigError


def _extents():
    # 100 Hz; class A: 2 runs of 12.3 s and 7 s -> 2 + 1 = 3 blocks of 5 s; class B: 1 run of 31 s -> 6 blocks.
    return [RunExtent("A/0", "A", 1230, 100.0), RunExtent("A/1", "A", 700, 100.0), RunExtent("B/0", "B", 3100, 100.0)]


def test_block_windows_counts_and_boundaries():
    wt = make_windows(_extents(), length_s=1.7, stride_s=0.1, block_s=5.0)
    assert (wt.length, wt.stride, wt.block) == (170, 10, 500)
    assert wt.blocks_per_class == {"A": 3, "B": 6}
    # (500 - 170) // 10 + 1 = 34 windows per block, every fitting window
    assert wt.windows_per_block == {"A": 34, "B": 34}
    assert wt.counts() == {"A": 3 * 34, "B": 6 * 34}
    f = wt.frame
    assert (f["start"] >= f["block_start"]).all()
    assert (f["start"] + wt.length <= f["block_start"] + wt.block).all()  # never crosses its block's end
    # blocks are unique per run x block, numbered in run order, and never straddle runs
    assert f.groupby("block")["run"].nunique().max() == 1
    assert f["block"].is_monotonic_increasing
    assert f.groupby("run")["block"].nunique().to_dict() == {"A/0": 2, "A/1": 1, "B/0": 6}
    # the tail (230 samples of A/0, 100 of B/0) is dropped
    assert f.loc[f["run"] == "A/0", "start"].max() + 170 <= 1000


def test_per_class_stride_follows_the_authors_formula():
    wt = make_windows(_extents(), length_s=1.7, stride_s=0.1, block_s=5.0, per_class_stride=True)
    n_base = (500 - 170) // 10  # 33 for the class with the fewest blocks (A, 3 blocks)
    n_b = int(n_base * 3 / 6)  # 16
    assert wt.windows_per_block == {"A": n_base, "B": n_b}
    assert wt.class_strides == {"A": 10, "B": (500 - 170) // n_b}
    assert wt.counts() == {"A": 3 * 33, "B": 6 * 16}
    f = wt.frame
    b = f[f["label"] == "B"]
    assert set(np.diff(b.groupby("block")["start"].apply(np.asarray).iloc[0])) == {20}
    assert (f["start"] + 170 <= f["block_start"] + 500).all()


def test_windows_without_blocks_and_balanced_stride():
    wt = make_windows(_extents(), length_s=1.0, stride_s=0.5, per_class_stride=False)
    # whole runs: (1230-100)//50+1 + (700-100)//50+1 = 23 + 13 ; B: (3100-100)//50+1 = 61
    assert wt.counts() == {"A": 36, "B": 61}
    assert wt.block is None and wt.frame.groupby("run")["block"].nunique().max() == 1
    bal = make_windows(_extents(), length_s=1.0, stride_s=0.5, per_class_stride=True)
    assert bal.class_strides["A"] == 50 and bal.class_strides["B"] == round(50 * 61 / 36)
    assert abs(bal.counts()["B"] - 36) <= 2


def test_window_config_errors():
    with pytest.raises(ConfigError, match="longer than a block"):
        make_windows(_extents(), length_s=6.0, stride_s=0.1, block_s=5.0)
    with pytest.raises(ConfigError, match="different grid rates"):
        make_windows([RunExtent("a", "A", 100, 100.0), RunExtent("b", "A", 100, 50.0)], length_s=0.5, stride_s=0.1)


def _aligned(key, label, n, rate, rng):
    t = np.arange(n) / rate
    data = pd.DataFrame({
        "x": np.sin(2 * np.pi * 12.0 * t) + 0.1 * rng.normal(size=n),
        "y": rng.gamma(2.0, size=n),
        "held": np.repeat(rng.normal(size=n // 10 + 1), 10)[:n],
    })
    return AlignedRun(key, label, key.split("/")[1], t, data, {"s": rate}, {"x": "s", "y": "s", "held": "s"})


def test_window_features_agree_with_the_simulator_feature_layer():
    rng = np.random.default_rng(1)
    runs = [_aligned("A/0", "A", 1230, 100.0, rng), _aligned("B/0", "B", 1100, 100.0, rng)]
    wt = make_windows([RunExtent(r.key, r.label, r.n_samples, r.rate) for r in runs], length_s=1.7, stride_s=0.3,
                      block_s=5.0)
    stats = ("mean", "std", "skew", "kurtosis", "rms", "min", "max")
    ft = window_feature_table(runs, wt, stats)
    assert list(ft.columns) == feature_names(["x", "y", "held"], stats)
    assert len(ft) == len(wt.frame)
    for run in runs:
        rows = np.flatnonzero(wt.frame["run"] == run.key)
        starts = wt.frame["start"].to_numpy()[rows]
        for c in ("x", "y", "held"):
            ref = window_statistics(run.data[c].to_numpy(), wt.length, stats)  # every position
            for s in stats:
                np.testing.assert_allclose(ft[f"{c}_{s}"].to_numpy()[rows], ref[s][starts], rtol=1e-9, atol=1e-9)


def test_welch_band_energy_and_centroid_of_a_sinusoid():
    rate, n = 100.0, 1000
    t = np.arange(n) / rate
    data = pd.DataFrame({"x": 2.0 * np.sin(2 * np.pi * 12.5 * t), "flat": np.full(n, 3.0)})
    run = AlignedRun("A/0", "A", "0", t, data, {"s": rate}, {"x": "s", "flat": "s"})
    wt = make_windows([RunExtent("A/0", "A", n, rate)], length_s=2.56, stride_s=1.0)
    bands = ((0.0, 5.0), (5.0, 20.0), (20.0, 50.0))
    ft = window_feature_table([run], wt, ("welch_bands", "spectral_centroid"), spectral_channels=("x", "flat"),
                              bands=bands)
    # Welch's density integrates to the variance: 2^2 / 2 = 2, all of it near 12.5 Hz
    total = ft[["x_band_0_5", "x_band_5_20", "x_band_20_50"]].sum(axis=1)
    np.testing.assert_allclose(total, 2.0, rtol=0.02)
    assert (ft["x_band_5_20"] / total > 0.99).all()
    np.testing.assert_allclose(ft["x_spectral_centroid"], 12.5, atol=0.6)
    assert (ft["flat_band_5_20"] == 0).all() and (ft["flat_spectral_centroid"] == 0).all()


def _three_class_windows():
    ext = [RunExtent(f"{c}/{i}", c, 1500 + 500 * i, 100.0) for c in "ABC" for i in range(4)]
    return make_windows(ext, length_s=1.7, stride_s=0.5, block_s=5.0).frame


def test_block_kfold_keeps_blocks_whole_and_stratifies_blocks():
    f = _three_class_windows()
    y, blocks = f["label"].to_numpy(), f["block"].to_numpy()
    s = make_splits(SplitConfig(protocol="block_kfold", n_splits=3, n_repeats=2, group="block"), y, seed=21,
                    groups=blocks)
    assert len(s.folds) == 6 and s.grouped
    for r in range(2):
        tests = np.concatenate([fo.test for fo in s.folds if fo.repeat == r])
        assert np.array_equal(np.sort(tests), np.arange(len(f)))
    for fo in s.folds:
        assert np.intersect1d(blocks[fo.train], blocks[fo.test]).size == 0  # no block in both
        assert np.intersect1d(fo.train, fo.test).size == 0
    # Exactly scikit-learn's StratifiedKFold over the blocks' labels, in order of first appearance
    from sklearn.model_selection import StratifiedKFold

    first = pd.Series(np.arange(len(f))).groupby(blocks).min().sort_values()
    block_ids, block_y = first.index.to_numpy(), y[first.to_numpy()]
    for k, (_, te) in enumerate(StratifiedKFold(3, shuffle=True, random_state=21).split(block_ids, block_y)):
        assert set(np.unique(blocks[s.folds[k].test])) == set(block_ids[te])
    # The published protocol leaks runs: some run has blocks on both sides of a fold
    runs = f["run"].to_numpy()
    assert any(np.intersect1d(runs[fo.train], runs[fo.test]).size for fo in s.folds)


def test_block_kfold_rejects_a_block_with_two_labels():
    y = np.array(["a", "a", "b", "b", "a", "b"] * 3)
    groups = np.array([0, 0, 0, 1, 2, 3] * 3)
    with pytest.raises(ConfigError, match="more than one class"):
        make_splits(SplitConfig(protocol="block_kfold", n_splits=2, n_repeats=1, group="block"), y, seed=0,
                    groups=groups)


def test_grouped_folds_by_run_never_mix_a_run():
    f = _three_class_windows()
    y, runs = f["label"].to_numpy(), f["run"].to_numpy()
    s = make_splits(SplitConfig(protocol="group_kfold", n_splits=4, n_repeats=1, group="run"), y, seed=21, groups=runs)
    for fo in s.folds:
        assert np.intersect1d(runs[fo.train], runs[fo.test]).size == 0
    assert np.array_equal(np.sort(np.concatenate([fo.test for fo in s.folds])), np.arange(len(f)))


def test_config_feature_names_match_the_window_feature_layer():
    import typing

    from workbench.config import WindowFeature
    from workbench.data.window_features import ALL_FEATURES

    assert set(typing.get_args(WindowFeature)) == set(ALL_FEATURES)
