"""Feature extraction against naive references (loops over windows with numpy)."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from scipy import stats

from workbench.data.features import build_feature_table, sliding_variance, window_statistics
from workbench.data.recipe import FeatureRecipe
from workbench.errors import ConfigError


def naive_sliding_variance(x, n):
    return np.array([np.var(x[i:i + n]) for i in range(len(x) - n + 1)])


@pytest.mark.parametrize("n", [1, 2, 3, 7, 50, 101])
@pytest.mark.parametrize("length", [1, 7, 100, 1001, 70_001])
def test_sliding_variance_matches_naive(n, length):
    x = np.random.default_rng(length + n).standard_normal(length) * 3 + 1
    got = sliding_variance(x, n)
    if length < n:
        assert got.size == 0
        return
    ref = naive_sliding_variance(x, n)
    assert got.shape == ref.shape
    np.testing.assert_allclose(got, ref, rtol=1e-10, atol=1e-12)


def test_sliding_variance_stable_with_large_offset_and_trend():
    # Offset 1e6 against unit spread, plus a steep trend over a long record: the naive
    # E[x^2] - E[x]^2 over global cumulative sums gives garbage here.
    rng = np.random.default_rng(0)
    t = np.arange(200_000, dtype=float)
    x = 1e6 + 10.0 * t + rng.standard_normal(t.size)
    n = 40
    got = sliding_variance(x, n)
    idx = np.r_[0:50, 99_000:99_050, len(got) - 50:len(got)]
    ref = np.array([np.var(x[i:i + n]) for i in idx])
    np.testing.assert_allclose(got[idx], ref, rtol=1e-6)
    c1 = np.cumsum(np.r_[0, x])
    c2 = np.cumsum(np.r_[0, x * x])
    naive = (c2[n:] - c2[:-n]) / n - ((c1[n:] - c1[:-n]) / n) ** 2
    assert np.max(np.abs(naive[idx] - ref) / ref) > 1e-3  # the test would catch the naive method


def test_sliding_variance_constant_is_zero_and_bad_n():
    assert np.all(sliding_variance(np.full(100, 9.81), 10) == 0.0)
    with pytest.raises(ConfigError):
        sliding_variance(np.ones(5), 0)


def test_window_statistics_match_naive():
    rng = np.random.default_rng(1)
    fs, n = 100.0, 32
    tt = np.arange(500) / fs
    x = np.sin(2 * np.pi * 5 * tt) + 0.3 * rng.standard_normal(tt.size)
    got = window_statistics(x, n, fs=fs, band=(2.0, 15.0))
    w = np.lib.stride_tricks.sliding_window_view(x, n)
    np.testing.assert_allclose(got["mean"], w.mean(1))
    np.testing.assert_allclose(got["std"], w.std(1), rtol=1e-9)
    np.testing.assert_allclose(got["min"], w.min(1))
    np.testing.assert_allclose(got["max"], w.max(1))
    np.testing.assert_allclose(got["rms"], np.sqrt((w ** 2).mean(1)))
    np.testing.assert_allclose(got["skew"], stats.skew(w, axis=1), rtol=1e-8, atol=1e-10)
    np.testing.assert_allclose(got["kurtosis"], stats.kurtosis(w, axis=1), rtol=1e-8, atol=1e-10)
    # Parseval: a full band carries the whole window variance.
    full = window_statistics(x, n, ("band_energy",), fs=fs, band=(0.0, 51.0))["band_energy"]
    np.testing.assert_allclose(full, w.var(1), rtol=1e-9)
    # A 5 Hz sine sits in the 2-15 Hz band: most of the variance is there.
    assert np.median(got["band_energy"] / w.var(1)) > 0.7


def _raw(run, n, rng):
    return pd.DataFrame({
        "run": run, "t": np.arange(n) / 100.0, "torque": rng.normal(0, 5, n),
        "accel_x": rng.standard_normal(n), "gyro_y": rng.standard_normal(n),
        "accel_z": 9.81 + rng.standard_normal(n), "slip": np.linspace(0, 99, n),
    })


def test_feature_table_per_run_windows_and_dropped_head():
    rng = np.random.default_rng(2)
    runs = [_raw(0, 40, rng), _raw(1, 25, rng), _raw(2, 5, rng)]
    cfg = FeatureRecipe(variance_window=10)
    ft = build_feature_table(runs, cfg)
    # 40 - 9 + 25 - 9 rows; run 2 is shorter than a window and contributes none.
    assert len(ft) == 31 + 16
    assert list(ft.columns) == ["run", "t", "torque_abs", "accel_x_var", "gyro_y_var", "accel_z_var", "slip", "label"]
    r1 = ft[ft.run == 1]
    assert r1["t"].iloc[0] == pytest.approx(0.09)  # first row: the first full window of run 1
    # No window crosses a run boundary: run 1's first value uses run 1's first 10 samples only.
    assert r1["accel_x_var"].iloc[0] == pytest.approx(np.var(runs[1]["accel_x"].iloc[:10]))
    np.testing.assert_allclose(ft["torque_abs"][ft.run == 0], np.abs(runs[0]["torque"].iloc[9:]))
    assert list(ft["label"].cat.categories) == ["low", "moderate", "high"]
    # Same result from one concatenated frame.
    ft2 = build_feature_table(pd.concat(runs, ignore_index=True), cfg)
    pd.testing.assert_frame_equal(ft, ft2)


def test_feature_table_window_stats_columns():
    raw = _raw(0, 30, np.random.default_rng(3))
    ft = build_feature_table([raw], FeatureRecipe(variance_window=8), stats_signals=("accel_z",), stats=("mean", "rms"))
    assert {"accel_z_mean", "accel_z_rms"} <= set(ft.columns)
    assert ft["accel_z_mean"].iloc[0] == pytest.approx(raw["accel_z"].iloc[:8].mean())
    assert ft["accel_z_rms"].iloc[-1] == pytest.approx(np.sqrt((raw["accel_z"].iloc[-8:] ** 2).mean()))
