"""Intervals checked against values computed by hand from the published formulas."""

import math

import pytest

from workbench.errors import UserError
from workbench.stats.intervals import corrected_cv_interval, t_interval, wilson_interval


def test_wilson_eight_of_ten_by_hand():
    # z = 1.959964, p = 0.8, n = 10: centre (p + z^2/2n) / (1 + z^2/n) = 0.716740,
    # half width z / (1 + z^2/n) * sqrt(p(1-p)/n + z^2/4n^2) = 0.226578.
    iv = wilson_interval(8, 10)
    assert iv.estimate == 0.8
    assert iv.low == pytest.approx(0.716740 - 0.226578, abs=2e-6)
    assert iv.high == pytest.approx(0.716740 + 0.226578, abs=2e-6)


def test_corrected_cv_interval_by_hand():
    # mean 0.8, s^2 = 0.02 / 3, variance factor 1/4 + 0.25 = 0.5, t(3, .975) = 3.182446.
    iv = corrected_cv_interval([0.8, 0.9, 0.7, 0.8], test_train_ratio=0.25)
    half = 3.182446 * math.sqrt(0.5 * 0.02 / 3)
    assert iv.estimate == pytest.approx(0.8)
    assert (iv.low, iv.high) == pytest.approx((0.8 - half, 0.8 + half), abs=1e-6)


def test_corrected_interval_wider_than_plain():
    scores = [0.81, 0.84, 0.79, 0.83, 0.80, 0.82]
    assert corrected_cv_interval(scores, 1 / 9).low < t_interval(scores).low
    assert corrected_cv_interval(scores, 0.0).low == pytest.approx(t_interval(scores).low)


def test_t_interval_single_value_is_nan_and_bad_input_named():
    assert math.isnan(t_interval([0.5]).low)
    with pytest.raises(UserError, match="successes"):
        wilson_interval(11, 10)
    with pytest.raises(UserError, match="finite"):
        t_interval([0.5, float("nan")])
    with pytest.raises(UserError, match="level"):
        t_interval([0.5, 0.6], level=1.0)


def test_range_cut_cuts_only_past_the_metric_range():
    from workbench.stats.intervals import range_cut

    assert range_cut(-1.243, 8.189, "mae") == (0.0, 8.189, ("lower",))
    assert range_cut(0.93, 1.01, "accuracy") == (0.93, 1.0, ("upper",))
    assert range_cut(-1.2, 1.3, "kappa") == (-1.0, 1.0, ("lower", "upper"))
    assert range_cut(0.2, 0.8, "kappa") == (0.2, 0.8, ())
    assert range_cut(-5.0, 5.0, "not_a_metric") == (-5.0, 5.0, ())
