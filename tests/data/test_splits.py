"""Shared folds: deterministic, stratified where asked, and group-aware folds never leak a run."""

from __future__ import annotations

import numpy as np
import pytest

from tests.conftest import make_toy_dataset
from workbench.config import SplitConfig
from workbench.data.splits import make_splits
from workbench.errors import ConfigError


def _folds_equal(a, b):
    return all(np.array_equal(x.train, y.train) and np.array_equal(x.test, y.test) for x, y in zip(a.folds, b.folds, strict=True))


@pytest.mark.parametrize("protocol", ["repeated_kfold", "holdout", "dev_cv_test", "group_kfold", "leave_runs_out"])
def test_same_seed_same_folds_other_seed_other_folds(protocol):
    ds = make_toy_dataset()
    cfg = SplitConfig(protocol=protocol, n_splits=3, n_repeats=2)
    a = make_splits(cfg, ds.y, seed=1, groups=ds.groups)
    b = make_splits(cfg, ds.y, seed=1, groups=ds.groups)
    assert _folds_equal(a, b) and a.fingerprint == b.fingerprint
    if protocol != "leave_runs_out":
        c = make_splits(cfg, ds.y, seed=2, groups=ds.groups)
        assert c.fingerprint != a.fingerprint


def test_repeated_kfold_partitions_every_repeat():
    ds = make_toy_dataset()
    s = make_splits(SplitConfig(n_splits=4, n_repeats=3), ds.y, seed=0)
    assert len(s.folds) == 12
    for r in range(3):
        tests = np.concatenate([f.test for f in s.folds if f.repeat == r])
        assert np.array_equal(np.sort(tests), np.arange(ds.n_rows))
    for f in s.folds:
        assert np.intersect1d(f.train, f.test).size == 0
        # stratified: each class's share in the test fold within one row of its overall share
        for cls in ds.classes:
            assert abs((ds.y[f.test] == cls).sum() - (ds.y == cls).mean() * len(f.test)) <= 1
    assert s.test_train_ratio == pytest.approx(1 / 3, rel=0.05)


def test_dev_cv_test_fractions_disjoint():
    ds = make_toy_dataset(n_per_class=100)
    s = make_splits(SplitConfig(protocol="dev_cv_test", n_splits=5, n_repeats=1), ds.y, seed=0)
    assert len(s.dev) == 60 and len(s.test) == 60 and len(s.pool) == 180
    assert np.intersect1d(s.dev, s.test).size == 0 and np.intersect1d(s.pool, s.test).size == 0
    assert np.intersect1d(s.pool, s.dev).size == 0
    assert all(np.isin(f.train, s.pool).all() and np.isin(f.test, s.pool).all() for f in s.folds)
    assert np.array_equal(np.sort(np.concatenate([s.train, s.test])), np.arange(ds.n_rows))


def test_holdout_ratio_and_stratification():
    ds = make_toy_dataset(n_per_class=100)
    s = make_splits(SplitConfig(protocol="holdout", test_size=0.3, n_splits=3, n_repeats=1), ds.y, seed=0)
    assert len(s.test) == 90 and len(s.train) == 210
    for cls in ds.classes:
        assert (ds.y[s.test] == cls).sum() == 30


@pytest.mark.parametrize("protocol", ["group_kfold", "leave_runs_out"])
def test_grouped_folds_never_put_one_run_in_train_and_test(protocol):
    ds = make_toy_dataset(n_runs=8)
    s = make_splits(SplitConfig(protocol=protocol, n_splits=4, n_repeats=3), ds.y, seed=0, groups=ds.groups)
    g = ds.groups
    assert s.grouped
    for f in s.folds:
        assert set(g[f.train]).isdisjoint(set(g[f.test]))
    if protocol == "leave_runs_out":
        assert len(s.folds) == 8 and all(len(set(g[f.test])) == 1 for f in s.folds)


def test_errors_name_the_key():
    ds = make_toy_dataset(n_per_class=3)
    with pytest.raises(ConfigError, match="splits.n_splits: 10 stratified folds need at least 10 rows per class"):
        make_splits(SplitConfig(n_splits=10), ds.y, seed=0)
    with pytest.raises(ConfigError, match="needs a group column 'run'"):
        make_splits(SplitConfig(protocol="group_kfold"), ds.y, seed=0, groups=None)
    ds = make_toy_dataset(n_runs=3)
    with pytest.raises(ConfigError, match="need at least 5 groups in 'run', found 3"):
        make_splits(SplitConfig(protocol="group_kfold", n_splits=5), ds.y, seed=0, groups=ds.groups)


def test_repeated_holdout_draws_independent_partitions():
    ds = make_toy_dataset(n_per_class=50)
    cfg = SplitConfig(protocol="repeated_holdout", test_size=0.333, n_repeats=10, stratify=False)
    s = make_splits(cfg, ds.y, seed=3, task="regression")
    assert len(s.folds) == 10 and s.n_splits == 1 and s.n_repeats == 10
    for f in s.folds:
        assert len(f.test) == 50 and len(f.train) == 100 and np.intersect1d(f.train, f.test).size == 0
    assert len({tuple(f.test) for f in s.folds}) == 10
    assert s.test_train_ratio == pytest.approx(0.5)
