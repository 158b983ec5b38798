"""Stage ``calibration``: the simulated dataset side by side with what papers 000/001 report.

Computed by the run on the study's own dataset with :func:`workbench.evaluation.calibration.calibration_table`
(class balance, distribution shapes, Weka-style Pearson merits, OneR / tree / MLP accuracy on a
70/30 hold-out, torque-only vs all-features MAE); the paper side comes from the shipped
``data/calibration/paper_figures.csv`` (each figure with its source). Only meaningful for the
built-in single-wheel simulator, whose paper-000 features it needs.
"""

from __future__ import annotations

from dataclasses import dataclass

import pandas as pd

from workbench.data.recipe import TORQUE_ABS, variance_column, variance_feature
from workbench.engine.stage import StageParams, stage
from workbench.errors import ConfigError
from workbench.evaluation.calibration import PAPER_FIGURES, calibration_table
from workbench.stages.context import StageContext

#: study feature name -> the calibration module's (feature-table) name for it
_NAMES = {TORQUE_ABS: TORQUE_ABS, **{variance_feature(s): variance_column(s) for s in ("accel_x", "gyro_y", "accel_z")}}


class CalibrationParams(StageParams):
    """No parameters: the hold-out split and the learners are seeded from the study seed."""


@dataclass(frozen=True)
class CalibrationResult:
    table: pd.DataFrame
    """quantity, paper, simulator, source, note."""
    n_rows: int


@stage("calibration", version=1, params=CalibrationParams, reads=(PAPER_FIGURES,))
def calibration(ctx: StageContext, params: CalibrationParams) -> CalibrationResult:
    """Paper vs simulator figures for the built-in single-wheel dataset."""
    ds = ctx.dataset
    missing = [f for f in _NAMES if f not in ds.frame]
    if not ds.simulated or missing or ds.continuous is None:
        raise ConfigError(
            "stage 'calibration' compares the built-in single-wheel simulator with papers 000/001; it needs "
            f"data.source: simulated_single_wheel with the paper-000 features {list(_NAMES)}"
            + (f" (missing: {missing})" if missing else "")
        )
    table = ds.frame.loc[:, list(_NAMES)].rename(columns=_NAMES)
    table["slip"] = ds.frame[ds.continuous].to_numpy()
    table["label"] = ds.frame[ds.target].astype(str).to_numpy()
    return CalibrationResult(calibration_table(table, seed=ctx.seed, executor=ctx.executor), len(table))


STAGE = calibration
