"""From simulated rover drives (20 Hz pose, 1 Hz motors) to paper 002's modelling table.

Features (paper 002 sec. 3.1): pitch, roll, mean current of the six driving motors, mean angular
velocity of the six motors. Targets: slip_x and slip_y (%, eqs. 2-3) from the 20 Hz positions.
The 1 Hz channels are interpolated onto the 0.05 s pose grid (``workbench.data.runs``) and
stretches where they fluctuate too much are dropped (``workbench.data.fluctuation``); how many
rows that removed is returned, not hidden.
"""

from __future__ import annotations

import pandas as pd

from workbench.data.fluctuation import steady_mask
from workbench.data.runs import align_streams

ROVER_FEATURES = ("pitch", "roll", "current_mean", "omega_mean")
ROVER_TARGETS = ("slip_x", "slip_y")


def build_rover_table(drives, *, method: str = "linear", max_relative_change: float = 0.15) -> tuple[pd.DataFrame, int]:
    """One row per 0.05 s grid point of every drive; returns (table, rows dropped as fluctuating)."""
    parts = []
    dropped = 0
    for d in drives:
        motors = d.motors
        cur = motors.filter(like="current_").mean(axis=1).to_numpy()
        om = motors.filter(like="omega_").mean(axis=1).to_numpy()
        low = pd.DataFrame({"current_mean": cur, "omega_mean": om})
        pose = d.pose[["pitch", "roll", "slip_x", "slip_y"]]
        grid, aligned = align_streams(
            {"pose": (d.pose["t"].to_numpy(), pose), "motors": (motors["t"].to_numpy(), low)},
            reference="pose",
            method=method,
        )
        keep = steady_mask(grid, motors["t"].to_numpy(), low.to_numpy(), max_relative_change=max_relative_change)
        dropped += int((~keep).sum())
        frame = aligned.loc[keep].reset_index(drop=True)
        frame.insert(0, "t", grid[keep])
        frame.insert(0, "run", d.drive)
        parts.append(frame)
    table = pd.concat(parts, ignore_index=True)
    return table[["run", "t", *ROVER_FEATURES, *ROVER_TARGETS]], dropped


