"""BP / GA-BP (paper 002): GA operators on hand-made chromosomes, eq. 7 fitness, reproducibility."""

from __future__ import annotations

import numpy as np
import pytest

from workbench.estimators.bp import (
    BPRegressor,
    GABPRegressor,
    chromosome_length,
    decode,
    fitness,
    forward,
    mutate,
    roulette_select,
    single_point_crossover,
)


def test_chromosome_length_counts_weights_and_thresholds():
    # 4 inputs, 10 hidden, 2 outputs: 40 + 10 + 20 + 2
    assert chromosome_length(4, 10, 2) == 72
    w1, b1, w2, b2 = decode(np.arange(72.0), 4, 10, 2)
    assert w1.shape == (4, 10) and b1.shape == (10,) and w2.shape == (10, 2) and b2.shape == (2,)
    assert w1[0, 0] == 0 and b1[0] == 40 and w2[0, 0] == 50 and b2[-1] == 71


def test_single_point_crossover_by_hand():
    a, b = np.array([1.0, 2, 3, 4, 5]), np.array([10.0, 20, 30, 40, 50])
    c1, c2 = single_point_crossover(a, b, 2)
    assert c1.tolist() == [1, 2, 30, 40, 50] and c2.tolist() == [10, 20, 3, 4, 5]
    with pytest.raises(ValueError):
        single_point_crossover(a, b, 0)


def test_mutation_probability_zero_and_one():
    rng = np.random.default_rng(0)
    c = np.zeros(1000)
    assert np.array_equal(mutate(c, 0.0, 1.0, rng), c)
    m = mutate(c, 1.0, 1.0, rng)
    assert np.count_nonzero(m) == 1000 and abs(m.std() - 1.0) < 0.1
    m = mutate(c, 0.05, 1.0, np.random.default_rng(1))
    assert 20 < np.count_nonzero(m) < 80


def test_roulette_selection_is_proportional_to_fitness():
    rng = np.random.default_rng(0)
    picks = roulette_select(np.array([1.0, 3.0, 0.0, 6.0]), 20000, rng)
    freq = np.bincount(picks, minlength=4) / 20000
    assert freq == pytest.approx([0.1, 0.3, 0.0, 0.6], abs=0.015)
    with pytest.raises(ValueError):
        roulette_select(np.array([0.0, 0.0]), 2, rng)


def test_fitness_is_eq7_by_hand():
    # zero network outputs b2 = (1, -1): errors are (1 - y)
    chrom = np.zeros(chromosome_length(1, 1, 2))
    chrom[-2:] = [1.0, -1.0]
    X = np.array([[0.0], [1.0]])
    Y = np.array([[0.0, 0.0], [2.0, 1.0]])
    assert np.allclose(forward(chrom, X, 1, 2), [[1, -1], [1, -1]])
    sse_x, sse_y = 1 + 1, 1 + 4
    assert fitness(chrom, X, Y, 1, np.array([2.0, 0.5])) == pytest.approx(1 / (2 * sse_x + 0.5 * sse_y))


def _problem(n=600, seed=0):
    rng = np.random.default_rng(seed)
    X = rng.uniform(-1, 1, (n, 4))
    Y = np.column_stack([np.sin(2 * X[:, 0]) + 0.5 * X[:, 1] ** 2, 0.3 * X[:, 2] - X[:, 3] * X[:, 0]])
    return X, Y + rng.normal(0, 0.02, Y.shape)


def test_bp_fits_two_outputs_jointly():
    X, Y = _problem()
    est = BPRegressor(hidden=8, max_iter=200, random_state=0).fit(X[:400], Y[:400])
    pred = est.predict(X[400:])
    assert pred.shape == (200, 2)
    assert np.mean(np.abs(pred - Y[400:])) < 0.08


def test_gabp_is_reproducible_and_starts_from_the_ga():
    X, Y = _problem()
    kw = dict(hidden=6, max_iter=60, population=10, generations=5, random_state=3)
    a = GABPRegressor(**kw).fit(X, Y)
    b = GABPRegressor(**kw).fit(X, Y)
    assert np.array_equal(a.predict(X), b.predict(X))
    assert len(a.ga_history_) == 6 and np.all(np.diff(a.ga_history_) >= 0)  # elitism: never worse
    c = GABPRegressor(**{**kw, "random_state": 4}).fit(X, Y)
    assert not np.array_equal(a.predict(X), c.predict(X))
