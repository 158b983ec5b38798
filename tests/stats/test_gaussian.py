"""gaussian_class_probabilities on hand-computed cases."""

import numpy as np
import pytest

from workbench.stats.gaussian import gaussian_class_probabilities


def test_hand_computed_standard_normal():
    # N(0, 1) cut at -1 and 1: Phi(-1) = 0.158655, Phi(1) - Phi(-1) = 0.682689
    p = gaussian_class_probabilities(np.array([0.0]), np.array([1.0]), [-1.0, 1.0])
    assert p[0] == pytest.approx([0.158655, 0.682689, 0.158655], abs=1e-6)
    # N(12, 2^2) cut at 10 and 20: Phi(-1) = 0.158655 below, Phi(4) - Phi(-1) = 0.841313, 1 - Phi(4) = 3.17e-5
    p = gaussian_class_probabilities(np.array([12.0]), np.array([2.0]), [10.0, 20.0])
    assert p[0] == pytest.approx([0.158655, 0.841313, 3.167e-5], abs=1e-6)
    assert p.sum(axis=1) == pytest.approx([1.0])


def test_zero_std_is_a_point_mass_lower_edge_inclusive():
    p = gaussian_class_probabilities(np.array([5.0, 10.0, 25.0]), np.zeros(3), [10.0, 20.0])
    assert p.tolist() == [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
    # the same class numpy.digitize gives (the discretised regressors' convention)
    assert np.argmax(p, axis=1).tolist() == np.digitize([5.0, 10.0, 25.0], [10.0, 20.0]).tolist()


def test_infinite_mean_and_nan_rows():
    p = gaussian_class_probabilities(np.array([np.inf, 1.0, np.nan]), np.array([1.0, np.nan, 1.0]), [0.0])
    assert p[0].tolist() == [0.0, 1.0]
    assert np.isnan(p[1]).all() and np.isnan(p[2]).all()


def test_negative_std_is_refused_naming_the_row():
    with pytest.raises(ValueError, match=r"std must be >= 0; received -1.0 at row 1"):
        gaussian_class_probabilities(np.array([0.0, 0.0]), np.array([1.0, -1.0]), [0.0])
