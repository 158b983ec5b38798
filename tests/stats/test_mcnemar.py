"""McNemar's test on hand-made 2x2 tables."""

import math

import numpy as np
import pytest

from workbench.errors import UserError
from workbench.stats import mcnemar_from_counts, mcnemar_test


def _predictions(n00, b, c, n11):
    """Truth and two prediction vectors with the given 2x2 table (n00: both right)."""
    y = np.zeros(n00 + b + c + n11, dtype=int)
    right, wrong = 0, 1
    pred_a = np.array([right] * n00 + [right] * b + [wrong] * c + [wrong] * n11)
    pred_b = np.array([right] * n00 + [wrong] * b + [right] * c + [wrong] * n11)
    return y, pred_a, pred_b


def test_exact_binomial_hand_case():
    y, pa, pb = _predictions(30, 2, 7, 5)
    res = mcnemar_test(y, pa, pb)
    # b + c = 9 < 25 -> exact: p = 2 * P[Bin(9, 1/2) <= 2] = 2 * (1 + 9 + 36) / 2**9.
    assert (res.b, res.c, res.n, res.method) == (2, 7, 44, "exact")
    assert res.statistic == 2
    assert res.p_value == pytest.approx(2 * (1 + 9 + 36) / 512, abs=1e-12)


def test_chi2_with_continuity_correction_hand_case():
    y, pa, pb = _predictions(50, 10, 25, 15)
    res = mcnemar_test(y, pa, pb)
    # b + c = 35 >= 25 -> chi2 = (|10 - 25| - 1)^2 / 35 = 196 / 35 = 5.6, 1 df:
    # P[chi2_1 > x] = erfc(sqrt(x / 2)).
    assert (res.b, res.c, res.method) == (10, 25, "chi2_corrected")
    assert res.statistic == pytest.approx(5.6, abs=1e-12)
    assert res.p_value == pytest.approx(math.erfc(math.sqrt(5.6 / 2)), abs=1e-12)


def test_method_can_be_forced():
    assert mcnemar_from_counts(10, 25, exact=True).method == "exact"
    plain = mcnemar_from_counts(2, 7, exact=False, correction=False)
    assert plain.method == "chi2"
    assert plain.statistic == pytest.approx(25 / 9)
    assert mcnemar_from_counts(24, 0).method == "exact"
    assert mcnemar_from_counts(25, 0).method == "chi2_corrected"


def test_string_labels_and_direction():
    y = np.array(["low", "high", "low", "high"])
    res = mcnemar_test(y, ["low", "high", "low", "high"], ["high", "high", "high", "low"])
    assert (res.b, res.c) == (3, 0)


def test_degenerate_tables_give_p_one():
    none = mcnemar_from_counts(0, 0, n=10)
    assert (none.statistic, none.p_value, none.n) == (0.0, 1.0, 10)
    tie = mcnemar_from_counts(20, 20)
    assert tie.method == "chi2_corrected" and tie.p_value == 1.0 and tie.statistic == 0.0


@pytest.mark.parametrize(
    ("args", "match"),
    [
        (([0, 1, 0], [0, 1], [0, 1, 1]), r"'y_true', 'pred_a', 'pred_b'.*lengths 3, 2 and 3"),
        (([], [], []), r"at least one"),
        (([0.0, np.nan], [0, 1], [0, 1]), r"'y_true'.*NaN at position 1"),
    ],
)
def test_bad_input(args, match):
    with pytest.raises(UserError, match=match):
        mcnemar_test(*args)


def test_bad_counts():
    with pytest.raises(UserError, match=r"'b'.*non-negative integer"):
        mcnemar_from_counts(-1, 3)
    with pytest.raises(UserError, match=r"'n'"):
        mcnemar_from_counts(3, 3, n=2)
