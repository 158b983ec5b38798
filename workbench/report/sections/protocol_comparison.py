"""Report section of the protocol_comparison stage: the shared folds vs leave-runs-out, with the gap."""

from __future__ import annotations

import math

import pandas as pd
import plotly.graph_objects as go

from workbench.report.model import Figure, ReportContext, Section, Table, Text
from workbench.stages.protocol_comparison import ProtocolComparisonResult

_PROTOCOL_NAMES = {
    "group_kfold": "grouped k-fold by run (leave runs out)",
    "leave_runs_out": "leave one run out",
}


def protocol_name(protocol: str, group: str | None = None, *, block_s: float | None = None,
                  published: bool = False) -> str:
    """The protocol as a reader would name it, from the protocol actually used (block length, group column)."""
    if protocol == "block_kfold":
        size = f"{block_s:g} s blocks" if block_s else "blocks"
        return f"{size}, stratified k-fold" + (" (published protocol)" if published else "")
    name = _PROTOCOL_NAMES.get(protocol, protocol)
    if group and protocol in ("group_kfold", "leave_runs_out") and group != "run":
        name = f"grouped k-fold by {group}" if protocol == "group_kfold" else f"leave one {group} out"
    return name


def _block_s(rc: ReportContext | None) -> float | None:
    windows = getattr(getattr(getattr(rc, "config", None), "data", None), "windows", None)
    return getattr(windows, "block_s", None)


def comparison_frame(result: ProtocolComparisonResult) -> pd.DataFrame:
    """One row per model: published %, pooled OOF % under both protocols, the gap, fold mean ± std."""
    t = result.table
    frame = pd.DataFrame({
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
    if not t["published_pct"].notna().any():  # no published figure for any model: no published columns
        frame = frame.drop(columns=["published %", "reproduction − published (points)"])
    return frame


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


def _published_caption(result: ProtocolComparisonResult, rc: ReportContext) -> str:
    """What the published column is, from this study's own data (skipped runs counted from the dataset)."""
    if not result.table["published_pct"].notna().any():
        return ""
    skipped = (getattr(rc.dataset, "extra", None) or {}).get("skipped_runs") or ()
    gap = (f"; the publication's data include the {len(skipped)} run(s) skipped here (see the overview), so the "
           "figures are comparable, not identical" if skipped else "")
    return f"published %: the figure the publication reports for that model{gap}. "


def info(result: ProtocolComparisonResult, rc: ReportContext) -> Section:
    """Tables, figure and text of the protocol comparison (nothing is recomputed)."""
    published = result.published is not None or bool(result.table["published_pct"].notna().any())
    shared = protocol_name(result.shared_protocol, block_s=_block_s(rc), published=published)
    leak = ("Blocks of one run land in training and test folds under the shared folds, so they measure partly how "
            "well a model recognises a run it has seen; " if result.shared_protocol == "block_kfold" else
            "Rows of one run can land in training and test folds under the shared folds; "
            if result.shared_protocol in ("repeated_kfold", "holdout", "repeated_holdout", "dev_cv_test") else
            "Both protocols keep runs apart to a degree; ")
    blocks = [
        Text(
            "Pooled out-of-fold accuracy (every test window of every fold" + (", the published metric" if published
                                                                            else "") + ") under the study's "
            f"shared folds -- {shared}, {result.shared_folds} folds -- and under "
            f"{protocol_name(result.honest_protocol, result.group)} ({result.honest_folds} folds over "
            f"{result.n_groups} groups of '{result.group}'). " + leak + "the grouped "
            "protocol tests every window on a model that never saw its group. The gap is the leak."
        ),
        Text(summary_text(result), kind="verdict"),
        Table("Accuracy under both protocols", comparison_frame(result),
              caption=_published_caption(result, rc) + "Per fold: mean ± std over folds.", decimals=2),
        Figure("Pooled accuracy by protocol", bars(result)),
        Table("Recall per class (%)", recall_frame(result), decimals=1),
    ]
    if result.published is not None:
        where = getattr(getattr(rc.config, "data", None), "published", None) if rc.config is not None else None
        blocks.append(Table("Published figures", result.published,
                            caption=f"Read from {where or 'the study’s published-figures table'} (data.published), "
                                    "with their source.", decimals=2))
    feats = pd.DataFrame({"model": list(result.features),
                          "features": [", ".join(f) for f in result.features.values()]})
    blocks.append(Table("Features of each model", feats))
    for n in result.notes:
        blocks.append(Text(n, kind="warning"))
    best = result.table.loc[result.table["shared_pct"].idxmax()] if len(result.table) else None
    summary = "" if best is None else (f"{best['model']}: {best['shared_pct']:.1f} % ({result.shared_protocol}) vs "
                                       f"{best['honest_pct']:.1f} % ({result.honest_protocol})")
    return Section("protocol_comparison", "Protocol comparison", tuple(blocks), summary)
