"""Slip schedules: the slip the testbed operator imposes over a run, as a piecewise-linear curve.

The single-wheel testbed imposes slip by driving the carriage and the wheel at different rates
(paper 000 sec. 4.1); a schedule gives the commanded slip ratio (0..1) as a function of time.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from workbench.errors import ConfigError


@dataclass(frozen=True)
class SlipSchedule:
    """Piecewise-linear commanded slip: knots ``times`` (s, increasing, starting at 0) and ``slips`` (0..1)."""

    times: tuple[float, ...]
    slips: tuple[float, ...]

    def __post_init__(self) -> None:
        t = np.asarray(self.times, dtype=float)
        s = np.asarray(self.slips, dtype=float)
        if t.ndim != 1 or t.shape != s.shape or len(t) < 2:
            raise ConfigError("a slip schedule needs >= 2 knots with matching times and slips", location="schedule")
        if t[0] != 0.0 or np.any(np.diff(t) <= 0):
            raise ConfigError(f"schedule times must start at 0 and increase, got {list(t)}", location="schedule")
        if np.any((s < 0) | (s > 1)):
            raise ConfigError(f"schedule slips must be in [0, 1], got {list(s)}", location="schedule")

    @property
    def duration(self) -> float:
        return float(self.times[-1])

    def __call__(self, t: np.ndarray | float) -> np.ndarray:
        return np.interp(t, self.times, self.slips)


def ramp(duration: float, start: float, end: float) -> SlipSchedule:
    """Linear ramp of commanded slip from ``start`` to ``end`` over ``duration`` seconds."""
    return SlipSchedule((0.0, float(duration)), (float(start), float(end)))


def steps(levels: list[float], dwell: float, transition: float = 0.5) -> SlipSchedule:
    """Hold each level for ``dwell`` seconds, moving between levels in ``transition`` seconds."""
    times, slips, t = [0.0], [float(levels[0])], 0.0
    for i, level in enumerate(levels):
        if i > 0:
            t += transition
            times.append(t)
            slips.append(float(level))
        t += dwell
        times.append(t)
        slips.append(float(level))
    return SlipSchedule(tuple(times), tuple(slips))


def gentle_schedule(duration: float = 13.0) -> SlipSchedule:
    """Ramp from 0 to 40 % and back: stays below the excavation threshold, never embeds."""
    return SlipSchedule((0.0, duration / 2, duration), (0.0, 0.4, 0.1))


def hard_schedule(duration: float = 13.0) -> SlipSchedule:
    """Ramp to 97 % in a third of the run and hold: the wheel digs in and embeds."""
    return SlipSchedule((0.0, duration / 3, duration), (0.02, 0.97, 0.97))


def random_schedule(rng: np.random.Generator, duration: float, *, p_hard: float = 0.3,
                    class_weights: tuple[float, float, float] = (0.5, 0.2, 0.3)) -> SlipSchedule:
    """Random operator schedule: dwell segments at levels drawn per slip band, joined by ramps.

    Levels are drawn from the low (0-30 %), moderate (30-60 %) and high (60-92 %) bands with
    ``class_weights``; with probability ``p_hard`` the run ends with a ramp to ~97 % and a hold,
    the way embedding experiments were run on the testbed.
    """
    bands = ((0.0, 0.28), (0.32, 0.58), (0.62, 0.92))
    w = np.asarray(class_weights, dtype=float)
    w = w / w.sum()
    hard = rng.random() < p_hard
    end_main = duration * (0.55 if hard else 1.0)
    times, slips = [0.0], [float(rng.uniform(0.0, 0.05))]
    t = 0.0
    while t < end_main - 0.5:
        band = bands[rng.choice(3, p=w)]
        level = float(rng.uniform(*band))
        t_ramp = float(rng.uniform(0.4, 1.5))
        t_dwell = float(rng.uniform(1.0, 3.5))
        t = min(t + t_ramp, end_main)
        times.append(t)
        slips.append(level)
        if t + 0.2 < end_main:
            t = min(t + t_dwell, end_main)
            times.append(t)
            slips.append(level)
    if hard:
        t_up = times[-1] + float(rng.uniform(1.0, 2.0))
        times += [t_up, duration]
        s_top = float(rng.uniform(0.95, 0.99))
        slips += [s_top, s_top]
    elif times[-1] < duration:
        times.append(duration)
        slips.append(slips[-1])
    return SlipSchedule(tuple(times), tuple(slips))
