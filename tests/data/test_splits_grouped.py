"""Grouped dev/CV/test and grouped repeated hold-out: whole runs in each part, clear errors."""

from __future__ import annotations

import numpy as np
import pytest
from sklearn.model_selection import StratifiedGroupKFold

from tests.conftest import make_toy_dataset
from workbench.config import SplitConfig
from workbench.data.splits import grouped_parts, inner_splits, make_splits, outer_folds
from workbench.errors import ConfigError


def _cfg(**kw):
    return SplitConfig.model_validate({"protocol": "dev_cv_test", "n_splits": 3, "n_repeats": 2, **kw})


def test_group_key_turns_dev_cv_test_grouped_only_when_given():
    assert _cfg(group="run").grouped is True
    assert _cfg().grouped is False
    assert _cfg(group="run", grouped=False).grouped is False
    assert SplitConfig.model_validate(_cfg(group="run").model_dump()).grouped is True  # survives a round trip
    assert SplitConfig.model_validate(_cfg().model_dump()).grouped is False


def test_grouped_dev_cv_test_puts_whole_runs_in_each_part():
    ds = make_toy_dataset(n_per_class=100, n_runs=10)
    g = ds.groups
    s = make_splits(_cfg(group="run"), ds.y, seed=0, groups=g)
    dev, pool, test = set(g[s.dev]), set(g[s.pool]), set(g[s.test])
    assert (len(dev), len(pool), len(test)) == (2, 6, 2)
    assert not (dev & pool) and not (dev & test) and not (pool & test)
    assert s.grouped and len(s.folds) == 6
    for f in s.folds:
        assert set(g[f.train]).isdisjoint(g[f.test]) and set(g[f.train]) | set(g[f.test]) == pool
    for part in (s.dev, s.test):  # stratified as far as runs allow: every class in every part
        assert set(ds.y[part]) == set(ds.classes)
    again = make_splits(_cfg(group="run"), ds.y, seed=0, groups=g)
    assert again.fingerprint == s.fingerprint


def test_grouped_parts_balance_classes_hand_checked():
    # runs 0-2 hold only class a, runs 3-5 only class b: dev and test must each get one run of each class
    y = np.repeat(["a", "a", "a", "b", "b", "b"], 10)
    runs = np.repeat(np.arange(6), 10)
    dev, pool, test = grouped_parts(y, runs, (1 / 3, 1 / 3, 1 / 3), seed=3)
    for part in (dev, pool, test):
        assert sorted(set(y[part])) == ["a", "b"] and len(set(runs[part])) == 2


def test_too_few_runs_is_a_clear_error():
    ds = make_toy_dataset(n_per_class=20, n_runs=2)
    with pytest.raises(ConfigError, match="at least 3 groups in 'run'"):
        make_splits(_cfg(group="run"), ds.y, seed=0, groups=ds.groups)
    ds = make_toy_dataset(n_per_class=20, n_runs=5)  # 1 dev, 3 CV, 1 test runs: 4 grouped folds impossible
    with pytest.raises(ConfigError, match="4 grouped folds need at least 4 groups"):
        make_splits(_cfg(group="run", n_splits=4), ds.y, seed=0, groups=ds.groups)
    with pytest.raises(ConfigError, match="needs a group column 'run'"):
        make_splits(_cfg(group="run"), ds.y, seed=0, groups=None)


def test_grouped_repeated_holdout_holds_out_whole_runs():
    ds = make_toy_dataset(n_per_class=30, n_runs=9)
    cfg = SplitConfig.model_validate({"protocol": "repeated_holdout", "test_size": 1 / 3, "n_repeats": 4,
                                      "group": "run", "stratify": False})
    s = make_splits(cfg, ds.y, seed=0, groups=ds.groups)
    assert s.grouped and len(s.folds) == 4
    for f in s.folds:
        assert len(set(ds.groups[f.test])) == 3 and set(ds.groups[f.train]).isdisjoint(ds.groups[f.test])


def test_group_kfold_protocol_unchanged_by_the_shared_helper():
    ds = make_toy_dataset(n_per_class=40, n_runs=6)
    s = make_splits(SplitConfig(protocol="group_kfold", n_splits=3, n_repeats=2), ds.y, seed=5, groups=ds.groups)
    for r in range(2):
        direct = list(StratifiedGroupKFold(n_splits=3, shuffle=True, random_state=5 + r).split(
            np.arange(ds.n_rows), ds.y, ds.groups))
        for k, (tr, te) in enumerate(direct):
            f = s.folds[r * 3 + k]
            assert np.array_equal(f.train, tr) and np.array_equal(f.test, te)


def test_outer_and_inner_folds_never_leave_the_outer_training_rows():
    ds = make_toy_dataset(n_per_class=40, n_runs=6)
    folds, grouped = outer_folds(ds.y, ds.groups, 3, seed=0)
    assert grouped
    for f in folds:
        inner = inner_splits(SplitConfig(n_splits=2, n_repeats=2), ds.y, f.train, seed=1, groups=ds.groups)
        assert np.array_equal(inner.pool, f.train) and inner.test is None and inner.grouped
        for g in inner.folds:
            assert np.isin(g.train, f.train).all() and np.isin(g.test, f.train).all()
            assert set(ds.groups[g.train]).isdisjoint(ds.groups[g.test])
    flat, grouped = outer_folds(ds.y, None, 4, seed=0)
    assert not grouped and len(flat) == 4
