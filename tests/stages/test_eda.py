"""The eda stage, called directly on tiny tables with hand-checkable answers."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from scipy import stats

from tests.conftest import make_toy_context, make_toy_dataset
from workbench.data.dataset import Dataset
from workbench.engine.fingerprint import hash_frame
from workbench.stages.eda import STAGE, EdaParams, class_balance, fit_families


def _dataset(frame: pd.DataFrame, features, target="y", task="classification", classes=None, **kw) -> Dataset:
    return Dataset(frame=frame, features=tuple(features), target=target, task=task, fingerprint=hash_frame(frame),
                   source="test", classes=classes, **kw)


def test_histogram_counts_sum_to_class_sizes(tmp_path):
    ctx = make_toy_context(workdir=tmp_path)
    res = STAGE(ctx, EdaParams(bins=17))
    y = ctx.dataset.y
    for f, h in res.histograms.items():
        assert len(h.edges) == 18 and h.counts.shape == (17,)
        assert h.counts.sum() == ctx.dataset.n_rows
        for k, c in enumerate(ctx.dataset.classes):
            assert h.by_class[k].sum() == np.sum(y == c)
        np.testing.assert_array_equal(h.by_class.sum(axis=0), h.counts)
        # overall counts are numpy's own histogram on the same edges
        np.testing.assert_array_equal(h.counts, np.histogram(ctx.dataset.frame[f], bins=h.edges)[0])
        # per-class counts likewise
        for k, c in enumerate(ctx.dataset.classes):
            np.testing.assert_array_equal(h.by_class[k], np.histogram(ctx.dataset.frame.loc[y == c, f], bins=h.edges)[0])


def test_class_balance_exact_numbers():
    y = np.array(["a"] * 60 + ["b"] * 30 + ["c"] * 10, dtype=object)
    frame, ratio, share, imbalanced, warning = class_balance(y, ("a", "b", "c"), 3.0, 0.5)
    assert frame["count"].tolist() == [60, 30, 10]
    assert frame["proportion"].tolist() == [0.6, 0.3, 0.1]
    assert ratio == 6.0 and share == 0.6 and imbalanced
    assert "ratio 6.00 > 3" in warning and "60.0%" in warning
    y = np.array(["a"] * 40 + ["b"] * 35 + ["c"] * 25, dtype=object)
    _, ratio, share, imbalanced, warning = class_balance(y, ("a", "b", "c"), 3.0, 0.5)
    assert ratio == pytest.approx(1.6) and share == 0.4 and not imbalanced and warning == ""
    # majority share alone triggers the warning; the thresholds are parameters
    y = np.array(["a"] * 55 + ["b"] * 45, dtype=object)
    assert class_balance(y, ("a", "b"), 3.0, 0.5)[3]
    assert not class_balance(y, ("a", "b"), 3.0, 0.6)[3]
    # an empty class gives an infinite ratio
    assert class_balance(y, ("a", "b", "c"), 3.0, 0.9)[1] == float("inf")


def test_mle_recovers_exponential_and_normal():
    rng = np.random.default_rng(3)
    x = rng.exponential(2.0, 4000)
    rows = {r["family"]: r for r in fit_families(x)}
    best = min((r for r in rows.values() if not r["skipped"]), key=lambda r: r["aic"])
    assert best["family"] == "exponential"
    assert rows["exponential"]["scale"] == pytest.approx(x.mean(), rel=1e-6)  # closed-form MLE
    assert rows["exponential"]["scale"] == pytest.approx(2.0, rel=0.05)
    assert rows["gamma"]["shape"] == pytest.approx(1.0, abs=0.06)
    # AIC = 2k - 2 lnL from an independent evaluation of the log-likelihood
    lnl = np.sum(stats.expon.logpdf(x, 0.0, x.mean()))
    assert rows["exponential"]["k"] == 1 and rows["exponential"]["aic"] == pytest.approx(2 - 2 * lnl)
    assert rows["exponential"]["ks"] == pytest.approx(stats.kstest(x, "expon", args=(0, x.mean())).statistic)
    assert rows["normal"]["k"] == 2 and rows["lognormal"]["k"] == 2 and rows["gamma"]["k"] == 2

    z = rng.normal(10.0, 2.0, 4000)
    rows = {r["family"]: r for r in fit_families(z)}
    best = min((r for r in rows.values() if not r["skipped"]), key=lambda r: r["aic"])
    assert best["family"] == "normal"
    assert rows["normal"]["loc"] == pytest.approx(z.mean()) and rows["normal"]["scale"] == pytest.approx(z.std())
    assert rows["normal"]["loc"] == pytest.approx(10.0, abs=0.1)


def test_family_outside_support_is_skipped_with_reason():
    x = np.random.default_rng(0).normal(0, 1, 500)
    rows = {r["family"]: r for r in fit_families(x, "fix_loc")}
    assert rows["normal"]["skipped"] == ""
    for fam in ("exponential", "lognormal", "gamma"):
        assert "excludes" in rows[fam]["skipped"] and np.isnan(rows[fam]["aic"])
    # zeros: exponential still fits (support [0, inf)), lognormal/gamma do not
    x0 = np.r_[0.0, np.random.default_rng(1).exponential(1.0, 300)]
    rows = {r["family"]: r for r in fit_families(x0, "fix_loc")}
    assert rows["exponential"]["skipped"] == "" and "non-positive" in rows["lognormal"]["skipped"]
    # free_loc shifts the support: every family fits, loc counts as a parameter
    rows = {r["family"]: r for r in fit_families(x, "free_loc")}
    assert all(r["skipped"] == "" for r in rows.values())
    assert rows["exponential"]["k"] == 2 and rows["exponential"]["loc"] == pytest.approx(x.min())


def test_stage_fits_verdict_and_evidence(tmp_path):
    rng = np.random.default_rng(5)
    n = 600
    frame = pd.DataFrame({
        "torque": rng.normal(30, 3, n), "acc": rng.exponential(1.0, n), "signed": rng.normal(0, 1, n),
        "y": np.where(rng.random(n) < 0.7, "low", "high"),
    })
    ds = _dataset(frame, ("torque", "acc", "signed"), classes=("low", "high"))
    res = STAGE(make_toy_context(ds, workdir=tmp_path), EdaParams(max_fit_rows=400))
    assert res.best_family == {"torque": "normal", "acc": "exponential", "signed": "normal"}
    assert res.n_best_normal == 2
    assert "2 of 3" in res.verdict and "acc: exponential" in res.verdict and "only family" in res.verdict
    assert set(res.fits["n"]) == {400} and res.fit_rows == 400
    assert res.fits.loc[res.fits["best"], "feature"].tolist() == ["torque", "acc", "signed"]
    assert res.imbalanced and res.class_balance["count"].sum() == n
    assert res.spearman_slip is None and res.timeseries == ()


def test_summary_missing_and_correlations(tmp_path):
    ds = make_toy_dataset()
    frame = ds.frame.copy()
    frame.loc[[0, 5, 9], "f2"] = np.nan
    ds = _dataset(frame, ds.features, target=ds.target, classes=ds.classes, continuous="slip", group="run", time="t")
    res = STAGE(make_toy_context(ds, workdir=tmp_path))
    assert res.summary.loc["f2", "count"] == len(frame) - 3
    assert res.summary.loc["f1", "mean"] == pytest.approx(frame["f1"].mean())
    assert res.summary.loc["f1", "skew"] == pytest.approx(stats.skew(frame["f1"], bias=False))
    assert res.summary.loc["f1", "kurtosis"] == pytest.approx(stats.kurtosis(frame["f1"], bias=False))
    miss = res.missing.set_index("column")
    assert miss.loc["f2", "n_missing"] == 3 and miss.loc["f1", "n_missing"] == 0
    assert res.histograms["f2"].counts.sum() == len(frame) - 3
    assert res.pearson.loc["f1", "noise"] == pytest.approx(np.corrcoef(frame["f1"], frame["noise"])[0, 1])
    assert res.spearman_slip["f1"] == pytest.approx(stats.spearmanr(frame["f1"], frame["slip"]).statistic)


def test_rows_dev_and_fallback(tmp_path):
    ctx = make_toy_context(protocol="dev_cv_test", n_splits=3, n_repeats=1, workdir=tmp_path)
    res = STAGE(ctx)
    assert res.rows_used == "dev" and res.n_rows == len(ctx.splits.dev)
    assert res.class_balance["count"].sum() == len(ctx.splits.dev)
    assert STAGE(ctx, EdaParams(rows="all")).n_rows == ctx.dataset.n_rows
    res = STAGE(make_toy_context(workdir=tmp_path))
    assert res.rows_used == "all" and "no development part" in res.rows_note


def test_time_series_per_run_downsampled(tmp_path):
    ctx = make_toy_context(workdir=tmp_path)
    res = STAGE(ctx, EdaParams(max_points_per_run=10))
    runs = ctx.dataset.frame["run"]
    assert [s.run for s in res.timeseries] == [str(r) for r in sorted(runs.unique())]
    for s in res.timeseries:
        assert s.n_original == int((runs.astype(str) == s.run).sum())
        assert len(s.t) <= 10 and len(s.t) == len(range(0, s.n_original, s.stride))
        assert np.all(np.diff(s.t) > 0) and set(s.values) == {"f1", "f2", "noise", "slip"}


def test_regression_dataset(tmp_path):
    rng = np.random.default_rng(0)
    frame = pd.DataFrame({"a": rng.normal(size=90), "b": rng.exponential(size=90)})
    frame["slip"] = 3 * frame["a"] + rng.normal(size=90)
    ds = _dataset(frame, ("a", "b"), target="slip", task="regression")
    res = STAGE(make_toy_context(ds, workdir=tmp_path, stratify=False))
    assert res.class_balance is None and res.histograms["a"].by_class is None
    assert res.spearman_slip["a"] > 0.8
