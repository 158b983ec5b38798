"""Model files written by main at 20b601c (format_version 1) still load and predict as they did.

The fixtures in ``tests/deploy/fixtures/`` were written by ``make_main_model.py`` on that commit,
before the feature recipe and the label spec became one class each (issue #16); they are not
regenerated, so a change of the model file format or of how a recipe is read back shows here.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from tests.deploy.helpers import raw_run
from workbench.deploy import load_model
from workbench.deploy.online import OnlineSlipEstimator

FIXTURES = Path(__file__).resolve().parent / "fixtures"


@pytest.mark.parametrize("name", ["j48", "discretised"])
def test_a_main_model_file_loads_and_predicts_as_written(name):
    model = load_model(FIXTURES / f"main_20b601c_{name}.wbm")
    recipe = model.recipe
    assert recipe.n_window == 30 and recipe.abs_torque
    assert recipe.variance_signals == ("accel_x", "gyro_y", "accel_z")
    assert recipe.raw_columns() == ("torque", "accel_x", "gyro_y", "accel_z")
    expected = pd.read_csv(FIXTURES / f"main_20b601c_{name}_pred.csv")
    got = model.predict_raw(raw_run(123))
    assert list(got.columns) == list(expected.columns)
    assert got["class"].tolist() == expected["class"].tolist()
    numeric = [c for c in expected.columns if c != "class"]
    np.testing.assert_allclose(got[numeric].to_numpy(float), expected[numeric].to_numpy(float), rtol=0, atol=1e-9)
    online = OnlineSlipEstimator(model).update_many(raw_run(123)[list(recipe.raw_columns())].to_numpy())
    assert [e.slip_class for e in online] == expected["class"].tolist()


def test_an_old_model_file_reads_as_a_label_spec():
    # the v1 fields classes / class_edges (or a DiscretisedRegressor's own edges) become the one LabelSpec
    from workbench.data.labels import LabelSpec

    for name in ("j48", "discretised"):
        model = load_model(FIXTURES / f"main_20b601c_{name}.wbm")
        assert model.labels == LabelSpec(edges=(30.0, 60.0), names=("low", "moderate", "high"))
