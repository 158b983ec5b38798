"""Misleading-figure warnings: each check on a hand-made case."""

from __future__ import annotations

import math

import numpy as np
import pytest

from workbench.report import misleading


def test_accuracy_without_a_class_hand_computed():
    # rows = true a, b, c; dropping 'c' leaves (5 + 3) correct of (5 + 1 + 0) + (2 + 3 + 1) = 12 rows
    cm = np.array([[5, 1, 0], [2, 3, 1], [0, 4, 0]])
    assert misleading.accuracy_without(cm, ("a", "b", "c"), ["c"]) == pytest.approx(8 / 12)
    assert math.isnan(misleading.accuracy_without(cm, ("a", "b", "c"), ["a", "b", "c"]))


def test_single_run_classes_and_their_warning_names_the_run_and_the_other_accuracy():
    y = np.array(["a", "a", "b", "b", "c", "c"])
    runs = np.array([1, 2, 1, 2, 3, 3])
    only = misleading.single_run_classes(y, runs, ("a", "b", "c"))
    assert only == {"c": "3"}
    cm = np.array([[2, 0, 0], [1, 1, 0], [0, 2, 0]])
    (w,) = misleading.single_run_class_warnings(only, "run", cm, ("a", "b", "c"))
    assert w["kind"] == "single_run_class" and "'c'" in w["message"] and "'3'" in w["message"]
    assert "accuracy on the other classes: 0.750" in w["message"]


def test_row_level_folds_on_data_with_runs():
    runs = np.repeat([0, 1, 2], 4)
    assert misleading.row_level_folds(runs, "run", "repeated_kfold", grouped=False)[0]["kind"] == "row_level_folds"
    assert misleading.row_level_folds(runs, "run", "group_kfold", grouped=True) == []
    assert "blocks of one run" in misleading.row_level_folds(runs, "run", "block_kfold", grouped=True)[0]["message"]
    assert misleading.row_level_folds(None, None, "repeated_kfold", grouped=False) == []
    assert misleading.row_level_folds(np.zeros(5), "run", "repeated_kfold", grouped=False) == []  # one run only


def test_bands_above_the_nyquist_rate_of_a_stream():
    bands = [[0, 2], [2, 5], [20, 50]]
    assert misleading.above_nyquist(bands, {"imu": 100.0}, ["imu"]) == []  # 50 Hz = Nyquist of 100 Hz: allowed
    (w,) = misleading.above_nyquist(bands, {"imu": 100.0, "pro": 6.5}, ["imu", "pro"])
    assert "'pro'" in w["message"] and "[20, 50]" in w["message"] and "[2, 5]" in w["message"]
    assert "[0, 2]" not in w["message"]  # 2 Hz < 3.25 Hz


def test_low_power_below_ten_paired_results():
    assert misleading.low_power(5, ["eda", "significance"])[0]["kind"] == "low_power"
    assert misleading.low_power(10, ["significance"]) == []
    assert misleading.low_power(3, ["eda"]) == []  # no paired test in the study
