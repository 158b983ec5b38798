"""Corrected resampled t-test: hand computation, reduction to the paired t-test, edge cases."""

import math

import numpy as np
import pytest
from scipy import stats

from workbench.errors import UserError
from workbench.stats import TTestResult, corrected_ttest

# Two repeats of 3-fold CV: n = 6 paired results, n_test / n_train = 1 / (3 - 1) = 1/2.
A = [0.80, 0.85, 0.78, 0.82, 0.84, 0.79]
B = [0.78, 0.80, 0.79, 0.77, 0.80, 0.76]


def hand_corrected_t(a, b, ratio):
    """Nadeau & Bengio's statistic with plain arithmetic, step by step."""
    d = [x - y for x, y in zip(a, b, strict=True)]
    n = len(d)
    mean = sum(d) / n
    var = sum((v - mean) ** 2 for v in d) / (n - 1)
    t = mean / math.sqrt((1 / n + ratio) * var)
    p = 2 * stats.t.sf(abs(t), n - 1)
    return t, p, mean, var


def test_matches_hand_computation():
    t, p, mean, var = hand_corrected_t(A, B, 1 / 2)
    # The same numbers written out: d = [.02, .05, -.01, .05, .04, .03], mean .03,
    # squared deviations sum to .0026, var = .0026 / 5, correction 1/6 + 1/2 = 2/3.
    assert mean == pytest.approx(0.03, abs=1e-15)
    assert var == pytest.approx(0.0026 / 5, abs=1e-15)
    assert t == pytest.approx(0.03 / math.sqrt(2 / 3 * 0.0026 / 5), rel=1e-12)

    res = corrected_ttest(A, B, n_folds=3)
    assert isinstance(res, TTestResult)
    assert res.t == pytest.approx(t, abs=1e-10)
    assert res.p_value == pytest.approx(p, abs=1e-10)
    assert res.df == 5
    assert res.n == 6
    assert res.correction == 0.5
    assert res.mean_diff == pytest.approx(0.03, abs=1e-12)
    assert res.std_diff == pytest.approx(math.sqrt(var), abs=1e-12)
    half = stats.t.ppf(0.975, 5) * math.sqrt((1 / 6 + 1 / 2) * var)
    assert res.ci_low == pytest.approx(0.03 - half, abs=1e-12)
    assert res.ci_high == pytest.approx(0.03 + half, abs=1e-12)


def test_ways_of_sizing_the_correction_agree():
    by_folds = corrected_ttest(A, B, n_folds=3)
    by_ratio = corrected_ttest(A, B, test_train_ratio=0.5)
    by_sizes = corrected_ttest(A, B, n_train=40, n_test=20)
    # Weka: summed test sizes over summed train sizes.
    by_fold_sizes = corrected_ttest(A, B, n_train=[40, 41, 39] * 2, n_test=[20, 19, 21] * 2)
    for other in (by_ratio, by_sizes, by_fold_sizes):
        assert other.t == pytest.approx(by_folds.t, rel=1e-12)
        assert other.p_value == pytest.approx(by_folds.p_value, rel=1e-12)


def test_2d_matrix_is_flattened():
    flat = corrected_ttest(A, B, n_folds=3)
    matrix = corrected_ttest(np.reshape(A, (2, 3)), np.reshape(B, (2, 3)), n_folds=3)
    assert matrix == flat


def test_uncorrected_equals_scipy_ttest_rel():
    rng = np.random.default_rng(0)
    for n in (2, 3, 10, 100):
        a = rng.random(n)
        b = a + rng.normal(0.01, 0.05, n)
        ours = corrected_ttest(a, b, corrected=False)
        ref = stats.ttest_rel(a, b)
        # Same formula; only the order of floating-point operations may differ.
        assert ours.t == pytest.approx(ref.statistic, rel=1e-12, abs=0)
        assert ours.p_value == pytest.approx(ref.pvalue, rel=1e-12, abs=0)
        assert ours.df == ref.df
        assert ours.correction == 0.0
        ci = ref.confidence_interval(0.95)
        assert (ours.ci_low, ours.ci_high) == pytest.approx((ci.low, ci.high), rel=1e-12)


def test_correction_makes_test_more_conservative():
    plain = corrected_ttest(A, B, corrected=False)
    corr = corrected_ttest(A, B, n_folds=3)
    assert abs(corr.t) < abs(plain.t)
    assert corr.p_value > plain.p_value
    assert corr.ci_high - corr.ci_low > plain.ci_high - plain.ci_low


def test_zero_variance_follows_weka():
    same = corrected_ttest([0.8, 0.9, 0.7], [0.8, 0.9, 0.7], n_folds=3)
    assert (same.t, same.p_value, same.mean_diff) == (0.0, 1.0, 0.0)
    # Constant non-zero difference (with float rounding noise in the subtraction).
    up = corrected_ttest([0.9, 0.8, 0.7], [0.8, 0.7, 0.6], n_folds=3)
    assert up.t == math.inf and up.p_value == 0.0 and up.std_diff == 0.0
    down = corrected_ttest([0.8, 0.7, 0.6], [0.9, 0.8, 0.7], n_folds=3)
    assert down.t == -math.inf and down.p_value == 0.0
    # 0.1 + 0.2 != 0.3 in floating point: still "all differences zero".
    noise = corrected_ttest([0.3, 0.3], [0.1 + 0.2, 0.1 + 0.2], n_folds=2)
    assert noise.p_value == 1.0


@pytest.mark.parametrize(
    ("a", "b", "kwargs", "match"),
    [
        ([0.1, 0.2, 0.3], [0.1, 0.2], {"n_folds": 3}, r"'a' and 'b'.*same shape"),
        ([0.1], [0.2], {"n_folds": 3}, r"at least 2"),
        ([0.1, float("nan")], [0.2, 0.3], {"n_folds": 3}, r"'a'.*finite.*position 1"),
        ([0.1, 0.2], [0.2, float("inf")], {"n_folds": 3}, r"'b'.*finite"),
        ([0.1, 0.2], [0.2, 0.3], {}, r"exactly one of"),
        ([0.1, 0.2], [0.2, 0.3], {"n_folds": 2, "test_train_ratio": 1.0}, r"exactly one of"),
        ([0.1, 0.2], [0.2, 0.3], {"n_folds": 1}, r"'n_folds'.*>= 2"),
        ([0.1, 0.2], [0.2, 0.3], {"test_train_ratio": -1}, r"'test_train_ratio'"),
        ([0.1, 0.2], [0.2, 0.3], {"n_train": 10}, r"'n_train' and 'n_test'"),
        ([0.1, 0.2], [0.2, 0.3], {"n_train": [10, 10], "n_test": [5]}, r"same number of entries"),
        ([0.1, 0.2], [0.2, 0.3], {"n_folds": 2, "confidence": 1.5}, r"'confidence'"),
        (["x", "y"], [0.2, 0.3], {"n_folds": 2}, r"'a'.*numeric"),
    ],
)
def test_bad_input_names_the_parameter(a, b, kwargs, match):
    with pytest.raises(UserError, match=match):
        corrected_ttest(a, b, **kwargs)
