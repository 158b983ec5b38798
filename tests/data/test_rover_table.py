"""Paper 002 table: 1 Hz channels interpolated onto the 20 Hz grid; fluctuating stretches dropped."""

from __future__ import annotations

import numpy as np
import pytest

from workbench.data.fluctuation import steady_mask
from workbench.data.rover_table import ROVER_FEATURES, ROVER_TARGETS, build_rover_table
from workbench.sim.rover import simulate_drives


def test_steady_mask_by_hand():
    low_t = np.array([0.0, 1.0, 2.0, 3.0])
    low_v = np.array([1.0, 1.05, 2.0, 2.02])  # the 1 -> 2 s step jumps by ~47 %
    grid = np.arange(0, 3.01, 0.25)
    keep = steady_mask(grid, low_t, low_v, max_relative_change=0.15)
    assert keep.tolist() == [True] * 4 + [False] * 5 + [True] * 4
    assert steady_mask(grid, low_t, low_v, max_relative_change=0.6).all()


def test_table_columns_interpolation_and_drop_count():
    drives = simulate_drives(3, seed=2)
    table, dropped = build_rover_table(drives, max_relative_change=0.15)
    assert list(table.columns) == ["run", "t", *ROVER_FEATURES, *ROVER_TARGETS]
    assert np.isfinite(table[list(ROVER_FEATURES)].to_numpy()).all()
    full, none_dropped = build_rover_table(drives, max_relative_change=1e9)
    assert none_dropped == 0 and len(full) == len(table) + dropped
    d = drives[0]
    t1 = d.motors["t"].to_numpy()
    cur = d.motors.filter(like="current_").mean(axis=1).to_numpy()
    run0 = full[full.run == 0]
    # at a 1 Hz sample time the interpolated value is the sample; half-way it is the midpoint
    at = run0.set_index(np.round(run0.t, 6))
    assert at.loc[round(t1[3], 6), "current_mean"] == pytest.approx(cur[3])
    assert at.loc[round(t1[3] + 0.5, 6), "current_mean"] == pytest.approx((cur[3] + cur[4]) / 2)


def test_no_row_outside_the_low_rate_span():
    table, _ = build_rover_table(simulate_drives(2, seed=4))
    assert table.groupby("run")["t"].min().min() >= 0.95 - 1e-9  # first 1 Hz sample: mean of the first second
