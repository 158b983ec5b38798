"""Rover simulator (paper 002 ground tests): rates, slip physics, determinism, geometry agreement."""

from __future__ import annotations

import numpy as np
import pytest

from workbench.errors import ConfigError
from workbench.geometry.arc_path import slip_corrected_path
from workbench.sim.rover import POSE_RATE, simulate_drives


@pytest.fixture(scope="module")
def drives():
    return simulate_drives(4, seed=1)


def test_stream_rates_and_columns(drives):
    d = drives[0]
    assert np.allclose(np.diff(d.pose["t"]), 1 / POSE_RATE)
    assert np.allclose(np.diff(d.motors["t"]), 1.0)
    assert {"pitch", "roll", "x", "y", "slip_x", "slip_y"} <= set(d.pose.columns)
    assert [c for c in d.motors.columns if c.startswith("current_")] == [f"current_{i}" for i in range(1, 7)]


def test_deterministic_by_seed():
    a = simulate_drives(2, seed=5)
    b = simulate_drives(2, seed=5)
    c = simulate_drives(2, seed=6)
    assert a[1].pose.equals(b[1].pose) and a[1].motors.equals(b[1].motors)
    assert not a[1].pose.equals(c[1].pose)


def test_slip_rises_with_uphill_pitch_and_current_follows():
    d = simulate_drives(12, seed=0)
    pitch = np.concatenate([x.true_slip["slip_x"].to_numpy() * 0 + x.pose["pitch"].to_numpy() for x in d])
    slip = np.concatenate([x.true_slip["slip_x"].to_numpy() for x in d])
    assert np.corrcoef(pitch, slip)[0, 1] > 0.8  # climbing needs traction: more slip
    cur = np.array([x.motors.filter(like="current_").to_numpy().mean() for x in d])
    mean_slip = np.array([x.true_slip["slip_x"].mean() for x in d])
    assert np.corrcoef(cur, mean_slip)[0, 1] > 0.8


def test_measured_slip_labels_track_the_true_slip(drives):
    for d in drives:
        err = d.pose["slip_x"].to_numpy()[30:-30] - d.true_slip["slip_x"].to_numpy()[30:-30]
        assert np.median(np.abs(err)) < 3.0  # percentage points


def test_drive_end_point_matches_the_path_geometry():
    """The simulator's integration and workbench.geometry agree (same frame and slip convention)."""
    d = simulate_drives(1, seed=3, plans=[(0.05, 2.0, 0.4)])[0]
    sx = d.true_slip["slip_x"].to_numpy()[:-1] / 100
    sy = d.true_slip["slip_y"].to_numpy()[:-1] / 100
    dist = 0.05 * (len(sx)) / POSE_RATE
    path = slip_corrected_path(0.05, dist, 0.4, sx, sy)
    # the simulator uses explicit Euler steps at 20 Hz; the geometry integrates each step's arc exactly
    assert path[-1] == pytest.approx([d.true_slip["x"].iloc[-1], d.true_slip["y"].iloc[-1]], abs=2e-3)


def test_unknown_option_names_the_closest():
    with pytest.raises(ConfigError, match="did you mean 'v_command'"):
        simulate_drives(1, seed=0, v_comand=0.1)
