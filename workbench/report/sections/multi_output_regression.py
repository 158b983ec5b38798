"""Report section of ``multi_output_regression``: paper 002 Table 3 layout, boxplots, GA-BP vs BP."""

from __future__ import annotations

import pandas as pd
import plotly.graph_objects as go

from workbench.report.model import Figure, ReportContext, Section, Table, Text
from workbench.stages.multi_output_regression import MultiOutputResult


def table3(result: MultiOutputResult) -> pd.DataFrame:
    """One row per repetition and model with MAE / RMSE per target, then the mean row (Table 3)."""
    cols = [c for c in result.per_repetition.columns if c.endswith(("_mae", "_rmse"))]
    rows = result.per_repetition.loc[:, ["model", "repetition", *cols]].copy()
    rows["repetition"] = rows["repetition"].astype(str)
    means = result.means.loc[:, ["model", *cols]].copy()
    means.insert(1, "repetition", "mean")
    return pd.concat([rows, means], ignore_index=True)


def boxplots(result: MultiOutputResult, metric: str) -> go.Figure:
    """Distribution over the repetitions of each target's ``metric`` per model (paper 002 Figs 9-10)."""
    fig = go.Figure()
    palette = ("#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2", "#7f7f7f")
    for k, label in enumerate(result.labels):
        # One trace per model across the targets: each model is listed once in the legend.
        sel = result.per_repetition.model == label
        y = [v for target in result.targets for v in result.per_repetition.loc[sel, f"{target}_{metric}"]]
        x = [target for target in result.targets for _ in range(int(sel.sum()))]
        fig.add_box(y=y, x=x, name=label, legendgroup=label, boxpoints="all", jitter=0.3,
                    marker_color=palette[k % len(palette)])
    fig.update_layout(boxmode="group", yaxis_title=f"{metric.upper()} (slip %)", xaxis_title="target",
                      margin={"t": 30})
    return fig


def examples_figure(result: MultiOutputResult, target: str) -> go.Figure:
    """Truth and predictions on sample test points of the first repetition (paper 002 Figs 11-12)."""
    ex = result.examples
    fig = go.Figure()
    x = list(range(len(ex)))
    fig.add_scatter(x=x, y=ex[f"{target}_true"], mode="lines+markers", name="measured")
    for label in result.labels:
        fig.add_scatter(x=x, y=ex[f"{target}_{label}"], mode="lines", name=label)
    fig.update_layout(xaxis_title="test point (first repetition, random sample)", yaxis_title=f"{target} (%)",
                      margin={"t": 30})
    return fig


def info(result: MultiOutputResult, rc: ReportContext) -> Section:
    blocks = [
        Text(
            f"{result.per_repetition['repetition'].nunique()} repeated hold-outs "
            f"(n_test/n_train = {result.test_train_ratio:.3f}); normalisation fitted on each training part only. "
            f"Targets: {', '.join(result.targets)} (percent)."
        ),
        Table("Mean errors over the repetitions", result.means, "MAE and RMSE in slip percentage points; seconds per fit."
              + (" ZeroR (mean) and median (baseline) predict each target's training mean / median (reference rows, "
                 "not in the paired tests)." if len(result.means) > len(result.labels) else ""), decimals=3),
        Table("Per repetition (paper 002 Table 3 layout)", table3(result), decimals=3),
        Figure("MAE over the repetitions", boxplots(result, "mae")),
        Figure("RMSE over the repetitions", boxplots(result, "rmse")),
    ]
    for target in result.targets:
        blocks.append(Figure(f"{target}: measured vs predicted", examples_figure(result, target),
                             f"{len(result.examples)} random test points of the first repetition."))
    if len(result.pairs):
        blocks.append(Table("Paired tests on MAE (corrected resampled t-test, Holm)", result.pairs, decimals=4))
        for row in result.pairs.itertuples():
            if {row.model_a, row.model_b} == {"BP", "GA-BP"}:
                verdict = (f"{row.better} has the lower {row.target} MAE (adjusted p = {row.p_adjusted:.3g})"
                           if row.significant else
                           f"GA-BP vs BP on {row.target} MAE: not significant (adjusted p = {row.p_adjusted:.3g})")
                blocks.append(Text(verdict, "verdict"))
    best = result.means[result.means["model"].isin(result.labels)].sort_values(f"{result.targets[0]}_mae").iloc[0]
    summary = f"best {result.targets[0]} MAE: {best['model']} {best[f'{result.targets[0]}_mae']:.2f} %"
    ga = result.pairs[(result.pairs.model_a.isin(["BP", "GA-BP"])) & (result.pairs.model_b.isin(["BP", "GA-BP"]))] \
        if len(result.pairs) else result.pairs
    if len(ga):
        summary += "; GA-BP vs BP " + ("significant" if ga["significant"].any() else "not significant")
    return Section("multi_output_regression", "Multi-output slip regression", tuple(blocks), summary)
