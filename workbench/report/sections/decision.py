"""Report section of the decision stage: verdict, ROPE vs Holm, candidates, then the post-decision test set."""

from __future__ import annotations

import pandas as pd
import plotly.graph_objects as go

from workbench.report.model import Figure, ReportContext, Section, Table, Text
from workbench.stages._decision_text import POINT_METRICS, fmt_rope
from workbench.stages.decision import Choice, DecisionResult

CANDIDATE_COLUMNS = ["model", "mean", "ci_low", "ci_high", "diff_vs_best", "diff_ci_low", "diff_ci_high",
                     "p_not_worse", "equivalent", "p_vs_best", "significantly_worse", "is_default", "chosen",
                     "holm_choice"]


def candidates_frame(choice: Choice) -> pd.DataFrame:
    """The candidates as shown: estimates, intervals and both rules' verdicts (booleans as marks)."""
    frame = choice.candidates.loc[:, [c for c in CANDIDATE_COLUMNS if c in choice.candidates]].copy()
    for col in ("equivalent", "significantly_worse", "is_default", "chosen", "holm_choice"):
        frame[col] = frame[col].map({True: "✓", False: ""})
    return frame


def equivalence_figure(choice: Choice) -> go.Figure:
    """Each model's difference from the best with its 95 % interval, over the shaded ROPE."""
    cand = choice.candidates
    scale = 100.0 if choice.metric in POINT_METRICS else 1.0
    unit = " (points)" if scale == 100.0 else ""
    sign = 1.0 if choice.higher_is_better else -1.0
    diff = scale * cand["diff_vs_best"]
    lo, hi = scale * cand["diff_ci_low"], scale * cand["diff_ci_high"]
    rope = scale * choice.rope
    fig = go.Figure()
    if rope == rope:  # no band when the Holm rule decides without a ROPE (NaN)
        fig.add_vrect(x0=-rope, x1=rope, fillcolor="#b8e186", opacity=0.4, line_width=0,
                      annotation_text=f"ROPE ±{fmt_rope(choice.rope, choice.metric)}",
                      annotation_position="top left")
    fig.add_trace(go.Scatter(
        x=diff, y=cand["model"], mode="markers", marker={"size": 9, "color": "#2166ac"},
        error_x={"type": "data", "symmetric": False, "array": hi - diff, "arrayminus": diff - lo},
        text=[f"P(not worse) = {p:.3f}" for p in cand["p_not_worse"]], hoverinfo="text+x+y", name="difference"))
    fig.update_layout(xaxis_title=f"{choice.metric} of model − best{unit}" + ("" if sign > 0 else " (lower is better)"),
                      yaxis_autorange="reversed", height=max(260, 40 * len(cand) + 140), showlegend=False)
    return fig


def post_decision_blocks(result: DecisionResult) -> list:
    """The single read of the test set, after the choice: figures with intervals, McNemar, confusion."""
    post = result.post_decision
    n = len(post.rows)
    blocks: list = [Text(f"Post-decision (test set read once, after the choice): the {n} untouched test rows were "
                         "not used by any stage before this point; these figures never feed back into the choice.",
                         kind="note")]
    blocks.append(Table("Post-decision: chosen, runner-up and default configuration on the test set", post.figures,
                        caption="CV mean with its corrected 95 % interval (Nadeau-Bengio) beside test accuracy with "
                                "its Wilson 95 % interval; each model fitted once on the training rows."))
    if post.mcnemar is not None and len(post.mcnemar):
        blocks.append(Table("Post-decision: McNemar, chosen vs runner-up and vs default", post.mcnemar,
                            caption="diff = accuracy_a − accuracy_b with its matched-pairs 95 % interval "
                                    "(Agresti); b = a right & b wrong, c = a wrong & b right; significant when "
                                    f"p_adjusted <= {post.alpha:g}."))
    rows = [{"metric": m, "test": v, "cv_mean": result.cv_summary.get(f"{m}_mean"),
             "cv_ci_low": (result.cv_intervals.get(m) or [None, None])[0],
             "cv_ci_high": (result.cv_intervals.get(m) or [None, None])[1]} for m, v in post.test_metrics.items()]
    blocks.append(Table("Post-decision: test-set metrics of the chosen model", pd.DataFrame(rows),
                        caption=f"'{result.chosen}' refitted on the training rows, evaluated once on the {n} "
                                "untouched test rows, beside its cross-validated mean and corrected interval.",
                        decimals=4))
    if post.confusion is not None:
        blocks.append(Figure("Post-decision: test confusion matrix", confusion_figure(post.confusion)))
        blocks.append(Table("Post-decision: test confusion matrix (counts)", post.confusion.reset_index()))
        blocks.append(Table("Post-decision: per-class precision and recall (test)", post.per_class))
    return blocks


def confusion_figure(cm: pd.DataFrame) -> go.Figure:
    """Counts heatmap, true class on rows."""
    fig = go.Figure(go.Heatmap(z=cm.to_numpy(), x=list(cm.columns), y=list(cm.index), text=cm.to_numpy(),
                               texttemplate="%{text}", colorscale="Blues"))
    fig.update_layout(xaxis_title="predicted", yaxis_title="true", yaxis_autorange="reversed")
    return fig


def info(result: DecisionResult, rc: ReportContext) -> Section:
    """Verdict, the two rules, candidates with intervals, and the post-decision test set."""
    choice = result.choice
    blocks: list = [Text(f"Final model: {result.chosen}. {result.reasoning}", kind="verdict"),
                    Text(choice.agreement, kind="warning" if choice.disagree else "note"),
                    Text(f"Rule: {result.rule}")]
    blocks.append(Figure("Difference from the best, with the region of practical equivalence",
                         equivalence_figure(choice),
                         caption="Mean per-fold difference from the best model with its corrected 95 % interval; "
                                 "hover for the posterior probability of not being practically worse."))
    blocks.append(Table("Candidates", candidates_frame(choice),
                        caption=f"mean with its corrected 95 % interval; p_not_worse = posterior probability of being "
                                f"at most {fmt_rope(choice.rope, choice.metric)} worse than the best (Bayesian "
                                f"correlated t-test), equivalent when >= {choice.min_probability:g}; p_vs_best = "
                                f"{choice.correction}-adjusted corrected t-test, significantly worse when p <= "
                                f"{choice.alpha:g}; holm_choice = what the Holm rule would choose."))
    if result.tuned_vs_default is not None:
        blocks.append(Table("Tuned vs default", result.tuned_vs_default,
                            caption="The significance stage's pair rows for each tuned model and its default."))
    if result.post_decision is not None:
        blocks.extend(post_decision_blocks(result))
        acc = result.test_metrics.get("accuracy")
        summary = (f"{result.chosen}; test accuracy {acc:.3f} (post-decision)" if acc is not None
                   else result.chosen)
    else:
        blocks.append(Text("No untouched test set in this protocol: only cross-validated figures are reported.",
                           kind="warning"))
        cv = pd.DataFrame([{"metric": k[: -len("_mean")], "cv_mean": v, "cv_std": result.cv_summary[k[:-5] + "_std"],
                            "cv_ci_low": (result.cv_intervals.get(k[:-5]) or [None, None])[0],
                            "cv_ci_high": (result.cv_intervals.get(k[:-5]) or [None, None])[1]}
                           for k, v in result.cv_summary.items() if k.endswith("_mean")])
        blocks.append(Table("Cross-validated metrics", cv, caption="Mean over the shared folds with its corrected "
                                                                   "95 % interval (Nadeau-Bengio)."))
        cv_acc = result.cv_summary.get("accuracy_mean")
        summary = (f"{result.chosen}; CV accuracy {cv_acc:.3f} (no test set)" if cv_acc is not None
                   else f"{result.chosen} (no test set)")
    for note in result.notes:
        blocks.append(Text(note))
    return Section("decision", "Decision", tuple(blocks), summary)
