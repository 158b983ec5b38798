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


def simulator_figures(feature_table: pd.DataFrame, *, seed: int = 0) -> dict[str, float]:
    """Compute the simulator side of every calibration quantity from a (cleaned) feature table."""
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
    # The workbench's own zoo definitions (what the studies run), not ad-hoc stand-ins.
    models = {"oner": "one_r", "tree": "j48", "mlp": "mlp"}
    for name, zoo_name in models.items():
        model = build_model(zoo_name, n_features=len(FEATURES), n_classes=n_classes, seed=seed, classes=declared)
        pred = model.fit(X[idx_tr], y[idx_tr]).predict(X[idx_te])
        out[f"{name}_accuracy_pct"] = 100.0 * float(np.mean(pred == y[idx_te]))
        out[f"{name}_kappa"] = float(cohen_kappa_score(y[idx_te], pred))

    merits = pearson_merits(X, y)
    for f, m in zip(FEATURES, merits, strict=True):
        out[f"pearson_{f}"] = float(m)
    out["skew_torque_abs"] = float(stats.skew(feature_table["torque_abs"]))
    out["skew_imu_var_median"] = float(np.median([stats.skew(feature_table[f]) for f in IMU_FEATURES]))

    def mae(cols: list[int]) -> float:
        reg = build_model("svr", n_features=len(cols), seed=seed).fit(X[idx_tr][:, cols], slip[idx_tr])
        return float(mean_absolute_error(slip[idx_te], reg.predict(X[idx_te][:, cols])))

    out["mae_all_pct"] = mae([0, 1, 2, 3])
    out["mae_torque_only_pct"] = mae([0])
    out["mae_ratio_torque_only"] = out["mae_torque_only_pct"] / out["mae_all_pct"]
    return out


def calibration_table(feature_table: pd.DataFrame, *, seed: int = 0,
                      paper_figures: str | Path | pd.DataFrame = PAPER_FIGURES) -> pd.DataFrame:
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

    Returns
    -------
    DataFrame
        Columns ``quantity, paper, simulator, source, note``. Rows for quantities the papers do not
        report (e.g. absolute MAE) carry ``paper = NaN`` and source ``simulator only``.
    """
    paper = paper_figures if isinstance(paper_figures, pd.DataFrame) else load_paper_figures(paper_figures)
    sim = simulator_figures(feature_table, seed=seed)
    rows = []
    for rec in paper.to_dict("records"):
        q = rec["quantity"]
        rows.append({"quantity": q, "paper": float(rec["paper"]), "simulator": sim.get(q, np.nan),
                     "source": rec["source"], "note": rec.get("note", "")})
    for q in sorted(set(sim) - set(paper["quantity"])):
        rows.append({"quantity": q, "paper": np.nan, "simulator": sim[q], "source": "simulator only", "note": ""})
    return pd.DataFrame(rows, columns=["quantity", "paper", "simulator", "source", "note"])
