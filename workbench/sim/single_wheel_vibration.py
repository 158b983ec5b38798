"""Vibrations of the single-wheel testbed at the simulation rate, from the kinematics (step 4 of
:mod:`workbench.sim.single_wheel`): soil-bin ripples, grouser passing, mount pitch and towing noise.
"""

from __future__ import annotations

import numpy as np
from scipy import signal

from workbench.sim.single_wheel_options import RunConditions, SimOptions
from workbench.sim.terramechanics import GRAVITY, Wheel


def smooth_noise(rng: np.random.Generator, n: int, fs: float, cutoff: float) -> np.ndarray:
    """Unit-variance Gaussian noise low-passed at ``cutoff`` Hz (2nd-order Butterworth)."""
    b, a = signal.butter(2, cutoff / (fs / 2))
    x = signal.lfilter(b, a, rng.standard_normal(n + int(fs)))[int(fs):]
    return x / (x.std() + 1e-12)


def _spatial_noise(rng: np.random.Generator, x: np.ndarray, wavelength: float) -> np.ndarray:
    """Unit-variance Gaussian surface profile along the travelled distance ``x`` (m).

    White noise on a grid of ``wavelength / 20`` spacing, low-passed at a spatial cut-off of
    ``1 / wavelength`` cycles per metre (2nd-order Butterworth), read off at ``x`` by linear
    interpolation.
    """
    step = wavelength / 20.0
    n_grid = int(np.ceil((float(x[-1]) if len(x) else 0.0) / step)) + 2
    profile = smooth_noise(rng, n_grid, 1.0 / step, 1.0 / wavelength)
    return np.interp(x, np.arange(n_grid) * step, profile)


def vibrations(st: dict[str, np.ndarray], cond: RunConditions, wheel: Wheel, opts: SimOptions,
                rng: np.random.Generator) -> dict[str, np.ndarray]:
    """Physical (noise-free) sensor signals at ``fs_sim`` from the state histories."""
    fs = opts.fs_sim
    dt = 1.0 / fs
    n = len(st["t"])
    x = np.cumsum(st["v"]) * dt  # carriage position
    theta_w = np.cumsum(st["omega"]) * dt  # wheel angle
    psi = wheel.grouser_count * theta_w  # grouser phase
    s = st["slip"]
    # Ripples: sinusoidal bin surface plus a little broadband roughness (both in metres).
    k_r = 2 * np.pi / cond.ripple_wavelength
    terrain = cond.ripple_amplitude * np.sin(k_r * x + cond.ripple_phase)
    # Roughness is a property of the bin surface, i.e. a function of carriage *position*: the wheel
    # rolls over it, so its temporal frequency scales with the carriage speed and a stopped carriage
    # feels none. (A time-domain roughness would put a slip-independent broadband floor under the
    # vertical acceleration and the pitch rate, which the testbed cannot produce.)
    roughness = opts.roughness_amplitude * _spatial_noise(rng, x, opts.roughness_wavelength)
    # Grouser engagement: slipping grousers shear and throw soil instead of biting cleanly, so the
    # rim bump grows with slip; a slowly varying lognormal factor stands for soil heterogeneity.
    g0, g1 = opts.grouser_bump
    engage = np.exp(opts.bump_modulation * smooth_noise(rng, n, fs, 0.7))
    bump_amp = wheel.grouser_height * (g0 + (g1 - g0) * s) * engage
    bump = bump_amp * 0.5 * (1.0 - np.cos(psi))
    centre = terrain + roughness - st["sinkage"] + bump  # wheel-centre height
    vel_z = np.gradient(centre, dt)
    acc_z = np.gradient(vel_z, dt)
    # Horizontal: carriage acceleration, gravity through the mount pitch, grouser push-off in quadrature.
    pitch = centre / opts.pitch_arm
    r0, r1 = opts.torque_ripple
    # Torque ripple comes from grousers entering and leaving the soil as the wheel turns; a wheel
    # that does not turn sees a static soil reaction, so the ripple fades out below ~0.2 rad/s
    # (otherwise a stalled wheel would log a frozen ripple offset instead of its stall torque).
    turning = np.tanh(st["omega"] / 0.2)
    ripple_T = st["torque"] * (r0 + (r1 - r0) * s) * engage * turning * np.sin(psi + 0.7)
    pitch = pitch + (st["torque"] + ripple_T) / opts.mount_torsion
    acc_carriage = np.gradient(st["v"], dt)
    bump_x = opts.grouser_push * bump_amp * np.sin(psi)
    # Carriage drive: the cable/pulley tow (paper 001 sec. II: runs differ in pulley rates and
    # loading) shakes the carriage longitudinally, 5-20 Hz, at a level set per run and only while
    # it moves. It carries no slip information and dilutes the accel-x variance feature.
    towing = np.clip(st["v"] / opts.v_ref, 0.0, 1.0)
    b_tow, a_tow = signal.butter(2, [5.0 / (fs / 2), 20.0 / (fs / 2)], btype="band")
    tow = signal.lfilter(b_tow, a_tow, rng.standard_normal(n))
    tow *= cond.tow_vibration / (tow.std() + 1e-12) * towing
    acc_x = acc_carriage + np.gradient(np.gradient(bump_x, dt), dt) + GRAVITY * np.sin(pitch) + tow
    # Lateral: grouser impacts couple weakly sideways (wheel flex), with its own modulation.
    lat = 0.25 * bump_amp * np.exp(0.5 * smooth_noise(rng, n, fs, 0.5)) * np.sin(psi + 1.9)
    acc_y = np.gradient(np.gradient(lat, dt), dt)
    gyro_y = np.gradient(pitch, dt)
    gyro_x = np.gradient(lat, dt) / 0.3
    gyro_z = 0.1 * gyro_x
    # The drive is current limited: the ripple rides on the motor torque only up to the limit (a
    # saturated drive cannot follow the grouser load fluctuations, the wheel speed does instead).
    torque = np.clip(st["torque"] + ripple_T, -cond.torque_limit, cond.torque_limit)
    return {"torque": torque, "accel_x": acc_x, "accel_y": acc_y,
            "accel_z": GRAVITY + acc_z, "gyro_x": gyro_x, "gyro_y": gyro_y, "gyro_z": gyro_z}
