"""Report section of the tuning stage: the sweep curve (paper 001 Figs 2-3), Optuna history and importances.

Every figure is built from the stored result (the trials table), never from the Optuna RDB.
"""

from __future__ import annotations

import pandas as pd
import plotly.graph_objects as go
from plotly.subplots import make_subplots

from workbench.report.model import Figure, ReportContext, Section, Table, Text
from workbench.stages.tuning import FamilyResult, SweepResult, TuningResult

_BAND = {"accuracy": "rgba(31,119,180,0.2)", "kappa": "rgba(255,127,14,0.2)"}
_LINE = {"accuracy": "#1f77b4", "kappa": "#ff7f0e"}


def sweep_figure(sweep: SweepResult) -> go.Figure:
    """Accuracy and kappa against the swept value, ± std bands, best and default marked."""
    metrics = [m for m in ("accuracy", "kappa") if f"{m}_mean" in sweep.curve]
    fig = make_subplots(rows=1, cols=len(metrics), subplot_titles=[f"{m} vs {sweep.parameter}" for m in metrics])
    x = [str(v) for v in sweep.curve["value"]]
    for col, m in enumerate(metrics, start=1):
        mean, std = sweep.curve[f"{m}_mean"], sweep.curve[f"{m}_std"]
        fig.add_scatter(x=x + x[::-1], y=list(mean + std) + list((mean - std)[::-1]), fill="toself",
                        fillcolor=_BAND[m], line={"width": 0}, hoverinfo="skip", name=f"{m} ± std",
                        showlegend=True, row=1, col=col)
        fig.add_scatter(x=x, y=mean, mode="lines+markers", name=f"{m} mean", line={"color": _LINE[m]},
                        row=1, col=col)
        best = x.index(str(sweep.best_value))
        fig.add_scatter(x=[x[best]], y=[mean.iloc[best]], mode="markers", marker={"symbol": "star", "size": 14,
                        "color": "black"}, name="best" if col == 1 else "best ", showlegend=col == 1, row=1, col=col)
        if str(sweep.default_value) in x:
            d = x.index(str(sweep.default_value))
            fig.add_scatter(x=[x[d]], y=[mean.iloc[d]], mode="markers",
                            marker={"symbol": "diamond-open", "size": 12, "color": "black"},
                            name="default", showlegend=col == 1, row=1, col=col)
        fig.update_xaxes(title_text=sweep.parameter, type="category", row=1, col=col)
        fig.update_yaxes(title_text=m, row=1, col=col)
    return fig


def sweep_text(sweep: SweepResult) -> str:
    t = sweep.test[sweep.metric]
    decision = ("the difference is significant" if t["significant"] else
                "the difference is not significant, so the default is as good as the best value found")
    return (f"Best {sweep.parameter} by mean {sweep.metric}: {sweep.best_value} "
            f"({sweep.curve.loc[sweep.curve['label'] == sweep.best_label, f'{sweep.metric}_mean'].iloc[0]:.4f}); "
            f"default {sweep.default_value}. Best vs default: mean difference {t['mean_diff']:+.4f}, corrected "
            f"resampled t = {t['t']:.3f}, p = {t['p']:.4g} — {decision}.")


def history_figure(fam: FamilyResult) -> go.Figure:
    """Objective per trial (complete: dots, pruned: crosses at their last inner-fold value), best so far."""
    fig = go.Figure()
    for state, symbol, colour in (("COMPLETE", "circle", "#1f77b4"), ("PRUNED", "x", "#aaaaaa")):
        part = fam.trials[fam.trials["state"] == state]
        if len(part):
            fig.add_scatter(x=part["number"], y=part["value"], mode="markers", name=state.lower(),
                            marker={"symbol": symbol, "color": colour},
                            text=[", ".join(f"{k}={v}" for k, v in p.items()) for p in part["params"]],
                            hovertemplate="trial %{x}: %{y:.4f}<br>%{text}<extra></extra>")
    if len(fam.history):
        fig.add_scatter(x=fam.history["number"], y=fam.history["best_value"], mode="lines", line={"shape": "hv"},
                        name="best so far")
    fig.update_layout(xaxis_title="trial", yaxis_title="inner-CV objective")
    return fig


def importance_figure(fam: FamilyResult) -> go.Figure:
    items = sorted(fam.importances.items(), key=lambda kv: kv[1])
    fig = go.Figure(go.Bar(x=[v for _, v in items], y=[k for k, _ in items], orientation="h"))
    fig.update_layout(xaxis_title="importance (fANOVA)", yaxis_title="parameter", height=max(250, 50 * len(items) + 120))
    return fig


def best_params_frame(result: TuningResult) -> pd.DataFrame:
    rows = []
    for name, fam in result.families.items():
        row = {"family": name, "model": fam.model, "best_trial": fam.best_trial, "inner_cv_objective": fam.best_value,
               "finished_trials": fam.n_finished, "stopped_by": fam.stopped_by, "search_s": fam.seconds}
        if fam.tuned_scores is not None:
            for m in ("accuracy", "kappa"):
                if m in fam.tuned_scores.metrics:
                    row[f"{m}_mean"] = fam.tuned_scores.mean(m)
                    row[f"{m}_std"] = fam.tuned_scores.std(m)
        row["best_params"] = ", ".join(f"{k}={v}" for k, v in fam.best_params.items())
        rows.append(row)
    return pd.DataFrame(rows)


def trials_frame(fam: FamilyResult) -> pd.DataFrame:
    return fam.trials.drop(columns=["params"])


def info(result: TuningResult, rc: ReportContext) -> Section:
    """Figures and tables of the tuning stage (nothing is recomputed, the Optuna RDB is not read)."""
    blocks: list = []
    summary = ""
    if result.sweep is not None:
        s = result.sweep
        blocks.append(Text(sweep_text(s), kind="verdict"))
        blocks.append(Figure(f"{s.model.name}: {s.parameter} sweep", sweep_figure(s),
                             caption=f"Mean over the shared folds with ± one standard deviation bands; star = best "
                                     f"by {s.metric}, open diamond = the estimator's default."))
        blocks.append(Table(f"{s.parameter} sweep", s.curve, highlight_max=tuple(
            c for c in ("accuracy_mean", "kappa_mean") if c in s.curve)))
        summary = f"{s.parameter}: best {s.best_value} ({'significant' if s.significant else 'n.s.'} vs default)"
    if result.families:
        blocks.append(Text(
            f"Optuna TPE search per model family; objective: mean {result.objective} over a {result.inner_folds}-fold "
            f"inner CV of the {result.inner_rows} training (pool) rows — the untouched test rows are never used. "
            "The tuned models' scores on the shared folds are optimistic: their settings were chosen on the same "
            "rows; the untouched test rows (decision stage) are the honest check.", kind="note"))
        blocks.append(Table("Best configuration per family", best_params_frame(result),
                            caption="inner_cv_objective: best trial's inner-CV mean; accuracy/kappa: the tuned "
                                    "model on the shared folds (mean and std)."))
        for name, fam in result.families.items():
            if fam.n_resumed:
                blocks.append(Text(f"{name}: resumed a stored search ({fam.n_resumed} trials already finished, "
                                   f"{fam.n_run_now} run now).", kind="note"))
            if fam.stopped_by == "timeout":
                blocks.append(Text(f"{name}: the time budget ({fam.timeout_s:g} s) ran out after {fam.n_finished} of "
                                   f"{fam.n_trials} trials.", kind="warning"))
            blocks.append(Figure(f"{name}: optimisation history", history_figure(fam),
                                 caption="Each finished trial's objective; pruned trials at their last inner-fold "
                                         "running mean (median pruner)."))
            if fam.importances:
                blocks.append(Figure(f"{name}: parameter importances", importance_figure(fam),
                                     caption=fam.importance_note))
            else:
                blocks.append(Text(f"{name}: {fam.importance_note}.", kind="note"))
            blocks.append(Table(f"{name}: trials", trials_frame(fam), caption=f"Optuna study {fam.study_name}."))
        best = ", ".join(f"{n} {f.best_value:.3f}" for n, f in result.families.items() if f.best_value is not None)
        summary = "; ".join(x for x in (summary, f"tuned: {best}" if best else "") if x)
    if not blocks:
        blocks.append(Text("Neither a sweep nor a search was configured.", kind="note"))
    return Section(id="tuning", title="Tuning", blocks=tuple(blocks), summary=summary)
