"""Report section of ``regression_vs_classification`` (paper 000 Figs. 5b, 6, 7a-d): pure, fits nothing."""

from __future__ import annotations

import numpy as np
import pandas as pd
import plotly.graph_objects as go
from plotly.subplots import make_subplots

from workbench.report.model import Figure, ReportContext, Section, Table, Text


def leaderboard(result) -> pd.DataFrame:
    """All protocols stacked: protocol, model, kind, MAE (regressors), accuracy, kappa, train/test seconds."""
    frames = []
    for pname, pr in result.protocols.items():
        t = pr.table[["model", "kind", "mae_mean", "mae_std", "rmse_mean", "r2_mean", "accuracy_mean", "accuracy_std",
                      "kappa_mean", "kappa_std", "fit_seconds", "predict_seconds"]].copy()
        t.insert(0, "protocol", pname)
        t.insert(1, "folds", pr.n_folds)
        frames.append(t)
    return pd.concat(frames, ignore_index=True)


def ablation_pivot(result) -> pd.DataFrame:
    """Per regressor: MAE with all features, with torque only, and their ratio (paper 000 Fig. 6)."""
    ab = result.ablation
    rows = []
    for reg, g in ab.groupby("regressor", sort=False):
        full = g.loc[g["is_full"], "mae"]
        torque = g.loc[g["is_torque_only"], "mae"]
        best = g.loc[g["mae"].idxmin()]
        row = {"regressor": reg, "mae_all_features": float(full.iloc[0]) if len(full) else np.nan,
               "mae_torque_only": float(torque.iloc[0]) if len(torque) else np.nan,
               "best_subset": best["subset"], "mae_best_subset": float(best["mae"])}
        row["torque_only_over_all"] = row["mae_torque_only"] / row["mae_all_features"]
        rows.append(row)
    return pd.DataFrame(rows)


def _confusion_figure(result, protocol: str, models: list[str]) -> go.Figure:
    pr = result.protocols[protocol]
    fig = make_subplots(rows=1, cols=len(models), subplot_titles=models, horizontal_spacing=0.12)
    labels = list(result.labels)
    for j, m in enumerate(models, start=1):
        cm = pr.models[m].confusion.astype(float)
        norm = cm / np.maximum(cm.sum(axis=1, keepdims=True), 1)
        for visible, z, text in ((True, cm, cm.astype(int).astype(str)), (False, norm, np.round(norm, 3).astype(str))):
            fig.add_trace(go.Heatmap(z=z, x=labels, y=labels, text=text, texttemplate="%{text}", colorscale="Blues",
                                     showscale=False, visible=visible), row=1, col=j)
        fig.update_xaxes(title_text="predicted", row=1, col=j)
        fig.update_yaxes(title_text="true", autorange="reversed", row=1, col=j)
    n = len(models)
    fig.update_layout(updatemenus=[{"type": "buttons", "direction": "right", "x": 0, "y": 1.25, "buttons": [
        {"label": "counts", "method": "update", "args": [{"visible": [True, False] * n}]},
        {"label": "row-normalised", "method": "update", "args": [{"visible": [False, True] * n}]}]}],
        height=380, margin={"t": 90})
    return fig


def _timing_figure(result, protocol: str) -> go.Figure:
    t = result.protocols[protocol].table
    fig = go.Figure([go.Bar(name="train", x=t["model"], y=t["fit_seconds"]),
                     go.Bar(name="test", x=t["model"], y=t["predict_seconds"])])
    # Log axis with plain decimal ticks at each power of ten (no ambiguous "2 5 2 5" minor labels).
    fig.update_layout(barmode="group", yaxis_type="log", yaxis_title="seconds per fit (log scale)", height=350,
                      yaxis={"dtick": 1, "tickformat": "~g", "minor": {"showgrid": True}})
    return fig


def _reliability_figure(cal, labels) -> go.Figure:
    fig = go.Figure([go.Scatter(x=[0, 1], y=[0, 1], mode="lines", line={"dash": "dot", "color": "grey"},
                                name="perfectly calibrated")])
    for lab in labels:
        r = cal.reliability[cal.reliability["class"] == lab]
        fig.add_trace(go.Scatter(x=r["mean_predicted"], y=r["observed_frequency"], mode="lines+markers", name=str(lab),
                                 customdata=r["count"], hovertemplate="predicted %{x:.2f}<br>observed %{y:.2f}"
                                 "<br>n=%{customdata}"))
    fig.update_layout(xaxis_title="predicted P(class) from the GPR Gaussian", yaxis_title="observed frequency",
                      height=380)
    return fig


def _series_figure(series: pd.DataFrame, protocol: str, band: float, max_points: int) -> tuple[go.Figure, bool]:
    s = series[series["protocol"] == protocol]
    runs = list(pd.unique(s["run"]))
    fig = go.Figure()
    thinned = False
    for i, run in enumerate(runs):
        r = s[s["run"] == run]
        if len(r) > max_points:
            r = r.iloc[np.linspace(0, len(r) - 1, max_points).astype(int)]
            thinned = True
        vis = i == 0
        fig.add_trace(go.Scatter(x=np.concatenate([r["t"], r["t"][::-1]]),
                                 y=np.concatenate([r["mu"] + band * r["sigma"], (r["mu"] - band * r["sigma"])[::-1]]),
                                 fill="toself", line={"width": 0}, fillcolor="rgba(31,119,180,0.2)",
                                 name=f"mean +/- {band:g} sigma", visible=vis, hoverinfo="skip"))
        fig.add_trace(go.Scatter(x=r["t"], y=r["mu"], mode="lines", name="GPR mean", visible=vis,
                                 line={"color": "rgb(31,119,180)"}))
        fig.add_trace(go.Scatter(x=r["t"], y=r["truth"], mode="markers", name="true slip", visible=vis,
                                 marker={"size": 3, "color": "black"}))
    buttons = [{"label": f"run {run}", "method": "update",
                "args": [{"visible": [k // 3 == i for k in range(3 * len(runs))]}]} for i, run in enumerate(runs)]
    fig.update_layout(updatemenus=[{"buttons": buttons, "x": 0, "y": 1.2}], xaxis_title="t (s)",
                      yaxis_title="slip (%)", height=400)
    return fig, thinned


def info(result, rc: ReportContext) -> Section:
    """Leaderboard over three protocols, confusion matrices, timings, ablation, GPR calibration."""
    blocks: list = []
    if result.simulated:
        blocks.append(Text("Data: the built-in simulated single-wheel testbed, not real measurements.", "warning"))
    protos = result.protocols
    lines = [f"{pr.title}: {pr.source}, {pr.n_folds} fit(s) per model, ~{pr.n_train_mean:.0f} training / "
             f"{pr.n_test_mean:.0f} test rows" for pr in protos.values()]
    blocks.append(Text("Protocols. " + "; ".join(lines) + ". Paired tests are only done within a protocol "
                       "(never across protocols). Regressors are fitted on continuous slip and cut at "
                       f"{', '.join(f'{e:g}' for e in result.edges)} % (lower edge inclusive)."))
    fl = result.flattery
    if not fl.empty and "holdout_minus_lro" in fl:
        acc = fl[fl["metric"] == "accuracy"]
        gap = float(acc["holdout_minus_lro"].mean())
        gap_cv = float(acc["repeated_cv_minus_lro"].mean()) if "repeated_cv_minus_lro" in acc else np.nan
        cv_text = "" if np.isnan(gap_cv) else f" (repeated CV {100 * gap_cv:+.1f})"  # repeated_cv not run
        blocks.append(Text(
            f"Random row splits flatter the models on autocorrelated 100 Hz data: accuracy under the 70/30 hold-out "
            f"is {100 * gap:+.1f} points{cv_text} against leave-runs-out, averaged over the "
            f"{len(acc)} models.", "verdict"))
    board = leaderboard(result)
    blocks.append(Table("Regressors and classifiers under every protocol", board,
                        "Mean (std) over folds. MAE/RMSE/R^2 in slip % for regressors; accuracy and kappa for all "
                        "after discretisation. Times are wall-clock per fit measured in this run (train includes "
                        "tuning / GPR hyperparameter fitting; test includes the GPR variance).", 4,
                        ("accuracy_mean", "kappa_mean")))
    if not fl.empty:
        blocks.append(Table("How much the random split flatters (vs leave-runs-out)", fl,
                            "Value per protocol; *_minus_lro > 0 for accuracy/kappa (< 0 for MAE) means the random "
                            "split looks better than held-out runs."))
    main = "holdout" if "holdout" in protos else next(iter(protos))
    reg0 = result.regressors[0]
    cm_models = [m for m in (protos[main].gpr_label or reg0, result.classifiers[0] if result.classifiers else None)
                 if m]
    blocks.append(Figure(f"Confusion matrices, {protos[main].title} (paper 000 Fig. 7a-b)",
                         _confusion_figure(result, main, cm_models), "Counts summed over the folds; toggle to "
                         "row-normalised (per-class recall)."))
    blocks.append(Figure(f"Train and test time per fit, {protos[main].title} (paper 000 Fig. 7d)",
                         _timing_figure(result, main), "Measured in this run on this machine."))
    if not result.ablation.empty:
        blocks.append(Table("Feature ablation: MAE with all features vs torque only (paper 000 Fig. 6)",
                            ablation_pivot(result), result.ablation_note))
        blocks.append(Table("Feature ablation: every subset", result.ablation.sort_values(["regressor", "mae"]),
                            result.ablation_note))
    cal_rows = []
    for pname, pr in protos.items():
        if pr.calibration is None:
            continue
        c = pr.calibration
        row = {"protocol": pname, "n": c.n, "mean_sigma": c.mean_sigma, "nlpd": c.nlpd, "brier": c.brier, "ece": c.ece}
        for lv, emp in zip(c.coverage["level"], c.coverage["empirical"], strict=True):
            row[f"coverage_{round(100 * lv)}"] = emp
        cal_rows.append(row)
    if cal_rows:
        blocks.append(Table("GPR calibration: interval coverage, NLPD, class probabilities", pd.DataFrame(cal_rows),
                            "coverage_L: fraction of true slips inside the central L % predictive interval (nominal "
                            "L %). nlpd: mean negative log predictive density (nats). brier/ece: of the class "
                            "probabilities Phi((hi-mu)/sigma) - Phi((lo-mu)/sigma)."))
        cal = protos[main].calibration
        if cal is not None:
            blocks.append(Figure(f"Reliability of GPR class probabilities, {protos[main].title}",
                                 _reliability_figure(cal, result.labels),
                                 f"One-vs-rest, equal-width probability bins; ECE {cal.ece:.3f}."))
    if result.series is not None:
        band = 2.0
        for pname in ("leave_runs_out", "holdout"):
            if pname in set(result.series["protocol"]):
                fig, thinned = _series_figure(result.series, pname, band, rc.config.report.max_points)
                cap = ("Test rows of the chosen run, GPR predictive mean with a +/-2 sigma band vs the true slip."
                       + (f" Downsampled to {rc.config.report.max_points} points per run." if thinned else ""))
                blocks.append(Figure(f"GPR prediction vs truth over time, {protos[pname].title} (paper 000 Fig. 5b)",
                                     fig, cap))
    for pr in protos.values():
        if not pr.tests.empty:
            blocks.append(Table(f"Paired tests, {pr.title} ({pr.test_kind})", pr.tests,
                                "Within this protocol only; Holm-adjusted p-values."))
    if not result.gpr_fits.empty:
        blocks.append(Table("GPR fits: path and rows used for the hyperparameters", result.gpr_fits,
                            "fast / local_blocks: marginal likelihood on a seeded subsample as the start, then the "
                            "block composite likelihood of all training rows (n_blocks k-d tree blocks); "
                            "fast / subsample: the subsample's hyperparameters kept. Both: exact posterior on all "
                            "training rows. exact: hyperparameters and posterior on all rows. factor: the "
                            "posterior's Cholesky factor; float32 when the kernel matrix's condition bound "
                            "(trace / noise) and the variance's noise floor allow it, with the mean refined to "
                            "float64 accuracy and the standard deviation within ~1e-5 relative of float64's "
                            "(workbench/estimators/spd_solve.py)."))
    if not result.tuning.empty:
        blocks.append(Table("SVR / KRR tuning per fit (grid search, inner CV on a training subsample)",
                            result.tuning))
    for note in result.notes:
        blocks.append(Text(note))
    best = protos[main].table.sort_values("accuracy_mean", ascending=False).iloc[0]
    summary = f"{best['model']} best on {main}: accuracy {100 * best['accuracy_mean']:.1f} %"
    return Section("regression_vs_classification", "Regression vs classification (paper 000)", tuple(blocks), summary)
