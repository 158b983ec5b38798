"""Significance reuses the wrapper's all-feature scores to complete baselines' J48 (no refit, same numbers)."""

from __future__ import annotations

import numpy as np

from tests.conftest import make_toy_context
from workbench.evaluation import complete_folds
from workbench.stages.baselines import STAGE as BASELINES
from workbench.stages.baselines import BaselinesParams
from workbench.stages.filter_selection import STAGE as FILTER
from workbench.stages.filter_selection import FilterSelectionParams
from workbench.stages.significance import STAGE as SIGNIFICANCE
from workbench.stages.significance import SignificanceParams
from workbench.stages.wrapper_selection import STAGE as WRAPPER
from workbench.stages.wrapper_selection import WrapperSelectionParams


def test_wrapper_all_feature_scores_complete_baselines_j48():
    ctx = make_toy_context(n_splits=3, n_repeats=2)
    base = BASELINES(ctx, BaselinesParams(models=("zero_r", "j48", "naive_bayes"), repeats=1))
    wrap = WRAPPER(ctx, WrapperSelectionParams(model="j48", use_filter=False))
    sig = SIGNIFICANCE(ctx, SignificanceParams(), baselines=base, wrapper_selection=wrap)
    assert any("wrapper_selection" in n and "j48" in n for n in sig.notes)
    assert sig.scores["j48"] is wrap.scores[tuple(ctx.dataset.features)]
    refit = complete_folds(base.scores["j48"], ctx.dataset, ctx.splits, seed=ctx.seed)
    np.testing.assert_array_equal(sig.scores["j48"].metrics["accuracy"], refit.metrics["accuracy"])
    np.testing.assert_array_equal(sig.scores["j48"].oof, refit.oof)
    # naive_bayes is no wrapper subset: completed by refitting its missing folds.
    assert len(sig.scores["naive_bayes"].metrics["accuracy"]) == len(ctx.splits.folds)


def test_filter_max_rows_subsamples_the_statistics_rows():
    ctx = make_toy_context()
    full = FILTER(ctx, FilterSelectionParams())
    sub = FILTER(ctx, FilterSelectionParams(max_rows=100))
    assert full.n_rows == len(ctx.splits.pool) > 100 and sub.n_rows == 100
    assert set(sub.features) == set(full.features)
