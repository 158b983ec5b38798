"""The shared fold loop: scores equal a hand loop, and Dask / joblib / serial runs agree exactly."""

from __future__ import annotations

import numpy as np
import pytest
from sklearn.metrics import accuracy_score, cohen_kappa_score
from sklearn.tree import DecisionTreeClassifier

from tests.conftest import make_toy_dataset
from workbench.config import SplitConfig
from workbench.data.splits import make_splits
from workbench.engine.executor import DaskExecutor, JoblibExecutor, SerialExecutor
from workbench.evaluation import ModelSpec, cross_validate
from workbench.evaluation.cross_validation import fold_seed


def _setup():
    ds = make_toy_dataset(n_per_class=60)
    splits = make_splits(SplitConfig(n_splits=5, n_repeats=2), ds.y, seed=0)
    return ds, splits


def test_scores_equal_a_hand_written_loop():
    ds, splits = _setup()
    res = cross_validate(ModelSpec(name="j48"), ds, splits, seed=11)
    X, y = ds.X, ds.y
    for i, f in enumerate(splits.folds):
        est = DecisionTreeClassifier(criterion="entropy", min_samples_leaf=2, random_state=fold_seed(11, ModelSpec(name="j48").identity, i))
        pred = est.fit(X[f.train], y[f.train]).predict(X[f.test])
        assert res.metrics["accuracy"][i] == pytest.approx(accuracy_score(y[f.test], pred))
        assert res.metrics["kappa"][i] == pytest.approx(cohen_kappa_score(y[f.test], pred))
        assert np.array_equal(np.asarray(ds.classes)[res.oof[f.repeat, f.test]], pred)
    assert (res.oof >= 0).all()  # every row predicted once per repeat
    assert res.n_test.sum() == 2 * ds.n_rows


def test_regressor_is_discretised_by_class_edges():
    ds, splits = _setup()
    res = cross_validate("tree_regressor", ds, splits, seed=0)
    assert {"accuracy", "kappa", "mae", "rmse"} <= set(res.metrics)
    codes = np.digitize(res.oof_value[0], [30, 60])
    assert np.array_equal(codes, res.oof[0])


def test_feature_subset_and_params():
    ds, splits = _setup()
    res = cross_validate(ModelSpec(name="j48", params={"min_samples_leaf": 7}), ds, splits, features=("f1",))
    assert res.features == ("f1",) and res.label == "j48[min_samples_leaf=7]"


def test_joblib_equals_serial():
    ds, splits = _setup()
    a = cross_validate("random_forest", ds, splits, executor=SerialExecutor(), seed=5)
    b = cross_validate("random_forest", ds, splits, executor=JoblibExecutor(n_jobs=2), seed=5)
    assert np.array_equal(a.metrics["accuracy"], b.metrics["accuracy"])
    assert np.array_equal(a.oof, b.oof)


@pytest.mark.slow
def test_dask_local_cluster_equals_joblib():
    """A real distributed.LocalCluster, 2 worker processes: identical fold scores to joblib."""
    ds, splits = _setup()
    local = cross_validate("random_forest", ds, splits, executor=JoblibExecutor(n_jobs=2), seed=5)
    with DaskExecutor("local", n_workers=2) as ex:
        assert ex.n_workers == 2
        assert ex.client.run(lambda: 1) and len(ex.client.scheduler_info()["workers"]) == 2
        remote = cross_validate("random_forest", ds, splits, executor=ex, seed=5)
    assert np.array_equal(local.metrics["accuracy"], remote.metrics["accuracy"])
    assert np.array_equal(local.metrics["kappa"], remote.metrics["kappa"])
    assert np.array_equal(local.oof, remote.oof)


def test_complete_folds_equals_one_run_over_all_folds():
    from workbench.evaluation import complete_folds

    ds, splits = _setup()
    full = cross_validate("j48", ds, splits, seed=4)
    first = cross_validate("j48", ds, splits, seed=4, folds=tuple(range(5)))
    assert first.fold_ids == (0, 1, 2, 3, 4) and (first.oof[1] == -1).all()
    merged = complete_folds(first, ds, splits, seed=4)
    assert merged.fold_ids == tuple(range(len(splits.folds)))
    for k in full.metrics:
        assert np.array_equal(merged.metrics[k], full.metrics[k])
    assert np.array_equal(merged.oof, full.oof) and np.array_equal(merged.n_test, full.n_test)
    assert complete_folds(full, ds, splits, seed=4) is full


def test_max_train_rows_subsamples_training_rows_only():
    from workbench.evaluation.models import training_rows

    ds, splits = _setup()
    spec = ModelSpec(name="j48", max_train_rows=50)
    assert "fit on <= 50 rows" in cross_validate(spec, ds, splits).label
    f = splits.folds[0]
    rows = training_rows(spec, f.train, 7)
    assert len(rows) == 50 and set(rows) <= set(f.train)
    assert np.array_equal(rows, training_rows(spec, f.train, 7))
    assert training_rows(ModelSpec(name="j48"), f.train, 7) is f.train
    res = cross_validate(spec, ds, splits, seed=2)
    assert res.n_test.sum() == 2 * ds.n_rows  # every test row still predicted
