"""Report section of the filter_selection stage: paper 001 Tables II-III side by side, bars per method."""

from __future__ import annotations

import pandas as pd
import plotly.graph_objects as go

from workbench.report.model import Figure, ReportContext, Section, Table, Text
from workbench.stages.filter_selection import FilterResult

_TITLES = {"pearson": "Pearson (CorrelationAttributeEval)", "info_gain": "Information gain (MDL)",
           "one_r": "OneR accuracy", "mutual_info": "Mutual information"}


def side_by_side(result: FilterResult) -> pd.DataFrame:
    """One row per rank; per method its ranked score and feature (paper 001 Tables II-III layout)."""
    out = pd.DataFrame({"rank": range(1, len(result.features) + 1)})
    for m in result.methods:
        r = result.rankings[m]
        out[f"{m} score"] = r["score"].to_numpy()
        out[f"{m} feature"] = r["feature"].to_numpy()
    return out


def per_feature(result: FilterResult) -> pd.DataFrame:
    """Per feature: each method's score and rank, and the irrelevant flag as text."""
    frame = result.wide.reset_index()
    frame["irrelevant"] = frame["irrelevant"].map({True: "yes", False: "no"})
    return frame


def method_figure(result: FilterResult, method: str) -> go.Figure:
    """Bar chart of one method's scores, best first; irrelevant features in a second colour."""
    r = result.rankings[method]
    flagged = r["feature"].isin(result.irrelevant)
    fig = go.Figure()
    fig.add_bar(x=r.loc[~flagged, "feature"], y=r.loc[~flagged, "score"], name="kept")
    if flagged.any():
        fig.add_bar(x=r.loc[flagged, "feature"], y=r.loc[flagged, "score"], name="irrelevant")
    if method == result.threshold_method:
        fig.add_hline(y=result.threshold, line_dash="dash", annotation_text=f"threshold {result.threshold:g}")
    fig.update_layout(xaxis={"title": "feature", "categoryorder": "array", "categoryarray": list(r["feature"])},
                      yaxis_title=f"score ({result.units[method]})")
    return fig


def info(result: FilterResult, rc: ReportContext) -> Section:
    """Blocks of the filter-selection section (numbers straight from the result)."""
    if result.irrelevant:
        verdict = (f"Irrelevant by {result.threshold_method} < {result.threshold:g}: {', '.join(result.irrelevant)}; "
                   f"kept: {', '.join(result.kept) or 'none'}.")
    else:
        verdict = (f"No feature falls below {result.threshold_method} {result.threshold:g}: all "
                   f"{len(result.features)} features are relevant by the filter (as paper 001 found).")
    blocks: list = [Text(verdict, kind="verdict")]
    if result.skipped:
        blocks.append(Text("Not computed: " + "; ".join(f"{m} ({why})" for m, why in result.skipped.items()),
                           kind="note"))
    units = ", ".join(f"{m}: {u}" for m, u in result.units.items())
    blocks.append(Table("Filter rankings side by side", side_by_side(result),
                        caption=f"Ranked score and feature per method (paper 001 Tables II-III); units: {units}; "
                                f"computed on the {result.rows} rows ({result.n_rows})."))
    for m in result.methods:
        blocks.append(Figure(_TITLES[m], method_figure(result, m), caption=f"Score per feature ({result.units[m]})."))
    blocks.append(Table("Scores and ranks per feature", per_feature(result),
                        caption=f"irrelevant: {result.threshold_method} score below {result.threshold:g}."))
    top = {m: result.rankings[m]["feature"].iloc[0] for m in result.methods}
    summary = "top feature: " + ", ".join(f"{m} {f}" for m, f in top.items())
    return Section(id="filter_selection", title="Filter feature selection", blocks=tuple(blocks), summary=summary)
