"""The tables of the error analysis (:mod:`workbench.stages.error_analysis`): confusion, error vs slip, rows, contrasts.

All read the out-of-fold predictions (``FoldScores.oof``) of the shared folds pooled over
repeats: an *instance* is a (repeat, row) pair.

LightSide's definitions
-----------------------
LightSide's ``ErrorAnalysisFeatureMetrics`` (LightSide Researcher's Workbench, package
``plugins.metrics.features.models``) computes, for the cell (actual ``a``, predicted ``b``):
"Average Cell Value" = the mean of the feature over the instances in the cell;
"Horizontal Difference" = ``avg(a, a) - avg(a, b)`` (the correct cell of the *actual* class, i.e.
the diagonal cell of the same row when rows are actual classes) and "Vertical Difference" =
``avg(b, b) - avg(a, b)`` (the correct cell of the *predicted* class, the diagonal cell of the
same column); the "Absolute" variants are their absolute values. We keep exactly these
(``horizontal_diff``, ``vertical_diff`` and their absolute values) and, with ``normalise``,
divide by the feature's standard deviation over the evaluated rows so features are comparable.

A feature with a large horizontal and a small vertical difference makes the misclassified
instances look like the *predicted* class rather than their own: it is the candidate culprit
of that confusion. Cells are ranked by ``horizontal - vertical`` (normalised) for that reason.
Paper 001 phrases its criterion the other way round ("low horizontal, high vertical"); both
columns are shown so either reading can be checked.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd

from workbench.evaluation import FoldScores
from workbench.stages.decision import per_class_table
from workbench.stats import confusion_matrix


@dataclass(frozen=True)
class ConfusionInfo:
    """Pooled out-of-fold confusion of one model: counts, row-normalised, per-class scores."""

    counts: pd.DataFrame
    normalised: pd.DataFrame
    per_class: pd.DataFrame
    n_predictions: int
    n_repeats: int



def class_codes(y: np.ndarray, classes: tuple[str, ...]) -> np.ndarray:
    """Index of each label in ``classes`` (-1 when absent)."""
    lookup = {c: i for i, c in enumerate(classes)}
    return np.fromiter((lookup.get(v, -1) for v in np.asarray(y).tolist()), dtype=np.int64, count=len(y))


def pooled_instances(oof: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(repeat, row, predicted code) of every out-of-fold prediction (rows not tested are skipped)."""
    rep, row = np.nonzero(oof >= 0)
    return rep, row, oof[rep, row].astype(np.int64)


def pooled_confusion(fs: FoldScores, y_codes: np.ndarray, classes: tuple[str, ...]) -> ConfusionInfo:
    """Confusion of ``fs``'s out-of-fold predictions pooled over repeats (rows = true class)."""
    _, row, pred = pooled_instances(fs.oof)
    names = np.asarray(classes, dtype=object)
    cm = confusion_matrix(names[y_codes[row]], names[pred], classes)
    with np.errstate(invalid="ignore", divide="ignore"):
        norm = cm / cm.sum(axis=1, keepdims=True)
    idx = pd.Index(classes, name="true")
    cols = pd.Index(classes, name="predicted")
    return ConfusionInfo(pd.DataFrame(cm, index=idx, columns=cols), pd.DataFrame(norm, index=idx, columns=cols),
                         per_class_table(cm, classes), int(cm.sum()), int(fs.oof.shape[0]))


def slip_analysis(fs: FoldScores, y_codes: np.ndarray, slip: np.ndarray, classes: tuple[str, ...], *,
                  bin_width: float, extreme_bins: int,
                  concentration_ratio: float) -> tuple[pd.DataFrame, dict[str, float], str]:
    """Error rate per ``bin_width``-wide slip bin, and whether errors concentrate at the extremes.

    The ``extreme_bins`` populated bins at each end are compared with the middle ones: an end
    is a concentration when its error rate is at least ``concentration_ratio`` times the
    middle's. Returns the bin table, the rates and ratios, and the verdict.
    """
    tested = fs.oof >= 0
    n_tested = tested.sum(axis=0)
    n_wrong = (tested & (fs.oof != y_codes[None, :])).sum(axis=0)
    keep = (n_tested > 0) & np.isfinite(slip)
    bw = bin_width
    lo = math.floor(slip[keep].min() / bw) * bw
    n_bins = int(math.floor((slip[keep].max() - lo) / bw)) + 1
    b = np.clip(np.floor((np.nan_to_num(slip, nan=lo) - lo) / bw).astype(np.int64), 0, n_bins - 1)
    rows = []
    for i in range(n_bins):
        m = keep & (b == i)
        preds = int(n_tested[m].sum())
        errs = int(n_wrong[m].sum())
        counts = np.bincount(y_codes[m], minlength=len(classes)) if m.any() else None
        rows.append({"bin_low": lo + i * bw, "bin_high": lo + (i + 1) * bw, "n_rows": int(m.sum()),
                     "n_predictions": preds, "n_errors": errs, "error_rate": errs / preds if preds else np.nan,
                     "majority_class": classes[int(np.argmax(counts))] if counts is not None else None})
    table = pd.DataFrame(rows)
    populated = np.flatnonzero(table["n_predictions"].to_numpy() > 0)
    table["zone"] = ""
    k = extreme_bins
    if len(populated) < 2 * k + 1:
        verdict = (f"Too few populated {bw:g} %-wide slip bins ({len(populated)}) to compare {k} extreme bin(s) at "
                   "each end with the middle.")
        return table, {}, verdict
    low, high, mid = populated[:k], populated[-k:], populated[k:-k]
    table.loc[low, "zone"] = "low extreme"
    table.loc[high, "zone"] = "high extreme"
    table.loc[mid, "zone"] = "middle"

    def rate(idx):
        return float(table.loc[idx, "n_errors"].sum() / table.loc[idx, "n_predictions"].sum())

    r_low, r_mid, r_high = rate(low), rate(mid), rate(high)

    def ratio(r: float) -> float:
        return r / r_mid if r_mid > 0 else (math.inf if r > 0 else 1.0)

    summary = {"low_rate": r_low, "middle_rate": r_mid, "high_rate": r_high, "low_ratio": ratio(r_low),
               "high_ratio": ratio(r_high), "low_range_low": float(table.loc[low[0], "bin_low"]),
               "low_range_high": float(table.loc[low[-1], "bin_high"]),
               "high_range_low": float(table.loc[high[0], "bin_low"]),
               "high_range_high": float(table.loc[high[-1], "bin_high"])}
    c = concentration_ratio
    at_low, at_high = summary["low_ratio"] >= c, summary["high_ratio"] >= c
    figures = (f"error rate {r_low:.1%} at extreme low slip ({summary['low_range_low']:g}-"
               f"{summary['low_range_high']:g} %), {r_mid:.1%} in the middle, {r_high:.1%} at extreme high slip "
               f"({summary['high_range_low']:g}-{summary['high_range_high']:g} %); ratios to the middle "
               f"{summary['low_ratio']:.2f} and {summary['high_ratio']:.2f} (threshold {c:g})")
    if at_low and at_high:
        verdict = f"Yes: errors are concentrated at both extreme low and extreme high slip, as paper 001 found — {figures}."
    elif at_low or at_high:
        end = "low" if at_low else "high"
        verdict = f"Partly: errors are concentrated at extreme {end} slip only — {figures}."
    else:
        verdict = f"No: errors are not concentrated at the slip extremes (paper 001's observation is not reproduced) — {figures}."
    worst = table.loc[table["error_rate"].idxmax()]
    verdict += f" The worst bin is {worst['bin_low']:g}-{worst['bin_high']:g} % ({worst['error_rate']:.1%})."
    return table, summary, verdict


def misclassified_rows(models: dict[str, FoldScores], y_codes: np.ndarray, ds: Any, classes: tuple[str, ...],
                   top_n: int) -> pd.DataFrame:
    n, k = len(y_codes), len(classes)
    n_wrong = np.zeros(n, np.int64)
    n_tested = np.zeros(n, np.int64)
    models_wrong = np.zeros(n, np.int64)
    wrong_as = np.zeros((n, k), np.int64)
    for fs in models.values():
        tested = fs.oof >= 0
        wrong = tested & (fs.oof != y_codes[None, :])
        n_tested += tested.sum(axis=0)
        w = wrong.sum(axis=0)
        n_wrong += w
        models_wrong += w > 0
        rep, row = np.nonzero(wrong)
        np.add.at(wrong_as, (row, fs.oof[rep, row].astype(np.int64)), 1)
    order = np.lexsort((np.arange(n), -np.where(n_tested > 0, n_wrong / np.maximum(n_tested, 1), 0), -n_wrong))
    order = order[n_tested[order] > 0][:top_n]
    frame = ds.frame
    out = pd.DataFrame({"row": order, "n_wrong": n_wrong[order], "n_predictions": n_tested[order],
                        "wrong_fraction": n_wrong[order] / n_tested[order], "models_wrong": models_wrong[order],
                        "true": np.asarray(classes, object)[y_codes[order]],
                        "most_common_wrong": [classes[int(np.argmax(wrong_as[i]))] if n_wrong[i] else None
                                              for i in order]})
    extra = {col: frame[col].to_numpy()[order] for col in (ds.group, ds.time, ds.continuous) if col and col in frame}
    extra.update({f: frame[f].to_numpy()[order] for f in ds.features if f not in extra})
    # One concat instead of a column insert per feature (wide window-feature tables fragment the frame).
    return pd.concat([out, pd.DataFrame(extra, index=out.index)], axis=1)


def feature_contrast(fs: FoldScores, y_codes: np.ndarray, ds: Any, classes: tuple[str, ...],
              normalise: bool) -> pd.DataFrame:
    _, row, pred = pooled_instances(fs.oof)
    feats = list(fs.features)
    X = ds.frame.loc[:, feats].to_numpy(dtype=np.float64)
    inst = pd.DataFrame(X[row], columns=feats)
    inst["_true"], inst["_pred"] = y_codes[row], pred
    means = inst.groupby(["_true", "_pred"])[feats].mean()
    sizes = inst.groupby(["_true", "_pred"]).size()
    evaluated = np.unique(row)
    std = pd.Series(np.std(X[evaluated], axis=0, ddof=1) if len(evaluated) > 1 else np.full(len(feats), np.nan),
                    index=feats)
    records = []
    for (a, b), n_cell in sizes.items():
        if a == b:
            continue
        cell = means.loc[(a, b)]
        horiz = means.loc[(a, a)] if (a, a) in means.index else pd.Series(np.nan, index=feats)
        vert = means.loc[(b, b)] if (b, b) in means.index else pd.Series(np.nan, index=feats)
        for f in feats:
            h = float(horiz[f] - cell[f])  # LightSide: horizCell - thisCell
            v = float(vert[f] - cell[f])  # LightSide: vertCell - thisCell
            s = float(std[f]) if normalise and std[f] > 0 else (np.nan if normalise else 1.0)
            records.append({"true": classes[a], "predicted": classes[b], "n_cell": int(n_cell), "feature": f,
                            "cell_mean": float(cell[f]), "row_correct_mean": float(horiz[f]),
                            "column_correct_mean": float(vert[f]), "horizontal_diff": h, "vertical_diff": v,
                            "horizontal_abs_diff": abs(h), "vertical_abs_diff": abs(v),
                            "horizontal_norm": abs(h) / s, "vertical_norm": abs(v) / s})
    table = pd.DataFrame(records, columns=["true", "predicted", "n_cell", "feature", "cell_mean", "row_correct_mean",
                                           "column_correct_mean", "horizontal_diff", "vertical_diff",
                                           "horizontal_abs_diff", "vertical_abs_diff", "horizontal_norm",
                                           "vertical_norm"])
    table["score"] = table["horizontal_norm"] - table["vertical_norm"]
    table = table.sort_values(["n_cell", "true", "predicted", "score"], ascending=[False, True, True, False],
                              kind="stable").reset_index(drop=True)
    table["rank_in_cell"] = table.groupby(["true", "predicted"]).cumcount() + 1
    return table
