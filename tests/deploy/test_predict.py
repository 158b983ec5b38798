"""The fast single-row path equals the batch predictions; schema validation names the columns."""

from __future__ import annotations

import numpy as np
import pytest

from tests.deploy.helpers import FEATURES, export, raw_run, training_table
from workbench.deploy import compile_row_predictor, gaussian_class_probabilities, load_model
from workbench.errors import DataError


@pytest.mark.parametrize("name", ["j48", "forest", "forest_reg", "tree_reg", "discretised", "gpr", "fast_gpr",
                                  "logistic"])
def test_row_predictor_equals_batch(tmp_path, name):
    model = load_model(export(tmp_path, name))
    X = training_table()[list(FEATURES)].to_numpy()[::5]
    batch = model.predict_array(X)
    fast = compile_row_predictor(model)
    rows = [fast(x) for x in X]
    assert [r[0] for r in rows] == list(batch["class"])
    if "value" in batch:
        np.testing.assert_allclose([r[1] for r in rows], batch["value"], rtol=0, atol=1e-9)
    if "std" in batch:
        np.testing.assert_allclose([r[2] for r in rows], batch["std"], rtol=0, atol=1e-9)
    if "proba" in batch:
        np.testing.assert_allclose(np.array([r[3] for r in rows]), batch["proba"], rtol=0, atol=1e-9)
    if name in ("j48", "forest", "tree_reg", "forest_reg"):  # trees: bit-identical, not merely close
        if "value" in batch:
            assert [r[1] for r in rows] == batch["value"].tolist()
        if "proba" in batch:
            assert np.array_equal(np.array([r[3] for r in rows]), batch["proba"])


def test_gaussian_class_probabilities_hand_computed():
    # N(45, 10^2), edges 30/60: P(low) = Phi(-1.5) = 0.0668072, P(moderate) = 0.8663856.
    p = gaussian_class_probabilities(np.array([45.0, 10.0, 60.0]), np.array([10.0, 0.0, 0.0]), (30, 60))
    np.testing.assert_allclose(p[0], [0.0668072013, 0.8663855975, 0.0668072013], atol=1e-9)
    np.testing.assert_array_equal(p[1], [1.0, 0.0, 0.0])
    np.testing.assert_array_equal(p[2], [0.0, 0.0, 1.0])  # an edge value belongs to the class above


def test_missing_feature_column_is_named_with_a_suggestion(tmp_path):
    model = load_model(export(tmp_path, "j48"))
    table = training_table().rename(columns={"var_gyro_y": "var_gyro_yy"})
    with pytest.raises(DataError, match=r"'var_gyro_y'.*did you mean 'var_gyro_y' -> 'var_gyro_yy'") as err:
        model.predict_table(table, source="in.csv")
    assert str(err.value).startswith("in.csv: missing feature column(s) 'var_gyro_y'")


def test_strict_mode_names_extra_columns(tmp_path):
    model = load_model(export(tmp_path, "j48"))
    table = training_table()[["run", "t", *FEATURES]].assign(bogus=1.0)
    assert len(model.predict_table(table)) == len(table)  # extras ignored by default
    with pytest.raises(DataError, match="extra column\\(s\\) 'bogus'"):
        model.predict_table(table, strict=True)


def test_non_finite_cell_is_located(tmp_path):
    model = load_model(export(tmp_path, "j48"))
    table = training_table()[list(FEATURES)].copy()
    table.loc[4, "var_accel_z"] = np.nan
    with pytest.raises(DataError, match="column 'var_accel_z', row 5"):
        model.predict_table(table)


def test_predict_raw_equals_table_of_batch_features(tmp_path):
    from workbench.data.features import build_feature_table

    model = load_model(export(tmp_path, "gpr"))
    run = raw_run()
    table = build_feature_table(run).rename(columns={"accel_x_var": "var_accel_x", "gyro_y_var": "var_gyro_y",
                                                     "accel_z_var": "var_accel_z"})
    a = model.predict_raw(run)
    b = model.predict_table(table)
    assert a.drop(columns="slip_logged").equals(b)
    np.testing.assert_array_equal(a["slip_logged"], table["slip"])
    # without run/t/slip columns (a rover's stream) the estimates are the same
    bare = model.predict_raw(run[["torque", "accel_x", "gyro_y", "accel_z"]])
    np.testing.assert_array_equal(bare["slip_estimate"], b["slip_estimate"])
    assert "slip_logged" not in bare


def test_predict_raw_missing_column(tmp_path):
    model = load_model(export(tmp_path, "j48"))
    with pytest.raises(DataError, match="missing column\\(s\\) 'gyro_y'"):
        model.predict_raw(raw_run().drop(columns="gyro_y"))


def test_table_only_model_refuses_raw(tmp_path):
    from workbench.errors import ArtefactError

    model = load_model(export(tmp_path, "j48", recipe=None))
    assert model.schema.raw_columns is None
    with pytest.raises(ArtefactError, match="without a feature recipe"):
        model.predict_raw(raw_run())
