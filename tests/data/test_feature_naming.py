"""One feature naming: var_<col> (study, model) <-> <col>_var (feature table), parsed in one place."""

import pytest

from workbench.config import FeatureRecipe
from workbench.data.features import (
    TORQUE_ABS,
    FeatureConfig,
    parse_study_features,
    variance_column,
    variance_feature,
)
from workbench.deploy.schema import FeatureRecipeSpec, recipe_from_feature_recipe
from workbench.errors import DataError


def test_names_and_the_parsed_recipe():
    assert variance_column("accel_x") == "accel_x_var" and variance_feature("accel_x") == "var_accel_x"
    parsed = parse_study_features(("torque_abs", "var_accel_x", "var_gyro_y"))
    assert parsed.abs_torque and parsed.variance_signals == ("accel_x", "gyro_y")
    assert parsed.names == {"accel_x_var": "var_accel_x", "gyro_y_var": "var_gyro_y"}
    assert not parse_study_features(("var_accel_z",)).abs_torque


def test_the_feature_table_the_model_file_and_the_study_agree():
    parsed = parse_study_features(("torque_abs", "var_accel_x", "var_gyro_y"))
    table = FeatureConfig(abs_torque=True, variance_signals=parsed.variance_signals).feature_names()
    spec = FeatureRecipeSpec.from_dict(recipe_from_feature_recipe(FeatureRecipe(features=("torque_abs", "var_accel_x",
                                                                                           "var_gyro_y"))))
    assert table == spec.batch_names() == [TORQUE_ABS, "accel_x_var", "gyro_y_var"]
    assert [spec.feature_name(b) for b in table] == ["torque_abs", "var_accel_x", "var_gyro_y"]


@pytest.mark.parametrize("bad", ["accel_x_var", "var_", "speed"])
def test_an_unknown_name_is_refused(bad):
    with pytest.raises(DataError, match=rf"unknown feature '{bad}'.*'torque_abs' or 'var_<raw column>'"):
        parse_study_features(("torque_abs", bad))
