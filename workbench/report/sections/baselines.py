"""Report section of the baselines stage: paper 001 Table I, the learnability verdict, the OneR rule."""

from __future__ import annotations

import pandas as pd
import plotly.graph_objects as go

from workbench.evaluation.models import stand_in_note
from workbench.report.model import Figure, ReportContext, Section, Table, Text
from workbench.report.one_r_rule import rule_table
from workbench.report.undefined_metrics import undefined_kappa_note
from workbench.stages.baselines import BaselinesResult


def table_one(result: BaselinesResult) -> pd.DataFrame:
    """Paper 001 Table I shape: model, kappa, % correctly classified (mean and std over the folds)."""
    t = result.table
    return pd.DataFrame({
        "model": t["model"],
        "kappa_mean": t["kappa_mean"],
        "kappa_std": t["kappa_std"],
        "pct_correct_mean": t["accuracy_pct_mean"],
        "pct_correct_std": t["accuracy_pct_std"],
        "kappa": [f"{m:.4f} ± {s:.4f}" for m, s in zip(t["kappa_mean"], t["kappa_std"], strict=True)],
        "% correct": [f"{m:.2f} ± {s:.2f}" for m, s in zip(t["accuracy_pct_mean"], t["accuracy_pct_std"], strict=True)],
        "beats ZeroR": [("baseline" if m == result.baseline else "yes" if result.verdicts.get(m) else "no")
                        for m in t["model"]],
    })


def metrics_frame(result: BaselinesResult) -> pd.DataFrame:
    """Mean and std of every shown metric per model."""
    cols = ["model"]
    for m in result.metrics:
        cols += [f"{m}_mean", f"{m}_std"]
    return result.table.loc[:, [c for c in cols if c in result.table.columns]].copy()


def times_frame(result: BaselinesResult) -> pd.DataFrame:
    """Mean fit and predict seconds per fold, and their totals over the folds."""
    rows = []
    for label, fs in result.scores.items():
        rows.append({"model": label, "fit_s_mean": float(fs.fit_seconds.mean()),
                     "predict_s_mean": float(fs.predict_seconds.mean()),
                     "fit_s_total": float(fs.fit_seconds.sum()), "predict_s_total": float(fs.predict_seconds.sum())})
    return pd.DataFrame(rows)


def tests_frame(result: BaselinesResult) -> pd.DataFrame:
    """Each model against ZeroR: mean difference, t, raw and adjusted p, significance."""
    frame = result.tests.copy()
    frame["significant"] = frame["significant"].map({True: "yes", False: "no"})
    return frame


def bars(result: BaselinesResult) -> go.Figure:
    """Kappa and accuracy per model, error bars = std over the folds."""
    t = result.table
    fig = go.Figure()
    fig.add_bar(name="kappa", x=t["model"], y=t["kappa_mean"], error_y={"type": "data", "array": t["kappa_std"]})
    fig.add_bar(name="accuracy", x=t["model"], y=t["accuracy_pct_mean"] / 100.0,
                error_y={"type": "data", "array": t["accuracy_pct_std"] / 100.0})
    fig.update_layout(barmode="group", yaxis_title="score (mean over folds)", xaxis_title="model",
                      legend_title="metric")
    return fig


def verdict_text(result: BaselinesResult) -> str:
    metrics = " and ".join(result.test_metrics)
    how = (f"corrected resampled t-test (Nadeau & Bengio) of each model against {result.baseline} on per-fold "
           f"{metrics}, {result.correction}-adjusted over the models, alpha = {result.alpha:g}, "
           f"n_test/n_train = {result.test_train_ratio:.4f}, {result.n_folds} folds")
    if result.learnable is None:
        return f"No model other than {result.baseline} was scored, so learnability is not assessed ({how})."
    failing = [m for m, ok in result.verdicts.items() if not ok]
    if result.learnable:
        return f"Learnable: every model is significantly better than {result.baseline} on {metrics} ({how})."
    return (f"Not shown learnable: {', '.join(failing)} {'is' if len(failing) == 1 else 'are'} not significantly "
            f"better than {result.baseline} on {metrics} ({how}).")


def regression_frame(result: BaselinesResult) -> pd.DataFrame:
    """The regression line-up: RMSE, MAE and R^2 (mean and std over the folds), baselines first."""
    t = result.table
    out = pd.DataFrame({"model": t["model"]})
    for m in ("rmse", "mae", "r2"):
        if f"{m}_mean" in t:
            out[m] = [f"{a:.3f} ± {b:.3f}" for a, b in zip(t[f"{m}_mean"], t[f"{m}_std"], strict=True)]
            out[f"{m}_mean"] = t[f"{m}_mean"]
    out["beats ZeroR"] = [("baseline" if m == result.baseline else "yes" if result.verdicts.get(m) else "no")
                          for m in t["model"]]
    return out


def regression_info(result: BaselinesResult, rc: ReportContext) -> Section:
    """The section of a regression study: the mean predictor (ZeroR) and the median are the references."""
    blocks: list = [Text(verdict_text(result), kind="verdict"),
                    Table("Regression baselines and models", regression_frame(result),
                          caption=f"Mean ± std over the {result.n_folds} shared folds; {result.baseline} predicts the "
                                  "training fold's mean (ZeroR), median_regressor its median; features: "
                                  f"{', '.join(result.features)}.", decimals=3),
                    Table(f"Each model against {result.baseline}", tests_frame(result),
                          caption="mean_diff = mean(model - ZeroR) per fold (lower RMSE/MAE is better); two-sided "
                                  "corrected resampled t-test; significant = adjusted p < alpha and the model is better."),
                    Table("Fit and predict times", times_frame(result),
                          caption="Wall-clock seconds per fold (mean) and over all folds (total).")]
    best = result.table.sort_values("rmse_mean").iloc[0]
    zero = result.table.set_index("model").loc[result.baseline]
    summary = (f"best baseline {best['model']}: RMSE {best['rmse_mean']:.3g} (ZeroR {zero['rmse_mean']:.3g}); "
               + ("learnable" if result.learnable else "not shown learnable"))
    return Section(id="baselines", title="Baselines", blocks=tuple(blocks), summary=summary)


def info(result: BaselinesResult, rc: ReportContext) -> Section:
    """Tables, figure and text of the baselines stage (nothing is recomputed)."""
    if "kappa_mean" not in result.table:
        return regression_info(result, rc)
    blocks: list = [Text(verdict_text(result), kind="verdict")]
    undefined = undefined_kappa_note(result.scores, rc.splits, rc.dataset)
    if undefined is not None:
        blocks.append(undefined)
    if result.baseline_added:
        blocks.append(Text(f"{result.baseline} was not in the model list; it was added as the reference.",
                           kind="note"))
    blocks.append(Table(
        "Learning model selection (paper 001 Table I layout)", table_one(result),
        caption=f"Mean ± std over the {result.n_folds} shared folds; features: {', '.join(result.features)}.",
        highlight_max=("kappa_mean", "pct_correct_mean")))
    if stand_ins := stand_in_note(fs.spec for fs in result.scores.values()):
        blocks.append(Text(stand_ins, kind="note"))
    blocks.append(Figure("Kappa and accuracy by model", bars(result),
                         caption="Bars: mean over the shared folds; error bars: ± one standard deviation."))
    blocks.append(Table(f"Each model against {result.baseline}", tests_frame(result),
                        caption="mean_diff = mean(model - ZeroR) per fold; two-sided corrected resampled t-test; "
                                "significant = adjusted p <= alpha and the model is better.", decimals=6))
    if result.one_r is not None:
        o = result.one_r
        ranked = sorted(o.attribute_accuracy.items(), key=lambda kv: -kv[1])
        ranking = ", ".join(f"{f} {a:.3f}" for f, a in ranked[:5]) + (
            f" (and {len(ranked) - 5} more)" if len(ranked) > 5 else "")
        line, intervals = rule_table(o.rule)
        blocks.append(Text(
            f"OneR rule fitted on the {len(rc.splits.pool) if rc.splits is not None else 'pool'} CV rows: the "
            f"minimum-error attribute is {o.feature} (training accuracy {o.training_accuracy:.3f}; best "
            f"per-attribute training accuracies: {ranking}). {line}.", kind="note"))
        if len(intervals) > 4:
            blocks.append(Table(f"OneR rule on {o.feature} (merged intervals)", intervals,
                                caption="Neighbouring buckets of one class merged; thresholds rounded."))
    blocks.append(Table("All metrics", metrics_frame(result), caption="Mean and std over the shared folds.",
                        highlight_max=tuple(f"{m}_mean" for m in result.metrics)))
    blocks.append(Table("Fit and predict times", times_frame(result),
                        caption="Wall-clock seconds per fold (mean) and over all folds (total)."))
    best = result.table.sort_values("kappa_mean", ascending=False).iloc[0]
    summary = (f"best baseline {best['model']}: kappa {best['kappa_mean']:.3f}, {best['accuracy_pct_mean']:.1f}% "
               f"correct; " + ("learnable" if result.learnable else "not shown learnable"))
    return Section(id="baselines", title="Baselines", blocks=tuple(blocks), summary=summary)
