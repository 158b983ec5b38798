"""Side-by-side comparison of the simulated dataset with what papers 000/001 report about the real one.

Every simulator number is computed here from the feature table passed in; the paper numbers are
read from ``data/calibration/paper_figures.csv`` (with their source). Nothing is typed in.

Protocol for the learned quantities: one stratified random 70/30 hold-out (paper 000's protocol;
random like both papers, hence optimistic on autocorrelated 100 Hz data), seed given.
The classifiers are the workbench's own model definitions
(:func:`workbench.evaluation.models.build_model` ``one_r``, ``j48``, ``mlp``), so the calibrated
figures are the ones the studies reproduce; ``j48`` and ``mlp`` are themselves sklearn
approximations of Weka's J48 and MultilayerPerceptron (see that module). The torque-only vs
all-features MAE ratio uses the zoo's ``svr`` (RBF SVR, one of paper 000's three regressors)
instead of GPR, which is cubic in the ~9k training rows.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd
from scipy import stats
from sklearn.metrics import cohen_kappa_score, mean_absolute_error
from sklearn.model_selection import train_test_split

from workbench.errors import DataError
from workbench.evaluation.models import build_model
from workbench.selection import pearson_merits

PAPER_FIGURES = Path(__file__).resolve().parents[2] / "data" / "calibration" / "paper_figures.csv"
FEATURES: tuple[str, ...] = ("torque_abs", "accel_x_var", "gyro_y_var", "accel_z_var")
IMU_FEATURES: tuple[str, ...] = ("accel_x_var", "gyro_y_var", "accel_z_var")


def load_paper_figures(path: str | Path = PAPER_FIGURES) -> pd.DataFrame:
    """Read the paper figures table (columns ``quantity, paper, source, note``)."""
    p = Path(path)
    if not p.exists():
        raise DataError("paper figures file not found", source=str(p))
    df = pd.read_csv(p, dtype={"quantity": str, "source": str, "note": str}, keep_default_na=False)
    missing = {"quantity", "paper", "source"} - set(df.columns)
    if missing:
        raise DataError(f"missing column(s) {sorted(missing)}", source=str(p))
    return df


@dataclass(frozen=True)
class _HoldoutFit:
    zoo: str
    X_train: np.ndarray
    y_train: np.ndarray
    X_test: np.ndarray
    n_classes: int | None
    seed: int
    classes: tuple[str, ...] | None


def _fit_predict(job: _HoldoutFit) -> np.ndarray:
    """Fit one zoo model on the hold-out's training part and predict its test part (runs in a worker)."""
    kwargs = {"n_classes": job.n_classes, "classes": job.classes} if job.n_classes is not None else {}
    model = build_model(job.zoo, n_features=job.X_train.shape[1], seed=job.seed, **kwargs)
    return model.fit(job.X_train, job.y_train).predict(job.X_test)


def simulator_figures(feature_table: pd.DataFrame, *, seed: int = 0, executor=None) -> dict[str, float]:
    """Compute the simulator side of every calibration quantity from a (cleaned) feature table.

    ``executor`` (anything with the engine executors' ``map``) runs the five hold-out fits side
    by side; None fits them in turn here. The figures are the same either way.
    """
    missing = sorted((set(FEATURES) | {"slip", "label"}) - set(feature_table.columns))
    if missing:
        raise DataError(f"feature table lacks column(s) {missing}")
    X = feature_table[list(FEATURES)].to_numpy(dtype=float)
    y = np.asarray(feature_table["label"].astype(str), dtype=object)
    slip = feature_table["slip"].to_numpy(dtype=float)
    out: dict[str, float] = {"n_samples": float(len(y))}
    _, counts = np.unique(y, return_counts=True)
    out["majority_class_pct"] = 100.0 * counts.max() / counts.sum()

    idx_tr, idx_te = train_test_split(np.arange(len(y)), test_size=0.3, random_state=seed, stratify=y)
    n_classes = len(np.unique(y))
    label = feature_table["label"]
    # ZeroR/OneR ties follow the declared label order (Weka), where the table declares one.
    declared = tuple(str(c) for c in label.cat.categories) if isinstance(label.dtype, pd.CategoricalDtype) else None
    # The workbench's own zoo definitions (what the studies run), not ad-hoc stand-ins; the five
    # fits are independent and seeded, so they run side by side on the executor (same figures).
    # (the two SVRs, the costliest, first: the pool starts them first)
    jobs = [_HoldoutFit("svr", X[idx_tr][:, cols], slip[idx_tr], X[idx_te][:, cols], None, seed, None)
            for cols in ([0, 1, 2, 3], [0])]
    jobs += [_HoldoutFit(zoo, X[idx_tr], y[idx_tr], X[idx_te], n_classes, seed, declared)
             for zoo in ("one_r", "j48", "mlp")]
    preds = (executor.map(_fit_predict, jobs) if executor is not None else [_fit_predict(j) for j in jobs])
    for name, pred in zip(("oner", "tree", "mlp"), preds[2:], strict=True):
        out[f"{name}_accuracy_pct"] = 100.0 * float(np.mean(pred == y[idx_te]))
        out[f"{name}_kappa"] = float(cohen_kappa_score(y[idx_te], pred))

    merits = pearson_merits(X, y)
    for f, m in zip(FEATURES, merits, strict=True):
        out[f"pearson_{f}"] = float(m)
    out["skew_torque_abs"] = float(stats.skew(feature_table["torque_abs"]))
    out["skew_imu_var_median"] = float(np.median([stats.skew(feature_table[f]) for f in IMU_FEATURES]))

    out["mae_all_pct"] = float(mean_absolute_error(slip[idx_te], preds[0]))
    out["mae_torque_only_pct"] = float(mean_absolute_error(slip[idx_te], preds[1]))
    out["mae_ratio_torque_only"] = out["mae_torque_only_pct"] / out["mae_all_pct"]
    return out


def calibration_table(feature_table: pd.DataFrame, *, seed: int = 0,
                      paper_figures: str | Path | pd.DataFrame = PAPER_FIGURES, executor=None) -> pd.DataFrame:
    """Paper vs simulator figures, one row per quantity.

    Parameters
    ----------
    feature_table : DataFrame
        Output of :func:`workbench.data.features.build_feature_table` (3-class labels) after
        cleaning; needs the four paper-000 features, ``slip`` and ``label``.
    seed : int
        Seed of the hold-out split and the learners.
    paper_figures : path or DataFrame
        The paper side (default ``data/calibration/paper_figures.csv``).
    executor : optional
        Runs the hold-out fits side by side (:func:`simulator_figures`).

    Returns
    -------
    DataFrame
        Columns ``quantity, paper, simulator, source, note``. Rows for quantities the papers do not
        report (e.g. absolute MAE) carry ``paper = NaN`` and source ``simulator only``.
    """
    paper = paper_figures if isinstance(paper_figures, pd.DataFrame) else load_paper_figures(paper_figures)
    sim = simulator_figures(feature_table, seed=seed, executor=executor)
    rows = []
    for rec in paper.to_dict("records"):
        q = rec["quantity"]
        rows.append({"quantity": q, "paper": float(rec["paper"]), "simulator": sim.get(q, np.nan),
                     "source": rec["source"], "note": rec.get("note", "")})
    for q in sorted(set(sim) - set(paper["quantity"])):
        rows.append({"quantity": q, "paper": np.nan, "simulator": sim[q], "source": "simulator only", "note": ""})
    return pd.DataFrame(rows, columns=["quantity", "paper", "simulator", "source", "note"])
