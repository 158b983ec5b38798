"""Report section of the significance stage: win/tie/loss heatmap, pairs and ranking with intervals, 5x2cv."""

from __future__ import annotations

import numpy as np
import pandas as pd
import plotly.graph_objects as go

from workbench.report.model import Figure, ReportContext, Section, Table, Text
from workbench.stages.significance import MetricComparison, SignificanceResult

_OUTCOME_CODE = {"loss": 0.0, "tie": 1.0, "win": 2.0}
_COLOURS = [[0.0, "#d6604d"], [0.333, "#d6604d"], [0.333, "#f7f7f7"], [0.666, "#f7f7f7"], [0.666, "#4393c3"],
            [1.0, "#4393c3"]]


def wtl_heatmap(comp: MetricComparison) -> go.Figure:
    """Row model vs column model: colour = win/tie/loss, text = Holm-adjusted p of the pair."""
    matrix = comp.wtl.matrix
    labels = list(matrix.index)
    z = matrix.apply(lambda col: col.map(lambda v: _OUTCOME_CODE.get(v, np.nan))).to_numpy(dtype=float)
    p = pd.DataFrame(np.nan, index=labels, columns=labels)
    for a, b, padj in zip(comp.pairs["model_a"], comp.pairs["model_b"], comp.pairs["p_adjusted"], strict=True):
        p.loc[a, b] = p.loc[b, a] = padj
    text = [[("" if np.isnan(p.loc[r, c]) else f"{matrix.loc[r, c]}<br>p={p.loc[r, c]:.3g}") for c in labels]
            for r in labels]
    fig = go.Figure(go.Heatmap(z=z, x=labels, y=labels, text=text, texttemplate="%{text}", zmin=0, zmax=2,
                               colorscale=_COLOURS, showscale=False, hoverinfo="text"))
    fig.update_layout(xaxis_title="versus", yaxis_title="model", yaxis_autorange="reversed",
                      height=max(300, 60 * len(labels) + 120))
    return fig


def pairs_frame(comp: MetricComparison) -> pd.DataFrame:
    """The all-pairs table as shown (winner as text, '' when no significant difference)."""
    frame = comp.pairs.copy()
    frame["winner"] = frame["winner"].map(lambda w: w if isinstance(w, str) else "")
    return frame


def ranking_frame(comp: MetricComparison) -> pd.DataFrame:
    """Ranking with the Weka-style mark against the baseline and a best-group marker."""
    frame = comp.ranking.reset_index()
    frame["best_group"] = np.where(frame["in_best_group"], "★", "")
    frame["mark_vs_baseline"] = frame["model"].map(comp.marks).fillna("")
    return frame


def info(result: SignificanceResult, rc: ReportContext) -> Section:
    """Tables and figures of the significance stage (nothing is recomputed)."""
    blocks: list = []
    primary = result.primary
    blocks.append(Text(
        f"Best by mean {primary.metric}: {primary.best}. Statistically indistinguishable from it "
        f"({result.correction}-adjusted corrected resampled t-test, alpha = {result.alpha:g}, "
        f"n_test/n_train = {result.test_train_ratio:.4f}): {', '.join(primary.best_group)}.", kind="verdict"))
    for metric, comp in result.comparisons.items():
        blocks.append(Figure(f"Win/tie/loss on {metric}", wtl_heatmap(comp),
                             caption=f"Row model against column model on per-fold {metric}: blue = row wins, "
                                     f"red = row loses, grey = no significant difference; text = "
                                     f"{result.correction}-adjusted p."))
        blocks.append(Table(f"All pairs on {metric}", pairs_frame(comp),
                            caption="Corrected resampled t-test (Nadeau & Bengio) on the shared folds; mean_diff "
                                    "= mean(a - b) with its corrected 95 % interval (ci_low, ci_high) beside p; "
                                    "p_adjusted over all pairs."))
        blocks.append(Table(f"Ranking on {metric}", ranking_frame(comp),
                            caption=f"mean with its corrected 95 % interval (Nadeau-Bengio); "
                                    f"★ = in the group not significantly different from the best; "
                                    f"p_vs_best adjusted over the comparisons with the best; letters: compact "
                                    f"letter display over all pairs; mark vs '{comp.baseline}': v better, * worse.",
                            highlight_max=("mean",)))
    for metric, table in result.five_by_two.items():
        frame = table.copy()
        frame["winner"] = frame["winner"].map(lambda w: w if isinstance(w, str) else "")
        blocks.append(Table(f"5x2cv F-test on {metric}", frame.rename(columns={"t": "F"}),
                            caption="Alpaydin's combined 5x2cv F-test on its own 5 repetitions of 2-fold CV."))
    blocks.append(Text("The test set is not read here: McNemar's test and every test-set figure come after the "
                       "decision (Decision section, post-decision)."))
    for note in result.notes:
        blocks.append(Text(note))
    summary = f"best {primary.best}; best group: {', '.join(primary.best_group)}"
    return Section("significance", "Significance", tuple(blocks), summary)
