"""Significance stage: tests equal direct stats calls, intervals by hand, upstream scores reused, 5x2cv, no test set."""

from __future__ import annotations

import time
from types import SimpleNamespace

import numpy as np
import pytest
from scipy import stats

from tests.conftest import make_toy_context
from workbench.config import SplitConfig
from workbench.data.splits import make_splits
from workbench.errors import UserError
from workbench.evaluation import FoldScores, ModelSpec, cross_validate
from workbench.stages.significance import STAGE, SignificanceParams, five_by_two_splits
from workbench.stats import adjust_pvalues, corrected_ttest, five_by_two_f_test


def _upstream(ctx, names):
    scores = {n: cross_validate(n, ctx.dataset, ctx.splits, seed=ctx.seed) for n in names}
    return SimpleNamespace(scores=scores, specs={n: ModelSpec(name=n) for n in names})


@pytest.fixture(scope="module")
def ctx(tmp_path_factory):
    return make_toy_context(workdir=tmp_path_factory.mktemp("sig"))


def test_pairs_equal_direct_corrected_ttest_and_holm(ctx):
    up = _upstream(ctx, ["zero_r", "naive_bayes", "j48"])
    res = STAGE(ctx, SignificanceParams(), baselines=up)
    pairs = res.comparisons["accuracy"].pairs
    assert len(pairs) == 3
    for row in pairs.itertuples():
        direct = corrected_ttest(up.scores[row.model_a].metrics["accuracy"], up.scores[row.model_b].metrics["accuracy"],
                                 test_train_ratio=ctx.splits.test_train_ratio)
        assert row.t == pytest.approx(direct.t) and row.p == pytest.approx(direct.p_value)
    assert np.allclose(pairs["p_adjusted"], adjust_pvalues(pairs["p"].to_numpy(), "holm"))
    assert "kappa" in res.comparisons  # also run on kappa
    # reused, not refitted: the very same FoldScores objects
    assert all(res.scores[n] is up.scores[n] for n in up.scores)


def test_clearly_better_model_wins(ctx):
    up = _upstream(ctx, ["zero_r", "naive_bayes"])
    res = STAGE(ctx, SignificanceParams(extra_metrics=()), baselines=up)
    comp = res.primary
    assert comp.wtl.matrix.loc["naive_bayes", "zero_r"] == "win"
    assert comp.wtl.matrix.loc["zero_r", "naive_bayes"] == "loss"
    assert comp.best == "naive_bayes" and comp.best_group == ("naive_bayes",)
    assert comp.marks["naive_bayes"] == "v"  # Weka mark vs the first model (zero_r)


def test_tuning_scores_and_extra_regressor_join_the_comparison(ctx):
    up = _upstream(ctx, ["zero_r", "j48"])
    tuned_spec = ModelSpec(name="j48", label="j48 (tuned)", params={"min_samples_leaf": 5})
    tuned = SimpleNamespace(scores={"j48 (tuned)": cross_validate(tuned_spec, ctx.dataset, ctx.splits, seed=ctx.seed)},
                            specs={"j48 (tuned)": tuned_spec})
    res = STAGE(ctx, SignificanceParams(models=["tree_regressor", "j48"]), baselines=up, tuning=tuned)
    assert res.labels == ("zero_r", "j48", "j48 (tuned)", "tree_regressor")
    assert res.source["tree_regressor"] == "models" and res.source["j48 (tuned)"] == "tuning"
    hand = cross_validate("tree_regressor", ctx.dataset, ctx.splits, seed=ctx.seed)
    pairs = res.primary.pairs.set_index(["model_a", "model_b"])
    direct = corrected_ttest(up.scores["j48"].metrics["accuracy"], hand.metrics["accuracy"],
                             test_train_ratio=ctx.splits.test_train_ratio)
    assert pairs.loc[("j48", "tree_regressor"), "t"] == pytest.approx(direct.t)
    assert len(pairs) == 6


def test_pairs_and_ranking_carry_corrected_intervals(ctx):
    up = _upstream(ctx, ["zero_r", "naive_bayes", "j48"])
    res = STAGE(ctx, SignificanceParams(), baselines=up)
    ratio = ctx.splits.test_train_ratio
    pairs = res.primary.pairs
    assert list(pairs.columns[:5]) == ["model_a", "model_b", "mean_diff", "ci_low", "ci_high"]
    for row in pairs.itertuples():
        direct = corrected_ttest(up.scores[row.model_a].metrics["accuracy"], up.scores[row.model_b].metrics["accuracy"],
                                 test_train_ratio=ratio)
        assert (row.ci_low, row.ci_high) == pytest.approx((direct.ci_low, direct.ci_high))
        assert row.ci_low <= row.mean_diff <= row.ci_high
    ranking = res.primary.ranking
    for model in ranking.index:
        x = up.scores[model].metrics["accuracy"]
        n = len(x)
        half = stats.t.ppf(0.975, n - 1) * np.sqrt((1 / n + ratio) * np.var(x, ddof=1))  # Nadeau-Bengio, by hand
        assert ranking.loc[model, "ci_low"] == pytest.approx(x.mean() - half)
        assert ranking.loc[model, "ci_high"] == pytest.approx(x.mean() + half)


def test_never_reads_the_test_set_and_mcnemar_moved(tmp_path):
    ctx = make_toy_context(protocol="holdout", workdir=tmp_path)
    res = STAGE(ctx, SignificanceParams(models=["zero_r", "j48"]))
    assert not hasattr(res, "mcnemar") and not hasattr(res, "test_predictions")
    with pytest.raises(ValueError, match="moved to the decision stage"):
        SignificanceParams.model_validate({"mcnemar": True})
    assert SignificanceParams.model_validate({"mcnemar": False}) == SignificanceParams()


def test_five_by_two_f_test(ctx):
    res = STAGE(ctx, SignificanceParams(models=["zero_r", "naive_bayes"], five_by_two=True))
    s52 = five_by_two_splits(ctx)
    assert len(s52.folds) == 10 and s52.n_repeats == 5
    for r in range(5):
        a, b = (f for f in s52.folds if f.repeat == r)
        assert len(np.intersect1d(a.test, b.test)) == 0
        assert np.array_equal(np.sort(np.concatenate([a.test, b.test])), np.sort(ctx.splits.pool))
    table = res.five_by_two["accuracy"]
    direct = five_by_two_f_test(res.five_by_two_scores["zero_r"]["accuracy"],
                                res.five_by_two_scores["naive_bayes"]["accuracy"])
    assert table["t"].iloc[0] == pytest.approx(direct.statistic)
    assert table["p"].iloc[0] == pytest.approx(direct.p_value)


def test_needs_two_models_and_the_same_folds(ctx):
    with pytest.raises(UserError, match="at least 2 models"):
        STAGE(ctx, SignificanceParams(models=["j48"]))
    other = make_splits(SplitConfig(n_splits=2, n_repeats=1), ctx.dataset.y, seed=1)
    bad = SimpleNamespace(scores={"j48": cross_validate("j48", ctx.dataset, other)}, specs={})
    with pytest.raises(UserError, match="same folds"):
        STAGE(ctx, SignificanceParams(models=["zero_r"]), baselines=bad)


def _synthetic_scores(label, splits, n_rows, mean, rng):
    n = len(splits.folds)
    metrics = {m: np.clip(rng.normal(mean, 0.01, n), 0, 1) for m in ("accuracy", "kappa")}
    oof = rng.integers(0, 3, size=(splits.n_repeats, n_rows)).astype(np.int16)
    return FoldScores(label, ModelSpec(name="j48"), metrics, np.zeros(n), np.zeros(n), oof, None,
                      ("low", "moderate", "high"), ("f1",), np.array([len(f.train) for f in splits.folds]),
                      np.array([len(f.test) for f in splits.folds]))


def test_performance_six_models_10x10_on_13k_rows_reused(tmp_path):
    from tests.conftest import make_toy_dataset

    ds = make_toy_dataset(n_per_class=4400)  # 13 200 rows
    ctx = make_toy_context(ds, n_splits=10, n_repeats=10, workdir=tmp_path)
    rng = np.random.default_rng(0)
    up = SimpleNamespace(scores={f"m{i}": _synthetic_scores(f"m{i}", ctx.splits, ds.n_rows, 0.7 + 0.01 * i, rng)
                                 for i in range(6)}, specs={})
    t0 = time.perf_counter()
    res = STAGE(ctx, SignificanceParams(), baselines=up)
    elapsed = time.perf_counter() - t0
    print(f"significance, 6 models x 100 folds x 13200 rows, reused scores: {elapsed:.3f} s; {res.timings}")
    assert len(res.primary.pairs) == 15  # the time is printed; make bench measures speed, not this test


def test_partial_upstream_scores_are_extended_to_all_shared_folds(ctx):
    from workbench.stages.baselines import STAGE as BASELINES
    from workbench.stages.baselines import BaselinesParams

    base = BASELINES(ctx, BaselinesParams(models=["zero_r", "j48"]))  # first repetition only
    assert len(base.scores["j48"].fold_ids) < len(ctx.splits.folds)
    res = STAGE(ctx, SignificanceParams(), baselines=base)
    full = cross_validate("j48", ctx.dataset, ctx.splits, seed=ctx.seed)
    np.testing.assert_array_equal(res.scores["j48"].metrics["accuracy"], full.metrics["accuracy"])
    assert any("Extended" in n for n in res.notes)
