"""ONNX export: every convertible zoo model reproduces scikit-learn under ONNX Runtime on the default
studies' data (reduced): equal class on every test row, probabilities within 1e-5; the workbench's own
estimators are refused with an error naming the model; metadata and the CLI flag."""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np
import onnx
import pytest
from threadpoolctl import threadpool_limits

from workbench.data.sources import load_dataset
from workbench.deploy.onnx_export import PROBA_TOLERANCE, VALUE_TOLERANCE, check_parity, onnx_session, to_onnx
from workbench.errors import UserError
from workbench.evaluation.models import MODEL_INPUTS, ZOO, build_model
from workbench.study import load_study

ROOT = Path(__file__).resolve().parents[2]
#: The zoo models skl2onnx cannot convert: the workbench's own estimators, and kernel ridge.
#: ``krr`` is the workbench's KernelRidge (scikit-learn's with a mixed-precision solve, for which
#: skl2onnx has no converter either).
OWN = {"zero_r", "one_r", "c45", "weka_mlp", "bp", "ga_bp", "krr"}
#: skl2onnx has no converter for these: the regression baselines (scikit-learn's DummyRegressor,
#: mean and median); each is refused with the model's name.
NO_CONVERTER = {"zero_r_regressor", "median_regressor"}
#: Every other zoo model must convert and reproduce scikit-learn.
#: Raw-window (Rocket) models read a window tensor, not these feature tables; their refusal is
#: tested in tests/deploy/test_window_model.py.
WINDOW = set(MODEL_INPUTS)
CLASSIFIERS = [m for m, (_, task) in ZOO.items() if task == "classification" and m not in OWN | WINDOW]
REGRESSORS = [m for m, (_, task) in ZOO.items() if task == "regression" and m not in OWN | NO_CONVERTER | WINDOW]
TRAIN_ROWS = 600
TEST_ROWS = 1500


def _reduced(study: str, **data):
    config = load_study(ROOT / "pipelines" / study)
    return config.model_copy(update={"data": config.data.model_copy(update=data)})


@pytest.fixture(scope="module")
def single_wheel():
    """single_wheel_slip and regression_vs_classification share this data (simulated testbed), 2 runs."""
    return load_dataset(_reduced("single_wheel_slip.yaml", runs=2))


@pytest.fixture(scope="module")
def rover():
    return load_dataset(_reduced("rover_multi_output.yaml", drives=3, redrives=False))


def _split(ds, target_cols, seed=0):
    rng = np.random.default_rng(seed)
    order = rng.permutation(len(ds.frame))
    train, test = order[:TRAIN_ROWS], order[TRAIN_ROWS:TRAIN_ROWS + TEST_ROWS]
    X = ds.frame[list(ds.features)].to_numpy(dtype=np.float64)
    y = ds.frame[target_cols].to_numpy()
    y = y.astype(str) if target_cols in ("slip_class", "label") else y.astype(float)
    return X[train], y[train], X[test], y[test]


def _check(name, ds, target):
    X, y, X_test, _ = _split(ds, target)
    if name == "gpr":  # its ARD optimiser dominates the test time otherwise
        X, y = X[:300], y[:300]
    est = build_model(name, n_features=X.shape[1], n_classes=len(ds.classes or ()), seed=0)
    with threadpool_limits(1):  # OpenMP fits (gradient boosting) crawl on a shared, loaded machine
        est.fit(X, y)
    model = to_onnx(est, tuple(ds.features), label=name)
    report = check_parity(model, est, X_test)
    assert report["rows"] == len(X_test) > 100
    return est, model, report


@pytest.mark.parametrize("name", CLASSIFIERS)
def test_classifier_parity_on_the_single_wheel_studies(name, single_wheel):
    est, model, report = _check(name, single_wheel, "slip_class")
    assert report["label_mismatches"] == 0
    if hasattr(est, "predict_proba"):
        assert report["max_proba_diff"] <= PROBA_TOLERANCE
    else:  # SVMs without probabilities: the graph's second output is named for what it is
        assert [o.name for o in model.graph.output] == ["label", "scores"]


@pytest.mark.parametrize("name", REGRESSORS)
def test_regressor_parity_on_the_single_wheel_and_rover_studies(name, single_wheel, rover):
    for ds, target in ((single_wheel, "slip"), (rover, ["slip_x", "slip_y"])):
        if name in ("gpr", "svr") and ds is rover:
            continue  # single-output models (the rover study's targets are slip_x and slip_y)
        _, _, report = _check(name, ds, target)
        assert report["max_value_rel_diff"] <= VALUE_TOLERANCE, (name, report)


BOREALTC = Path(os.environ.get("WORKBENCH_BOREALTC_DIR") or (ROOT / ".." / "shared" / "data" / "borealtc").resolve())


@pytest.mark.slow
@pytest.mark.skipif(not BOREALTC.is_dir(), reason=f"BorealTC data not found at {BOREALTC}")
def test_classifier_parity_on_borealtc(tmp_path):
    config = load_study(ROOT / "pipelines" / "borealtc_terrain.yaml")
    data = config.data.model_copy(update={"path": str(BOREALTC), "classes": ("ASPHALT", "FLOORING", "ICE")})
    ds = load_dataset(config.model_copy(update={"data": data}))
    for name in CLASSIFIERS:
        est, _, report = _check(name, ds, "label")
        assert report["label_mismatches"] == 0, (name, report)
        if hasattr(est, "predict_proba"):
            assert report["max_proba_diff"] <= PROBA_TOLERANCE, (name, report)


@pytest.mark.parametrize("name", sorted(OWN | NO_CONVERTER))
def test_unconvertible_models_are_refused_by_name(name, single_wheel):
    est = build_model(name, n_features=4, n_classes=3, seed=0)
    if name in NO_CONVERTER:  # refused by skl2onnx, which needs a fitted model
        X, y, _, _ = _split(single_wheel, "slip")
        est.fit(X[:100], y[:100])
    why = "is the workbench's own estimator" if name in OWN else "skl2onnx cannot convert it"
    with pytest.raises(UserError, match=rf"model '{name}' \(\w+\) cannot be exported to ONNX: .*{why}.*export this "
                                         r"model as .wbm"):
        to_onnx(est, tuple(single_wheel.features), label=name)


def test_metadata_names_features_classes_and_the_input(single_wheel):
    X, y, X_test, _ = _split(single_wheel, "slip_class")
    est = build_model("svm_rbf", n_features=X.shape[1]).fit(X, y)
    model = to_onnx(est, tuple(single_wheel.features), label="svm_rbf", metadata={"study": "s", "task": "classification"})
    meta = {p.key: p.value for p in model.metadata_props}
    assert json.loads(meta["workbench.features"]) == list(single_wheel.features)
    assert json.loads(meta["workbench.classes"]) == [str(c) for c in est.classes_]
    assert meta["workbench.study"] == "s"
    session = onnx_session(model)
    (inp,) = session.get_inputs()
    assert inp.name == "features" and inp.type == "tensor(double)" and inp.shape[1] == len(single_wheel.features)
    onnx.checker.check_model(model)


@pytest.mark.slow
def test_cli_export_onnx_writes_a_checked_graph(tmp_path, monkeypatch):
    import yaml

    from workbench.cli import main

    monkeypatch.chdir(tmp_path)
    study = {
        "name": "onnx_cli", "data": {"source": "simulated_single_wheel", "runs": 3},
        "splits": {"protocol": "dev_cv_test", "n_splits": 3, "n_repeats": 1},
        "stages": {"baselines": {"models": ["zero_r", "j48", "svm_rbf"]}, "significance": {}, "decision": {}},
    }
    path = tmp_path / "onnx_cli.yaml"
    path.write_text(yaml.safe_dump(study))
    assert main(["run", str(path), "-q"]) == 0
    assert main(["export", str(path), "--format", "onnx", "-q"]) == 0
    out = tmp_path / "reports" / "onnx_cli" / "model.onnx"
    model = onnx.load(out)
    meta = {p.key: p.value for p in model.metadata_props}
    parity = json.loads(meta["workbench.parity"])
    assert parity["label_mismatches"] == 0 and parity["rows"] > 100
    assert json.loads(meta["workbench.features"]) == ["torque_abs", "var_accel_x", "var_gyro_y", "var_accel_z"]
    assert main(["export", str(path), "-q"]) == 0  # .wbm still the default
    assert (tmp_path / "reports" / "onnx_cli" / "model.wbm").exists()


@pytest.mark.parametrize("name", sorted(NO_CONVERTER))
def test_models_without_a_converter_are_refused_by_name(name, single_wheel):
    X, y, _, _ = _split(single_wheel, "slip")
    est = build_model(name, n_features=X.shape[1], seed=0).fit(X[:200], y[:200])
    with pytest.raises(UserError, match=f"model '{name}'"):
        to_onnx(est, tuple(single_wheel.features), label=name)
