"""Report section of the decision stage: verdict, candidates, test-set metrics and confusion."""

from __future__ import annotations

import pandas as pd
import plotly.graph_objects as go

from workbench.report.model import Figure, ReportContext, Section, Table, Text
from workbench.stages.decision import DecisionResult


def test_metrics_frame(result: DecisionResult) -> pd.DataFrame:
    """Test-set metric next to the chosen model's cross-validated mean +/- std."""
    rows = []
    for m, v in (result.test_metrics or {}).items():
        rows.append({"metric": m, "test": v, "cv_mean": result.cv_summary.get(f"{m}_mean"),
                     "cv_std": result.cv_summary.get(f"{m}_std")})
    return pd.DataFrame(rows, columns=["metric", "test", "cv_mean", "cv_std"])


def confusion_figure(cm: pd.DataFrame) -> go.Figure:
    """Counts heatmap, true class on rows."""
    fig = go.Figure(go.Heatmap(z=cm.to_numpy(), x=list(cm.columns), y=list(cm.index), text=cm.to_numpy(),
                               texttemplate="%{text}", colorscale="Blues"))
    fig.update_layout(xaxis_title="predicted", yaxis_title="true", yaxis_autorange="reversed")
    return fig


def info(result: DecisionResult, rc: ReportContext) -> Section:
    """Verdict, rule, candidates, and the single test-set evaluation."""
    blocks: list = [Text(f"Final model: {result.chosen}. {result.reasoning}", kind="verdict"),
                    Text(f"Rule: {result.rule}")]
    blocks.append(Table("Candidates", result.candidates,
                        caption="not_worse = not significantly worse than the best (p_vs_best >= alpha)."))
    if result.tuned_vs_default is not None:
        blocks.append(Table("Tuned vs default", result.tuned_vs_default,
                            caption="The significance stage's pair rows for each tuned model and its default."))
    if result.has_test:
        blocks.append(Table("Test-set metrics", test_metrics_frame(result),
                            caption=f"'{result.chosen}' refitted on the training rows, evaluated once on the "
                                    f"{len(result.test_rows)} untouched test rows.", decimals=4))
        blocks.append(Figure("Test confusion matrix", confusion_figure(result.test_confusion)))
        blocks.append(Table("Test confusion matrix (counts)", result.test_confusion.reset_index()))
        blocks.append(Table("Per-class precision and recall (test)", result.per_class))
        acc = result.test_metrics.get("accuracy")
        summary = f"{result.chosen}; test accuracy {acc:.3f}" if acc is not None else result.chosen
    else:
        blocks.append(Text("No untouched test set in this protocol: only cross-validated figures are reported.",
                           kind="warning"))
        cv = pd.DataFrame([{"metric": k[: -len("_mean")], "cv_mean": v, "cv_std": result.cv_summary[k[:-5] + "_std"]}
                           for k, v in result.cv_summary.items() if k.endswith("_mean")])
        blocks.append(Table("Cross-validated metrics", cv))
        cv_acc = result.cv_summary.get("accuracy_mean")
        summary = (f"{result.chosen}; CV accuracy {cv_acc:.3f} (no test set)" if cv_acc is not None
                   else f"{result.chosen} (no test set)")
    for note in result.notes:
        blocks.append(Text(note))
    return Section("decision", "Decision", tuple(blocks), summary)
