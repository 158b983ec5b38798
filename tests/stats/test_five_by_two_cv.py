"""5x2cv combined F-test and Dietterich's 5x2cv t-test on a hand-computed matrix."""

import math

import numpy as np
import pytest
from scipy import stats

from workbench.errors import UserError
from workbench.stats import five_by_two_f_test, five_by_two_t_test

# p_i^(j): 5 replications x 2 folds of score differences.
P = [[0.02, 0.04], [0.01, 0.03], [0.00, 0.02], [0.03, 0.03], [0.05, 0.01]]
# By hand: replication means .03 .02 .01 .03 .03; s_i^2 = 2e-4, 2e-4, 2e-4, 0, 8e-4 (sum 14e-4);
# sum of squared differences = 78e-4.
SUM_S2 = 14e-4
SUM_P2 = 78e-4


def test_f_test_hand_matrix():
    res = five_by_two_f_test(P)
    f = SUM_P2 / (2 * SUM_S2)  # = 78 / 28
    assert res.statistic == pytest.approx(78 / 28, rel=1e-12)
    assert res.statistic == pytest.approx(f, rel=1e-12)
    assert res.df == (10, 5)
    assert res.p_value == pytest.approx(stats.f.sf(78 / 28, 10, 5), rel=1e-12)
    assert res.mean_diff == pytest.approx(0.024, abs=1e-12)
    assert res.method == "5x2cv F"


def test_t_test_hand_matrix():
    res = five_by_two_t_test(P)
    t = 0.02 / math.sqrt(SUM_S2 / 5)
    assert res.statistic == pytest.approx(t, rel=1e-12)
    assert res.df == (5,)
    assert res.p_value == pytest.approx(2 * stats.t.sf(t, 5), rel=1e-12)


def test_scores_form_equals_difference_form():
    b = np.full((5, 2), 0.7)
    a = b + np.array(P)
    assert five_by_two_f_test(a, b).statistic == pytest.approx(five_by_two_f_test(P).statistic, rel=1e-9)
    assert five_by_two_t_test(a, b).statistic == pytest.approx(five_by_two_t_test(P).statistic, rel=1e-9)


def test_zero_variance():
    zero = five_by_two_f_test(np.zeros((5, 2)))
    assert (zero.statistic, zero.p_value) == (0.0, 1.0)
    const = five_by_two_f_test(np.tile([[0.1, 0.1]], (5, 1)))
    assert const.statistic == math.inf and const.p_value == 0.0
    t = five_by_two_t_test(np.tile([[-0.1, -0.1]], (5, 1)))
    assert t.statistic == -math.inf and t.p_value == 0.0


@pytest.mark.parametrize(
    ("value", "match"),
    [
        (np.zeros((2, 5)), r"'differences'.*5 x 2.*\(2, 5\)"),
        (np.zeros(10), r"5 x 2"),
        ([[np.nan, 0]] + [[0, 0]] * 4, r"'differences'.*finite"),
    ],
)
def test_bad_shape(value, match):
    with pytest.raises(UserError, match=match):
        five_by_two_f_test(value)


def test_bad_second_matrix():
    with pytest.raises(UserError, match=r"'b'.*5 x 2"):
        five_by_two_t_test(np.zeros((5, 2)), np.zeros((5, 3)))
