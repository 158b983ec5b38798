"""The online estimator reproduces the batch features (to 1e-9) and predictions (exactly)."""

from __future__ import annotations

import numpy as np
import pytest

from tests.deploy.helpers import FEATURES, RECIPE, export, raw_run
from workbench.data.features import build_feature_table
from workbench.data.recipe import FeatureRecipe
from workbench.deploy import load_model
from workbench.deploy.online import OnlineSlipEstimator, _WindowVariance
from workbench.errors import DataError
from workbench.sim.single_wheel import simulate_runs


@pytest.mark.parametrize("name", ["j48", "forest", "gpr", "discretised"])
def test_online_equals_batch_on_a_simulated_run(tmp_path, name):
    model = load_model(export(tmp_path, name))
    run = simulate_runs(1, seed=2024)[0]
    est = OnlineSlipEstimator(model)
    estimates = est.update_many(run[list(est.columns)].to_numpy())
    batch_features = build_feature_table(run, FeatureRecipe(variance_window=30)).rename(columns=RECIPE["names"])
    online = np.array([e.features for e in estimates])
    assert online.shape == (len(batch_features), len(FEATURES))
    np.testing.assert_allclose(online, batch_features[list(FEATURES)].to_numpy(), rtol=0, atol=1e-9)
    batch = model.predict_raw(run)
    assert [e.slip_class for e in estimates] == batch["class"].tolist()
    assert estimates[0].index == 29
    if "slip_std" in batch:
        np.testing.assert_allclose([e.slip_std for e in estimates], batch["slip_std"], rtol=0, atol=1e-9)
        np.testing.assert_allclose([e.proba["moderate"] for e in estimates], batch["p_moderate"], atol=1e-9)


def test_other_window_and_signals(tmp_path):
    from sklearn.tree import DecisionTreeClassifier

    runs = simulate_runs(2, seed=5)
    cfg = FeatureRecipe(variance_window=17, features=("var_gyro_x", "var_accel_z"))
    table = build_feature_table(runs, cfg)
    feats = ["accel_z_var", "gyro_x_var"]  # the model's order differs from the recipe's
    y = np.digitize(table["slip"], (30, 60)).astype(str)
    tree = DecisionTreeClassifier(random_state=0).fit(table[feats].to_numpy(), y)
    recipe = {"n_window": 17, "abs_torque": False, "variance_signals": ["gyro_x", "accel_z"], "names": {}}
    model = load_model(export(tmp_path, "j48", estimator=tree, features=feats, recipe=recipe, classes=None,
                              class_edges=None))
    est = OnlineSlipEstimator(model)
    assert est.columns == ("gyro_x", "accel_z")
    got = []
    for run in runs:  # mappings with a 'run' key: a new run restarts the window
        for rec in run.to_dict("records"):
            e = est.update(rec)
            if e is not None:
                got.append(e)
    np.testing.assert_allclose([e.features for e in got], table[feats].to_numpy(), rtol=0, atol=1e-9)
    assert [e.slip_class for e in got] == tree.predict(table[feats].to_numpy()).tolist()
    np.testing.assert_allclose([e.t for e in got], table["t"])


def test_window_variance_is_stable_on_a_large_offset_long_record():
    # accel-z-like: 9.81 offset, 0.01 spread, 200k samples; the plain E[x^2]-E[x]^2 loses ~8 digits.
    rng = np.random.default_rng(0)
    x = 9.81 + 0.01 * rng.standard_normal(200_000) + 1e-7 * np.arange(200_000)
    w = _WindowVariance(30)
    got = []
    for v in x.tolist():
        w.push(v)
        if w.count >= 30:
            got.append(w.variance())
    exact = np.lib.stride_tricks.sliding_window_view(x, 30).var(axis=1)
    np.testing.assert_allclose(got, exact, rtol=1e-9, atol=1e-15)


def test_constant_signal_has_zero_variance():
    w = _WindowVariance(5)
    for _ in range(12):
        w.push(3.3)
    assert w.variance() == 0.0


def test_sample_errors(tmp_path):
    est = OnlineSlipEstimator(load_model(export(tmp_path, "j48")))
    with pytest.raises(DataError, match="no column 'gyro_y'"):
        est.update({"torque": 1.0, "accel_x": 0.0, "accel_z": 9.8})
    with pytest.raises(DataError, match="expected 4"):
        est.update([1.0, 2.0])
    assert est.update([1.0, 0.0, 0.0, 9.8]) is None


def test_reset_restarts_the_window(tmp_path):
    est = OnlineSlipEstimator(load_model(export(tmp_path, "j48")))
    rows = raw_run()[list(est.columns)].to_numpy()
    first = est.update_many(rows[:40])
    est.reset()
    again = est.update_many(rows[:40])
    assert len(first) == len(again) == 11
    assert [e.slip_class for e in first] == [e.slip_class for e in again]
