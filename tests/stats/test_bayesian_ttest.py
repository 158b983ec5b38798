"""Bayesian correlated t-test: a posterior computed by hand, and baycomp's own outputs on the same cases.

The ``BAYCOMP`` figures were computed by ``baycomp`` 1.0.3 (``baycomp.two_on_single``, with numpy
2.4 / scipy 1.17) on the arrays below; baycomp is not a dependency (see the module docstring of
:mod:`workbench.stats.bayesian_ttest`), so its outputs are kept here as golden values.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from workbench.errors import UserError
from workbench.stats import bayesian_correlated_ttest, probability_not_worse


def _t4_cdf(t: float) -> float:
    """Student t distribution function with 4 degrees of freedom, closed form (no scipy).

    F(t) = 1/2 + (3/8) u (1 - u^2 / 12) with u = t / sqrt(1 + t^2 / 4).
    """
    u = t / math.sqrt(1.0 + t * t / 4.0)
    return 0.5 + 0.375 * u * (1.0 - u * u / 12.0)


# One run of 5-fold CV. d = a - b = [0.02, 0.04, 0.00, 0.02, 0.02]: mean 0.02,
# s^2 = (0 + 0.02^2 + 0.02^2 + 0 + 0) / 4 = 0.0002; n_test/n_train = 1/4;
# scale^2 = (1/5 + 1/4) * 0.0002 = 0.00009.
A = np.array([0.82, 0.84, 0.80, 0.83, 0.81])
B = np.array([0.80, 0.80, 0.80, 0.81, 0.79])


def test_posterior_of_a_small_case_equals_the_hand_computation():
    res = bayesian_correlated_ttest(A, B, rope=0.01, test_train_ratio=0.25)
    scale = math.sqrt(0.45 * 0.0002)
    assert res.mean_diff == pytest.approx(0.02, abs=1e-12)
    assert res.scale == pytest.approx(scale, rel=1e-9)
    assert res.df == 4 and res.n == 5
    p_a = 1.0 - _t4_cdf((0.01 - 0.02) / scale)      # P(mu > +rope)
    p_b = _t4_cdf((-0.01 - 0.02) / scale)           # P(mu < -rope)
    assert res.p_a_better == pytest.approx(p_a, abs=1e-9)
    assert res.p_b_better == pytest.approx(p_b, abs=1e-9)
    assert res.p_rope == pytest.approx(1.0 - p_a - p_b, abs=1e-9)
    # baycomp on the same case (one run of 5 folds: n_test/n_train = 1/4; its differences are A - B)
    left, rope_p, right = BAYCOMP["two_on_single(B, A, rope=0.01, runs=1)"]
    assert (left, rope_p, right) == pytest.approx((p_b, 1.0 - p_a - p_b, p_a), abs=1e-6)
    assert (res.p_b_better, res.p_rope, res.p_a_better) == pytest.approx((left, rope_p, right), abs=1e-6)
    # the hand figures themselves: t = -1.0541 and -3.1623
    assert p_a == pytest.approx(0.824, abs=1e-3) and p_b == pytest.approx(0.0171, abs=1e-3)


X1 = np.array([0.80, 0.82, 0.79, 0.85, 0.81])
Y1 = np.array([0.78, 0.80, 0.80, 0.79, 0.83])
X2 = np.array([0.71, 0.74, 0.69, 0.73, 0.75, 0.70, 0.72, 0.76, 0.68, 0.74])  # 2 runs of 5-fold CV
Y2 = np.array([0.73, 0.75, 0.72, 0.72, 0.78, 0.74, 0.73, 0.77, 0.71, 0.75])
#: baycomp 1.0.3 outputs (p_left, p_rope, p_right) for differences y - x.
BAYCOMP = {
    "two_on_single(B, A, rope=0.01, runs=1)": (0.017054711583704803, 0.15859578989792578, 0.8243494985183695),
    "two_on_single(X1, Y1, rope=0.01, runs=1)": (0.5708937653302595, 0.27067881146156103, 0.15842742320817949),
    "two_on_single(X2, Y2, rope=0.01, runs=2)": (0.005354009977837408, 0.18634256325193743, 0.8083034267702252),
}


@pytest.mark.parametrize("case,x,y,k", [("two_on_single(X1, Y1, rope=0.01, runs=1)", X1, Y1, 5),
                                        ("two_on_single(X2, Y2, rope=0.01, runs=2)", X2, Y2, 5)])
def test_equals_baycomp_for_k_fold(case, x, y, k):
    left, rope_p, right = BAYCOMP[case]
    res = bayesian_correlated_ttest(y, x, rope=0.01, test_train_ratio=1.0 / (k - 1))
    assert res.p_b_better == pytest.approx(left, abs=1e-6)
    assert res.p_rope == pytest.approx(rope_p, abs=1e-6)
    assert res.p_a_better == pytest.approx(right, abs=1e-6)


def test_zero_rope_equals_baycomp_two_sided():
    res = bayesian_correlated_ttest(Y2, X2, rope=0.0, test_train_ratio=0.25)
    # baycomp 1.0.3: two_on_single(X2, Y2, rope=0, runs=2) = (0.03464293008944186, 0.9653570699105581)
    assert (res.p_b_better, res.p_a_better) == pytest.approx((0.03464293008944186, 0.9653570699105581), abs=1e-6)
    assert res.p_rope == 0.0


def test_probability_not_worse_for_an_error_metric_is_oriented():
    best_mae = np.array([1.0, 1.1, 0.9, 1.0, 1.05])
    worse_mae = best_mae + np.array([0.5, 0.6, 0.4, 0.5, 0.55])
    res = probability_not_worse(best_mae, worse_mae, rope=0.1, test_train_ratio=0.25, higher_is_better=False)
    assert res.p_a_better > 0.99  # the lower-MAE model is practically better


def test_zero_variance_is_a_point_mass_and_zero_rope_has_no_equivalence():
    res = bayesian_correlated_ttest([0.9, 0.8, 0.7], [0.85, 0.75, 0.65], rope=0.01, test_train_ratio=0.5)
    assert (res.p_a_better, res.p_rope, res.p_b_better) == (1.0, 0.0, 0.0)
    res0 = bayesian_correlated_ttest(A, B, rope=0.0, test_train_ratio=0.25)
    assert res0.p_rope == 0.0 and res0.p_a_better + res0.p_b_better == pytest.approx(1.0)


def test_bad_rope_is_a_user_error():
    with pytest.raises(UserError, match="rope"):
        bayesian_correlated_ttest(A, B, rope=-0.1, test_train_ratio=0.25)
