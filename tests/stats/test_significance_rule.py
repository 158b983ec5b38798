"""Weka's boundary (p <= alpha is significant) and its correction term (total test / total train)."""

import math

import numpy as np
import pytest

from workbench.data.splits import Fold, Splits
from workbench.stats import all_pairs, corrected_ttest, is_significant, rank_models


def test_boundary_is_significant():
    assert is_significant(0.05, 0.05) is True
    assert is_significant(0.05 + 1e-12, 0.05) is False
    assert is_significant(float("nan"), 0.05) is False
    assert is_significant(np.array([0.01, 0.05, 0.2, np.nan]), 0.05).tolist() == [True, True, False, False]


def _fixed_test(p):
    class Result:
        p_value = p
        statistic = 1.0
        mean_diff = 1.0

    return lambda a, b: Result()


def test_all_pairs_and_best_group_use_the_boundary():
    scores = {"a": [0.9, 0.8], "b": [0.7, 0.6]}
    at = all_pairs(scores, _fixed_test(0.05), alpha=0.05, correction="none")
    assert at["significant"].tolist() == [True] and at["winner"].tolist() == ["a"]
    above = all_pairs(scores, _fixed_test(0.0500001), alpha=0.05, correction="none")
    assert above["significant"].tolist() == [False]
    table = rank_models(scores, _fixed_test(0.05), alpha=0.05, correction="none")
    assert table.loc["b", "in_best_group"] == False  # noqa: E712 - p = alpha: significantly worse


def test_corrected_ttest_by_hand_with_unequal_folds():
    # d = 3, 1, 2: mean 2, variance 1; n_test/n_train = (4+3+2)/(8+9+10) = 1/3 (the mean of the
    # per-fold ratios would be 0.344). se = sqrt((1/3 + 1/3) * 1), t = 2 / sqrt(2/3) = sqrt(6);
    # Student t with 2 df: two-sided p = 1 - t / sqrt(t^2 + 2) = 1 - sqrt(3)/2.
    res = corrected_ttest([3.0, 1.0, 2.0], [0.0, 0.0, 0.0], n_train=[8, 9, 10], n_test=[4, 3, 2])
    assert res.correction == pytest.approx(1 / 3, abs=1e-15)
    assert res.t == pytest.approx(math.sqrt(6), abs=1e-12)
    assert res.p_value == pytest.approx(1 - math.sqrt(3) / 2, abs=1e-12)


def test_splits_ratio_is_total_test_over_total_train():
    rows = np.arange(12)
    folds = (Fold(0, 0, rows[:8], rows[8:]), Fold(0, 1, rows[3:], rows[:3]), Fold(0, 2, rows[2:], rows[:2]))
    splits = Splits(protocol="repeated_kfold", folds=folds, n_rows=12, n_splits=3, n_repeats=1, pool=rows)
    assert splits.test_train_ratio == pytest.approx((4 + 3 + 2) / (8 + 9 + 10), abs=1e-15)
