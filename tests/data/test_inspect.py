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


def _continuous_slip_table(path):
    rng = np.random.default_rng(0)
    n = 60
    frame = pd.DataFrame({"trial": np.repeat(["a", "b", "c"], n // 3), "time_s": np.tile(np.arange(20) / 20, 3),
                          "torque": rng.normal(size=n), "slip_pct": np.linspace(0.5, 99.5, n)})
    frame.to_csv(path, index=False)
    return frame


def test_a_continuous_target_asked_to_be_classes_is_cut_into_the_slip_classes(tmp_path):
    """--task classification on 60 distinct slip values: three slip classes (data.labels), not 60 classes."""
    from workbench.data.sources import load_dataset
    from workbench.study import load_study
    from workbench.study_init import write_study

    _continuous_slip_table(tmp_path / "t.csv")
    s = inspect_path(tmp_path / "t.csv", task="classification")
    assert s.classes == ("low", "moderate", "high") and s.labels is not None
    # linspace(0.5, 99.5, 60): 0.5 + 99 k / 59 < 30 for k <= 17, < 60 for k <= 35
    assert s.class_counts == {"low": 18, "moderate": 18, "high": 24}
    study = write_study(s, tmp_path / "s.yaml")
    text = study.read_text()
    assert "labels: {edges: [30.0, 60.0], names: [low, moderate, high]}" in text and "classes:" not in text
    assert "time: time_s" in text and "nested_estimate: {}" in text
    ds = load_dataset(load_study(study))
    assert ds.classes == ("low", "moderate", "high") and ds.features == ("torque",) and ds.time == "time_s"


def test_a_regression_study_is_written_with_a_decision_and_the_honest_estimate(tmp_path):
    from workbench.study import load_study
    from workbench.study_init import write_study

    _continuous_slip_table(tmp_path / "t.csv")
    s = inspect_path(tmp_path / "t.csv")
    assert s.task == "regression" and s.labels is None
    cfg = load_study(write_study(s, tmp_path / "r.yaml"))
    assert list(cfg.stages)[-3:] == ["significance", "decision", "nested_estimate"]
    assert cfg.stages["significance"].metric == "rmse"
    assert cfg.stages["decision"].rope == {"rmse": 0.99}  # 1 % of the range 0.5 .. 99.5
