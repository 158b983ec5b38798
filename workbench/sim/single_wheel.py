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

from pathlib import Path

import numpy as np
import pandas as pd
from scipy import signal

from workbench.errors import ConfigError
from workbench.sim.schedules import SlipSchedule
from workbench.sim.single_wheel_options import (  # noqa: F401 - re-exported
    FS_OUT,
    RunConditions,
    SimOptions,
    draw_conditions,
    make_options,
)
from workbench.sim.single_wheel_vibration import smooth_noise, vibrations
from workbench.sim.terramechanics import (
    GRAVITY,
    ForceTable,
    Wheel,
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
    sig = vibrations(st, cond, wheel, opts, rng)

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
    v_pulley = st["v"] + opts.pulley_jitter * moving * smooth_noise(rng, len(st["v"]), opts.fs_sim, 2.0)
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
