"""The single-wheel simulator's knobs (:class:`SimOptions`) and the conditions drawn for one run.

Part of :mod:`workbench.sim.single_wheel` (which re-exports :class:`SimOptions`): the testbed,
soil, controller, vibration and sensor parameters, and the per-run draw of conditions (soil
variation, ripple, torque limit...) from a run's random generator.
"""

from __future__ import annotations

import difflib
from dataclasses import dataclass, fields, replace

import numpy as np

from workbench.errors import ConfigError
from workbench.sim.schedules import SlipSchedule, random_schedule
from workbench.sim.terramechanics import Soil, get_soil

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
