"""Rocket-family window models: scaling, layout, leakage, and a shape-only problem."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from workbench.data.dataset import Dataset
from workbench.data.runs import AlignedRun
from workbench.data.splits import Fold, Splits
from workbench.data.window_features import window_feature_table
from workbench.data.window_tensor import WindowTensor, tensor_from_windows
from workbench.data.windows import RunExtent, make_windows
from workbench.estimators.rocket import ChannelScaler, RocketTransform, configure_window, rocket_pipeline
from workbench.evaluation import cross_validate
from workbench.evaluation.models import ModelSpec, build_model

# --------------------------------------------------------------------------- ChannelScaler


def test_channel_scaler_hand_computed():
    # Two windows, 2 channels x 3 samples, one tabular column in front.
    # channel 0 samples: 1 2 3 | 3 4 5 -> mean 3, population std sqrt(((4+1+0)+(0+1+4))/6) = sqrt(10/6)
    # channel 1 samples: 10 10 10 | 10 10 10 -> mean 10, std 0 -> scale 1
    X = np.array([[7.0, 1, 2, 3, 10, 10, 10],
                  [9.0, 3, 4, 5, 10, 10, 10]])
    sc = ChannelScaler(n_channels=2, length=3).fit(X)
    np.testing.assert_allclose(sc.mean_, [8.0, 3.0, 10.0])
    np.testing.assert_allclose(sc.scale_, [1.0, np.sqrt(10 / 6), 1.0])
    Z = sc.transform(X)
    np.testing.assert_allclose(Z[0], [-1.0, *((np.array([1, 2, 3]) - 3) / np.sqrt(10 / 6)), 0, 0, 0], rtol=1e-6)


def test_layout_errors_name_the_parameters():
    with pytest.raises(ValueError, match="n_channels \\* length"):
        ChannelScaler(n_channels=3, length=10).fit(np.zeros((4, 20)))
    with pytest.raises(ValueError, match="at least 9 samples"):
        RocketTransform(n_channels=1, length=5, n_kernels=84).fit(np.random.default_rng(0).normal(size=(4, 5)))
    with pytest.raises(ValueError, match="kind must be one of"):
        RocketTransform(kind="hydra", n_channels=1, length=20).fit(np.zeros((4, 20)))


def test_tabular_columns_pass_through_rocket():
    rng = np.random.default_rng(0)
    X = rng.normal(size=(12, 2 + 2 * 30))
    tr = RocketTransform(n_kernels=168, n_channels=2, length=30, random_state=0).fit(X)
    out = tr.transform(X)
    np.testing.assert_allclose(out[:, :2], X[:, :2].astype(np.float32))
    assert out.shape[1] == tr.n_features_out_ > 2


def test_same_seed_same_features():
    rng = np.random.default_rng(1)
    X = rng.normal(size=(10, 3 * 40))
    a = RocketTransform(n_kernels=168, n_channels=3, length=40, random_state=5).fit(X).transform(X)
    b = RocketTransform(n_kernels=168, n_channels=3, length=40, random_state=5).fit(X).transform(X)
    np.testing.assert_array_equal(a, b)


# --------------------------------------------------------------------------- leakage


def _tiny_window_dataset(n=60, channels=2, length=24, seed=0) -> Dataset:
    rng = np.random.default_rng(seed)
    y = np.array(["a", "b"] * (n // 2), object)
    values = rng.normal(size=(n, channels, length)).astype(np.float32)
    values[y == "b", 0, :] += np.linspace(-1, 1, length, dtype=np.float32)
    # Row id written into the first sample of channel 1: a fit can be traced to the rows it saw.
    values[:, 1, 0] = np.arange(n)
    frame = pd.DataFrame({"f0": values[:, 0].mean(axis=1).astype(float), "label": pd.Categorical(y),
                          "run": np.arange(n) // 6})
    return Dataset(frame=frame, features=("f0",), target="label", task="classification", fingerprint="t",
                   source="test", classes=("a", "b"), group="run",
                   windows=WindowTensor(values, ("c0", "c1"), 100.0))


@pytest.mark.parametrize("name", ["minirocket", "minirocket_features"])
def test_rocket_transform_and_scaling_never_see_test_fold_rows(monkeypatch, name):
    ds = _tiny_window_dataset()
    n = ds.n_rows
    rows = np.arange(n)
    folds = tuple(Fold(repeat=0, fold=k, train=rows[rows % 3 != k], test=rows[rows % 3 == k]) for k in range(3))
    splits = Splits(protocol="test", folds=folds, n_rows=n, n_splits=3, n_repeats=1, pool=rows)
    seen: dict[str, list[set]] = {"channels": [], "rocket": []}
    p_tab = 0 if name == "minirocket" else 1
    length = ds.windows.length
    chan_fit, rocket_fit = ChannelScaler.fit, RocketTransform.fit

    def ids(X):
        return set(np.rint(np.asarray(X)[:, p_tab + length]).astype(int).tolist())

    def spy_channels(self, X, y=None):
        seen["channels"].append(ids(X))
        return chan_fit(self, X, y)

    def spy_rocket(self, X, y=None):
        # After ChannelScaler the marker is standardised: undo it with the fitted scaler's numbers.
        seen["rocket"].append(np.asarray(X)[:, p_tab + length].copy())
        return rocket_fit(self, X, y)

    monkeypatch.setattr(ChannelScaler, "fit", spy_channels)
    monkeypatch.setattr(RocketTransform, "fit", spy_rocket)
    spec = ModelSpec(name=name, params={"rocket__n_kernels": 168})
    fs = cross_validate(spec, ds, splits, seed=0)
    assert len(seen["channels"]) == len(folds) == len(seen["rocket"])
    for fold, got, z in zip(folds, seen["channels"], seen["rocket"], strict=True):
        assert got == set(fold.train.tolist())
        assert not got & set(fold.test.tolist())
        # The transform was fitted on the scaled training rows, in order: the marker column is an
        # affine image (the channel's scaling) of the training row ids, and of nothing else.
        assert len(z) == len(fold.train)
        a, b = np.polyfit(fold.train.astype(float), z.astype(float), 1)
        np.testing.assert_allclose(z, a * fold.train + b, atol=1e-4)
        assert a > 0
    assert fs.metrics["accuracy"].shape == (3,)


def test_scaler_statistics_are_the_training_rows_only():
    ds = _tiny_window_dataset()
    train = np.arange(0, 40)
    est = build_model(ModelSpec(name="minirocket", params={"rocket__n_kernels": 168}), n_features=48, n_classes=2,
                      seed=0, window=(2, ds.windows.length))
    X = ds.windows.flat()
    est.fit(X[train], ds.y[train])
    v = ds.windows.values[train]
    np.testing.assert_allclose(est.named_steps["channels"].mean_, v.mean(axis=(0, 2)), rtol=1e-5)
    assert est.named_steps["channels"].mean_[1] == pytest.approx(np.mean(v[:, 1, :]), rel=1e-5)


def test_window_model_without_windows_is_a_config_error():
    from workbench.errors import ConfigError

    with pytest.raises(ConfigError, match="reads raw windows"):
        build_model("minirocket", n_features=3, n_classes=2)


# --------------------------------------------------------------------------- shape-only classes


def _sawtooth_runs(rng, n_runs=3, seconds=12.0, fs=100.0):
    """Class ``up`` is a rising sawtooth, ``down`` the same signal reversed in time.

    Time reversal keeps every sample value (so mean, variance, skew, kurtosis, min, max, rms of a
    window agree in distribution) and the magnitude spectrum (so Welch band powers and the
    spectral centroid agree): the classes differ only in the *shape* of each period.
    """
    runs = []
    n = int(seconds * fs)
    period = 25
    for label in ("up", "down"):
        for r in range(n_runs):
            phase = rng.integers(period)
            saw = ((np.arange(n) + phase) % period) / period - 0.5
            saw = saw if label == "up" else saw[::-1]
            data = pd.DataFrame({"x": saw + 0.05 * rng.normal(size=n), "z": 0.3 * rng.normal(size=n)})
            runs.append(AlignedRun(f"{label}/{r}", label, str(r), np.arange(n) / fs, data, {"s": fs},
                                   {"x": "s", "z": "s"}))
    return runs


@pytest.mark.slow
def test_rocket_separates_shape_only_classes_that_window_statistics_cannot():
    from sklearn.ensemble import HistGradientBoostingClassifier
    from sklearn.model_selection import GroupKFold, cross_val_predict

    rng = np.random.default_rng(0)
    runs = _sawtooth_runs(rng)
    table = make_windows([RunExtent(r.key, r.label, r.n_samples, r.rate) for r in runs], length_s=1.0, stride_s=0.25)
    feats = window_feature_table(runs, table, ["mean", "std", "skew", "kurtosis", "rms", "min", "max",
                                               "welch_bands", "spectral_centroid"],
                                 spectral_channels=("x", "z"), bands=((0, 2), (2, 5), (5, 10), (10, 20), (20, 50)))
    y = table.frame["label"].to_numpy()
    groups = table.frame["run"].to_numpy()
    cv = GroupKFold(n_splits=3)
    stats_pred = cross_val_predict(HistGradientBoostingClassifier(random_state=0), feats.to_numpy(), y,
                                   groups=groups, cv=cv)
    tensor = tensor_from_windows(runs, table)
    est = configure_window(rocket_pipeline("minirocket", n_kernels=840, random_state=0), tensor.n_channels,
                           tensor.length)
    rocket_pred = cross_val_predict(est, tensor.flat(), y, groups=groups, cv=cv)
    stats_acc = float(np.mean(stats_pred == y))
    rocket_acc = float(np.mean(rocket_pred == y))
    assert rocket_acc >= 0.95, rocket_acc
    assert stats_acc <= 0.65, stats_acc
