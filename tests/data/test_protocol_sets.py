"""Protocol sets: hold-out / repeated CV / leave-runs-out from the study's folds or seeded in-stage; the row cap."""

import numpy as np
import pytest

from workbench.config import SplitConfig
from workbench.data.protocol_sets import ProtocolOptions, SplitRecipe, cap_training_rows, protocol_splits
from workbench.data.splits import make_splits

Y = np.repeat(["a", "b", "c"], 40)
GROUPS = np.arange(120) % 6


def _shared(**kw):
    return make_splits(SplitConfig(**kw), Y, seed=0, groups=GROUPS)


def test_study_holdout_and_its_folds_are_reused():
    shared = _shared(protocol="holdout", test_size=0.3, n_splits=3, n_repeats=2)
    ho, src = protocol_splits("holdout", shared, Y, GROUPS, 0, ProtocolOptions())
    assert src == "study splits" and len(ho.folds) == 1
    np.testing.assert_array_equal(ho.folds[0].test, shared.test)
    cv, src = protocol_splits("repeated_cv", shared, Y, GROUPS, 0, ProtocolOptions())
    assert cv is shared and src == "study splits"
    lro, src = protocol_splits("leave_runs_out", shared, Y, GROUPS, 0, ProtocolOptions(runs_splits=3))
    assert src.startswith("in-stage") and len(lro.folds) == 3
    for f in lro.folds:  # whole runs held out
        assert not set(GROUPS[f.train]) & set(GROUPS[f.test])


def test_in_stage_partitions_equal_make_splits_with_the_study_s_split_config():
    # the data-layer recipe stands in for SplitConfig: the same folds
    shared = _shared(protocol="leave_runs_out")
    opts = ProtocolOptions(holdout_test_size=0.25, cv_splits=4, cv_repeats=1, runs_splits=None)
    ho, _ = protocol_splits("holdout", shared, Y, GROUPS, 7, opts)
    ref = make_splits(SplitConfig(protocol="holdout", test_size=0.25, n_splits=2, n_repeats=1), Y, seed=7, groups=GROUPS)
    np.testing.assert_array_equal(ho.folds[0].test, ref.test)
    cv, _ = protocol_splits("repeated_cv", shared, Y, GROUPS, 7, opts)
    ref = make_splits(SplitConfig(protocol="repeated_kfold", n_splits=4, n_repeats=1), Y, seed=7, groups=GROUPS)
    assert [f.test.tolist() for f in cv.folds] == [f.test.tolist() for f in ref.folds]
    lro, src = protocol_splits("leave_runs_out", shared, Y, GROUPS, 7, opts)
    assert lro is shared and src == "study splits"
    one_per_run, _ = protocol_splits("leave_runs_out", _shared(protocol="repeated_kfold", n_splits=3, n_repeats=1),
                                     Y, GROUPS, 7, opts)
    assert len(one_per_run.folds) == 6
    assert SplitRecipe("holdout").stratify and not SplitRecipe("holdout").grouped


def test_no_group_column_skips_leave_runs_out_and_unknown_names_raise():
    shared = _shared(protocol="repeated_kfold", n_splits=3, n_repeats=1)
    assert protocol_splits("leave_runs_out", shared, Y, None, 0, ProtocolOptions()) == (
        None, "no group (run) column in the data")
    with pytest.raises(ValueError, match="protocol must be one of"):
        protocol_splits("bootstrap", shared, Y, GROUPS, 0, ProtocolOptions())


def test_cap_training_rows_keeps_test_rows_and_is_seeded():
    shared = _shared(protocol="repeated_kfold", n_splits=3, n_repeats=2)
    capped = cap_training_rows(shared, 50, seed=3)
    for f, g in zip(shared.folds, capped.folds, strict=True):
        np.testing.assert_array_equal(f.test, g.test)
        assert len(g.train) == 50 and set(g.train) <= set(f.train) and np.all(np.diff(g.train) > 0)
    again = cap_training_rows(shared, 50, seed=3)
    assert all(np.array_equal(a.train, b.train) for a, b in zip(capped.folds, again.folds, strict=True))
    assert cap_training_rows(shared, 500, seed=3).folds[0].train.tolist() == shared.folds[0].train.tolist()
