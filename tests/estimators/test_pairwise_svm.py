"""PairwiseLinearSVC's vote rule (hand-computed) and its agreement with libsvm's linear SVC, ties included."""

from __future__ import annotations

import numpy as np
from sklearn.svm import SVC

from workbench.estimators import PairwiseLinearSVC


def _three_classes(n=300, seed=0):
    rng = np.random.default_rng(seed)
    X = rng.uniform(0, 1, size=(n, 2))
    y = np.array(["a", "b", "c"])[np.digitize(X[:, 0] + 0.3 * rng.normal(size=n), [0.35, 0.65])]
    return X, y


def test_vote_matrices_hand_case():
    X, y = _three_classes()
    est = PairwiseLinearSVC(random_state=0).fit(X, y)
    # pairs (a,b), (a,c), (b,c): a win (positive decision) is a vote for the second class, a loss for the first
    assert np.array_equal(est.vote_matrix_, [[-1, 1, 0], [-1, 0, 1], [0, -1, 1]])
    assert np.allclose(est.vote_offset_, [2 + 3 / 4, 1 + 2 / 4, 0 + 1 / 4])
    # a three-way tie (wins on pairs (a,b) and (b,c), a loss on (a,c)): one vote each -> the first class, a
    scores = np.array([1.0, 0.0, 1.0]) @ est.vote_matrix_ + est.vote_offset_
    assert np.allclose(scores, [1.75, 1.5, 1.25]) and est.classes_[np.argmax(scores)] == "a"


def test_predictions_equal_libsvm_linear_svc_including_ties():
    X, y = _three_classes(600, seed=1)
    X_test = np.random.default_rng(2).uniform(-1, 2, size=(2000, 2))  # far outside: many three-way ties
    ours = PairwiseLinearSVC(random_state=0).fit(X, y)
    ref = SVC(kernel="linear", C=1.0).fit(X, y)
    votes = np.floor(ours.decision_function(X_test))
    assert (votes.max(axis=1) == 1).sum() > 0  # the case exists in this test
    assert np.mean(ours.predict(X_test) == ref.predict(X_test)) >= 0.99
