"""The end-to-end bench's nested-estimate ratio (issue #17 budget), on a hand-computed manifest record."""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_end_to_end import nested_ratio, report_nested_ratio  # noqa: E402


def test_nested_ratio_hand_computed():
    rec = {"stages": {"eda": {"seconds": 10.0, "cache_hit": False}, "baselines": {"seconds": 30.0, "cache_hit": False},
                      "nested_estimate": {"seconds": 25.0, "cache_hit": False}}}
    r = nested_ratio(rec)
    assert r["nested_s"] == 25.0 and r["rest_s"] == 40.0 and r["ratio"] == 0.625 and not r["within_budget"]
    rec["stages"]["nested_estimate"]["seconds"] = 20.0
    assert nested_ratio(rec)["within_budget"]  # 20 / 40 = 0.5: at the budget
    assert nested_ratio({"stages": {"eda": {"seconds": 1.0, "cache_hit": False}}}) is None


def test_report_ratio_is_the_run_over_the_run_without_its_nested_estimates():
    nested = {"nested_s": 30.0, "rest_s": 60.0, "ratio": 0.5}
    cold = {"wall_s": 150.0, "studies": {"a": {"nested_ratio": nested}, "b": {"nested_ratio": {**nested, "nested_s": 20.0}},
                                         "c": {"nested_ratio": None}}}
    r = report_nested_ratio(cold)
    assert r["nested_s"] == 50.0 and r["ratio"] == 1.5 and r["within_budget"]  # 150 / (150 - 50): at the budget
    cold["wall_s"] = 140.0
    assert report_nested_ratio(cold)["ratio"] == round(140 / 90, 3) and not report_nested_ratio(cold)["within_budget"]
    assert report_nested_ratio({"wall_s": 10.0, "studies": {"c": {"nested_ratio": None}}}) is None
