"""Report section of the nested estimate: the honest figure, its interval, the optimism gap per step."""

from __future__ import annotations

import math

import pandas as pd
import plotly.graph_objects as go

from workbench.report.model import Figure, ReportContext, Section, Table, Text
from workbench.stages.nested_estimate import NestedEstimateResult


def headline_text(result: NestedEstimateResult) -> str:
    """One sentence: the procedure's estimate with its interval beside the paper-style figure and the gap."""
    m = result.metric
    est = result.estimates[m]
    opt = result.optimistic.get(m, math.nan)
    gap = (opt - est.estimate) if result.higher_is_better else (est.estimate - opt)
    return (f"Honest estimate of the whole selection procedure: {m} {est.estimate:.3f} "
            f"(95 % CI {est.low:.3f} to {est.high:.3f}, {est.n} outer folds); the study's paper-style (non-nested) "
            f"CV figure of the chosen model is {opt:.3f}, an optimism gap of {gap:+.3f}.")


def folds_frame(result: NestedEstimateResult) -> pd.DataFrame:
    """One row per outer fold: its test groups, the chosen model and features, the outer scores."""
    rows = []
    for f in result.folds:
        rows.append({"fold": f.fold, "test_groups": ", ".join(f.test_groups), "test_rows": len(f.test_rows),
                     "train_rows": f.train_rows, "chosen": f.chosen, "features": " + ".join(f.features),
                     **{m: f.metrics.get(m, math.nan) for m in result.metrics}, "seconds": f.seconds})
    return pd.DataFrame(rows)


def estimates_frame(result: NestedEstimateResult) -> pd.DataFrame:
    """Nested estimate with its interval beside the paper-style figure, per metric."""
    rows = []
    for m, est in result.estimates.items():
        opt = result.optimistic.get(m, math.nan)
        rows.append({"metric": m, "nested": est.estimate, "ci_low": est.low, "ci_high": est.high,
                     "paper_style_cv": opt, "gap": (opt - est.estimate) if result.higher_is_better
                     else (est.estimate - opt)})
    return pd.DataFrame(rows)


def gap_figure(result: NestedEstimateResult) -> go.Figure:
    """Inner (reported) vs outer (honest) figure of each step's pick."""
    m = result.metric
    s = result.steps
    fig = go.Figure()
    fig.add_bar(name="inner CV (what a paper reports)", x=s["step"], y=s[f"inner_{m}"])
    fig.add_bar(name="outer test fold (honest)", x=s["step"], y=s[f"outer_{m}"])
    fig.update_layout(barmode="group", yaxis_title=m, xaxis_title="step of the procedure")
    return fig


def info(result: NestedEstimateResult, rc: ReportContext) -> Section:
    """Verdict, estimates, the gap per step, the outer folds, the row-level comparison."""
    blocks: list = [Text(headline_text(result), kind="verdict"), Text(f"Protocol: {result.protocol}")]
    blocks.append(Table("Nested estimate vs paper-style figure", estimates_frame(result),
                        caption="nested = mean over the outer folds with a t interval (stats.intervals.t_interval); "
                                "paper_style_cv = the chosen model's mean on the study's own shared folds, which "
                                "also chose it."))
    blocks.append(Table("Optimism gap step by step", result.steps,
                        caption="inner_* = the pick's CV mean on the inner folds (on the outer training rows), "
                                "outer_* = its score on the outer test fold, both averaged over the outer folds; "
                                "gap = inner - outer (for errors: outer - inner); added = what this step's choosing "
                                "added to the gap of the step before; paper_* = the same pick's figure in the "
                                "study itself."))
    blocks.append(Figure("Reported vs honest figure per step", gap_figure(result)))
    choices = pd.Series(result.choices).value_counts()
    blocks.append(Text("Chosen in the outer folds: " + ", ".join(f"{k} ({v}x)" for k, v in choices.items())
                       + (". The procedure is stable." if len(choices) == 1 else
                          ". Different folds chose differently: the estimate is of the procedure, not of one model.")))
    blocks.append(Table("Outer folds", folds_frame(result)))
    if result.row_level is not None:
        blocks.append(Table("Row-level vs grouped test accuracy (paper 001 comparison)", result.row_level,
                            caption="The chosen model refitted on each split's training part and scored once on its "
                                    "test part (Wilson 95 % interval). The row-level split puts 100 Hz neighbours "
                                    "of every test row in training, so its figure flatters the model."))
    for note in result.notes:
        blocks.append(Text(note))
    est = result.estimates[result.metric]
    summary = f"nested {result.metric} {est.estimate:.3f} [{est.low:.3f}, {est.high:.3f}]"
    return Section("nested_estimate", "Nested estimate", tuple(blocks), summary)
