"""Report section of the eda stage: class balance, histograms, summary, distribution fits, correlations, runs."""

from __future__ import annotations

import numpy as np
import pandas as pd
import plotly.graph_objects as go

from workbench.report.model import Figure, ReportContext, Section, Table, Text
from workbench.stages.eda import EdaResult


def balance_figure(result: EdaResult) -> go.Figure:
    """Bar chart of the class counts (proportion as hover text)."""
    b = result.class_balance
    fig = go.Figure(go.Bar(x=b["class"], y=b["count"], text=[f"{p:.1%}" for p in b["proportion"]],
                           textposition="outside", name="rows"))
    fig.update_layout(xaxis_title="class", yaxis_title="rows")
    return fig


def histogram_figure(result: EdaResult, feature: str) -> go.Figure:
    """One feature's histogram: overall, or each class overlaid, switched by a toggle (updatemenus)."""
    h = result.histograms[feature]
    centers = (h.edges[:-1] + h.edges[1:]) / 2
    widths = np.diff(h.edges)
    fig = go.Figure()
    fig.add_bar(x=centers, y=h.counts, width=widths, name="all rows", visible=True)
    n_cls = 0
    if h.by_class is not None:
        n_cls = len(result.classes)
        for k, c in enumerate(result.classes):
            fig.add_bar(x=centers, y=h.by_class[k], width=widths, name=str(c), opacity=0.55, visible=False)
        fig.update_layout(updatemenus=[{
            "type": "buttons", "direction": "right", "x": 0, "y": 1.15, "xanchor": "left",
            "buttons": [
                {"label": "overall", "method": "update",
                 "args": [{"visible": [True] + [False] * n_cls}, {"barmode": "overlay"}]},
                {"label": "by class", "method": "update",
                 "args": [{"visible": [False] + [True] * n_cls}, {"barmode": "overlay"}]},
            ],
        }])
    fig.update_layout(barmode="overlay", xaxis_title=feature, yaxis_title="rows", bargap=0)
    return fig


#: Above this many features the histograms share one figure with a feature dropdown: a hundred
#: separate plotly figures take seconds for a browser to lay out.
MAX_HISTOGRAM_FIGURES = 12


def histograms_dropdown_figure(result: EdaResult) -> go.Figure:
    """Every feature's histogram in one figure, classes overlaid, the feature chosen in a dropdown.

    One trace per class; each dropdown button restyles those traces with its feature's bins
    (plotly lays out a handful of traces fast; hundreds of hidden ones take seconds).
    """
    groups = list(result.classes) if result.histograms[result.features[0]].by_class is not None else ["all rows"]

    def columns(feature):
        h = result.histograms[feature]
        centers = (h.edges[:-1] + h.edges[1:]) / 2
        ys = list(h.by_class) if h.by_class is not None else [h.counts]
        return centers, np.diff(h.edges), ys

    fig = go.Figure()
    centers, widths, ys = columns(result.features[0])
    for g, y in zip(groups, ys, strict=True):
        fig.add_bar(x=centers, y=y, width=widths, name=str(g), opacity=0.55 if len(groups) > 1 else 1.0)
    buttons = []
    for feature in result.features:
        centers, widths, ys = columns(feature)
        buttons.append({"label": feature, "method": "update",
                        "args": [{"x": [centers] * len(ys), "y": ys, "width": [widths] * len(ys)},
                                 {"xaxis.title.text": feature}]})
    fig.update_layout(barmode="overlay", bargap=0, yaxis_title="rows", xaxis_title=result.features[0],
                      updatemenus=[{"buttons": buttons, "direction": "down", "x": 0, "y": 1.15, "xanchor": "left"}])
    return fig


def summary_frame(result: EdaResult) -> pd.DataFrame:
    """Summary statistics per feature (the result's table with the feature as a column)."""
    return result.summary.reset_index()


def fits_frame(result: EdaResult) -> pd.DataFrame:
    """Wide distribution-fit table: per feature the AIC and KS of each family, the best family."""
    f = result.fits
    rows = []
    for feat in result.features:
        sub = f[f["feature"] == feat].set_index("family")
        row = {"feature": feat}
        for fam in sub.index:
            row[f"aic_{fam}"] = sub.loc[fam, "aic"]
            row[f"ks_{fam}"] = sub.loc[fam, "ks"]
        row["best"] = result.best_family.get(feat, "none")
        skipped = [f"{fam}: {sub.loc[fam, 'skipped']}" for fam in sub.index if sub.loc[fam, "skipped"]]
        row["skipped"] = "; ".join(skipped)
        rows.append(row)
    return pd.DataFrame(rows)


def correlation_figure(result: EdaResult) -> go.Figure:
    """Pearson correlation heatmap among the features (values annotated)."""
    c = result.pearson
    fig = go.Figure(go.Heatmap(z=c.to_numpy(), x=list(c.columns), y=list(c.index), zmin=-1, zmax=1,
                               colorscale="RdBu", reversescale=True, text=np.round(c.to_numpy(), 2),
                               texttemplate="%{text}", colorbar={"title": "r"}))
    fig.update_layout(yaxis={"autorange": "reversed"})
    return fig


#: At most this many series (features, plus the continuous target) and runs in the time-series
#: view: a table with a hundred window features and seventy runs would otherwise draw 7,000
#: traces and make the page tens of MB. The caption says what was left out.
MAX_SERIES = 8
MAX_RUNS = 30


def timeseries_figure(result: EdaResult, max_points: int) -> tuple[go.Figure, int]:
    """Features and slip against time, one run visible at a time (run dropdown).

    Returns the figure and the stride applied here on top of the stage's own (to ``max_points``
    points per run in total over all traces). Draws the first :data:`MAX_SERIES` series (the
    continuous target always among them) of the first :data:`MAX_RUNS` runs.
    """
    series = result.timeseries[:MAX_RUNS]
    names = list(series[0].values)
    if len(names) > MAX_SERIES:
        keep = [n for n in names if n == result.continuous]
        names = keep + [n for n in names if n not in keep][: MAX_SERIES - len(keep)]
    extra = max(1, int(np.ceil(max(len(s.t) for s in series) * len(names) / max_points)))
    # One trace per series; the run dropdown restyles them with that run's samples (a few traces
    # render fast, runs x series hidden traces do not).
    fig = go.Figure()
    first = series[0]
    for name in names:
        axis = "y2" if name == result.continuous else "y"
        fig.add_scatter(x=first.t[::extra], y=first.values[name][::extra], mode="lines", name=f"{name}", yaxis=axis)
    buttons = [{"label": f"run {s.run}", "method": "update",
                "args": [{"x": [s.t[::extra]] * len(names), "y": [s.values[n][::extra] for n in names]},
                         {"title": f"run {s.run}"}]}
               for s in series]
    layout = {"xaxis_title": result.time_column, "yaxis_title": "feature value",
              "updatemenus": [{"buttons": buttons, "direction": "down", "x": 0, "y": 1.15, "xanchor": "left"}]}
    if result.continuous in names:
        layout["yaxis2"] = {"title": result.continuous, "overlaying": "y", "side": "right"}
    fig.update_layout(**layout)
    return fig, extra


def info(result: EdaResult, rc: ReportContext) -> Section:
    """Blocks of the EDA section (nothing recomputed; every number comes from the result)."""
    blocks: list = [Text(f"Rows analysed: {result.rows_note}", kind="note")]
    if result.class_balance is not None:
        if result.warning:
            blocks.append(Text(result.warning, kind="warning"))
        blocks.append(Figure("Class balance", balance_figure(result),
                             caption=f"Rows per class ({result.n_rows} rows); labels: share of the rows. "
                                     f"Majority/minority ratio {result.imbalance_ratio:.2f}, majority share "
                                     f"{result.majority_share:.1%}."))
        blocks.append(Table("Class balance", result.class_balance.copy(), caption="Counts and proportions."))
    if len(result.features) <= MAX_HISTOGRAM_FIGURES:
        for feat in result.features:
            blocks.append(Figure(f"Histogram of {feat}", histogram_figure(result, feat),
                                 caption=f"{len(result.histograms[feat].counts)} bins on edges common to all classes; "
                                         "the toggle overlays the classes."))
    else:
        blocks.append(Figure("Histograms per feature", histograms_dropdown_figure(result),
                             caption=f"{len(result.features)} features: choose one in the dropdown; classes "
                                     "overlaid, bins on edges common to all classes."))
    blocks.append(Table("Summary statistics", summary_frame(result),
                        caption="Skew: bias-corrected sample skewness; kurtosis: bias-corrected excess kurtosis."))
    blocks.append(Text(result.verdict, kind="verdict"))
    support = ("loc fixed at 0 for exponential, lognormal and gamma (families outside their support are skipped)"
               if result.fit_support == "fix_loc" else "loc estimated by maximum likelihood for every family")
    blocks.append(Table("Distribution fits (maximum likelihood)", fits_frame(result),
                        caption=f"AIC = 2k - 2 ln L (lower is better) and Kolmogorov-Smirnov statistic per family; "
                                f"{support}; fitted on {result.fit_rows} rows."))
    blocks.append(Table("Missing values", result.missing.copy(), caption="Per column of the table."))
    blocks.append(Figure("Feature correlations (Pearson)", correlation_figure(result),
                         caption="Pairwise complete rows."))
    if result.spearman_slip is not None:
        frame = result.spearman_slip.rename("spearman").rename_axis("feature").reset_index()
        blocks.append(Table(f"Spearman correlation with {result.continuous}", frame,
                            caption="Rank correlation of each feature with the continuous quantity."))
    if result.timeseries:
        max_points = rc.config.report.max_points if rc.config is not None else 5000
        fig, extra = timeseries_figure(result, max_points)
        strides = sorted({s.stride * extra for s in result.timeseries[:MAX_RUNS]})
        n_series = len(result.timeseries[0].values)
        left_out = ""
        if n_series > MAX_SERIES or len(result.timeseries) > MAX_RUNS:
            left_out = (f" Shown: {min(n_series, MAX_SERIES)} of {n_series} series and "
                        f"{min(len(result.timeseries), MAX_RUNS)} of {len(result.timeseries)} runs (page size).")
        blocks.append(Figure(
            "Time series per run", fig,
            caption=(f"Features and {result.continuous or 'no slip'} against {result.time_column}; choose the run in "
                     f"the dropdown. Downsampled: every {'/'.join(map(str, strides))}-th sample is drawn "
                     f"(at most {result.max_points_per_run} points per run kept by the stage); "
                     f"{len(result.timeseries)} runs.{left_out}")))
    summary = f"{result.n_best_normal} of {len(result.best_family)} features best fitted by a normal distribution"
    if result.imbalanced:
        summary += "; classes imbalanced"
    return Section(id="eda", title="Exploratory data analysis", blocks=tuple(blocks), summary=summary)
