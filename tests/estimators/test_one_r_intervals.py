"""OneR's compiled first pass makes the same interval decisions as the Python reference."""

from __future__ import annotations

import numpy as np
import pytest

from workbench.estimators.one_r_intervals import first_pass, first_pass_python


def _inputs(values_class_counts: np.ndarray):
    """cum / value_class / run_last as OneR's _numeric_rule builds them from per-value class counts."""
    dist = np.asarray(values_class_counts, np.int64)
    n_values = len(dist)
    cum = np.zeros((n_values + 1, dist.shape[1]), np.int64)
    np.cumsum(dist, axis=0, out=cum[1:])
    value_class = dist.argmax(axis=1)
    change = np.flatnonzero(value_class[1:] != value_class[:-1])
    run_last = np.repeat(np.append(change, n_values - 1), np.diff(np.concatenate(([-1], change, [n_values - 1]))))
    return cum, value_class, run_last


def test_hand_computed_intervals():
    # Two classes, one row per distinct value: a a a b b b a b, B = 2.
    # Interval 1 takes values 0-1 (class a reaches 2) and absorbs value 2 (also a): ends at 2.
    # Interval 2 starts at 3: b reaches 2 at value 4, value 5 is b too: ends at 5.
    # Interval 3 starts at 6 (a), value 7 (b): no class reaches 2 before the end: ends at 7.
    labels = [0, 0, 0, 1, 1, 1, 0, 1]
    dist = np.eye(2, dtype=np.int64)[labels]
    cum, vc, rl = _inputs(dist)
    assert first_pass(cum, vc, rl, 2).tolist() == [2, 5, 7]
    assert first_pass_python(cum, vc, rl, 2).tolist() == [2, 5, 7]


@pytest.mark.parametrize("seed", range(12))
def test_compiled_pass_equals_the_python_reference(seed):
    rng = np.random.default_rng(seed)
    n_values, n_classes = int(rng.integers(1, 400)), int(rng.integers(2, 6))
    # mostly one row per value, some values shared by several rows (ties in the class counts)
    dist = rng.multinomial(int(rng.integers(1, 4)), np.ones(n_classes) / n_classes, size=n_values)
    cum, vc, rl = _inputs(dist)
    for b in (1, 2, 6, 50):
        assert np.array_equal(first_pass(cum, vc, rl, b), first_pass_python(cum, vc, rl, b))
