"""Report section of the wrapper_selection stage: every subset's score, best and recommended subsets."""

from __future__ import annotations

import pandas as pd
import plotly.graph_objects as go

from workbench.report.model import Figure, ReportContext, Section, Table, Text
from workbench.stages.wrapper_selection import WrapperResult


def subset_frame(result: WrapperResult) -> pd.DataFrame:
    """Subset, size, metric (and kappa) mean and std, p against the best, flags; best first."""
    t = result.table
    m = result.metric
    out = pd.DataFrame({"subset": t["subset"], "size": t["size"],
                        f"{m}_mean": t[f"{m}_mean"], f"{m}_std": t[f"{m}_std"],
                        m: [f"{a:.4f} ± {b:.4f}" for a, b in zip(t[f"{m}_mean"], t[f"{m}_std"], strict=True)]})
    if "kappa_mean" in t and m != "kappa":
        out["kappa_mean"] = t["kappa_mean"]
        out["kappa_std"] = t["kappa_std"]
        out["kappa"] = [f"{a:.4f} ± {b:.4f}" for a, b in zip(t["kappa_mean"], t["kappa_std"], strict=True)]
    out["p_vs_best"] = t["p_vs_best"]
    out["worse than best"] = t["worse_than_best"].map({True: "yes", False: "no"})
    marks = []
    for best, rec, torque, all_f in zip(t["is_best"], t["is_recommended"], t["torque_only"], t["all_features"],
                                        strict=True):
        marks.append(", ".join(x for x, on in (("best", best), ("recommended", rec), ("torque only", torque),
                                                ("all features", all_f)) if on))
    out["marks"] = marks
    return out


TOP_SUBSETS = 30
"""Subsets drawn in the dot plot; the distribution of every subset's score is drawn beside it."""


def top_subsets(result: WrapperResult, n: int = TOP_SUBSETS) -> pd.DataFrame:
    """The ``n`` best-scoring subsets, plus the best and recommended ones wherever they rank."""
    t = result.table
    m = result.metric
    order = t.sort_values(f"{m}_mean", ascending=not result.higher_is_better, kind="stable")
    keep = order.head(n).index.union(t.index[t["is_best"] | t["is_recommended"]])
    return order.loc[[i for i in order.index if i in keep]]


def score_distribution(result: WrapperResult) -> go.Figure:
    """Histogram of the mean score of every subset scored (the dot plot shows only the top ones)."""
    m = result.metric
    fig = go.Figure(go.Histogram(x=result.table[f"{m}_mean"], nbinsx=40, name="subsets"))
    fig.update_layout(xaxis_title=f"{m} (mean over {result.n_folds} folds)", yaxis_title="subsets", height=320,
                      showlegend=False)
    return fig


def subset_figure(result: WrapperResult) -> go.Figure:
    """Dot plot of the mean score of the top subsets with ± std error bars; best and recommended marked."""
    t = top_subsets(result)
    m = result.metric
    colour = ["best" if b else "recommended" if r else "other" for b, r in zip(t["is_best"], t["is_recommended"],
                                                                            strict=True)]
    fig = go.Figure()
    for group in ("best", "recommended", "other"):
        sel = [c == group for c in colour]
        if not any(sel):
            continue
        sub = t[sel]
        fig.add_scatter(x=sub[f"{m}_mean"], y=sub["subset"], mode="markers", name=group,
                        error_x={"type": "data", "array": sub[f"{m}_std"]})
    fig.update_layout(xaxis_title=f"{m} (mean ± std over {result.n_folds} folds)",
                      yaxis={"title": "subset", "categoryorder": "array", "categoryarray": list(t["subset"])[::-1]},
                      height=max(300, 22 * len(t) + 120))
    return fig


def verdict_text(result: WrapperResult) -> str:
    m = result.metric
    t = result.table.set_index("subset")
    best, rec = " + ".join(result.best), " + ".join(result.recommended)
    text = (f"Best subset ({result.search} search, {result.model}): {best} with {m} "
            f"{t.loc[best, f'{m}_mean']:.4f} ± {t.loc[best, f'{m}_std']:.4f}. ")
    if result.recommended == result.best:
        text += "It is also the smallest subset not significantly worse than the best"
    else:
        text += (f"Recommended: {rec} ({len(result.recommended)} features, {m} {t.loc[rec, f'{m}_mean']:.4f}), the "
                 "smallest subset not significantly worse than the best")
    text += (f" (corrected resampled t-test, alpha = {result.alpha:g}, n_test/n_train = "
             f"{result.test_train_ratio:.4f}, {result.n_folds} folds).")
    return text


def torque_text(result: WrapperResult) -> str | None:
    c = result.torque_comparison
    if c is None:
        return None
    better = "higher" if (c.all_mean > c.torque_mean) == result.higher_is_better else "lower"
    sig = "significant" if c.test.p_value < result.alpha else "not significant"
    return (f"Torque only ({' + '.join(c.torque)}) vs all features ({' + '.join(c.all_features)}), paper 000 Fig. 6: "
            f"{c.metric} {c.torque_mean:.4f} vs {c.all_mean:.4f}; all features score {better} "
            f"(difference {c.test.mean_diff:+.4f}, p = {c.test.p_value:.3g}, {sig} at {result.alpha:g}).")


def info(result: WrapperResult, rc: ReportContext) -> Section:
    """Blocks of the wrapper-selection section (numbers straight from the result)."""
    blocks: list = [Text(verdict_text(result), kind="verdict")]
    torque = torque_text(result)
    if torque:
        blocks.append(Text(torque, kind="verdict"))
    for note in result.notes:
        blocks.append(Text(note, kind="note"))
    blocks.append(Table(f"Feature subsets scored by {result.model}", subset_frame(result),
                        caption=f"{len(result.table)} subsets ({result.search}); mean ± std over the shared folds; "
                                "p_vs_best: corrected resampled t-test against the best subset.",
                        highlight_max=(f"{result.metric}_mean",) if result.higher_is_better else ()))
    n = len(result.table)
    shown = len(top_subsets(result))
    blocks.append(Figure("Score by subset", subset_figure(result),
                         caption="Dots: mean over the folds; error bars: ± one standard deviation."
                                 + (f" The {shown} best subsets of {n} (best and recommended always shown); the "
                                    "distribution of all of them follows." if shown < n else "")))
    if shown < n:
        blocks.append(Figure("Score of every subset (distribution)", score_distribution(result),
                             caption=f"All {n} subsets scored by the search."))
    if len(result.trace):
        blocks.append(Table("SFFS steps", result.trace.copy(),
                            caption="Sequential floating forward selection (Pudil et al. 1994): add / conditional "
                                    "remove / jump to the best known subset of that size."))
    summary = f"best {' + '.join(result.best)}; recommended {' + '.join(result.recommended)}"
    return Section(id="wrapper_selection", title="Wrapper feature selection", blocks=tuple(blocks), summary=summary)
