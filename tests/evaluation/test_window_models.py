"""Raw-window zoo models on the simulated single-wheel study: classifier and regressor on the same folds."""

from __future__ import annotations

import numpy as np
import pytest

from workbench.config import SplitConfig
from workbench.data.sources import simulated_single_wheel
from workbench.data.splits import make_splits
from workbench.errors import ConfigError
from workbench.evaluation import cross_validate
from workbench.evaluation.models import ModelSpec
from workbench.study import parse_study


@pytest.fixture(scope="module")
def study():
    cfg = parse_study({"name": "s", "data": {"source": "simulated_single_wheel", "runs": 3}}, "s.yaml", {})
    ds = simulated_single_wheel(cfg.data, seed=0)
    splits = make_splits(SplitConfig(protocol="group_kfold", n_splits=3, n_repeats=1, group="run"), ds.y, seed=0,
                         groups=ds.groups, task=ds.task)
    return ds, splits


@pytest.mark.slow
def test_rocket_classifier_and_regressor_meet_the_feature_models_on_the_same_folds(study):
    ds, splits = study
    small = {"rocket__n_kernels": 168}
    clf = cross_validate(ModelSpec(name="minirocket", params=small), ds, splits, seed=0)
    reg = cross_validate(ModelSpec(name="minirocket_regressor", params=small), ds, splits, seed=0)
    tree = cross_validate("j48", ds, splits, seed=0)
    for fs in (clf, reg, tree):
        assert fs.metrics["accuracy"].shape == (3,) and np.all(fs.metrics["accuracy"] > 0.4)
        np.testing.assert_array_equal(fs.n_test, tree.n_test)
    assert clf.features == () and reg.features == ()
    assert "mae" in reg.metrics and np.isfinite(reg.oof_value[reg.oof_value == reg.oof_value]).all()
    assert np.all(clf.fit_seconds > 0) and np.all(clf.predict_seconds > 0)


def test_a_window_model_on_a_feature_table_is_a_config_error(study):
    from dataclasses import replace

    ds, splits = study
    with pytest.raises(ConfigError, match="reads raw windows"):
        cross_validate("minirocket", replace(ds, windows=None), splits, seed=0)
