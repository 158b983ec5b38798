"""Data sources: the simulated testbed dataset and user tables with continuous slip targets."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from workbench.data.sources import load_dataset, resolve_path
from workbench.engine.store import ResultStore
from workbench.errors import DataError
from workbench.study import parse_study


def _table_study(tmp_path, frame, **data):
    path = tmp_path / "t.csv"
    frame.to_csv(path, index=False)
    raw = {"name": "t", "data": {"source": "table", "path": str(path), **data}, "splits": {"n_splits": 2}}
    return parse_study(raw, str(tmp_path / "s.yaml"), {})


def test_continuous_slip_is_cleaned_and_cut_into_classes(tmp_path):
    frame = pd.DataFrame({"f": np.arange(8.0), "slip": [-5, 10, 29.9, 30, 59, 60, 100, 120]})
    labels = {"edges": [30, 60], "names": ["low", "moderate", "high"]}
    with pytest.raises(DataError, match="column 'slip', row 1: value -5 is outside \\[0, 100\\] % \\(2 such rows\\)"):
        load_dataset(_table_study(tmp_path, frame, target="slip", labels=labels, out_of_range="error"))
    cfg = _table_study(tmp_path, frame, target="slip", labels=labels, drop_out_of_range=True)
    ds = load_dataset(cfg)
    assert ds.target == "slip_class" and ds.continuous == "slip" and ds.class_edges == (30.0, 60.0)
    assert ds.frame["slip"].tolist() == [10, 29.9, 30, 59, 60, 100]
    assert ds.frame["slip_class"].astype(str).tolist() == ["low", "low", "moderate", "moderate", "high", "high"]
    assert any("dropped 2 of 8 rows" in n for n in ds.notes)


@pytest.mark.parametrize(("policy", "slip", "classes"), [
    ("keep", [-5, 10, 60, 120], ["low", "low", "high", "high"]),
    ("clip", [0, 10, 60, 100], ["low", "low", "high", "high"]),
])
def test_slip_range_policy_keeps_every_row_by_default(tmp_path, policy, slip, classes):
    frame = pd.DataFrame({"f": np.arange(4.0), "slip": [-5, 10, 60, 120]})
    labels = {"edges": [30, 60], "names": ["low", "moderate", "high"]}
    extra = {} if policy == "keep" else {"out_of_range": policy}
    ds = load_dataset(_table_study(tmp_path, frame, target="slip", labels=labels, **extra))
    assert ds.frame["slip"].tolist() == slip
    assert ds.frame["slip_class"].astype(str).tolist() == classes
    assert any("2 of 4 rows" in n and f"out_of_range: {policy}" in n for n in ds.notes)


def test_slip_range_is_declared(tmp_path):
    frame = pd.DataFrame({"f": np.arange(4.0), "slip": [-5.0, 10, 60, 120]})
    ds = load_dataset(_table_study(tmp_path, frame, target="slip", task="regression", out_of_range="drop",
                                   slip_range=[-10, 110]))
    assert ds.frame["slip"].tolist() == [-5, 10, 60]
    with pytest.raises(Exception, match="contradicts"):
        _table_study(tmp_path, frame, target="slip", drop_out_of_range=True, out_of_range="keep")


def test_all_rows_out_of_range_is_an_error(tmp_path):
    frame = pd.DataFrame({"f": [1.0, 2.0], "slip": [-1.0, 101.0]})
    cfg = _table_study(tmp_path, frame, target="slip", labels={"edges": [30, 60], "names": ["a", "b", "c"]},
                       drop_out_of_range=True)
    with pytest.raises(DataError, match="no row has a value in \\[0, 100\\]"):
        load_dataset(cfg)


def test_simulated_dataset_is_cached_and_flagged(tmp_path):
    cfg = parse_study({"name": "s", "data": {"source": "simulated_single_wheel", "runs": 2}}, "s.yaml", {})
    store = ResultStore(tmp_path)
    a = load_dataset(cfg, store=store)
    b = load_dataset(cfg, store=store)
    assert a.simulated and "simulated" in a.source and a.fingerprint == b.fingerprint
    assert {"embedded", "run", "t", "slip"} <= set(a.frame.columns)
    assert a.classes == ("low", "moderate", "high")


def test_resolve_path_relative_to_study_and_env(tmp_path, monkeypatch):
    assert resolve_path("d/x.csv", str(tmp_path / "p" / "s.yaml")) == (tmp_path / "p" / "d" / "x.csv").resolve()
    monkeypatch.setenv("WB_TEST_DIR", str(tmp_path))
    assert resolve_path("$WB_TEST_DIR/x.csv", None) == tmp_path / "x.csv"


def _timed_frame():
    return pd.DataFrame({"run": ["a"] * 4 + ["b"] * 4, "time_s": np.tile(np.arange(4) * 0.1, 2),
                         "torque": np.arange(8.0), "slip": [1.0, 2, 3, 4, 5, 6, 7, 8]})


def test_a_time_column_is_found_by_name_and_kept_out_of_the_features(tmp_path):
    ds = load_dataset(_table_study(tmp_path, _timed_frame(), target="slip", task="regression"))
    assert ds.features == ("torque",) and ds.time == "time_s" and ds.group == "run"
    assert any("'time_s' is taken as the time within a run" in n for n in ds.notes)
    ds = load_dataset(_table_study(tmp_path, _timed_frame(), target="slip", task="regression", time=False))
    assert ds.features == ("time_s", "torque") and ds.time is None
    frame = _timed_frame().rename(columns={"time_s": "clock"})
    ds = load_dataset(_table_study(tmp_path, frame, target="slip", task="regression", time="clock"))
    assert ds.features == ("torque",) and ds.time == "clock" and not any("time within" in n for n in ds.notes)


@pytest.mark.parametrize(("data", "message"), [
    ({"time": "clock"}, "data.time: no column 'clock' in the table"),
    ({"time": "time_s", "features": ["time_s", "torque"]}, "data.time: 'time_s' is also listed in data.features"),
])
def test_a_declared_time_column_must_exist_and_not_be_a_feature(tmp_path, data, message):
    with pytest.raises(DataError, match=message):
        load_dataset(_table_study(tmp_path, _timed_frame(), target="slip", task="regression", **data))


@pytest.mark.parametrize("value", [True, "", 5])
def test_data_time_must_be_a_column_name_or_false(tmp_path, value):
    from workbench.errors import ConfigError

    with pytest.raises(ConfigError, match="data.time.*expected a column name .* or false"):
        _table_study(tmp_path, _timed_frame(), target="slip", task="regression", time=value)


def test_validate_checks_a_declared_time_column(tmp_path):
    from workbench.data.preflight import check_table

    cfg = _table_study(tmp_path, _timed_frame(), target="slip", task="regression", time="clock")
    with pytest.raises(DataError, match="data.time: no column 'clock'"):
        check_table(cfg)
