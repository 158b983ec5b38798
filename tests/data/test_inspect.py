"""workbench.data.inspect: what ``workbench init`` guesses from a table or a folder of runs."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from workbench.data.inspect import class_order
from workbench.data.survey import inspect_path
from workbench.errors import DataError


def test_continuous_slip_with_runs_is_a_grouped_regression(tmp_path):
    n = 40
    frame = pd.DataFrame({"session": np.repeat(["a", "b", "c", "d"], n // 4), "time": np.tile(np.arange(10) / 20, 4),
                          "f": np.arange(n, dtype=float), "wheel_slip": np.linspace(-20, 130, n)})
    frame.to_csv(tmp_path / "t.csv", index=False)
    s = inspect_path(tmp_path / "t.csv")
    assert (s.target, s.task, s.group, s.n_groups, s.time) == ("wheel_slip", "regression", "session", 4, "time")
    assert s.features == ("f",) and s.target_range == (-20.0, 130.0)
    assert s.rate_hz == pytest.approx(20.0)


def test_class_target_order_and_flags(tmp_path):
    frame = pd.DataFrame({"f": np.arange(9.0), "label": ["high", "low", "moderate"] * 3})
    frame.to_csv(tmp_path / "t.csv", index=False)
    s = inspect_path(tmp_path / "t.csv")
    assert s.task == "classification" and s.classes == ("low", "moderate", "high") and s.ordered
    assert s.class_counts == {"low": 3, "moderate": 3, "high": 3} and s.group is None
    s = inspect_path(tmp_path / "t.csv", target="f", task="regression")
    assert s.target == "f" and s.task == "regression"
    with pytest.raises(DataError, match="--target 'lable' is not a column; did you mean 'label'"):
        inspect_path(tmp_path / "t.csv", target="lable")
    subset = inspect_path(tmp_path / "t.csv", classes=("high", "low"))
    assert subset.classes == ("high", "low") and subset.other_classes == "drop"
    assert subset.class_counts == {"high": 3, "low": 3} and any("'moderate' (3 rows)" in n for n in subset.notes)
    assert inspect_path(tmp_path / "t.csv", classes=("high", "moderate", "low")).other_classes == "error"


def test_class_order_rules():
    assert class_order(["grass", "asphalt"]) == (("asphalt", "grass"), False)
    assert class_order(["10", "9", "100"]) == (("9", "10", "100"), True)
    assert class_order(["b", "a"], declared=("b", "a", "c")) == (("b", "a"), True)


def test_raw_runs_folder_streams_and_rates(tmp_path):
    for cls in ("sand", "clay"):
        (tmp_path / cls).mkdir()
        for run in ("00", "01"):
            pd.DataFrame({"time": np.arange(100) / 100, "ax": 0.0}).to_csv(tmp_path / cls / f"imu_{run}.csv", index=False)
            pd.DataFrame({"time": np.arange(10) / 10, "cur": 1.0}).to_csv(tmp_path / cls / f"pro_{run}.csv", index=False)
    (tmp_path / "empty").mkdir()
    s = inspect_path(tmp_path)
    assert s.kind == "raw_runs" and s.classes == ("clay", "sand") and not s.ordered
    assert [(st.name, st.pattern, st.columns) for st in s.streams] == [("imu", "imu_{run}.csv", ("ax",)),
                                                                       ("pro", "pro_{run}.csv", ("cur",))]
    assert s.streams[0].rate_hz == pytest.approx(100) and s.streams[1].rate_hz == pytest.approx(10)
    assert s.runs_per_class == {"clay": 2, "sand": 2} and any("empty" in n for n in s.notes)
    assert inspect_path(tmp_path, classes=("sand",)).classes == ("sand",)


def test_unreadable_inputs_are_user_errors(tmp_path):
    with pytest.raises(DataError, match="no such file or folder"):
        inspect_path(tmp_path / "nope.csv")
    (tmp_path / "x.xlsx").write_text("x")
    with pytest.raises(DataError, match="unsupported file type '.xlsx'"):
        inspect_path(tmp_path / "x.xlsx")
    (tmp_path / "runs").mkdir()
    with pytest.raises(DataError, match="found no run files"):
        inspect_path(tmp_path / "runs")


def test_arff_nominal_declaration_sets_the_class_order(tmp_path):
    (tmp_path / "t.arff").write_text(
        "@relation t\n@attribute f numeric\n@attribute terrain {snow,ice,asphalt}\n@data\n"
        + "".join(f"{i}.5,{('asphalt', 'ice', 'snow')[i % 3]}\n" for i in range(9)))
    s = inspect_path(tmp_path / "t.arff")
    assert s.target == "terrain" and s.task == "classification"
    assert s.classes == ("snow", "ice", "asphalt") and s.ordered  # declared order, not alphabetical


def test_parquet_table(tmp_path):
    pytest.importorskip("pyarrow")
    pd.DataFrame({"run": np.repeat([1, 2, 3], 4), "slip": np.linspace(0, 50, 12), "f": 1.0}).to_parquet(
        tmp_path / "t.parquet")
    s = inspect_path(tmp_path / "t.parquet")
    assert (s.target, s.task, s.group, s.n_groups) == ("slip", "regression", "run", 3)
