"""Report section of the error-analysis stage.

The confusion figure has one heatmap trace per model (a model dropdown switches visibility) and
a counts/row-normalised toggle that restyles ``z`` and ``text`` of every trace at once, so the
two menus stay consistent whichever is used first.
"""

from __future__ import annotations

import numpy as np
import plotly.graph_objects as go

from workbench.report.model import Figure, ReportContext, Section, Table, Text
from workbench.stages.error_analysis import ErrorAnalysisResult


def _text(z: np.ndarray, normalised: bool) -> list[list[str]]:
    return [["" if np.isnan(v) else (f"{v:.1%}" if normalised else f"{int(v)}") for v in row] for row in z]


def confusion_figure(result: ErrorAnalysisResult) -> go.Figure:
    """Pooled out-of-fold confusion, model dropdown + counts/normalised toggle."""
    labels = list(result.confusion)
    counts = [result.confusion[m].counts.to_numpy(dtype=float) for m in labels]
    norms = [result.confusion[m].normalised.to_numpy(dtype=float) for m in labels]
    classes = list(result.classes)
    fig = go.Figure()
    for i, m in enumerate(labels):
        fig.add_trace(go.Heatmap(z=counts[i], x=classes, y=classes, text=_text(counts[i], False),
                                 texttemplate="%{text}", colorscale="Blues", visible=i == 0, name=m,
                                 showscale=False))
    model_buttons = [dict(label=m, method="restyle", args=[{"visible": [j == i for j in range(len(labels))]}])
                     for i, m in enumerate(labels)]
    toggle = [dict(label="counts", method="restyle",
                   args=[{"z": counts, "text": [_text(z, False) for z in counts]}]),
              dict(label="row-normalised", method="restyle",
                   args=[{"z": norms, "text": [_text(z, True) for z in norms]}])]
    fig.update_layout(
        xaxis_title="predicted", yaxis_title="true", yaxis_autorange="reversed",
        updatemenus=[dict(buttons=model_buttons, direction="down", x=0.0, y=1.18, xanchor="left"),
                     dict(buttons=toggle, type="buttons", direction="right", x=1.0, y=1.18, xanchor="right")])
    return fig


def slip_figure(result: ErrorAnalysisResult) -> go.Figure:
    """Error rate per slip bin, coloured by zone (extreme low / middle / extreme high)."""
    bins = result.slip_bins
    colour = bins["zone"].map({"low extreme": "#d6604d", "high extreme": "#d6604d", "middle": "#4393c3"}).fillna(
        "#bbbbbb")
    centres = (bins["bin_low"] + bins["bin_high"]) / 2
    fig = go.Figure(go.Bar(x=centres, y=bins["error_rate"], width=bins["bin_high"] - bins["bin_low"],
                           marker_color=list(colour),
                           customdata=np.stack([bins["n_predictions"], bins["n_errors"]], axis=1),
                           hovertemplate="slip %{x}: error %{y:.1%} (%{customdata[1]} of %{customdata[0]})"))
    fig.update_layout(xaxis_title="true slip (%)", yaxis_title="error rate", yaxis_tickformat=".0%")
    return fig


def info(result: ErrorAnalysisResult, rc: ReportContext) -> Section:
    """Confusions, error vs slip, most-misclassified rows, feature contrasts, embedding comparison."""
    final = result.confusion[result.final]
    blocks: list = [Figure("Out-of-fold confusion matrices", confusion_figure(result),
                           caption=f"Out-of-fold predictions pooled over {final.n_repeats} repeat(s) "
                                   f"({final.n_predictions} predictions for the final model "
                                   f"'{result.final}'); pick a model and counts or row-normalised.")]
    blocks.append(Table(f"Per-class precision and recall ({result.final}, out-of-fold)", final.per_class))
    if result.slip_bins is not None:
        blocks.append(Figure("Error rate against true slip", slip_figure(result),
                             caption="Red bars: the bins counted as extreme low/high slip."))
        blocks.append(Table("Error rate per slip bin", result.slip_bins))
    blocks.append(Text(result.slip_verdict, kind="verdict"))
    blocks.append(Table("Most-misclassified rows", result.misclassified,
                        caption=f"Wrong (model, repeat) predictions per row over {len(result.misclassified_models)} "
                                f"model(s): {', '.join(result.misclassified_models)}. 'row' is the position in "
                                "the data table; run and t locate it in the time-series view."))
    blocks.append(Table("Feature contrast per confusion cell (LightSide)", result.contrast,
                        caption="horizontal = vs the correct cell of the true class (same row), vertical = vs the "
                                "correct cell of the predicted class (same column); *_diff = reference mean - cell "
                                "mean as LightSide; *_norm = |diff| / feature std; score = horizontal_norm - "
                                "vertical_norm (high: the feature makes these rows look like the predicted class)."))
    emb = result.embedding
    if emb is None:
        blocks.append(Text(result.embedding_note, kind="note"))
    else:
        blocks.append(Text(result.embedding_note))
        blocks.append(Table("3-class vs 4-class: per-class recall", emb.per_class))
        blocks.append(Table("3-class vs 4-class: accuracy and kappa", emb.summary,
                            caption="Per-fold means on the same shared folds; corrected resampled t-test of "
                                    "4-class minus 3-class."))
        blocks.append(Table("3-class vs 4-class: McNemar on pooled out-of-fold correctness", emb.mcnemar))
        blocks.append(Table("Where the embedded rows go", emb.transition,
                            caption="Embedded rows, pooled over repeats: true 3-class label and 3-class "
                                    "prediction against the 4-class prediction (counts)."))
        blocks.append(Text(emb.verdict, kind="verdict"))
    for note in result.notes:
        blocks.append(Text(note))
    acc = float(np.trace(final.counts.to_numpy()) / final.n_predictions)
    return Section("error_analysis", "Error analysis", tuple(blocks),
                   f"{result.final}: out-of-fold accuracy {acc:.3f}")



