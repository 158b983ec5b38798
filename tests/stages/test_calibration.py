"""The calibration stage: computed on the study's dataset, refused on non-simulated data."""

from __future__ import annotations

import pytest

from tests.conftest import make_toy_context
from workbench.data.sources import load_dataset
from workbench.errors import ConfigError
from workbench.evaluation.calibration import calibration_table
from workbench.stages.calibration import STAGE
from workbench.study import parse_study


def test_calibration_equals_the_module_function_on_the_study_data(tmp_path):
    cfg = parse_study({"name": "c", "data": {"source": "simulated_single_wheel", "runs": 3}}, "c.yaml", {})
    ds = load_dataset(cfg)
    ctx = make_toy_context(ds, workdir=tmp_path)
    res = STAGE(ctx)
    table = ds.frame[["torque_abs", "var_accel_x", "var_gyro_y", "var_accel_z"]].rename(
        columns={"var_accel_x": "accel_x_var", "var_gyro_y": "gyro_y_var", "var_accel_z": "accel_z_var"})
    table["slip"], table["label"] = ds.frame["slip"], ds.frame["slip_class"].astype(str)
    ref = calibration_table(table, seed=ctx.seed)
    assert res.table["simulator"].round(9).tolist() == ref["simulator"].round(9).tolist()
    assert res.table.set_index("quantity").loc["majority_class_pct", "paper"] == pytest.approx(45.5)


def test_refused_on_user_tables(tmp_path):
    with pytest.raises(ConfigError, match="built-in single-wheel simulator"):
        STAGE(make_toy_context(workdir=tmp_path))
