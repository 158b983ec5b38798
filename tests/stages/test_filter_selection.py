"""The filter_selection stage on tables whose feature relevance is known by construction."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from pydantic import ValidationError

from tests.conftest import make_toy_context
from workbench.data.dataset import Dataset
from workbench.engine.fingerprint import hash_frame
from workbench.stages.filter_selection import STAGE, FilterSelectionParams


def _known_relevance(n_per_class: int = 60, seed: int = 0) -> Dataset:
    rng = np.random.default_rng(seed)
    y = np.repeat(np.array(["low", "moderate", "high"], dtype=object), n_per_class)
    k = np.repeat([0, 1, 2], n_per_class)
    frame = pd.DataFrame({
        "noise": rng.normal(0, 1, y.size),           # independent of the class
        "weak": k + rng.normal(0, 2.0, y.size),      # some signal
        "strong": k + rng.normal(0, 0.3, y.size),    # nearly separates the classes
        "y": y,
    })
    return Dataset(frame=frame, features=("noise", "weak", "strong"), target="y", task="classification",
                   fingerprint=hash_frame(frame), source="test", classes=("low", "moderate", "high"))


def _weka_pearson(x: np.ndarray, y: np.ndarray) -> float:
    """Independent check: sum_k (n_k/n) |corr(x, [y == k])| with numpy's corrcoef."""
    return sum(np.mean(y == c) * abs(np.corrcoef(x, (y == c).astype(float))[0, 1]) for c in np.unique(y))


def test_known_relevance_order_and_noise_flagged(tmp_path):
    ctx = make_toy_context(_known_relevance(), workdir=tmp_path)
    res = STAGE(ctx)
    assert res.methods == ("pearson", "info_gain", "one_r", "mutual_info")
    for m in res.methods:
        assert res.rankings[m]["feature"].tolist() == ["strong", "weak", "noise"], m
        assert res.rankings[m]["rank"].tolist() == [1, 2, 3]
        assert list(res.rankings[m].columns) == ["rank", "score", "feature"]
    assert res.irrelevant == ("noise",) and res.kept == ("weak", "strong")
    assert bool(res.wide.loc["noise", "irrelevant"]) and not res.wide.loc["weak", "irrelevant"]
    assert len(res.table) == 4 * 3 and set(res.table["method"]) == set(res.methods)


def test_scores_are_computed_on_the_pool_rows(tmp_path):
    ds = _known_relevance()
    ctx = make_toy_context(ds, protocol="holdout", test_size=0.3, workdir=tmp_path)
    res = STAGE(ctx)
    pool = ctx.splits.pool
    assert res.rows == "pool" and res.n_rows == len(pool) < ds.n_rows
    y = ds.y[pool]
    for f in ds.features:
        expect = _weka_pearson(ds.frame[f].to_numpy()[pool], y)
        assert res.wide.loc[f, "pearson_score"] == pytest.approx(expect, rel=1e-10)
    # OneR scores are percentages of correctly classified rows (CV)
    assert 0 <= res.wide["one_r_score"].min() and res.wide["one_r_score"].max() <= 100
    res_all = STAGE(ctx, FilterSelectionParams(rows="all"))
    assert res_all.n_rows == ds.n_rows
    assert res_all.wide.loc["weak", "pearson_score"] == pytest.approx(_weka_pearson(ds.frame["weak"].to_numpy(), ds.y))


def test_threshold_is_a_parameter(tmp_path):
    ctx = make_toy_context(_known_relevance(), workdir=tmp_path)
    res = STAGE(ctx, FilterSelectionParams(methods=("pearson",), threshold=0.95))
    assert res.methods == ("pearson",) and res.irrelevant == ("noise", "weak", "strong") and res.kept == ()
    res = STAGE(ctx, FilterSelectionParams(methods=("pearson", "one_r"), threshold=0.0))
    assert res.irrelevant == ()
    with pytest.raises(ValidationError, match="methods"):
        FilterSelectionParams(methods=("chi2",))
    with pytest.raises(ValidationError, match="threshold_method"):
        FilterSelectionParams(threshold_method="gini")


def test_regression_study(tmp_path):
    rng = np.random.default_rng(1)
    frame = pd.DataFrame({"a": rng.normal(size=120), "b": rng.normal(size=120)})
    frame["slip"] = 2 * frame["a"] + 0.5 * rng.normal(size=120)
    ds = Dataset(frame=frame, features=("a", "b"), target="slip", task="regression", fingerprint=hash_frame(frame),
                 source="test")
    res = STAGE(make_toy_context(ds, stratify=False, workdir=tmp_path))
    assert res.methods == ("pearson", "mutual_info") and set(res.skipped) == {"info_gain", "one_r"}
    pool = np.arange(120)
    r = abs(np.corrcoef(frame["a"].to_numpy()[pool], frame["slip"].to_numpy()[pool])[0, 1])
    assert res.wide.loc["a", "pearson_score"] == pytest.approx(r)
    assert res.rankings["mutual_info"]["feature"].tolist() == ["a", "b"]


def test_statistics_on_two_workers_equal_serial(tmp_path):
    """The statistics run side by side on the executor: the same tables as one after another."""
    ds = _known_relevance()
    serial = STAGE(make_toy_context(ds, workdir=tmp_path / "a", n_jobs=1), FilterSelectionParams())
    pooled = STAGE(make_toy_context(ds, workdir=tmp_path / "b", n_jobs=2), FilterSelectionParams())
    pd.testing.assert_frame_equal(serial.table, pooled.table, check_exact=True)
    pd.testing.assert_frame_equal(serial.wide, pooled.wide, check_exact=True)
    assert serial.methods == pooled.methods == ("pearson", "info_gain", "one_r", "mutual_info")
    assert list(serial.rankings) == list(serial.methods)
