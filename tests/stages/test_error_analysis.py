"""Error analysis: pooled confusions, slip bins, misclassified ranking, LightSide contrasts, 4-class rerun."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pandas as pd
import pytest

from tests.conftest import make_toy_context, make_toy_dataset
from workbench.evaluation import cross_validate
from workbench.stages.decision import STAGE as DECISION
from workbench.stages.decision import DecisionParams
from workbench.stages.error_analysis import STAGE, ErrorAnalysisParams
from workbench.stages.significance import STAGE as SIGNIFICANCE
from workbench.stages.significance import SignificanceParams
from workbench.stats import corrected_ttest

MODELS = ("zero_r", "naive_bayes", "j48")


def _chain(ctx, params=None):
    up = SimpleNamespace(scores={m: cross_validate(m, ctx.dataset, ctx.splits, seed=ctx.seed) for m in MODELS},
                         specs={})
    sig = SIGNIFICANCE(ctx, SignificanceParams(), baselines=up)
    dec = DECISION(ctx, DecisionParams(), significance=sig)
    return sig, dec, STAGE(ctx, params or ErrorAnalysisParams(), decision=dec, significance=sig)


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    ds = make_toy_dataset()
    ds.frame["embedded"] = (ds.frame["slip"] < 6) | (ds.frame["slip"] > 75)
    ctx = make_toy_context(ds, n_splits=3, n_repeats=2, workdir=tmp_path_factory.mktemp("ea"))
    return (ctx, *_chain(ctx))


def test_confusions_sum_to_rows_times_repeats_and_equal_a_hand_count(run):
    ctx, sig, dec, res = run
    n, r = ctx.dataset.n_rows, ctx.splits.n_repeats
    assert set(res.confusion) == set(sig.labels)
    classes = list(ctx.dataset.classes)
    y = ctx.dataset.y
    for lab, info in res.confusion.items():
        assert info.counts.to_numpy().sum() == n * r
        oof = sig.scores[lab].oof
        hand = np.zeros((3, 3), int)
        for rep in range(r):
            for i in range(n):
                hand[classes.index(y[i]), oof[rep, i]] += 1
        assert np.array_equal(info.counts.to_numpy(), hand)
        assert np.allclose(info.normalised.to_numpy().sum(axis=1), 1.0)
        with np.errstate(invalid="ignore"):
            precision = np.diag(hand) / hand.sum(axis=0)  # zero_r never predicts two classes: NaN there
        assert np.allclose(info.per_class["precision"], precision, equal_nan=True)


def test_misclassified_ranking_equals_a_hand_count(run):
    ctx, sig, dec, res = run
    classes = list(ctx.dataset.classes)
    y = ctx.dataset.y
    wrong = {}
    for i in range(ctx.dataset.n_rows):
        wrong[i] = sum(int(fs.oof[rep, i] != classes.index(y[i]))
                       for fs in sig.scores.values() for rep in range(ctx.splits.n_repeats))
    table = res.misclassified
    assert len(table) == 50
    assert [wrong[i] for i in table["row"]] == list(table["n_wrong"])
    assert list(table["n_wrong"]) == sorted(wrong.values(), reverse=True)[:50]
    assert {"run", "t", "slip", "f1", "f2", "noise"} <= set(table.columns)
    i = int(table["row"].iloc[0])
    assert table["run"].iloc[0] == ctx.dataset.frame["run"].iloc[i]


def test_contrast_values_equal_hand_computed_means(run):
    ctx, sig, dec, res = run
    fs = dec.fold_scores
    classes = list(ctx.dataset.classes)
    frame = ctx.dataset.frame
    truth, pred, vals = [], [], []
    for rep in range(ctx.splits.n_repeats):
        for i in range(ctx.dataset.n_rows):
            truth.append(classes.index(frame["slip_class"].iloc[i]))
            pred.append(int(fs.oof[rep, i]))
            vals.append(frame["f1"].iloc[i])
    inst = pd.DataFrame({"t": truth, "p": pred, "v": vals})
    row = res.contrast[(res.contrast.feature == "f1")].iloc[0]
    a, b = classes.index(row["true"]), classes.index(row["predicted"])
    cell = inst[(inst.t == a) & (inst.p == b)].v.mean()
    aa = inst[(inst.t == a) & (inst.p == a)].v.mean()
    bb = inst[(inst.t == b) & (inst.p == b)].v.mean()
    assert row["cell_mean"] == pytest.approx(cell)
    assert row["horizontal_abs_diff"] == pytest.approx(abs(aa - cell))  # same row (true class) correct cell
    assert row["vertical_abs_diff"] == pytest.approx(abs(bb - cell))  # same column (predicted class) correct cell
    assert row["horizontal_diff"] == pytest.approx(aa - cell)  # LightSide's sign: reference - cell
    assert row["horizontal_norm"] == pytest.approx(abs(aa - cell) / frame["f1"].std(ddof=1))
    assert (res.contrast["true"] != res.contrast["predicted"]).all()


def test_slip_bins_count_errors_by_true_slip(run):
    ctx, sig, dec, res = run
    fs = dec.fold_scores
    classes = list(ctx.dataset.classes)
    slip = ctx.dataset.frame["slip"].to_numpy()
    y = np.array([classes.index(v) for v in ctx.dataset.y])
    bins = res.slip_bins
    for b in bins.itertuples():
        m = (slip >= b.bin_low) & (slip < b.bin_high) if b.Index < len(bins) - 1 else slip >= b.bin_low
        assert b.n_predictions == m.sum() * ctx.splits.n_repeats
        assert b.n_errors == (fs.oof[:, m] != y[m]).sum()
    assert res.slip_verdict.split(":")[0] in {"Yes", "No", "Partly"}
    assert set(res.slip_summary) >= {"low_rate", "middle_rate", "high_rate"}


def test_four_class_rerun_on_the_same_folds(run):
    ctx, sig, dec, res = run
    emb = res.embedding
    assert emb is not None and emb.classes4 == ("low", "moderate", "high", "embedded")
    flags = ctx.dataset.frame["embedded"].to_numpy()
    assert emb.n_embedded == flags.sum()
    assert emb.fold_scores4.labels == emb.classes4 and len(emb.fold_scores4.metrics["accuracy"]) == 6
    counts = emb.transition[list(emb.classes4)].to_numpy().sum()
    assert counts == flags.sum() * ctx.splits.n_repeats
    assert emb.per_class.set_index("class").loc["embedded", "support_4class"] == flags.sum() * ctx.splits.n_repeats
    # non-embedded per-fold accuracy, by hand, then the corrected t-test
    classes4 = list(emb.classes4)
    y4 = np.where(flags, "embedded", ctx.dataset.y)
    codes4 = np.array([classes4.index(v) for v in y4])
    acc3, acc4 = [], []
    for f in ctx.splits.folds:
        rows = [i for i in f.test if not flags[i]]
        acc3.append(np.mean([dec.fold_scores.oof[f.repeat, i] == codes4[i] for i in rows]))
        acc4.append(np.mean([emb.fold_scores4.oof[f.repeat, i] == codes4[i] for i in rows]))
    direct = corrected_ttest(acc4, acc3, test_train_ratio=ctx.splits.test_train_ratio)
    row = emb.summary.iloc[0]
    assert row["p"] == pytest.approx(direct.p_value) and row["t"] == pytest.approx(direct.t)
    assert row["three_class"] == pytest.approx(np.mean(acc3))
    assert "embedded" in emb.verdict


def test_without_embedded_column_the_rerun_is_skipped(tmp_path):
    ctx = make_toy_context(workdir=tmp_path)
    _, _, res = _chain(ctx, ErrorAnalysisParams(top_n=5))
    assert res.embedding is None and "No 'embedded' column" in res.embedding_note
    assert len(res.misclassified) == 5
