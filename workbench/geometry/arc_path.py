"""Planned constant-curvature paths and their slip-corrected versions (paper 002, sec. 4.2).

Frame (paper 002, Fig. 13): each drive starts at (0, 0); +X points north, +Y east. The heading
``theta`` is measured from +X towards +Y, so the forward unit vector is ``f = (cos θ, sin θ)``
and the body's right-hand unit vector is ``r = (-sin θ, cos θ)``. A positive curvature is a
right turn: ``dθ/ds = κ`` with ``s`` the *commanded* (planned) distance.

Slip in the body frame (paper 002 eqs. 2-3): ``slip_x = (v_c - v_x) / v_c`` and
``slip_y = v_y / v_c``, so over a commanded step ``ds`` the body moves ``(1 - slip_x) ds`` forward
and ``slip_y ds`` sideways (to the right for a positive ``slip_y`` — the paper does not state the
sign of its lateral axis; this choice is documented and used consistently).

Modelling assumption: in blind-drive mode the heading follows the plan as a function of the
commanded distance (steering and yaw come from odometry and the IMU), while the position
integrates the slipping body velocity. Over a sub-arc of constant slip the displacement is then
integrated exactly (no Euler error): ``∫ f ds`` over an arc is its chord vector.
"""

from __future__ import annotations

import numpy as np


def _arc_integrals(theta0: np.ndarray, kappa: float, ds: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """∫_0^ds (cos θ, sin θ) dσ with θ = θ0 + κσ, exactly (straight-line limit for κ→0)."""
    theta0 = np.asarray(theta0, float)
    ds = np.asarray(ds, float)
    if abs(kappa) < 1e-12:
        return ds * np.cos(theta0), ds * np.sin(theta0)
    t1 = theta0 + kappa * ds
    return (np.sin(t1) - np.sin(theta0)) / kappa, (np.cos(theta0) - np.cos(t1)) / kappa


def chord_length(curvature: float, distance: float) -> float:
    """Straight-line distance from start to end of an arc: ``2 / |κ| · sin(|κ| d / 2)`` (``d`` if κ = 0)."""
    k = abs(curvature)
    return distance if k < 1e-12 else 2.0 / k * np.sin(k * distance / 2.0)


def initial_heading(curvature: float, distance: float, end_x: float, end_y: float) -> float:
    """Heading at the start that makes the arc end at ``(end_x, end_y)``.

    The chord of a circular arc points along the heading at its midpoint, ``θ0 + κ d / 2``,
    so ``θ0 = atan2(Y_end, X_end) - κ d / 2``.
    """
    return float(np.arctan2(end_y, end_x) - curvature * distance / 2.0)


def planned_path(curvature: float, distance: float, heading0: float, n_points: int = 200) -> np.ndarray:
    """Points ``(n_points, 2)`` along the planned arc, from (0, 0) to its end."""
    s = np.linspace(0.0, distance, n_points)
    x, y = _arc_integrals(np.full_like(s, heading0), curvature, s)
    return np.column_stack([x, y])


def slip_corrected_path(
    curvature: float, distance: float, heading0: float, slip_x: np.ndarray, slip_y: np.ndarray
) -> np.ndarray:
    """Path followed when the body slips by ``slip_x[i], slip_y[i]`` on the i-th of n equal steps.

    Returns the ``(n + 1, 2)`` points, starting at (0, 0). Each step's slip is constant over its
    sub-arc of commanded length ``distance / n``; the forward part integrates ``f`` and the lateral
    part ``r = f`` rotated by +90°, both exactly.
    """
    sx = np.asarray(slip_x, float).ravel()
    sy = np.asarray(slip_y, float).ravel()
    if sx.shape != sy.shape or sx.size == 0:
        raise ValueError(f"slip_x and slip_y must be non-empty and of equal length, got {sx.size} and {sy.size}")
    n = sx.size
    ds = distance / n
    theta_start = heading0 + curvature * ds * np.arange(n)
    fx, fy = _arc_integrals(theta_start, curvature, np.full(n, ds))
    # r = (-sin θ, cos θ): its integral is the forward integral rotated by +90°: (-fy, fx).
    step_x = (1.0 - sx) * fx + sy * (-fy)
    step_y = (1.0 - sx) * fy + sy * fx
    return np.vstack([[0.0, 0.0], np.column_stack([np.cumsum(step_x), np.cumsum(step_y)])])


def infer_constant_slip(plan_x: float, plan_y: float, actual_x: float, actual_y: float) -> tuple[float, float]:
    """Constant (slip_x, slip_y) that moves the planned end point onto the actual one.

    With constant slip the end point is ``(1 - slip_x) P + slip_y J P`` where ``P`` is the planned
    end point and ``J P = (-P_Y, P_X)`` (the integral of ``r`` is ``∫ f`` rotated by +90°). ``P``
    and ``J P`` are orthogonal with equal norms, so ``1 - slip_x = A·P / |P|²`` and
    ``slip_y = A·JP / |P|²`` for the actual end point ``A``.
    """
    p = np.array([plan_x, plan_y], float)
    jp = np.array([-plan_y, plan_x], float)
    a = np.array([actual_x, actual_y], float)
    norm2 = float(p @ p)
    if norm2 == 0.0:
        raise ValueError("the planned end point is the start point; slip is undefined")
    return 1.0 - float(a @ p) / norm2, float(a @ jp) / norm2
