"""A six-wheel rover driving planned arcs over sloped terrain (paper 002's ground tests, simulated).

What is physical and what is not:

- **Longitudinal slip** comes from the terramechanics core (Wong-Reece / Bekker, the same
  :class:`~workbench.sim.terramechanics.ForceTable` as the single-wheel testbed) on the JLU Mars-2
  soil of paper 002 Table 1: the body slip is the common wheel slip at which the six wheels'
  drawbar pulls carry the grade resistance ``m g sin(pitch)`` plus a small turning resistance.
  Wheel loads follow the slope (Mars gravity, as the low-gravity device in the ground tests
  reproduces it) with front/rear load transfer.
- **Lateral slip** is phenomenological: a side slope makes the rover creep downhill in proportion
  to ``tan(roll)`` (scaled by the longitudinal slip, as shear capacity is shared), and turning
  adds a small skid term. Rover-level lateral dynamics are not needed for the study's purpose
  (learning slip_y from pitch/roll/current/speed), so they are kept this simple, and said so.
- **Motor current** per wheel is its terramechanics torque over the motor's torque constant
  (through the gearbox) plus a no-load current and noise. **Wheel angular velocity** is the
  commanded one (inner/outer side differ in a turn) with a speed droop under load — the
  "non-ideal motor behaviour" paper 002 cites for why speed carries slip information.
- **Sensors** (paper 002 Table 2): pose (position, pitch, roll) at 20 Hz; per-wheel motor current
  and angular velocity at 1 Hz (averages over the preceding second). Slip labels are computed the
  way the tests did, from the measured 20 Hz positions (smoothed derivative) with eqs. 2-3.

Heading follows the plan in commanded distance (see :mod:`workbench.geometry.arc_path`), the
position integrates the slipping body velocity, so the simulated drive and the path-validation
geometry agree by construction.
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields

import numpy as np
import pandas as pd
from scipy.signal import savgol_filter

from workbench.config_errors import did_you_mean
from workbench.errors import ConfigError
from workbench.sim.terramechanics import ForceTable, Wheel, get_soil

MARS_G = 3.721  # m/s^2
POSE_RATE = 20.0  # Hz (iGPS)
MOTOR_RATE = 1.0  # Hz


@dataclass(frozen=True)
class RoverOptions:
    """Knobs of the rover simulator (defaults: a Zhurong-like rover in the ground-test hall)."""

    mass: float = 240.0  # kg
    wheel_radius: float = 0.15  # m
    wheel_width: float = 0.20  # m
    track: float = 1.0  # m, left-right wheel distance
    wheelbase: float = 1.2  # m, front-rear wheel distance
    cg_height: float = 0.5  # m, for front/rear load transfer
    v_command: float = 0.05  # m/s
    soil: str = "jlu_mars2"
    max_grade_deg: float = 15.0  # slopes drawn up to this grade (the ramp area goes to 35 deg)
    undulation_amp: float = 0.02  # m
    undulation_wavelength: tuple[float, float] = (0.6, 2.0)  # m
    lateral_gain: float = 0.35  # slip_y per unit tan(roll)
    turn_skid: float = 0.15  # slip_y per unit (curvature * track / 2)
    turn_resistance: float = 0.04  # extra pull per unit |curvature| * track, fraction of weight
    torque_constant: float = 8.0  # N m per A at the wheel (motor k_t x gear ratio x efficiency)
    no_load_current: float = 0.3  # A
    speed_droop: float = 0.08  # fractional speed loss at the reference torque
    droop_torque: float = 20.0  # N m
    current_noise: float = 0.05  # A
    omega_noise: float = 0.002  # rad/s
    attitude_noise_deg: float = 0.05
    position_noise: float = 0.001  # m
    slip_noise: float = 0.01  # slow variation of soil strength: relative sd of the pull capacity
    slip_window_s: float = 1.0  # smoothing window of the position derivative for the slip labels


def make_rover_options(**options) -> RoverOptions:
    """Build :class:`RoverOptions`, rejecting unknown keys with the closest valid name."""

    valid = {f.name for f in fields(RoverOptions)}
    for key in options:
        if key not in valid:
            raise ConfigError(
                f"unknown rover simulator option {key!r}" + did_you_mean(key, sorted(valid)),
                location="data.rover",
            )
    return RoverOptions(**options)


@dataclass(frozen=True)
class Drive:
    """One planned drive and its simulated streams."""

    drive: int
    curvature: float
    distance: float
    heading0: float
    pose: pd.DataFrame = field(repr=False)
    """20 Hz: t, x, y, heading, pitch, roll (deg), slip_x, slip_y (%, from the measured positions)."""
    motors: pd.DataFrame = field(repr=False)
    """1 Hz: t, current_1..6 (A), omega_1..6 (rad/s)."""
    true_slip: pd.DataFrame = field(repr=False)
    """20 Hz: the simulator's own slip_x, slip_y (%) before measurement, for tests."""


class _Terrain:
    """A planar slope plus sinusoidal undulations; gradient gives pitch and roll along a heading."""

    def __init__(self, rng: np.random.Generator, opts: RoverOptions):
        grade = np.deg2rad(rng.uniform(0.0, opts.max_grade_deg))
        direction = rng.uniform(0, 2 * np.pi)
        self.g0 = np.tan(grade) * np.array([np.cos(direction), np.sin(direction)])
        n = 3
        self.k = rng.uniform(*opts.undulation_wavelength, n)
        self.k = 2 * np.pi / self.k
        self.dirs = rng.uniform(0, 2 * np.pi, n)
        self.phase = rng.uniform(0, 2 * np.pi, n)
        self.amp = opts.undulation_amp * rng.uniform(0.5, 1.0, n)

    def gradient(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        gx = np.full_like(x, self.g0[0])
        gy = np.full_like(y, self.g0[1])
        for k, d, p, a in zip(self.k, self.dirs, self.phase, self.amp, strict=True):
            u = np.cos(d) * x + np.sin(d) * y
            c = a * k * np.cos(k * u + p)
            gx = gx + c * np.cos(d)
            gy = gy + c * np.sin(d)
        return np.stack([gx, gy], axis=-1)


def _pull_curve(table: ForceTable, load: float) -> tuple[np.ndarray, np.ndarray]:
    """Drawbar pull per wheel vs slip in [0, 1] at a given vertical load (steady sinkage)."""
    s = table.slip
    z = table.sinkage_for(s, np.full_like(s, load))
    dp, _ = table.forces(s, z)
    return s, dp


def _torque(table: ForceTable, slip: np.ndarray, load: np.ndarray) -> np.ndarray:
    s = np.clip(slip, 0.0, 1.0)
    z = table.sinkage_for(s, load)
    _, t = table.forces(s, z)
    return t


def simulate_drive(
    rng: np.random.Generator, drive: int, curvature: float, distance: float, heading0: float,
    opts: RoverOptions, table: ForceTable,
) -> Drive:
    """Simulate one drive along a planned arc (see module docstring)."""
    dt = 1.0 / POSE_RATE
    n = int(np.ceil(distance / opts.v_command / dt)) + 1
    t = np.arange(n) * dt
    terrain = _Terrain(rng, opts)
    weight = opts.mass * MARS_G
    s_grid, dp_grid = _pull_curve(table, weight / 6)
    dp_peak = float(dp_grid.max())
    # the increasing branch of DP(s) for inversion
    upto = int(np.argmax(dp_grid)) + 1
    s_up, dp_up = s_grid[:upto], np.maximum.accumulate(dp_grid[:upto])
    slope0 = (dp_up[1] - dp_up[0]) / (s_up[1] - s_up[0])

    x = np.zeros(n)
    y = np.zeros(n)
    heading = heading0 + curvature * opts.v_command * t
    pitch = np.zeros(n)
    roll = np.zeros(n)
    sx = np.zeros(n)
    sy = np.zeros(n)
    capacity = np.exp(np.cumsum(rng.normal(0, opts.slip_noise, n)) * np.sqrt(dt))  # slow soil variation
    for i in range(n):
        f = np.array([np.cos(heading[i]), np.sin(heading[i])])
        r = np.array([-np.sin(heading[i]), np.cos(heading[i])])
        g = terrain.gradient(np.array([x[i]]), np.array([y[i]]))[0]
        pitch[i] = np.arctan(g @ f)  # nose up when climbing
        roll[i] = np.arctan(g @ r)  # right side up when the ground rises to the right
        need = weight * np.sin(pitch[i]) + opts.turn_resistance * weight * abs(curvature) * opts.track
        per_wheel = need / 6 / capacity[i]
        if per_wheel <= 0:
            sx[i] = per_wheel / slope0  # downhill: skid (negative slip), linear near s = 0
        elif per_wheel >= dp_peak:
            sx[i] = 0.95
        else:
            sx[i] = float(np.interp(per_wheel, dp_up, s_up))
        # side slope: the rover creeps towards the low side (-roll direction)
        sy[i] = -opts.lateral_gain * np.tan(roll[i]) * (1 + max(sx[i], 0)) + opts.turn_skid * curvature * opts.track / 2
        if i + 1 < n:
            v = opts.v_command * ((1 - sx[i]) * f + sy[i] * r)
            x[i + 1] = x[i] + v[0] * dt
            y[i + 1] = y[i] + v[1] * dt

    # wheel loads with front/rear transfer on the slope; torques and currents per wheel
    cosp = np.cos(pitch) * np.cos(roll)
    transfer = opts.cg_height / opts.wheelbase * np.tan(pitch)
    loads = np.stack([weight / 6 * cosp * (1 + k * transfer) for k in (1, 0, -1, 1, 0, -1)], axis=1)
    loads = np.clip(loads, 1.0, None)
    torque = np.stack([_torque(table, sx, loads[:, w]) for w in range(6)], axis=1)
    side = np.array([-1, -1, -1, 1, 1, 1])  # left wheels, right wheels
    omega_cmd = opts.v_command / opts.wheel_radius * (1 + side[None, :] * curvature * opts.track / 2)
    omega = omega_cmd * (1 - opts.speed_droop * torque / opts.droop_torque)
    current = torque / opts.torque_constant + opts.no_load_current

    # 1 Hz motor telemetry: mean over the preceding second, plus noise
    per = int(POSE_RATE / MOTOR_RATE)
    m = n // per
    cur_1hz = current[: m * per].reshape(m, per, 6).mean(axis=1) + rng.normal(0, opts.current_noise, (m, 6))
    om_1hz = omega[: m * per].reshape(m, per, 6).mean(axis=1) + rng.normal(0, opts.omega_noise, (m, 6))
    t_1hz = t[per - 1 : m * per : per]

    # measured pose (iGPS + IMU) and slip labels from the measured positions (eqs. 2-3)
    xm = x + rng.normal(0, opts.position_noise, n)
    ym = y + rng.normal(0, opts.position_noise, n)
    win = max(5, int(opts.slip_window_s * POSE_RATE) | 1)
    vx_w = savgol_filter(xm, win, 2, deriv=1, delta=dt)
    vy_w = savgol_filter(ym, win, 2, deriv=1, delta=dt)
    f_all = np.stack([np.cos(heading), np.sin(heading)], axis=1)
    r_all = np.stack([-np.sin(heading), np.cos(heading)], axis=1)
    vel = np.stack([vx_w, vy_w], axis=1)
    v_body_x = np.sum(vel * f_all, axis=1)
    v_body_y = np.sum(vel * r_all, axis=1)
    noise_deg = opts.attitude_noise_deg
    pose = pd.DataFrame(
        {
            "t": t,
            "x": xm,
            "y": ym,
            "heading": heading,
            "pitch": np.rad2deg(pitch) + rng.normal(0, noise_deg, n),
            "roll": np.rad2deg(roll) + rng.normal(0, noise_deg, n),
            "slip_x": 100 * (opts.v_command - v_body_x) / opts.v_command,
            "slip_y": 100 * v_body_y / opts.v_command,
        }
    )
    motors = pd.DataFrame({"t": t_1hz})
    for w in range(6):
        motors[f"current_{w + 1}"] = cur_1hz[:, w]
    for w in range(6):
        motors[f"omega_{w + 1}"] = om_1hz[:, w]
    true = pd.DataFrame({"t": t, "slip_x": 100 * sx, "slip_y": 100 * sy, "x": x, "y": y})
    return Drive(drive, curvature, distance, heading0, pose, motors, true)


def simulate_drives(
    n_drives: int = 12,
    seed: int = 0,
    *,
    distance_range: tuple[float, float] = (1.5, 4.0),
    curvature_range: tuple[float, float] = (-0.1, 0.1),
    plans: list[tuple[float, float, float]] | None = None,
    **options,
) -> list[Drive]:
    """Simulate ground-test drives: random arcs, or the given ``plans`` of (curvature, distance, heading0).

    Deterministic: drive ``i`` uses child ``i`` of ``SeedSequence(seed)``.
    """
    opts = make_rover_options(**options)
    wheel = Wheel(radius=opts.wheel_radius, width=opts.wheel_width, grouser_count=16, grouser_height=0.005)
    table = ForceTable.build(wheel, get_soil(opts.soil), max_load=opts.mass * MARS_G / 2)
    count = len(plans) if plans is not None else n_drives
    children = np.random.SeedSequence(seed).spawn(count)
    drives = []
    for i in range(count):
        rng = np.random.default_rng(children[i])
        if plans is not None:
            kappa, dist, heading0 = plans[i]
        else:
            kappa = float(rng.uniform(*curvature_range))
            dist = float(rng.uniform(*distance_range))
            heading0 = float(rng.uniform(0, 2 * np.pi))
        drives.append(simulate_drive(rng, i, kappa, dist, heading0, opts, table))
    return drives
