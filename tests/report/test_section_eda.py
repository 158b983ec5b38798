"""EDA section: tables carry the result's numbers; figures have the expected traces and toggles."""

from __future__ import annotations

import numpy as np
import pytest

from tests.conftest import make_toy_context
from workbench.report.model import Figure, ReportContext, Table, Text
from workbench.report.sections.eda import info
from workbench.stages.eda import STAGE, EdaParams


@pytest.fixture
def section(tmp_path):
    ctx = make_toy_context(workdir=tmp_path)
    res = STAGE(ctx, EdaParams(bins=12, max_points_per_run=10))
    rc = ReportContext(config=ctx.config, dataset=ctx.dataset, splits=ctx.splits, manifest={})
    return res, info(res, rc)


def _blocks(section, kind, title_part=""):
    return [b for b in section.blocks if isinstance(b, kind) and title_part in getattr(b, "title", "")]


def test_tables_equal_result(section):
    res, sec = section
    bal = _blocks(sec, Table, "Class balance")[0].frame
    assert bal["count"].tolist() == res.class_balance["count"].tolist()
    summ = _blocks(sec, Table, "Summary")[0].frame.set_index("feature")
    assert summ.loc["f1", "mean"] == res.summary.loc["f1", "mean"]
    assert summ.loc["f2", "kurtosis"] == res.summary.loc["f2", "kurtosis"]
    fits = _blocks(sec, Table, "Distribution fits")[0].frame.set_index("feature")
    for _, r in res.fits.iterrows():
        got = fits.loc[r["feature"], f"aic_{r['family']}"]
        assert (np.isnan(got) and np.isnan(r["aic"])) or got == r["aic"]
    assert fits["best"].to_dict() == res.best_family
    verdicts = [b.text for b in sec.blocks if isinstance(b, Text) and b.kind == "verdict"]
    assert verdicts == [res.verdict]


def test_histograms_have_class_toggle(section):
    res, sec = section
    fig = _blocks(sec, Figure, "Histogram of f2")[0].figure
    assert len(fig.data) == 1 + 3
    assert list(fig.data[0].y) == res.histograms["f2"].counts.tolist()
    for k in range(3):
        assert list(fig.data[1 + k].y) == res.histograms["f2"].by_class[k].tolist()
        assert fig.data[1 + k].name == res.classes[k]
    buttons = fig.layout.updatemenus[0].buttons
    assert [b.label for b in buttons] == ["overall", "by class"]
    assert buttons[1].args[0]["visible"] == [False, True, True, True]


def test_correlation_and_timeseries(section):
    res, sec = section
    heat = _blocks(sec, Figure, "correlations")[0].figure.data[0]
    np.testing.assert_array_equal(np.asarray(heat.z), res.pearson.to_numpy())
    ts = _blocks(sec, Figure, "Time series")[0]
    n_runs, n_vars = len(res.timeseries), len(res.timeseries[0].values)
    assert len(ts.figure.data) == n_vars
    buttons = ts.figure.layout.updatemenus[0].buttons
    assert len(buttons) == n_runs
    assert "Downsampled" in ts.caption
    # the button of run k carries run k's samples for every series
    k = n_runs - 1
    run = res.timeseries[k]
    x = np.asarray(buttons[k].args[0]["x"][0])
    pos = np.searchsorted(run.t, x)
    np.testing.assert_array_equal(run.t[pos], x)
    for j, trace in enumerate(ts.figure.data):
        np.testing.assert_array_equal(np.asarray(buttons[k].args[0]["y"][j]), run.values[trace.name][pos])


def _wide_eda(tmp_path, n_extra, n_runs=6):
    """EDA result and section on the toy table widened by ``n_extra`` noise features."""
    import dataclasses

    from tests.conftest import make_toy_context, make_toy_dataset
    from workbench.report.model import ReportContext
    from workbench.report.sections.eda import info
    from workbench.stages.eda import STAGE as EDA

    ds = make_toy_dataset(n_per_class=40, n_runs=n_runs)
    frame = ds.frame.copy()
    extra = [f"x{i}" for i in range(n_extra)]
    for i, name in enumerate(extra):
        frame[name] = np.random.default_rng(i).normal(size=len(frame))
    ds = dataclasses.replace(ds, frame=frame, features=ds.features + tuple(extra))
    ctx = make_toy_context(ds, workdir=tmp_path)
    res = EDA(ctx)
    return ds, res, info(res, ReportContext(ctx.config, ds, ctx.splits, {}))


def test_time_series_view_is_capped_for_wide_tables(tmp_path):
    from workbench.report.sections.eda import MAX_RUNS, MAX_SERIES

    ds, res, sec = _wide_eda(tmp_path, 12, n_runs=40)
    fig = next(b for b in sec.blocks if getattr(b, "title", "") == "Time series per run")
    assert len(fig.figure.data) == MAX_SERIES and len(fig.figure.layout.updatemenus[0].buttons) == MAX_RUNS
    assert "slip" in {t.name for t in fig.figure.data}
    assert "Shown: 8 of" in fig.caption


def test_wide_tables_get_one_histogram_figure_with_a_feature_dropdown(tmp_path):
    from workbench.report.model import Figure
    from workbench.report.sections.eda import MAX_HISTOGRAM_FIGURES

    ds, res, sec = _wide_eda(tmp_path, MAX_HISTOGRAM_FIGURES)
    figs = [b for b in sec.blocks if isinstance(b, Figure) and "istogram" in b.title]
    assert [f.title for f in figs] == ["Histograms per feature"]
    fig = figs[0].figure
    assert len(fig.data) == 3  # one trace per class
    buttons = fig.layout.updatemenus[0].buttons
    assert [b.label for b in buttons] == list(ds.features)
    for k in range(3):
        np.testing.assert_array_equal(buttons[1].args[0]["y"][k], res.histograms["f2"].by_class[k])
    np.testing.assert_array_equal(fig.data[0].y, res.histograms[ds.features[0]].by_class[0])
