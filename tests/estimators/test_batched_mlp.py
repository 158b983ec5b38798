"""The zoo's mlp: batches of 1,000 rows, clipped without a warning on small tables; otherwise MLPClassifier."""

from __future__ import annotations

import warnings

import numpy as np
from sklearn.neural_network import MLPClassifier

from workbench.estimators import BatchedMLPClassifier
from workbench.evaluation.models import build_model


def _data(n=150):
    rng = np.random.default_rng(0)
    X = rng.normal(size=(n, 3))
    return X, (X[:, 0] > 0).astype(int)


def test_small_table_trains_in_one_batch_without_a_warning():
    X, y = _data()
    with warnings.catch_warnings():
        warnings.filterwarnings("error", message=".*batch_size")
        est = BatchedMLPClassifier(hidden_layer_sizes=(3,), batch_size=1000, max_iter=5, random_state=0).fit(X, y)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        ref = MLPClassifier(hidden_layer_sizes=(3,), batch_size=1000, max_iter=5, random_state=0).fit(X, y)
    assert any("batch_size" in str(w.message) for w in caught)  # the warning this class drops
    assert np.array_equal(est.predict_proba(X), ref.predict_proba(X))  # same network otherwise


def test_zoo_mlp_settings():
    est = build_model("mlp", n_features=4, n_classes=3, seed=0)
    final = est.steps[-1][1]
    assert isinstance(final, BatchedMLPClassifier)
    assert (final.hidden_layer_sizes, final.batch_size, final.learning_rate_init) == ((3,), 1000, 0.05)
