"""Raw-window (MiniRocket) models through export, load, predict and stream."""

from __future__ import annotations

from functools import lru_cache

import numpy as np
import pandas as pd
import pytest
import skops.io as sio

from workbench.data.window_tensor import flat_names, trailing_tensor
from workbench.deploy import export_model
from workbench.deploy.artefact import is_allowed_type, load_model
from workbench.deploy.commands import replay
from workbench.deploy.window_stream import OnlineWindowEstimator, window_feature_frame, window_layout
from workbench.errors import ArtefactError, DataError
from workbench.estimators.rocket import configure_window, rocket_pipeline
from workbench.sim.single_wheel import simulate_runs

CHANNELS = ("torque", "accel_x", "gyro_y", "accel_z")
W = 30


@lru_cache(maxsize=1)
def _fitted():
    runs = simulate_runs(2, seed=3)
    tensor = trailing_tensor(runs, CHANNELS, W, rate=100.0)
    slip = np.concatenate([r["slip"].to_numpy()[W - 1:] for r in runs])
    y = np.asarray(["low", "moderate", "high"], object)[np.digitize(slip, (30.0, 60.0))]
    rows = np.arange(0, len(y), 7)  # a small training set keeps the test fast
    est = configure_window(rocket_pipeline("minirocket", n_kernels=168, random_state=0), len(CHANNELS), W)
    est.fit(tensor.flat()[rows], y[rows])
    return est


@pytest.fixture(scope="module")
def artefact(tmp_path_factory):
    path = tmp_path_factory.mktemp("wbm") / "rocket.wbm"
    return export_model(path, estimator=_fitted(), features=flat_names(CHANNELS, W), classes=("low", "moderate", "high"),
                        task="classification", study="test")


def test_layout_is_read_back_from_the_feature_names():
    assert window_layout(flat_names(("a", "b"), 3)) == (("a", "b"), 3, 0)
    assert window_layout(("f1", *flat_names(("a",), 4))) == (("a",), 4, 1)
    assert window_layout(("f1", "f2")) is None
    assert window_layout(("a@0", "a@2")) is None  # not a contiguous window


def test_only_the_exact_aeon_transform_types_are_allowed():
    assert is_allowed_type("aeon.transformations.collection.convolution_based._minirocket.MiniRocket")
    assert is_allowed_type("aeon.transformations.collection.convolution_based._multirocket.MultiRocket")
    assert not is_allowed_type("aeon.transformations.collection.convolution_based._rocket.Rocket")
    assert not is_allowed_type("aeon.utils.validation.check_n_jobs")


def test_export_load_and_predict_equal_the_fitted_pipeline(artefact):
    model = load_model(artefact)
    assert "aeon.transformations.collection.convolution_based._minirocket.MiniRocket" in model.manifest["trusted_types"]
    run = simulate_runs(1, seed=9)[0].iloc[:300]
    table, last = window_feature_frame(model, run)
    assert len(table) == len(run) - W + 1 and last[0] == W - 1
    expected = _fitted().predict(table.to_numpy())
    np.testing.assert_array_equal(model.predict_table(table)["class"].to_numpy(), expected)


def test_a_payload_with_another_aeon_type_is_refused(tmp_path):
    from aeon.transformations.collection.convolution_based import Rocket

    est = _fitted()
    bad = sio.dumps(Rocket(n_kernels=10, random_state=0).fit(np.zeros((3, 1, 20), np.float32) + np.arange(20)))
    assert any("_rocket.Rocket" in t for t in sio.get_untrusted_types(data=bad))
    path = export_model(tmp_path / "ok.wbm", estimator=est, features=flat_names(CHANNELS, W),
                        classes=("low", "moderate", "high"))
    import workbench.deploy.artefact as art

    with pytest.raises(ArtefactError, match="not on the allow-list"):
        art._check_types(sio.get_untrusted_types(data=bad), str(path))


def test_stream_equals_batch_and_resets_between_runs(artefact):
    model = load_model(artefact)
    runs = [r.iloc[:120] for r in simulate_runs(2, seed=5)]  # 91 estimates per run keep the test fast
    both = pd.concat(runs, ignore_index=True)
    out = replay(model, both)
    table, _ = window_feature_frame(model, both)
    assert len(out) == len(table) == sum(len(r) - W + 1 for r in runs)
    np.testing.assert_array_equal(out["class"].to_numpy(), model.predict_table(table)["class"].to_numpy())
    first = out.groupby("run")["index"].min().to_numpy()
    np.testing.assert_array_equal(first, [W - 1, W - 1])


def test_stream_rejects_a_short_sample(artefact):
    est = OnlineWindowEstimator(load_model(artefact))
    assert est.columns == CHANNELS and est.n_window == W
    with pytest.raises(DataError, match="expected 4"):
        est.update([1.0, 2.0])


def test_the_feature_estimator_points_a_window_model_to_the_window_estimator(artefact):
    from workbench.deploy.online import OnlineSlipEstimator

    with pytest.raises(ArtefactError, match="OnlineWindowEstimator"):
        OnlineSlipEstimator(load_model(artefact))


def test_onnx_export_refuses_a_window_model_by_name():
    from workbench.deploy.onnx_export import to_onnx
    from workbench.errors import UserError

    with pytest.raises(UserError, match=r"model 'minirocket' .*cannot be exported to ONNX: .*workbench's own estimator"):
        to_onnx(_fitted(), flat_names(CHANNELS, W), label="minirocket")
