"""cross_validate_many / complete_folds_many: one executor map, exactly the per-model results."""

from __future__ import annotations

import numpy as np

from tests.conftest import make_toy_context
from workbench.evaluation import (
    CVRequest,
    ModelSpec,
    complete_folds,
    complete_folds_many,
    cross_validate,
    cross_validate_many,
)


class _Counting:
    """Serial executor that records how many maps it served and how many items each had."""

    n_workers = 1

    def __init__(self):
        self.calls: list[int] = []

    def map(self, fn, items, on_done=None):
        items = list(items)
        self.calls.append(len(items))
        return [fn(i) for i in items]


def test_many_equals_separate_calls_in_one_map():
    ctx = make_toy_context(n_splits=3, n_repeats=2)
    ds, splits = ctx.dataset, ctx.splits
    reqs = [CVRequest("zero_r"), CVRequest("one_r", ("f1",)), CVRequest("j48", None, (0, 2, 4)),
            CVRequest(ModelSpec(name="random_forest", params={"n_estimators": 5})), CVRequest("naive_bayes")]
    ex = _Counting()
    many = cross_validate_many(reqs, ds, splits, executor=ex, seed=7)
    assert ex.calls == [6 + 6 + 3 + 6 + 6]
    for r, fs in zip(reqs, many, strict=True):
        one = cross_validate(r.spec, ds, splits, seed=7, features=r.features, folds=r.folds)
        assert fs.label == one.label and fs.fold_ids == one.fold_ids and fs.features == one.features
        for m in one.metrics:
            np.testing.assert_array_equal(fs.metrics[m], one.metrics[m])
        np.testing.assert_array_equal(fs.oof, one.oof)


def test_integer_coded_targets_give_the_label_predictions():
    """sklearn classifiers are fitted on codes of the sorted labels; predictions come back as labels."""
    ctx = make_toy_context(n_splits=3, n_repeats=1)
    fs = cross_validate("j48", ctx.dataset, ctx.splits, seed=0)
    from sklearn.tree import DecisionTreeClassifier

    X, y = ctx.dataset.X, ctx.dataset.y
    for k, fold in enumerate(ctx.splits.folds):
        from workbench.evaluation.cross_validation import fold_seed
        from workbench.evaluation.models import ModelSpec

        est = DecisionTreeClassifier(criterion="entropy", min_samples_leaf=2, random_state=fold_seed(0, ModelSpec(name="j48").identity, k))
        pred = est.fit(X[fold.train], y[fold.train]).predict(X[fold.test])
        assert np.mean(pred == y[fold.test]) == fs.metrics["accuracy"][k]


def test_complete_folds_many_matches_complete_folds():
    ctx = make_toy_context(n_splits=3, n_repeats=2)
    ds, splits = ctx.dataset, ctx.splits
    first = [cross_validate(m, ds, splits, seed=1, folds=(0, 1, 2)) for m in ("j48", "naive_bayes")]
    ex = _Counting()
    done = complete_folds_many(first, ds, splits, executor=ex, seed=1)
    assert ex.calls == [6]
    for a, b in zip(done, [complete_folds(f, ds, splits, seed=1) for f in first], strict=True):
        assert a.fold_ids == tuple(range(6))
        np.testing.assert_array_equal(a.metrics["accuracy"], b.metrics["accuracy"])
        np.testing.assert_array_equal(a.oof, b.oof)
