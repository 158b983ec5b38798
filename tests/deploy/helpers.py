"""Small fitted models on simulated single-wheel features, shared by the deploy and online tests.

Fitted once per process (``lru_cache``) and kept small (3 training runs, 10-tree forest, GPR on
300 rows with fixed or subsample-fitted hyperparameters) so each test file stays well under 20 s.
"""

from __future__ import annotations

import warnings
from functools import cache, lru_cache

import numpy as np
import pandas as pd

from workbench.data.features import build_feature_table
from workbench.data.recipe import FeatureRecipe
from workbench.deploy import export_model
from workbench.sim.single_wheel import simulate_runs

FEATURES = ("torque_abs", "var_accel_x", "var_gyro_y", "var_accel_z")
CLASSES = ("low", "moderate", "high")
EDGES = (30.0, 60.0)
RECIPE = FeatureRecipe().to_dict()


@lru_cache(maxsize=1)
def training_table() -> pd.DataFrame:
    return build_feature_table(simulate_runs(3, seed=11)).rename(columns=RECIPE["names"])


@lru_cache(maxsize=4)
def raw_run(seed: int = 123) -> pd.DataFrame:
    return simulate_runs(1, seed=seed)[0]


def xy() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    t = training_table()
    X = t[list(FEATURES)].to_numpy()
    slip = t["slip"].to_numpy()
    return X, slip, np.asarray(CLASSES, dtype=object)[np.digitize(slip, EDGES)]


@cache
def fitted(name: str):
    """A fitted estimator by short name: j48, forest, forest_reg, tree_reg, discretised, gpr, fast_gpr, logistic,
    weka_mlp."""
    from sklearn.ensemble import RandomForestClassifier, RandomForestRegressor
    from sklearn.tree import DecisionTreeRegressor

    from workbench.estimators import DiscretisedRegressor
    from workbench.estimators.gpr import FastGPRegressor
    from workbench.evaluation.models import build_model

    X, slip, cls = xy()
    sub = np.random.default_rng(0).choice(len(X), 300, replace=False)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        if name == "j48":
            return build_model("j48", n_features=4, n_classes=3, seed=0).fit(X, cls)
        if name == "forest":
            return RandomForestClassifier(n_estimators=10, random_state=0, n_jobs=1).fit(X, cls)
        if name == "forest_reg":
            return RandomForestRegressor(n_estimators=10, random_state=0, n_jobs=1).fit(X, slip)
        if name == "tree_reg":
            return build_model("tree_regressor", n_features=4, seed=0).fit(X, slip)
        if name == "discretised":
            return DiscretisedRegressor(DecisionTreeRegressor(min_samples_leaf=5, random_state=0),
                                        edges=EDGES, labels=CLASSES).fit(X, slip)
        if name == "gpr":  # the zoo's GPR: StandardScaler + GaussianProcessRegressor
            # fixed hyperparameters keep the test fast; the posterior (alpha_, L_) is what is checked
            est = build_model("gpr", n_features=4, seed=0).set_params(model__optimizer=None)
            return est.fit(X[sub], slip[sub])
        if name == "fast_gpr":
            return FastGPRegressor(n_restarts_optimizer=0, fast=True, subsample_size=60, random_state=0).fit(X[sub], slip[sub])
        if name == "weka_mlp":  # 50 epochs keep the test fast; the weights are what is stored
            est = build_model("weka_mlp", n_features=4, n_classes=3, seed=0, classes=tuple(CLASSES))
            return est.set_params(n_epochs=50).fit(X, cls)
        if name == "logistic":
            return build_model("logistic", n_features=4, n_classes=3, seed=0).fit(X, cls)
    raise KeyError(name)


def export(tmp_path, name: str, **overrides):
    est = fitted(name)
    kwargs = dict(estimator=est, features=FEATURES, classes=CLASSES, class_edges=EDGES, recipe=RECIPE,
                  task="classification", metrics={"accuracy": 0.9}, data_fingerprint="abc123",
                  study="unit", spec={"name": name}, simulated=True)
    kwargs.update(overrides)
    return export_model(tmp_path / f"{name}.wbm", **kwargs)
