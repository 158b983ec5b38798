"""Report section of the protocol_comparison stage: published protocol vs leave-runs-out, with the gap."""

from __future__ import annotations

import math

import pandas as pd
import plotly.graph_objects as go

from workbench.report.model import Figure, ReportContext, Section, Table, Text
from workbench.stages.protocol_comparison import ProtocolComparisonResult

_PROTOCOL_NAMES = {
    "block_kfold": "5 s blocks, stratified k-fold (published protocol)",
    "group_kfold": "grouped k-fold by run (leave runs out)",
    "leave_runs_out": "leave one run out",
}


def protocol_name(protocol: str, group: str | None = None) -> str:
    name = _PROTOCOL_NAMES.get(protocol, protocol)
    if group and protocol == "group_kfold" and group != "run":
        name = f"grouped k-fold by {group}"
    return name


def comparison_frame(result: ProtocolComparisonResult) -> pd.DataFrame:
    """One row per model: published %, pooled OOF % under both protocols, the gap, fold mean ± std."""
    t = result.table
    return pd.DataFrame({
        "model": t["model"],
        "features": t["n_features"],
        "published %": t["published_pct"],
        f"{result.shared_protocol} pooled %": t["shared_pct"],
        f"{result.honest_protocol} pooled %": t["honest_pct"],
        "gap (points)": t["gap_points"],
        f"{result.shared_protocol} per fold %": [f"{m:.2f} ± {s:.2f}" for m, s in
                                                zip(t["shared_fold_mean_pct"], t["shared_fold_std_pct"], strict=True)],
        f"{result.honest_protocol} per fold %": [f"{m:.2f} ± {s:.2f}" for m, s in
                                                zip(t["honest_fold_mean_pct"], t["honest_fold_std_pct"], strict=True)],
        "reproduction − published (points)": t["shared_pct"] - t["published_pct"],
    })


def recall_frame(result: ProtocolComparisonResult) -> pd.DataFrame:
    """Per-class recall (%), one column per (model, protocol)."""
    pc = result.per_class
    if pc.empty:
        return pc
    wide = pc.pivot_table(index="class", columns=["model", "protocol"], values="recall_pct", sort=False)
    wide.columns = [f"{m} ({p})" for m, p in wide.columns]
    return wide.reset_index()


def bars(result: ProtocolComparisonResult) -> go.Figure:
    """Pooled accuracy per model under each protocol, with the published figure where there is one."""
    t = result.table
    fig = go.Figure()
    fig.add_bar(name=protocol_name(result.shared_protocol), x=t["model"], y=t["shared_pct"])
    fig.add_bar(name=protocol_name(result.honest_protocol, result.group), x=t["model"], y=t["honest_pct"])
    if t["published_pct"].notna().any():
        fig.add_scatter(name="published", x=t["model"], y=t["published_pct"], mode="markers",
                        marker={"symbol": "diamond", "size": 12})
    fig.update_layout(barmode="group", yaxis_title="pooled out-of-fold accuracy (%)", xaxis_title="model",
                      legend_title="protocol")
    return fig


def summary_text(result: ProtocolComparisonResult) -> str:
    t = result.table
    parts = []
    for _, r in t.iterrows():
        pub = "" if math.isnan(r["published_pct"]) else f" (published {r['published_pct']:.2f} %)"
        parts.append(f"{r['model']}: {r['shared_pct']:.2f} % under {result.shared_protocol}{pub}, "
                     f"{r['honest_pct']:.2f} % under {result.honest_protocol} (gap {r['gap_points']:+.2f} points)")
    return "; ".join(parts) + "."


def info(result: ProtocolComparisonResult, rc: ReportContext) -> Section:
    """Tables, figure and text of the protocol comparison (nothing is recomputed)."""
    blocks = [
        Text(
            f"Pooled out-of-fold accuracy (every test window of every fold, the published metric) under the study's "
            f"shared folds -- {protocol_name(result.shared_protocol)}, {result.shared_folds} folds -- and under "
            f"{protocol_name(result.honest_protocol, result.group)} ({result.honest_folds} folds over "
            f"{result.n_groups} groups of '{result.group}'). Blocks of one run land in training and test folds under "
            "the published protocol, so it measures partly how well a model recognises a run it has seen; the grouped "
            "protocol tests every window on a model that never saw its run. The gap is the leak."
        ),
        Text(summary_text(result), kind="verdict"),
        Table("Accuracy under both protocols", comparison_frame(result),
              caption="published %: from the paper, with the four missing IMU files included (comparable, not "
                      "identical). Per fold: mean ± std over folds.", decimals=2),
        Figure("Pooled accuracy by protocol", bars(result)),
        Table("Recall per class (%)", recall_frame(result), decimals=1),
    ]
    if result.published is not None:
        blocks.append(Table("Published figures", result.published,
                            caption="Stored in data/borealtc/published.csv with their source.", decimals=2))
    feats = pd.DataFrame({"model": list(result.features),
                          "features": [", ".join(f) for f in result.features.values()]})
    blocks.append(Table("Features of each model", feats))
    for n in result.notes:
        blocks.append(Text(n, kind="warning"))
    best = result.table.loc[result.table["shared_pct"].idxmax()] if len(result.table) else None
    summary = "" if best is None else (f"{best['model']}: {best['shared_pct']:.1f} % ({result.shared_protocol}) vs "
                                       f"{best['honest_pct']:.1f} % ({result.honest_protocol})")
    return Section("protocol_comparison", "Protocol comparison", tuple(blocks), summary)
