"""Result types and scoring of the regression-vs-classification stage (paper 000).

The stage (:mod:`workbench.stages.regression_vs_classification`) fits; this module turns the
fits into what the report shows: per-protocol model runs (fold scores of discretised regressors and
classifiers on the same partitions), leaderboards, the paired tests within a protocol (McNemar on a
single hold-out, the corrected resampled t-test on folds), the GPR calibration
(:mod:`workbench.stats.calibration`), the protocol-flattery table and the time series of the GPR.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np
import pandas as pd

from workbench.data.splits import Splits
from workbench.evaluation import ModelSpec, cross_validate
from workbench.evaluation.cross_validation import discretise_codes
from workbench.evaluation.fold_fit import describe_fit
from workbench.stats import (
    adjust_pvalues,
    all_pairs,
    classification_scores,
    confusion_matrix,
    corrected_ttest,
    mcnemar_test,
    regression_scores,
)
from workbench.stats.calibration import (
    brier_score,
    class_probabilities,
    expected_calibration_error,
    interval_coverage,
    interval_z,
    mean_nlpd,
    reliability_table,
)
from workbench.stats.metrics import UNDEFINED_KAPPA
from workbench.stats.significance_rule import is_significant

# --------------------------------------------------------------------------- results


@dataclass(frozen=True)
class ModelRun:
    """One model under one protocol: per-fold scores, timings, out-of-fold predictions."""

    label: str
    kind: Literal["regressor", "classifier"]
    metrics: dict[str, np.ndarray]
    fit_seconds: np.ndarray
    predict_seconds: np.ndarray
    confusion: np.ndarray
    """Summed over the folds (rows: truth, columns: prediction, in class order)."""
    pred_code: np.ndarray
    """(n_repeats, n_rows) predicted class code, -1 where the row was not tested."""
    value: np.ndarray | None = None
    """(n_repeats, n_rows) continuous prediction of regressors (NaN where not tested)."""
    std: np.ndarray | None = None
    """GPR predictive standard deviation, same layout as ``value``."""
    fold_info: tuple[dict, ...] = ()
    undefined: tuple[str, ...] = ()
    """One sentence per fold where a metric is undefined (NaN in ``metrics``): R^2 on a constant-target fold."""

    def mean(self, m: str) -> float:
        """Mean over the folds where ``m`` is defined (NaN when it is defined on none)."""
        v = self.metrics[m]
        v = v[np.isfinite(v)]
        return float(np.mean(v)) if v.size else float("nan")

    def std_of(self, m: str) -> float:
        v = self.metrics[m]
        v = v[np.isfinite(v)]
        return float(np.std(v, ddof=1)) if len(v) > 1 else (0.0 if len(v) else float("nan"))


@dataclass(frozen=True)
class Calibration:
    """Calibration of the GPR predictive Gaussian on one protocol's out-of-fold predictions."""

    coverage: pd.DataFrame
    """Columns level, z, empirical (fraction of truths inside mu +/- z sigma)."""
    nlpd: float
    reliability: pd.DataFrame
    ece: float
    brier: float
    mean_sigma: float
    n: int


@dataclass(frozen=True)
class ProtocolResult:
    name: str
    title: str
    source: str
    """'study splits' or 'in-stage (make_splits, seed N)'."""
    n_folds: int
    n_train_mean: float
    n_test_mean: float
    test_train_ratio: float
    models: dict[str, ModelRun]
    table: pd.DataFrame
    tests: pd.DataFrame
    test_kind: str
    calibration: Calibration | None
    gpr_label: str | None


@dataclass(frozen=True)
class RegressionVsClassificationResult:
    """Everything the report section shows (see the module docstring)."""

    protocols: dict[str, ProtocolResult]
    regressors: tuple[str, ...]
    classifiers: tuple[str, ...]
    labels: tuple[str, ...]
    edges: tuple[float, ...]
    features: tuple[str, ...]
    ablation: pd.DataFrame
    """Long table: regressor, subset, n_features, is_full, is_torque_only, mae, rmse, r2, accuracy, kappa."""
    ablation_note: str
    flattery: pd.DataFrame
    """Per model and metric: the value under each protocol and the random-split minus leave-runs-out gap."""
    gpr_fits: pd.DataFrame
    """Per GPR fit: protocol, fold, path, hyperparameter_method, n_train, n_hyperparameter, n_blocks, kernel."""
    tuning: pd.DataFrame
    series: pd.DataFrame | None
    """GPR test rows for the time plots: protocol, run, t, truth, mu, sigma."""
    simulated: bool
    notes: tuple[str, ...] = field(default=())
    gpr_choice: str = ""
    """Exact or fast GPR and why (:meth:`workbench.estimators.gpr.PathChoice.describe`)."""



# --------------------------------------------------------------------------- scoring


def fold_regression_scores(y_true: np.ndarray, y_pred: np.ndarray) -> dict[str, float]:
    """MAE, RMSE and R^2 of one fold (:func:`workbench.stats.regression_scores`), R^2 NaN on a constant target.

    ``R^2 = 1 - SS_res / SS_tot`` with ``SS_tot = sum (y - mean y)^2 = 0`` when every test row has the
    same target (a single short run held out): the ratio is undefined, so the fold carries NaN,
    is left out of the R^2 mean and is named in the notes, rather than the 0 / 1 that
    scikit-learn's ``force_finite`` convention would put into a mean (issue #21).
    """
    scores = regression_scores(y_true, y_pred)
    if np.ptp(y_true) == 0:
        scores["r2"] = float("nan")
    return scores


def regressor_run(label: str, outputs: list[dict], splits: Splits, ds, labels, edges, fold_ids,
                  protocol: str = "") -> ModelRun:
    """Scores of one regressor under one protocol: continuous metrics and those of its cut into classes.

    R^2 on a fold whose test target is constant is undefined (:func:`fold_regression_scores`): NaN in
    ``metrics["r2"]``, one sentence in ``undefined`` naming protocol, fold and test runs.
    """
    y_cont, y_true = ds.y_continuous, ds.y
    n_rep = max(f.repeat for f in splits.folds) + 1
    code = np.full((n_rep, splits.n_rows), -1, np.int16)
    value = np.full((n_rep, splits.n_rows), np.nan, np.float32)
    std = np.full((n_rep, splits.n_rows), np.nan, np.float32) if outputs[0]["std"] is not None else None
    metrics: dict[str, list[float]] = {}
    cm = np.zeros((len(labels), len(labels)), np.int64)
    undefined: list[str] = []
    for i, out in zip(fold_ids, outputs, strict=True):
        fold = splits.folds[i]
        c = discretise_codes(out["pred"], edges)
        pred_labels = np.asarray(labels, object)[c]
        scores = classification_scores(y_true[fold.test], pred_labels, labels, kappa_undefined=UNDEFINED_KAPPA)
        scores.update(fold_regression_scores(y_cont[fold.test], out["pred"]))
        if not np.isfinite(scores["r2"]):
            where = describe_fit(label, fold, ds.groups, ds.group).removeprefix(f"model '{label}', ")
            undefined.append(f"R^2 undefined on {where}{f' under protocol {protocol}' if protocol else ''}: every "
                             f"test row has {ds.continuous} = {float(y_cont[fold.test][0]):g}; the fold is left out "
                             "of every regressor's R^2 mean and of any paired test on R^2")
        for k, v in scores.items():
            metrics.setdefault(k, []).append(float(v))
        cm += confusion_matrix(y_true[fold.test], pred_labels, labels)
        code[fold.repeat, fold.test] = c
        value[fold.repeat, fold.test] = out["pred"]
        if std is not None:
            std[fold.repeat, fold.test] = out["std"]
    return ModelRun(label, "regressor", {k: np.asarray(v) for k, v in metrics.items()},
                    np.asarray([o["fit"] for o in outputs]), np.asarray([o["predict"] for o in outputs]), cm, code,
                    value, std, tuple(o["info"] for o in outputs), tuple(undefined))


def classifier_run(spec: ModelSpec, splits: Splits, ds, labels, executor, seed: int) -> ModelRun:
    """Cross-validate one classifier on ``splits``; the confusion matrix summed over the folds."""
    fs = cross_validate(spec, ds, splits, executor=executor, seed=seed)
    cm = np.zeros((len(labels), len(labels)), np.int64)
    lookup = {lab: i for i, lab in enumerate(labels)}
    codes = np.fromiter((lookup[v] for v in ds.y.tolist()), np.int64, count=ds.n_rows)
    for fold in splits.folds:
        p = fs.oof[fold.repeat, fold.test]
        cm += np.bincount(codes[fold.test] * len(labels) + p, minlength=len(labels) ** 2).reshape(len(labels), -1)
    return ModelRun(fs.label, "classifier", dict(fs.metrics), fs.fit_seconds, fs.predict_seconds, cm, fs.oof)


def leaderboard(models: dict[str, ModelRun]) -> pd.DataFrame:
    """One row per model: mean and standard deviation (ddof 1) of each metric over the folds, mean times."""
    rows = []
    for label, run in models.items():
        row = {"model": label, "kind": run.kind}
        for m in ("mae", "rmse", "r2", "accuracy", "kappa", "weighted_kappa", "macro_f1"):
            if m in run.metrics:
                row[f"{m}_mean"], row[f"{m}_std"] = run.mean(m), run.std_of(m)
            else:
                row[f"{m}_mean"], row[f"{m}_std"] = np.nan, np.nan
        row["fit_seconds"] = float(np.mean(run.fit_seconds))
        row["predict_seconds"] = float(np.mean(run.predict_seconds))
        rows.append(row)
    return pd.DataFrame(rows)


def paired_tests(models: dict[str, ModelRun], splits: Splits, ds, labels, *, metrics: tuple[str, ...], alpha: float,
                 correction: str) -> tuple[pd.DataFrame, str]:
    """All pairs within one protocol: McNemar on a single hold-out, else the corrected resampled t-test.

    McNemar (Dietterich 1998) on the discordant test rows; the corrected resampled t-test of
    Nadeau & Bengio (2003) on per-fold ``metrics`` with the protocol's test/train ratio. p-values
    adjusted by ``correction`` (:func:`workbench.stats.adjust_pvalues`).
    """
    if len(models) < 2:
        return pd.DataFrame(), "none"
    frames = []
    if len(splits.folds) == 1:
        fold = splits.folds[0]
        truth = ds.y[fold.test]
        lab = np.asarray(labels, object)
        preds = {k: lab[r.pred_code[0, fold.test]] for k, r in models.items()}
        rows = []
        for a, b in itertools.combinations(models, 2):
            res = mcnemar_test(truth, preds[a], preds[b])
            diff = float(np.mean(preds[a] == truth) - np.mean(preds[b] == truth))
            rows.append({"metric": "accuracy", "model_a": a, "model_b": b, "mean_diff": diff,
                         "t": float(res.statistic), "p": float(res.p_value)})
        frame = pd.DataFrame(rows)
        frame["p_adjusted"] = adjust_pvalues(frame["p"].to_numpy(), correction)
        frame["significant"] = is_significant(frame["p_adjusted"].to_numpy(), alpha)
        frame["winner"] = [(r.model_a if r.mean_diff > 0 else r.model_b) if r.significant and r.mean_diff != 0
                           else None for r in frame.itertuples()]
        return frame, "McNemar (single hold-out test set)"
    for metric in metrics:
        scores = {k: r.metrics[metric] for k, r in models.items() if metric in r.metrics}
        if len(scores) < 2 or not all(np.isfinite(v).all() for v in scores.values()):  # undefined on a fold
            continue
        frame = all_pairs(scores, corrected_ttest, alpha=alpha, correction=correction,
                          test_train_ratio=splits.test_train_ratio)
        frame.insert(0, "metric", metric)
        frames.append(frame)
    return (pd.concat(frames, ignore_index=True) if frames else pd.DataFrame()), "corrected resampled t-test"


def gpr_calibration(run: ModelRun, ds, labels, edges, *, levels: tuple[float, ...], n_bins: int) -> Calibration:
    """Coverage, NLPD, reliability, ECE and Brier score of the predictive Gaussians (:mod:`workbench.stats.calibration`)."""
    m = np.isfinite(run.value) & np.isfinite(run.std)
    mu, sd = run.value[m].astype(float), run.std[m].astype(float)
    truth = np.broadcast_to(ds.y_continuous, run.value.shape)[m]
    cov = pd.DataFrame([{"level": lv, "z": interval_z(lv),
                         "empirical": interval_coverage(truth, mu, sd, lv)} for lv in levels])
    prob = class_probabilities(mu, sd, edges)
    observed = discretise_codes(truth, edges)
    rel = reliability_table(prob, observed, labels, n_bins)
    return Calibration(cov, mean_nlpd(truth, mu, sd), rel, expected_calibration_error(rel), brier_score(prob, observed),
                       float(np.mean(sd)), int(m.sum()))



def flattery(protocols: dict[str, ProtocolResult]) -> pd.DataFrame:
    """Per model and metric: value under each protocol and the gap of each random split to leave-runs-out."""
    rows = []
    if not protocols:
        return pd.DataFrame()
    models = next(iter(protocols.values())).models
    for label in models:
        for metric in ("accuracy", "kappa", "mae"):
            row: dict[str, Any] = {"model": label, "metric": metric}
            for pname, pr in protocols.items():
                run = pr.models.get(label)
                row[pname] = run.mean(metric) if run is not None and metric in run.metrics else np.nan
            if "leave_runs_out" in protocols:
                for rnd in ("holdout", "repeated_cv"):
                    if rnd in protocols:
                        row[f"{rnd}_minus_lro"] = row[rnd] - row["leave_runs_out"]
            if not all(np.isnan(v) for k, v in row.items() if k in protocols):
                rows.append(row)
    return pd.DataFrame(rows)


def gpr_series(protocols: dict[str, ProtocolResult], ds) -> pd.DataFrame | None:
    """GPR test predictions with run and time (first repeat) for the Fig. 5b plots."""
    if ds.time is None or ds.group is None:
        return None
    frames = []
    for pname, pr in protocols.items():
        if pr.gpr_label is None or pname == "repeated_cv":
            continue
        run = pr.models[pr.gpr_label]
        m = np.isfinite(run.value[0]) & np.isfinite(run.std[0])
        frames.append(pd.DataFrame({"protocol": pname, "run": ds.frame[ds.group].to_numpy()[m],
                                    "t": ds.frame[ds.time].to_numpy(float)[m], "truth": ds.y_continuous[m],
                                    "mu": run.value[0][m].astype(float), "sigma": run.std[0][m].astype(float)}))
    return pd.concat(frames, ignore_index=True).sort_values(["protocol", "run", "t"]) if frames else None


