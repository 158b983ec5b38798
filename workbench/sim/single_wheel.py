"""Simulator of the MIT single-wheel testbed (papers 000 and 001): the workbench's default data.

**The data is simulated.** The real MIT dataset is not public; this module produces runs that
mimic its structure (10 runs, ~2 m each, 100 Hz, ~13,000 samples) from a terramechanics model.

Per run:

1. A slip schedule (``workbench.sim.schedules``) sets the commanded slip ``s*(t)``. The carriage is
   commanded to ``v* = min(v_ref, v_wheel_max (1 - s*))`` and the wheel to ``omega* = v* / (r (1 - s*))``
   (``omega_max`` at ``s* = 1``): carriage and wheel driven at different rates impose slip,
   ``s = 1 - v_carriage / (r omega_wheel)``.
2. A 1 kHz time loop integrates the carriage (mass, speed controller with a force limit) and the
   wheel (inertia, PI speed controller with a torque limit). Soil forces come from a precomputed
   Wong-Reece :class:`~workbench.sim.terramechanics.ForceTable`: the sinkage meets the vertical
   load balance at the current slip (slip-sinkage, Ishigami et al. 2007).
3. Excavation: above ``excavation_slip`` the grousers carry soil away and the wheel digs a pit at a
   rate proportional to the slipping rim speed; forward travel climbs out of it. The soil face in
   front resists by Rankine passive pressure (:func:`~workbench.sim.terramechanics.bulldozing_resistance`),
   which lowers the net drawbar pull in full and raises the torque by the part the grousers drag
   over the face (``excavation_torque_arm``). When the net pull falls below what the carriage drive
   can pull, the carriage stops, slip climbs to 100 %, the dig deepens until the torque demand
   exceeds the motor limit and the wheel stalls (omega ~ 0): *embedding*.
4. Vibrations at 1 kHz from the kinematics: ripples in the soil bin (terrain height), grouser
   passing (vertical/horizontal rim bumps at ``grouser_count * omega``, amplitude growing with slip
   as grousers shear rather than bite), the mount pitching with the wheel-centre height and with
   the motor reaction torque. Anti-alias FIR filter + decimation to 100 Hz (``scipy.signal.decimate``),
   then white noise, per-run bias and encoder quantisation.
5. Logged slip as the testbed computes it from the encoders, in percent; 0 when both the rim
   speed and the carriage speed are below ``still_speed`` -- so a stalled, embedded wheel logs as
   *low* slip, the artefact paper 001 (sec. V.B.3) describes.

Raw columns (one row per 10 ms sample): see :data:`RAW_COLUMNS`.
"""

from __future__ import annotations

import difflib
from dataclasses import dataclass, fields, replace
from pathlib import Path

import numpy as np
import pandas as pd
from scipy import signal

from workbench.errors import ConfigError
from workbench.sim.schedules import SlipSchedule, random_schedule
from workbench.sim.terramechanics import (
    GRAVITY,
    ForceTable,
    Soil,
    Wheel,
    get_soil,
)

#: Raw column names and meaning (units).
RAW_COLUMNS: dict[str, str] = {
    "run": "run index (int)",
    "t": "time since run start, s",
    "torque": "wheel motor torque, N m (torque sensor)",
    "accel_x": "IMU linear acceleration, longitudinal, m/s^2",
    "accel_y": "IMU linear acceleration, lateral, m/s^2",
    "accel_z": "IMU linear acceleration, vertical (includes gravity), m/s^2",
    "gyro_x": "IMU angular rate about x (roll rate), rad/s",
    "gyro_y": "IMU angular rate about y (pitch rate), rad/s",
    "gyro_z": "IMU angular rate about z (yaw rate), rad/s",
    "omega_wheel": "wheel angular velocity from the encoder, rad/s",
    "v_carriage": "carriage velocity from the pulley encoder, m/s",
    "slip": "slip as logged, percent: 100 (1 - v_carriage / (r omega_wheel)); 0 when both are ~0",
    "sinkage": "wheel sinkage below the undisturbed surface (displacement sensor), m",
}

FS_OUT = 100.0  # Hz, the testbed's logging rate (paper 000 sec. 4.1)


@dataclass(frozen=True)
class SimOptions:
    """All simulator knobs. Pass any of them as keyword arguments to :func:`simulate_runs`."""

    # testbed
    duration: float = 13.3  # s per run (10 runs ~ 13,000 samples at 100 Hz, like paper 000's 13,193)
    v_ref: float = 0.15  # m/s carriage speed (paper 000 sec. 4.1)
    v_wheel_max: float = 0.6  # m/s max rim speed r*omega the wheel drive is commanded to
    wheel_radius: float = 0.25
    wheel_width: float = 0.40
    grouser_count: int = 24
    grouser_height: float = 0.0075
    soil: str | Soil = "jlu_mars2"
    load: float = 150.0  # N vertical load on the wheel (mean over runs)
    # Calibration (issue #3): 46 N m (was 55). With the full bulldozing moment on the motor
    # (excavation_torque_arm 1.0) a limit below ~50 N m saturated the drive before the pit face had
    # stopped the carriage, and the wheel crept at ~55-80 % slip instead of embedding. With the
    # smaller arm below, the pit face stops the carriage first and the wheel keeps digging at 100 %
    # slip until the torque demand reaches this limit (the hard schedule still embeds). A stall torque
    # far above the high-slip running torque (~30 N m) made the few embedded rows -- logged as
    # *low* slip -- outliers that dominated torque's correlation with the class and its skewness.
    torque_limit: float = 46.0  # N m motor torque limit (mean over runs)
    carriage_pull: float = 10.0  # N max force the carriage drive can pull the wheel with (mean)
    carriage_mass: float = 40.0  # kg
    wheel_inertia: float = 0.5  # kg m^2 reflected through the gearbox
    # excavation / embedding
    excavation_slip: float = 0.6  # slip ratio above which the wheel excavates
    excavation_rate: float = 0.05  # m of dig per m of slipping rim travel at full excess slip
    refill_length: float = 0.1  # m of forward travel to climb out of the pit (e-folding)
    # Calibration (issue #3): 0.3 (was 1.0). Bulldozing (Bekker/Wong) is a resistance to *translation*:
    # the passive pressure of the pit face acts on the wheel's front and opposes the drawbar pull in
    # full; only the soil the grousers drag up and over the face loads the motor, a fraction of the
    # face force at the rim.
    excavation_torque_arm: float = 0.3  # fraction of r at which the soil face resists rotation
    stall_hold: float = 2.0  # s the operator lets a stalled wheel sit before stopping the run (calibrated)
    # vibration model
    ripple_amplitude: tuple[float, float] = (0.004, 0.012)  # m, uniform range per run
    ripple_wavelength: tuple[float, float] = (0.25, 0.5)  # m
    # Calibration (issue #3): 0.5 (was 1.0). The loose ripple crests are partly compacted and pushed
    # aside rather than climbed, so the wheel carries about half the slope load W dh/dx.
    ripple_compaction: float = 0.5  # fraction of the ripple-slope load W dh/dx the wheel must overcome
    # Calibration (issue #3): (0.05, 0.2) (was (0.05, 0.15)) and modulation 0.2 (was 0.3). The bin is
    # loosened and levelled before each run, so the soil the grousers meet varies less along the bin;
    # a fully spinning wheel throws soil out of the grouser spaces and bumps a little harder.
    grouser_bump: tuple[float, float] = (0.05, 0.2)  # rim bump height / grouser height at s=0 and s=1
    bump_modulation: float = 0.2  # lognormal sigma of the slowly varying grouser engagement
    roughness_amplitude: float = 0.0005  # m rms of the broadband bin-surface roughness (along x)
    roughness_wavelength: float = 0.05  # m, shortest roughness wavelength (spatial low-pass)
    # Calibration (issue #3): 0.3 (was 0.6). The carriage runs on rails and is stiff longitudinally: a
    # grouser's push-off moves the mount less than its vertical bump (paper 001 ranks accel-x last).
    grouser_push: float = 0.3  # horizontal / vertical rim-bump ratio (grouser push-off, quadrature)
    pitch_arm: float = 0.6  # m, wheel-mount arm: pitch = wheel-centre height / arm
    # Calibration (issue #3): 5000 (was 2500), a stiffer mount: the torque-ripple pitching then no
    # longer swamps the pitch rate from the wheel-centre motion (heavy-tailed gyro-y variance).
    mount_torsion: float = 5000.0  # N m / rad, mount compliance to motor reaction torque
    torque_ripple: tuple[float, float] = (0.03, 0.08)  # torque ripple fraction at s=0 and s=1 (calibrated)
    # Calibration (issue #3): 0.35 m/s^2, sigma 0.7 (was off). The cable/pulley tow shakes the carriage
    # at a level that differs from run to run (paper 001 sec. II: pulley rates, loading).
    tow_vibration: float = 0.35  # m/s^2 rms longitudinal carriage-drive vibration (median over runs)
    tow_vibration_sd: float = 0.7  # lognormal sigma of that level across runs
    # sensors
    accel_noise: float = 0.1  # m/s^2 white noise per sample
    gyro_noise: float = 0.01  # rad/s per sample
    torque_full_scale: float = 100.0  # N m
    # Calibration (issue #3): 1 % of full scale (was 0.4 %): strain-gauge amplifier and motor-commutation
    # noise of a 100 N m transducer sampled at 100 Hz; the instantaneous |T| feature sees it in full.
    torque_noise_fraction: float = 0.01  # of full scale
    accel_bias: float = 0.05  # m/s^2 per-run bias sd
    gyro_bias: float = 0.003  # rad/s per-run bias sd
    wheel_counts_per_rev: int = 204_800  # motor encoder x gearbox
    carriage_count_m: float = 1e-5  # m per pulley-encoder count
    pulley_jitter: float = 0.02  # m/s sd of cable-stretch velocity seen by the pulley encoder (~2 Hz)
    still_speed: float = 0.005  # m/s: below this for both rim and carriage, slip is logged as 0
    sinkage_noise: float = 0.0005  # m
    # run-to-run variability
    # Calibration: 0.05 (was 0.2, then 0.1): the carriage ballast is set per experiment series, a wider
    # spread made the run-to-run torque level swamp its slip dependence (paper 001 ranks torque first).
    load_sd: float = 0.05  # relative
    soil_sd: float = 0.1  # lognormal sigma on kc, kphi, c, K
    phi_sd: float = 1.0  # degrees
    torque_limit_sd: float = 0.05  # relative
    p_hard: float = 0.3  # probability a run ends with an embedding attempt
    # Operator's choice of dwell levels per slip band (low, moderate, high), see random_schedule.
    # Calibration (issue #3): (0.6, 0.15, 0.25) (random_schedule's own default is (0.5, 0.2, 0.3)):
    # the share of low-slip time that gives paper 001's class balance (ZeroR 45.5 %).
    schedule_weights: tuple[float, float, float] = (0.6, 0.15, 0.25)
    # integration
    fs_sim: float = 1000.0  # Hz; decimated by fs_sim / 100


def make_options(**options) -> SimOptions:
    """Build :class:`SimOptions`, rejecting unknown keys with the closest valid name."""
    valid = {f.name for f in fields(SimOptions)}
    for key in options:
        if key not in valid:
            close = difflib.get_close_matches(key, sorted(valid), n=1)
            hint = f"; did you mean {close[0]!r}?" if close else ""
            raise ConfigError(f"unknown simulator option {key!r}{hint}", location="simulate_runs")
    opts = replace(SimOptions(), **options)
    ratio = opts.fs_sim / FS_OUT
    if abs(ratio - round(ratio)) > 1e-9 or ratio < 2:
        raise ConfigError(f"fs_sim must be an integer multiple (>= 2) of {FS_OUT} Hz, got {opts.fs_sim}",
                          location="fs_sim")
    return opts


@dataclass(frozen=True)
class RunConditions:
    """The per-run draw of experiment conditions (load, soil, ripples, limits)."""

    load: float
    soil: Soil
    torque_limit: float
    carriage_pull: float
    ripple_amplitude: float
    ripple_wavelength: float
    ripple_phase: float
    schedule: SlipSchedule
    tow_vibration: float = 0.0


def draw_conditions(rng: np.random.Generator, opts: SimOptions, schedule: SlipSchedule | None = None) -> RunConditions:
    """Draw one run's conditions: load, soil parameters, ripple geometry, drive limits, schedule."""
    base = get_soil(opts.soil)
    ln = rng.lognormal(0.0, opts.soil_sd, size=4)
    soil = replace(base, kc=base.kc * ln[0], kphi=base.kphi * ln[1], c=base.c * ln[2], K=base.K * ln[3],
                   phi_deg=base.phi_deg + rng.normal(0.0, opts.phi_sd))
    return RunConditions(
        load=opts.load * (1.0 + opts.load_sd * rng.standard_normal()),
        soil=soil,
        torque_limit=opts.torque_limit * (1.0 + opts.torque_limit_sd * rng.standard_normal()),
        carriage_pull=opts.carriage_pull * rng.uniform(0.5, 1.5),
        ripple_amplitude=rng.uniform(*opts.ripple_amplitude),
        ripple_wavelength=rng.uniform(*opts.ripple_wavelength),
        ripple_phase=rng.uniform(0, 2 * np.pi),
        schedule=schedule if schedule is not None else random_schedule(rng, opts.duration, p_hard=opts.p_hard,
                                                                         class_weights=opts.schedule_weights),
        # Drawn last so the draws above (and hence load, soil and schedule) keep their streams.
        tow_vibration=opts.tow_vibration * float(rng.lognormal(0.0, opts.tow_vibration_sd)),
    )


def _integrate(cond: RunConditions, wheel: Wheel, table: ForceTable, opts: SimOptions) -> dict[str, np.ndarray]:
    """Carriage/wheel dynamics at ``fs_sim``; returns the state histories (explicit Euler)."""
    dt = 1.0 / opts.fs_sim
    n_max = int(round(cond.schedule.duration * opts.fs_sim))
    r = wheel.radius
    t_grid = np.arange(n_max) * dt
    s_cmd = cond.schedule(t_grid)
    # Commands are precomputed vectorised; only the state update needs the loop.
    v_cmd = np.minimum(opts.v_ref, opts.v_wheel_max * (1.0 - s_cmd))
    w_cmd = np.where(s_cmd < 1.0, v_cmd / (r * np.maximum(1.0 - s_cmd, 1e-9)), opts.v_wheel_max / r)
    w_cmd = np.minimum(w_cmd, opts.v_wheel_max / r)

    # Scalar bilinear lookups into plain Python lists: far faster than numpy calls on scalars.
    sg, zg, lg = table.slip, table.sinkage, table.load
    ds, dz, dl = sg[1] - sg[0], zg[1] - zg[0], lg[1] - lg[0]
    z0g = float(zg[0])
    ns, nz, nl = len(sg) - 2, len(zg) - 2, len(lg) - 2
    DPt, Tt, Zt = table.DP.tolist(), table.T.tolist(), table.z_eq.tolist()
    load_f = min(max(cond.load / dl, 0.0), nl + 0.999)
    jl = int(load_f)
    al = load_f - jl

    kp = (np.tan(np.radians(45.0 + cond.soil.phi_deg / 2.0))) ** 2
    gamma = cond.soil.density * GRAVITY
    bw, coh = wheel.width, cond.soil.c
    sqrt_kp = float(np.sqrt(kp))

    m_c, J = opts.carriage_mass, opts.wheel_inertia
    kc_gain, kw_p, kw_i = 15000.0, 100.0, 400.0
    f_pull, f_brake = cond.carriage_pull, 2000.0
    t_lim = cond.torque_limit
    exc_s, exc_rate, refill = opts.excavation_slip, opts.excavation_rate, opts.refill_length
    arm = opts.excavation_torque_arm * r
    z_cap = 0.5 * r

    # Ripples (paper 001 sec. II: "small soil ripples ... to create soil compaction resistance"):
    # climbing a ripple face of slope dh/dx the wheel must carry the load component W dh/dx on top
    # of the flat-soil forces (resisting torque r W dh/dx, drawbar pull reduced by W dh/dx); going
    # down the lee side it is helped. Symmetric, slip-independent torque variation along the bin.
    k_rip = 2.0 * np.pi / cond.ripple_wavelength
    slope_amp = cond.ripple_amplitude * k_rip * opts.ripple_compaction
    rip_phase = cond.ripple_phase
    load_w = cond.load
    x_pos = 0.0
    from math import cos as cos_  # scalar cos: much faster than numpy on floats
    out_v = np.empty(n_max)
    out_w = np.empty(n_max)
    out_s = np.empty(n_max)
    out_z = np.empty(n_max)
    out_T = np.empty(n_max)
    out_dp = np.empty(n_max)
    v, w, integ, z_exc = float(v_cmd[0]), float(w_cmd[0]), 0.0, 0.0
    stall_since = -1.0
    n = n_max
    vc_l, wc_l = v_cmd.tolist(), w_cmd.tolist()
    for k in range(n_max):
        rim = r * w
        s = (rim - v) / rim if rim > 1e-4 else (1.0 if v < 1e-4 else 0.0)
        s = 0.0 if s < 0.0 else (1.0 if s > 1.0 else s)
        fs_ = s / ds
        i = int(fs_)
        if i > ns:
            i = ns
        a = fs_ - i
        z_eq = ((1 - a) * ((1 - al) * Zt[i][jl] + al * Zt[i][jl + 1])
                + a * ((1 - al) * Zt[i + 1][jl] + al * Zt[i + 1][jl + 1]))
        fz = (z_eq - z0g) / dz
        j = int(fz) if fz > 0 else 0
        if j > nz:
            j = nz
        b = fz - j
        b = 0.0 if b < 0 else (1.0 if b > 1 else b)
        dp = ((1 - a) * ((1 - b) * DPt[i][j] + b * DPt[i][j + 1])
              + a * ((1 - b) * DPt[i + 1][j] + b * DPt[i + 1][j + 1]))
        tq = ((1 - a) * ((1 - b) * Tt[i][j] + b * Tt[i][j + 1])
              + a * ((1 - b) * Tt[i + 1][j] + b * Tt[i + 1][j + 1]))
        # Rankine passive resistance of the soil face left by excavation (see terramechanics).
        r_b = bw * (0.5 * gamma * z_exc * z_exc * kp + 2.0 * coh * z_exc * sqrt_kp)
        f_slope = load_w * slope_amp * cos_(k_rip * x_pos + rip_phase)
        dp_net = dp - r_b - f_slope
        # Soil torque acts like Coulomb friction on the rim: full resistance while turning, and up to
        # that capacity while stuck (so a wheel whose motor cannot exceed it stays stalled).
        t_cap = tq + arm * r_b + r * f_slope
        if t_cap < 0.0:
            t_cap = 0.0

        # Wheel: PI speed controller saturating at the torque limit (anti-windup by clamping).
        err = wc_l[k] - w
        t_m = kw_p * err + kw_i * integ + t_cap
        if t_m > t_lim:
            t_m = t_lim
        elif t_m < -t_lim:
            t_m = -t_lim
        else:
            integ += err * dt
        if w <= 1e-3 and t_m <= t_cap:
            w = 0.0  # stuck: static soil reaction balances the motor
        else:
            w += (t_m - t_cap) / J * dt
            if w < 0.0:
                w = 0.0
        # Carriage: speed controller that can brake hard but only pull weakly.
        f_c = kc_gain * (vc_l[k] - v)
        f_c = f_pull if f_c > f_pull else (-f_brake if f_c < -f_brake else f_c)
        v += (dp_net + f_c) / m_c * dt
        if v < 0.0:
            v = 0.0  # the pulley cannot push the carriage backwards
        x_pos += v * dt
        # Excavation: slipping rim speed beyond the threshold digs; forward travel climbs out.
        excess = (s - exc_s) / (1.0 - exc_s)
        if excess > 0.0:
            z_exc += exc_rate * excess * (r * w) * dt
        z_exc -= v * z_exc / refill * dt
        if z_exc > z_cap:
            z_exc = z_cap

        out_v[k], out_w[k], out_s[k] = v, w, s
        out_z[k], out_T[k], out_dp[k] = z_eq + z_exc, t_m, dp_net
        if w < 0.01 and t_m >= 0.98 * t_lim:
            if stall_since < 0:
                stall_since = k * dt
            elif k * dt - stall_since >= opts.stall_hold:
                n = k + 1
                break
        else:
            stall_since = -1.0
    sl = slice(0, n)
    return {"t": t_grid[sl], "v": out_v[sl], "omega": out_w[sl], "slip": out_s[sl], "sinkage": out_z[sl],
            "torque": out_T[sl], "dp": out_dp[sl], "s_cmd": s_cmd[sl]}


def _smooth_noise(rng: np.random.Generator, n: int, fs: float, cutoff: float) -> np.ndarray:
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
    profile = _smooth_noise(rng, n_grid, 1.0 / step, 1.0 / wavelength)
    return np.interp(x, np.arange(n_grid) * step, profile)


def _vibrations(st: dict[str, np.ndarray], cond: RunConditions, wheel: Wheel, opts: SimOptions,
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
    engage = np.exp(opts.bump_modulation * _smooth_noise(rng, n, fs, 0.7))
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
    lat = 0.25 * bump_amp * np.exp(0.5 * _smooth_noise(rng, n, fs, 0.5)) * np.sin(psi + 1.9)
    acc_y = np.gradient(np.gradient(lat, dt), dt)
    gyro_y = np.gradient(pitch, dt)
    gyro_x = np.gradient(lat, dt) / 0.3
    gyro_z = 0.1 * gyro_x
    # The drive is current limited: the ripple rides on the motor torque only up to the limit (a
    # saturated drive cannot follow the grouser load fluctuations, the wheel speed does instead).
    torque = np.clip(st["torque"] + ripple_T, -cond.torque_limit, cond.torque_limit)
    return {"torque": torque, "accel_x": acc_x, "accel_y": acc_y,
            "accel_z": GRAVITY + acc_z, "gyro_x": gyro_x, "gyro_y": gyro_y, "gyro_z": gyro_z}


def simulate_run(seed: np.random.SeedSequence | int, run: int = 0, *, schedule: SlipSchedule | None = None,
                 **options) -> pd.DataFrame:
    """Simulate one testbed run and return its raw 100 Hz table (columns :data:`RAW_COLUMNS`).

    Parameters
    ----------
    seed : SeedSequence or int
        Seed for this run's ``numpy.random.Generator``.
    run : int
        Run index written to the ``run`` column.
    schedule : SlipSchedule, optional
        Commanded slip; default: :func:`~workbench.sim.schedules.random_schedule` drawn from the seed.
    **options
        Any :class:`SimOptions` field.
    """
    opts = make_options(**options)
    ss = seed if isinstance(seed, np.random.SeedSequence) else np.random.SeedSequence(seed)
    rng = np.random.default_rng(ss)
    cond = draw_conditions(rng, opts, schedule)
    wheel = Wheel(radius=opts.wheel_radius, width=opts.wheel_width, grouser_count=opts.grouser_count,
                  grouser_height=opts.grouser_height)
    table = ForceTable.build(wheel, cond.soil, max_load=max(600.0, 2 * cond.load))
    st = _integrate(cond, wheel, table, opts)
    sig = _vibrations(st, cond, wheel, opts, rng)

    q = int(round(opts.fs_sim / FS_OUT))
    n_out = len(st["t"]) // q
    if n_out < 2:
        raise ConfigError(f"run {run} is shorter than two samples; increase duration", location="duration")
    keep = n_out * q

    def dec(x: np.ndarray) -> np.ndarray:
        # FIR anti-alias filter, zero phase, then keep every q-th sample (scipy.signal.decimate).
        return signal.decimate(x[:keep], q, ftype="fir", zero_phase=True)

    out: dict[str, np.ndarray] = {"run": np.full(n_out, run, dtype=np.int64), "t": np.arange(n_out) / FS_OUT}
    noise = {"accel_x": opts.accel_noise, "accel_y": opts.accel_noise, "accel_z": opts.accel_noise,
             "gyro_x": opts.gyro_noise, "gyro_y": opts.gyro_noise, "gyro_z": opts.gyro_noise}
    out["torque"] = dec(sig["torque"]) + opts.torque_noise_fraction * opts.torque_full_scale * rng.standard_normal(n_out)
    for name, sd in noise.items():
        bias_sd = opts.accel_bias if name.startswith("accel") else opts.gyro_bias
        out[name] = dec(sig[name]) + bias_sd * rng.standard_normal() + sd * rng.standard_normal(n_out)

    # Encoders: accumulated counts sampled at 100 Hz; speed = count difference / 10 ms.
    idx = np.arange(1, n_out + 1) * q - 1
    dt = 1.0 / opts.fs_sim
    theta = np.cumsum(st["omega"]) * dt
    # The pulley encoder sees the carriage through an elastic cable: stretch adds a band-limited
    # velocity error, which is why logged slip is noisier than the slip the soil experiences.
    moving = np.clip(st["v"] / opts.v_ref, 0.0, 1.0)
    v_pulley = st["v"] + opts.pulley_jitter * moving * _smooth_noise(rng, len(st["v"]), opts.fs_sim, 2.0)
    x = np.cumsum(v_pulley) * dt
    cnt_w = np.floor(theta[idx] * opts.wheel_counts_per_rev / (2 * np.pi) + rng.uniform())
    cnt_x = np.floor(x[idx] / opts.carriage_count_m + rng.uniform())
    omega_m = np.diff(cnt_w, prepend=cnt_w[0] - (cnt_w[1] - cnt_w[0])) * (2 * np.pi / opts.wheel_counts_per_rev) * FS_OUT
    v_m = np.diff(cnt_x, prepend=cnt_x[0] - (cnt_x[1] - cnt_x[0])) * opts.carriage_count_m * FS_OUT
    out["omega_wheel"] = omega_m
    out["v_carriage"] = v_m
    out["slip"] = logged_slip(v_m, omega_m, opts.wheel_radius, opts.still_speed)
    out["sinkage"] = st["sinkage"][idx] + opts.sinkage_noise * rng.standard_normal(n_out)
    return pd.DataFrame(out, columns=list(RAW_COLUMNS))


def logged_slip(v_carriage: np.ndarray, omega_wheel: np.ndarray, radius: float, still_speed: float) -> np.ndarray:
    """Slip in percent as the testbed logs it: ``100 (1 - v / (r omega))``, and 0 when both are still.

    Values are *not* clipped: encoder quantisation can give slightly negative slip near 0 %, and
    cleaning (paper 001 sec. IV.B) removes samples outside [0, 100] %.
    """
    rim = radius * np.asarray(omega_wheel, dtype=float)
    v = np.asarray(v_carriage, dtype=float)
    still = (np.abs(rim) < still_speed) & (np.abs(v) < still_speed)
    with np.errstate(divide="ignore", invalid="ignore"):
        s = 100.0 * (1.0 - v / rim)
    # Rim still but carriage moving would divide by ~0: the testbed would report a large negative slip.
    s = np.where(np.abs(rim) < 1e-9, np.where(still, 0.0, -100.0), s)
    return np.where(still, 0.0, s)


def simulate_runs(n_runs: int = 10, seed: int = 0, **options) -> list[pd.DataFrame]:
    """Simulate ``n_runs`` independent testbed runs (the workbench's default, simulated dataset).

    Parameters
    ----------
    n_runs : int
        Number of runs (default 10, as in paper 000: ten experiments, ~20 m in total).
    seed : int
        Root seed. Run ``i`` uses child ``i`` of ``numpy.random.SeedSequence(seed)``, so a run does
        not change when ``n_runs`` changes; no global random state is touched.
    **options
        Any :class:`SimOptions` field (unknown names raise :class:`~workbench.errors.ConfigError`).

    Returns
    -------
    list of pandas.DataFrame
        One raw table per run with the columns of :data:`RAW_COLUMNS`.
    """
    if not isinstance(n_runs, int | np.integer) or n_runs < 1:
        raise ConfigError(f"n_runs must be an integer >= 1, got {n_runs!r}", location="n_runs")
    make_options(**options)  # validate once, before any work
    children = np.random.SeedSequence(seed).spawn(n_runs)
    return [simulate_run(children[i], run=i, **options) for i in range(n_runs)]


def write_runs(runs: list[pd.DataFrame], out_dir: str | Path) -> list[Path]:
    """Write each run to ``out_dir/run_XX.csv`` (one file per run, index not written).

    Floats are written with a fixed format (``%.9g``) so equal data give byte-identical files.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    for i, df in enumerate(runs):
        run_id = int(df["run"].iloc[0]) if len(df) else i
        p = out / f"run_{run_id:02d}.csv"
        tmp = p.with_suffix(".csv.tmp")
        df.to_csv(tmp, index=False, float_format="%.9g", lineterminator="\n")
        tmp.replace(p)  # atomic: never leave a half-written run file
        paths.append(p)
    return paths
