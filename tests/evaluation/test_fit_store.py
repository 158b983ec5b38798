"""The per-fit store: identical work is not refitted, a late failure keeps every finished fit and names it."""

from __future__ import annotations

import numpy as np
import pytest
from sklearn.base import BaseEstimator, ClassifierMixin

from tests.conftest import make_toy_context, make_toy_dataset
from workbench.config import SplitConfig
from workbench.data.splits import make_splits
from workbench.errors import UserError
from workbench.evaluation import FitStore, ModelSpec, cross_validate, cross_validate_many
from workbench.evaluation import models as zoo
from workbench.evaluation.cross_validation import CVRequest
from workbench.stages.baselines import STAGE as BASELINES
from workbench.stages.baselines import BaselinesParams


class _Counting(ClassifierMixin, BaseEstimator):
    """Majority class of the training rows' first-feature sign; counts its fits, fails on request."""

    fits: list[int] = []
    fail_at: int | None = None

    def fit(self, X, y):
        if _Counting.fail_at is not None and len(_Counting.fits) == _Counting.fail_at:
            raise ValueError("synthetic failure")
        _Counting.fits.append(len(y))
        self.classes_ = np.unique(y)
        pos = X[:, 0] > np.median(X[:, 0])
        self.hi_ = self.classes_[np.argmax([np.sum(y[pos] == c) for c in self.classes_])]
        self.lo_ = self.classes_[np.argmax([np.sum(y[~pos] == c) for c in self.classes_])]
        self.cut_ = float(np.median(X[:, 0]))
        return self

    def predict(self, X):
        return np.where(X[:, 0] > self.cut_, self.hi_, self.lo_)


@pytest.fixture
def counting(monkeypatch):
    monkeypatch.setitem(zoo.ZOO, "counting_test", (lambda p, k, s: _Counting(), "classification"))
    _Counting.fits = []
    _Counting.fail_at = None
    yield _Counting
    _Counting.fits = []
    _Counting.fail_at = None


def _setup():
    ds = make_toy_dataset(n_per_class=30)
    return ds, make_splits(SplitConfig(n_splits=3, n_repeats=2), ds.y, seed=0)


def _same(a, b):
    assert a.label == b.label and a.fold_ids == b.fold_ids
    assert set(a.metrics) == set(b.metrics)
    for m in a.metrics:
        np.testing.assert_array_equal(a.metrics[m], b.metrics[m], err_msg=m)
    np.testing.assert_array_equal(a.oof, b.oof)


def test_second_call_with_the_same_work_fits_nothing_and_scores_the_same(tmp_path, counting):
    ds, splits = _setup()
    fits = FitStore(tmp_path / "cache")
    plain = cross_validate("counting_test", ds, splits, seed=3)
    assert len(counting.fits) == 6
    first = cross_validate("counting_test", ds, splits, seed=3, fits=fits)
    assert len(counting.fits) == 12
    again = cross_validate_many([CVRequest(ModelSpec(name="counting_test"))], ds, splits, seed=3, fits=fits)[0]
    assert len(counting.fits) == 12  # every fold read from the store
    _same(plain, first)
    _same(plain, again)
    np.testing.assert_array_equal(first.fit_seconds, again.fit_seconds)  # the timings measured when it ran


def test_any_change_of_the_work_refits(tmp_path, counting):
    ds, splits = _setup()
    fits = FitStore(tmp_path / "cache")
    cross_validate("counting_test", ds, splits, seed=3, fits=fits)
    n = len(counting.fits)
    cross_validate("counting_test", ds, splits, seed=4, fits=fits)  # another seed
    cross_validate("counting_test", ds, splits, seed=3, fits=fits, features=("f2", "f1"))  # other columns
    other = make_splits(SplitConfig(n_splits=3, n_repeats=2), ds.y, seed=1)
    cross_validate("counting_test", ds, other, seed=3, fits=fits)  # other rows
    assert len(counting.fits) == n + 3 * 6


def test_a_second_stage_with_the_same_work_does_not_fit_again(tmp_path, counting):
    ctx = make_toy_context(workdir=tmp_path)
    a = BASELINES(ctx, BaselinesParams(models=["counting_test"], repeats=None))
    n = len(counting.fits)
    assert n == len(ctx.splits.folds)
    # Another stage (here: the same stage with other params, so its own cache misses) doing the same fits.
    b = BASELINES(ctx, BaselinesParams(models=["zero_r", "counting_test"], repeats=None))
    assert len(counting.fits) == n
    _same(a.scores["counting_test"], b.scores["counting_test"])


def test_a_late_failure_names_model_fold_and_runs_and_the_rerun_refits_nothing_done(tmp_path, counting):
    ds, splits = _setup()
    fits = FitStore(tmp_path / "cache")
    counting.fail_at = 4
    with pytest.raises(UserError) as err:
        cross_validate("counting_test", ds, splits, seed=3, fits=fits)
    text = str(err.value)
    assert "model 'counting_test', repeat 2, fold 2" in text and "test runs" in text and "synthetic failure" in text
    assert len(counting.fits) == 4
    counting.fail_at = None
    rerun = FitStore(tmp_path / "cache")  # a new run: only the files on disk carry over
    done = cross_validate("counting_test", ds, splits, seed=3, fits=rerun)
    assert len(counting.fits) == 4 + 2  # only the two folds that had not finished
    _same(done, cross_validate("counting_test", ds, splits, seed=3))


def test_a_relabelled_model_reads_the_same_fits(tmp_path, counting):
    ds, splits = _setup()
    fits = FitStore(tmp_path / "cache")
    a = cross_validate("counting_test", ds, splits, seed=3, fits=fits)
    n = len(counting.fits)
    b = cross_validate(ModelSpec(name="counting_test", label="the same model, named otherwise"), ds, splits, seed=3,
                       fits=fits)
    assert len(counting.fits) == n and b.label == "the same model, named otherwise"
    np.testing.assert_array_equal(a.oof, b.oof)
