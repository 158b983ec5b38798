"""One feature recipe and one naming: var_<col> (study, model) <-> <col>_var (feature table)."""

from pathlib import Path

import pytest
from pydantic import ValidationError

from tests.engine.toy_stages import REGISTRY
from workbench.config import SimulatedSingleWheel
from workbench.data.features import build_feature_table
from workbench.data.recipe import TORQUE_ABS, FeatureRecipe, variance_column, variance_feature
from workbench.deploy import load_model
from workbench.deploy.online import OnlineSlipEstimator
from workbench.errors import ConfigError
from workbench.sim.single_wheel import simulate_runs
from workbench.study import parse_study

FIXTURES = Path(__file__).resolve().parents[1] / "deploy" / "fixtures"


def test_names_and_the_parsed_recipe():
    assert variance_column("accel_x") == "accel_x_var" and variance_feature("accel_x") == "var_accel_x"
    parsed = FeatureRecipe(features=("torque_abs", "var_accel_x", "var_gyro_y"))
    assert parsed.abs_torque and parsed.variance_signals == ("accel_x", "gyro_y")
    assert parsed.names == {"accel_x_var": "var_accel_x", "gyro_y_var": "var_gyro_y"}
    assert parsed.raw_columns() == ("torque", "accel_x", "gyro_y")
    assert not FeatureRecipe(features=("var_accel_z",)).abs_torque


def test_the_feature_table_the_model_file_and_the_study_agree():
    recipe = FeatureRecipe(variance_window=12, features=("torque_abs", "var_accel_x", "var_gyro_y"))
    table = build_feature_table(simulate_runs(1, seed=3), recipe)
    assert recipe.batch_names() == [TORQUE_ABS, "accel_x_var", "gyro_y_var"]
    assert [c for c in table.columns if c not in ("run", "t", "slip", "label")] == recipe.batch_names()
    back = FeatureRecipe.from_dict(recipe.to_dict())  # the model file's round trip
    assert back == recipe and back.n_window == 12
    assert [back.feature_name(b) for b in recipe.batch_names()] == ["torque_abs", "var_accel_x", "var_gyro_y"]


def test_one_class_from_the_study_file_to_the_online_estimator():
    """The study file's ``data.features`` is the recipe the model file and the online estimator read back."""
    source = SimulatedSingleWheel(source="simulated_single_wheel", features={"variance_window": 20})
    assert type(source.features) is FeatureRecipe and source.feature_recipe is source.features
    model = load_model(FIXTURES / "main_20b601c_j48.wbm")
    assert type(model.recipe) is FeatureRecipe and model.recipe == FeatureRecipe()
    assert type(OnlineSlipEstimator(model).recipe) is FeatureRecipe


def test_a_model_file_recipe_may_name_its_features_freely():
    recipe = FeatureRecipe.from_dict({"n_window": 17, "abs_torque": False, "variance_signals": ["gyro_x", "accel_z"],
                                      "names": {}})
    assert recipe.features == ("gyro_x_var", "accel_z_var") and recipe.raw_columns() == ("gyro_x", "accel_z")
    assert FeatureRecipe.from_dict(recipe.to_dict()) == recipe


@pytest.mark.parametrize("bad", ["accel_x_var", "var_", "speed"])
def test_an_unknown_name_is_refused(bad):
    with pytest.raises(ValidationError, match=rf"unknown feature '{bad}'.*'torque_abs' or 'var_<raw column>'"):
        FeatureRecipe(features=("torque_abs", bad))
    with pytest.raises(ConfigError, match=rf"key 'data.features.features': unknown feature '{bad}'"):
        parse_study({"name": "s", "data": {"source": "simulated_single_wheel", "features": {"features": [bad]}}},
                    "s.yaml", REGISTRY)
