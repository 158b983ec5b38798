"""The ``simulated_rover`` data source: paper 002's modelling table from simulated ground tests.

Ground-test drives (random arcs on random slopes, :mod:`workbench.sim.rover`) become the
modelling table of :mod:`workbench.data.rover_table` (features pitch, roll, mean current, mean
angular velocity; targets slip_x, slip_y in %). The published Zhurong Tables 4-5 (shipped in
``data/zhurong/`` with their source) and simulated re-drives of those five sols' planned arcs
travel with the dataset in ``extra["zhurong"]`` for the path-validation stage.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from workbench.data.dataset import Dataset
from workbench.data.rover_table import ROVER_FEATURES, ROVER_TARGETS, build_rover_table
from workbench.engine.fingerprint import hash_frame
from workbench.errors import DataError
from workbench.geometry.arc_path import initial_heading

ZHURONG_DIR = Path(__file__).resolve().parents[2] / "data" / "zhurong"
SOURCE = "simulated six-wheel rover (built-in simulator of paper 002's ground tests; not real data)"


def load_zhurong_tables(folder: Path = ZHURONG_DIR) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Paper 002 Tables 4 and 5 as shipped in ``data/zhurong/``."""
    try:
        return pd.read_csv(folder / "table4_planning.csv"), pd.read_csv(folder / "table5_predicted.csv")
    except OSError as exc:
        raise DataError(f"the shipped Zhurong tables are missing ({exc}); reinstall the workbench", source=str(folder)) from None


def _redrives(table4: pd.DataFrame, seed: int, options: dict) -> list[dict]:
    # lazy, here and in simulated_rover: sim.rover's imports cost ~0.5 s; only rover studies pay it
    from workbench.sim.rover import simulate_drives

    plans = [
        (r.curvature_per_m, r.distance_m, initial_heading(r.curvature_per_m, r.distance_m, r.x_plan_m, r.y_plan_m))
        for r in table4.itertuples()
    ]
    # Zhurong drove on the nearly flat Utopia Planitia (its deviations imply |slip| of a few %):
    # the re-drives use gentle slopes unless the study overrides max_grade_deg.
    drives = simulate_drives(seed=seed, plans=plans, **{"max_grade_deg": 3.0, **options})
    out = []
    for sol, drive in zip(table4["sol"], drives, strict=True):
        # Every step needs a prediction to integrate the path: no fluctuation filtering here.
        table, _ = build_rover_table([drive], max_relative_change=1e9)
        t_all = drive.pose["t"].to_numpy()
        feats = pd.DataFrame({f: np.interp(t_all, table["t"], table[f]) for f in ROVER_FEATURES})
        true = drive.true_slip
        out.append(
            {
                "sol": int(sol),
                "curvature": drive.curvature,
                "distance": drive.distance,
                "heading0": drive.heading0,
                "features": feats,
                "actual_end": (float(true["x"].iloc[-1]), float(true["y"].iloc[-1])),
                "actual_path": true[["x", "y"]].to_numpy()[:: max(1, len(true) // 200)],
            }
        )
    return out


def simulated_rover(data, *, seed: int) -> Dataset:
    """Build the rover dataset from a ``data: {source: simulated_rover, ...}`` section."""
    from workbench.sim.rover import simulate_drives

    sim_seed = data.seed if data.seed is not None else seed
    options = dict(data.options)
    drives = simulate_drives(
        data.drives, seed=sim_seed, distance_range=tuple(data.distance_range),
        curvature_range=tuple(data.curvature_range), **options,
    )
    table, dropped = build_rover_table(drives, method=data.align, max_relative_change=data.max_relative_change)
    frame = table.reset_index(drop=True)
    t4, t5 = load_zhurong_tables()
    extra = {
        "targets": ROVER_TARGETS,
        "zhurong": {"table4": t4, "table5": t5, "redrives": _redrives(t4, sim_seed + 10_000, options) if data.redrives else []},
        "n_dropped_fluctuating": dropped,
    }
    notes = (
        f"{data.drives} simulated ground-test drives: 20 Hz pose, 1 Hz motor current and speed "
        f"({data.align} interpolation onto the 0.05 s grid)",
        f"dropped {dropped} grid rows where the 1 Hz current or speed changed by more than "
        f"{100 * data.max_relative_change:.0f} % between samples",
    )
    return Dataset(
        frame=frame,
        features=ROVER_FEATURES,
        target="slip_x",
        task="regression",
        fingerprint=hash_frame(frame),
        source=SOURCE,
        group="run",
        time="t",
        simulated=True,
        notes=notes,
        extra=extra,
    )
