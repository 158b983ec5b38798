"""GaussianNBSubsets: the predictions of a real GaussianNB fit on every subset and fold."""

from __future__ import annotations

import numpy as np
import pytest
from sklearn.naive_bayes import GaussianNB

from workbench.selection.naive_bayes_subsets import GaussianNBSubsets


def _folds(n, k, rng):
    order = rng.permutation(n)
    parts = np.array_split(order, k)
    return [(np.sort(np.concatenate(parts[:i] + parts[i + 1:])), np.sort(parts[i])) for i in range(k)]


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_equals_gaussian_nb_on_random_subsets(seed):
    rng = np.random.default_rng(seed)
    n, p = 600, 15
    y = rng.choice(np.array(["a", "b", "c", "d"]), size=n)
    # columns of very different scales, so eps_S = 1e-9 * max variance differs by subset
    X = rng.normal(size=(n, p)) * rng.uniform(0.01, 100.0, size=p) + (y == "b")[:, None] * rng.normal(size=p)
    folds = _folds(n, 5, rng)
    nb = GaussianNBSubsets(X, y, folds)
    for _ in range(40):
        cols = np.sort(rng.choice(p, size=int(rng.integers(1, p + 1)), replace=False))
        for f, (train, test) in enumerate(folds):
            Xs = X[:, cols]
            want = GaussianNB().fit(Xs[train], y[train]).predict(Xs[test])
            np.testing.assert_array_equal(nb.predict(f, cols), want)


def test_ties_and_a_class_missing_from_a_fold_go_to_gaussian_nb():
    # classes "p" and "q" have the very same rows (so the same statistics: exact ties, which the
    # guard hands to GaussianNB); class "z" is absent from the first fold's training rows
    rng = np.random.default_rng(3)
    base = rng.normal(size=(60, 3))
    X = np.vstack([base, base, rng.normal(size=(6, 3)) + 3.0])
    y = np.array(["p"] * 60 + ["q"] * 60 + ["z"] * 6)
    n = len(y)
    folds = [(np.arange(0, 120), np.arange(100, n)), (np.arange(10, n), np.arange(0, 10))]
    nb = GaussianNBSubsets(X, y, folds)
    for f, (train, test) in enumerate(folds):
        for cols in ([0], [0, 2], [1, 2], [0, 1, 2]):
            Xs = X[:, cols]
            want = GaussianNB().fit(Xs[train], y[train]).predict(Xs[test])
            np.testing.assert_array_equal(nb.predict(f, cols), want)
    assert "z" not in set(nb.predict(0, [0, 1]))
    assert nb.n_refits > 0  # the tie guard was exercised
