"""The raw window tensor: the same rows as the features, each window where its row says."""

from __future__ import annotations

from functools import lru_cache

import numpy as np
import pandas as pd
import pytest

from workbench.data.runs import AlignedRun
from workbench.data.sources import simulated_single_wheel
from workbench.data.window_tensor import flat_names, tensor_from_windows, trailing_tensor
from workbench.data.windows import RunExtent, make_windows
from workbench.errors import DataError
from workbench.study import parse_study


def _run(key, label, n, seed):
    rng = np.random.default_rng(seed)
    data = pd.DataFrame({"a": rng.normal(size=n), "b": np.arange(n, dtype=float)})
    return AlignedRun(key, label, key, np.arange(n) / 100.0, data, {"s": 100.0}, {"a": "s", "b": "s"})


def test_tensor_from_windows_holds_each_window_samples():
    runs = [_run("x/0", "x", 700, 0), _run("y/0", "y", 1200, 1)]
    table = make_windows([RunExtent(r.key, r.label, r.n_samples, r.rate) for r in runs], length_s=1.7,
                         stride_s=0.1, per_class_stride=True, block_s=5.0)
    t = tensor_from_windows(runs, table)
    assert t.values.shape == (len(table.frame), 2, 170) and t.values.dtype == np.float32
    by = {r.key: r for r in runs}
    for i in (0, 7, len(table.frame) - 1):
        run, start = table.frame["run"].iloc[i], table.frame["start"].iloc[i]
        np.testing.assert_array_equal(t.values[i, 1], np.arange(start, start + 170, dtype=np.float32))
        np.testing.assert_allclose(t.values[i, 0], by[run].data["a"].to_numpy()[start:start + 170], rtol=1e-6)
    # Flattened channel-major, with names to match.
    np.testing.assert_array_equal(t.flat()[3, 170:], t.values[3, 1])
    assert t.names()[:2] == ("a@0", "a@1") and t.names()[170] == "b@0" == flat_names(("a", "b"), 170)[170]


def test_trailing_tensor_rejects_a_wrong_cleaning_mask():
    df = pd.DataFrame({"u": np.arange(10.0)})
    t = trailing_tensor([df], ("u",), 4, rate=100.0)
    np.testing.assert_array_equal(t.values[:, 0, -1], np.arange(3, 10))
    with pytest.raises(DataError, match="cleaning mask"):
        trailing_tensor([df], ("u",), 4, rate=100.0, keep=np.ones(3, bool))


@lru_cache(maxsize=1)
def _simulated():
    cfg = parse_study({"name": "s", "data": {"source": "simulated_single_wheel", "runs": 2}}, "s.yaml", {})
    return simulated_single_wheel(cfg.data, seed=0)


def test_simulated_windows_end_at_their_row_and_survive_cleaning():
    ds = _simulated()
    w = ds.windows
    assert w.values.shape[0] == ds.n_rows and w.channels == ("torque", "accel_x", "gyro_y", "accel_z")
    # |T| of the row's own sample is the window's last torque; var_* are the windows' population variances.
    np.testing.assert_allclose(np.abs(w.values[:, 0, -1]), ds.frame["torque_abs"], rtol=1e-5, atol=1e-4)
    for j, c in enumerate(("accel_x", "gyro_y", "accel_z"), start=1):
        np.testing.assert_allclose(w.values[:, j, :].astype(float).var(axis=1), ds.frame[f"var_{c}"],
                                   rtol=2e-3, atol=1e-6)
