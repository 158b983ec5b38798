"""Path geometry on hand-checkable cases and on the five published Zhurong sols (paper 002 Table 4)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from workbench.geometry.arc_path import (
    chord_length,
    infer_constant_slip,
    initial_heading,
    planned_path,
    slip_corrected_path,
)

TABLE4 = Path(__file__).resolve().parents[2] / "data" / "zhurong" / "table4_planning.csv"


def test_straight_line_north_and_east():
    p = planned_path(0.0, 10.0, 0.0, 11)
    assert np.allclose(p[:, 0], np.arange(11)) and np.allclose(p[:, 1], 0)
    p = planned_path(0.0, 5.0, np.pi / 2, 3)
    assert np.allclose(p[-1], [0, 5])
    assert chord_length(0.0, 7.0) == 7.0


def test_full_circle_returns_to_start_and_turns_right():
    kappa = 0.5  # radius 2 m
    p = planned_path(kappa, 2 * np.pi / kappa, 0.0, 401)
    assert np.allclose(p[-1], [0, 0], atol=1e-12)
    # heading north, a right turn bends towards +Y (east): the centre is at (0, +2)
    assert np.allclose(np.hypot(p[:, 0], p[:, 1] - 2.0), 2.0)
    assert p[50, 1] > 0
    # a quarter circle: from (0,0) heading north to (2, 2) heading east
    q = planned_path(kappa, np.pi / kappa / 2, 0.0, 3)
    assert np.allclose(q[-1], [2.0, 2.0])


def test_chord_equals_distance_to_planned_point_on_all_five_sols():
    t = pd.read_csv(TABLE4)
    for row in t.itertuples():
        chord = chord_length(row.curvature_per_m, row.distance_m)
        assert chord == pytest.approx(np.hypot(row.x_plan_m, row.y_plan_m), abs=1e-3), row.sol
        theta0 = initial_heading(row.curvature_per_m, row.distance_m, row.x_plan_m, row.y_plan_m)
        end = planned_path(row.curvature_per_m, row.distance_m, theta0, 50)[-1]
        assert end == pytest.approx([row.x_plan_m, row.y_plan_m], abs=1e-3), row.sol


def test_zero_slip_path_is_the_plan_and_constant_slip_is_recovered():
    kappa, d, th = -0.05, 9.0, 0.3
    plan = planned_path(kappa, d, th, 101)
    zero = slip_corrected_path(kappa, d, th, np.zeros(100), np.zeros(100))
    assert np.allclose(zero, plan, atol=1e-12)
    end = slip_corrected_path(kappa, d, th, np.full(100, 0.12), np.full(100, -0.04))[-1]
    sx, sy = infer_constant_slip(plan[-1, 0], plan[-1, 1], end[0], end[1])
    assert sx == pytest.approx(0.12, abs=1e-12) and sy == pytest.approx(-0.04, abs=1e-12)


def test_pure_longitudinal_slip_shortens_along_the_plan():
    end = slip_corrected_path(0.0, 10.0, 0.0, np.full(10, 0.25), np.zeros(10))[-1]
    assert np.allclose(end, [7.5, 0.0])
    right = slip_corrected_path(0.0, 10.0, 0.0, np.zeros(10), np.full(10, 0.1))[-1]
    assert np.allclose(right, [10.0, 1.0])  # heading north, positive slip_y moves east (right)


def test_inferred_slip_of_sol_27_by_hand():
    # P = (-4.9805, -6.7917), A = (-4.9408, -7.1753): 1 - sx = A.P/|P|^2, sy = A.JP/|P|^2
    p2 = 4.9805**2 + 6.7917**2
    ap = 4.9408 * 4.9805 + 7.1753 * 6.7917
    ajp = -4.9408 * 6.7917 + 7.1753 * 4.9805  # JP = (6.7917, -4.9805)
    sx, sy = infer_constant_slip(-4.9805, -6.7917, -4.9408, -7.1753)
    assert sx == pytest.approx(1 - ap / p2, abs=1e-12)
    assert sy == pytest.approx(ajp / p2, abs=1e-12)
    assert sy > 0  # the rover deviated to the right, as the paper says
