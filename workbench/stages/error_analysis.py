"""Error analysis of the final model (paper 001, section V.B.3) on out-of-fold predictions.

Everything here reads the out-of-fold predictions (``FoldScores.oof``) of the shared folds,
pooled over repeats: an *instance* is a (repeat, row) pair, so a confusion matrix of ``r``
repeats over ``n`` rows counts ``n * r`` predictions.

- Confusion matrices (counts, row-normalised) and per-class precision/recall, for the final
  model and every model of the significance stage.
- Error rate against the true slip value, in ``bin_width``-wide bins: are errors concentrated
  at extreme low and extreme high slip, as paper 001 observed?
- Most-misclassified rows: how many (model, repeat) predictions got each row wrong.
- Feature contrast per confusion cell, after LightSide's error-analysis metrics.
- The embedding class: rerun the final model with a fourth class for rows flagged ``embedded``
  on the same folds, and compare with the 3-class run.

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

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pandas as pd
from pydantic import Field

from workbench.engine.contracts import ScoredModels
from workbench.engine.fingerprint import hash_frame
from workbench.engine.stage import StageParams, stage
from workbench.errors import ConfigError
from workbench.evaluation import FoldScores, cross_validate
from workbench.stages.context import StageContext
from workbench.stages.decision import DecisionResult, per_class_table
from workbench.stats import (
    TTestResult,
    confusion_matrix,
    corrected_ttest,
    kappa_from_confusion,
    mcnemar_test,
)
from workbench.stats.significance_rule import is_significant


class ErrorAnalysisParams(StageParams):
    """Parameters of the error-analysis stage.

    Attributes
    ----------
    top_n
        Number of most-misclassified rows kept.
    bin_width
        Width of the slip bins (same unit as the continuous target, % slip).
    extreme_bins
        How many populated bins at each end count as "extreme" low/high slip (2 x 5 % = the
        lowest and highest 10 % of the slip range by default).
    concentration_ratio
        An end counts as concentrating errors when its error rate is at least this multiple
        of the middle bins' error rate.
    normalise
        Divide the feature contrasts by the feature's standard deviation (ddof=1) over the
        evaluated rows.
    embedded_column
        Boolean column flagging embedded (stalled) rows; the 4-class rerun needs it.
    embedded_label
        Name of the fourth class.
    """

    top_n: int = Field(50, ge=1)
    bin_width: float = Field(5.0, gt=0)
    extreme_bins: int = Field(2, ge=1)
    concentration_ratio: float = Field(1.5, gt=0)
    normalise: bool = True
    embedded_column: str = "embedded"
    embedded_label: str = "embedded"
    alpha: float = Field(0.05, gt=0, lt=1)
    """Level of the 3- vs 4-class significance verdict."""


@dataclass(frozen=True)
class ConfusionInfo:
    """Pooled out-of-fold confusion of one model: counts, row-normalised, per-class scores."""

    counts: pd.DataFrame
    normalised: pd.DataFrame
    per_class: pd.DataFrame
    n_predictions: int
    n_repeats: int


@dataclass(frozen=True)
class EmbeddingComparison:
    """3-class vs 4-class (with ``embedded``) runs of the final model on the same folds.

    Attributes
    ----------
    n_embedded
        Rows flagged embedded.
    classes3, classes4
        Class order of both runs (4-class = 3-class + embedded label).
    fold_scores4
        The 4-class run's FoldScores.
    confusion3, confusion4
        Pooled confusion of both runs.
    per_class
        Recall (per-class accuracy) of each class in both runs.
    transition
        Embedded rows only, pooled over repeats: true 3-class label and 3-class prediction
        (rows) against the 4-class prediction (columns), counts.
    summary
        One row per comparison: ``accuracy (non-embedded rows)``, ``accuracy (overall)``,
        ``kappa (overall)``: per-fold means of both runs, the difference (4 - 3), corrected
        t-test t and p.
    mcnemar
        McNemar tests on pooled out-of-fold correctness: non-embedded rows (same labels in both
        runs) and all rows (each run judged on its own labelling).
    verdict
        Plain-text conclusion.
    """

    n_embedded: int
    classes3: tuple[str, ...]
    classes4: tuple[str, ...]
    fold_scores4: FoldScores
    confusion3: ConfusionInfo
    confusion4: ConfusionInfo
    per_class: pd.DataFrame
    transition: pd.DataFrame
    summary: pd.DataFrame
    mcnemar: pd.DataFrame
    verdict: str


@dataclass(frozen=True)
class ErrorAnalysisResult:
    """Everything the error-analysis section shows.

    Attributes
    ----------
    final
        Label of the final model (from the decision stage).
    classes
        Class order.
    confusion
        Label -> ConfusionInfo, the final model first, then the other compared models.
    slip_bins
        Per slip bin: bin_low, bin_high, n_rows, n_predictions, n_errors, error_rate,
        majority_class, zone (``low extreme``/``middle``/``high extreme``); None without a
        continuous target.
    slip_summary
        Error rates of the low extreme, middle and high extreme, and their ratios.
    slip_verdict
        Answer to "are errors concentrated at extreme low and high slip?".
    misclassified
        Top ``top_n`` rows by number of wrong (model, repeat) predictions, with run, t, slip and
        features.
    misclassified_models
        Models whose out-of-fold predictions were counted.
    contrast
        Feature contrast per off-diagonal cell of the final model (LightSide metrics).
    embedding
        The 3- vs 4-class comparison, or None (see ``embedding_note``).
    embedding_note
        Why the embedding comparison was skipped, or what it did.
    """

    final: str
    classes: tuple[str, ...]
    confusion: dict[str, ConfusionInfo]
    slip_bins: pd.DataFrame | None
    slip_summary: dict[str, float]
    slip_verdict: str
    misclassified: pd.DataFrame
    misclassified_models: tuple[str, ...]
    contrast: pd.DataFrame
    embedding: EmbeddingComparison | None
    embedding_note: str
    notes: tuple[str, ...] = field(default=())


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


def _slip_analysis(fs: FoldScores, y_codes: np.ndarray, slip: np.ndarray, classes: tuple[str, ...],
                   params: ErrorAnalysisParams) -> tuple[pd.DataFrame, dict[str, float], str]:
    tested = fs.oof >= 0
    n_tested = tested.sum(axis=0)
    n_wrong = (tested & (fs.oof != y_codes[None, :])).sum(axis=0)
    keep = (n_tested > 0) & np.isfinite(slip)
    bw = params.bin_width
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
    k = params.extreme_bins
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
    c = params.concentration_ratio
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


def _misclassified(models: dict[str, FoldScores], y_codes: np.ndarray, ds: Any, classes: tuple[str, ...],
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


def _contrast(fs: FoldScores, y_codes: np.ndarray, ds: Any, classes: tuple[str, ...],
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


def _ttest_row(name: str, a3: np.ndarray, a4: np.ndarray, ratio: float) -> dict[str, Any]:
    res: TTestResult = corrected_ttest(a4, a3, test_train_ratio=ratio)
    return {"comparison": name, "three_class": float(np.mean(a3)), "four_class": float(np.mean(a4)),
            "difference": res.mean_diff, "t": res.t, "p": res.p_value}


def embedding_comparison(ctx: Any, fs3: FoldScores, params: ErrorAnalysisParams) -> EmbeddingComparison:
    """Rerun ``fs3``'s model with the ``embedded`` class on the same folds and compare (see module docs)."""
    ds, splits = ctx.dataset, ctx.splits
    classes3 = tuple(ds.classes)
    label = params.embedded_label
    if label in classes3:
        raise ConfigError(f"error_analysis.embedded_label: {label!r} is already one of the classes {list(classes3)}")
    emb = ds.frame[params.embedded_column].fillna(False).astype(bool).to_numpy()
    target4 = f"{ds.target}_with_{label}"
    frame4 = ds.frame.copy()
    frame4[target4] = np.where(emb, label, ds.frame[ds.target].astype(object).to_numpy())
    classes4 = (*classes3, label)
    # Same rows, same order: the shared folds (row positions) stay valid for the derived dataset.
    ds4 = dataclasses.replace(ds, frame=frame4, target=target4, classes=classes4, class_edges=None,
                              fingerprint=hash_frame(frame4))
    fs4 = cross_validate(fs3.spec, ds4, splits, executor=ctx.executor, seed=ctx.seed, features=fs3.features)
    y3 = class_codes(ds.y, classes3)
    y4 = class_codes(ds4.y, classes4)
    conf3 = pooled_confusion(fs3, y3, classes3)
    conf4 = pooled_confusion(fs4, y4, classes4)
    rec3 = conf3.per_class.set_index("class")["recall"]
    rec4 = conf4.per_class.set_index("class")["recall"]
    per_class = pd.DataFrame({"class": list(classes4), "recall_3class": [rec3.get(c, np.nan) for c in classes4],
                              "recall_4class": [rec4[c] for c in classes4],
                              "support_4class": conf4.per_class["support"].to_numpy()})

    # Per-fold accuracy restricted to the non-embedded rows (same labels in both runs).
    acc3_ne, acc4_ne = [], []
    for f in splits.folds:
        rows = f.test[~emb[f.test]]
        acc3_ne.append(float(np.mean(fs3.oof[f.repeat, rows] == y3[rows])) if len(rows) else np.nan)
        acc4_ne.append(float(np.mean(fs4.oof[f.repeat, rows] == y4[rows])) if len(rows) else np.nan)
    ratio = splits.test_train_ratio
    summary = pd.DataFrame([
        _ttest_row("accuracy (non-embedded rows)", np.asarray(acc3_ne), np.asarray(acc4_ne), ratio),
        _ttest_row("accuracy (overall, own labels)", fs3.metrics["accuracy"], fs4.metrics["accuracy"], ratio),
        _ttest_row("kappa (overall, own labels)", fs3.metrics["kappa"], fs4.metrics["kappa"], ratio),
    ])
    summary["pooled_kappa_3class"] = np.nan
    summary["pooled_kappa_4class"] = np.nan
    summary.loc[2, "pooled_kappa_3class"] = kappa_from_confusion(conf3.counts.to_numpy())
    summary.loc[2, "pooled_kappa_4class"] = kappa_from_confusion(conf4.counts.to_numpy())

    both = (fs3.oof >= 0) & (fs4.oof >= 0)
    rep, row = np.nonzero(both)
    ok3 = fs3.oof[rep, row] == y3[row]
    ok4 = fs4.oof[rep, row] == y4[row]
    ne = ~emb[row]
    mc_rows = []
    for name, m in (("non-embedded rows", ne), ("all rows (own labels)", np.ones_like(ne))):
        # Correctness vectors as labels: "right" = 1; model A = 4-class run, model B = 3-class run.
        res = mcnemar_test(np.ones(int(m.sum()), int), ok4[m].astype(int), ok3[m].astype(int))
        mc_rows.append({"rows": name, "n": res.n, "four_right_three_wrong": res.b, "three_right_four_wrong": res.c,
                        "statistic": res.statistic, "p": res.p_value, "method": res.method})
    mcnemar = pd.DataFrame(mc_rows)

    names3 = np.asarray(classes3, object)
    names4 = np.asarray(classes4, object)
    er = emb[row]
    trans = pd.DataFrame({"true_3class": names3[y3[row[er]]], "pred_3class": names3[fs3.oof[rep[er], row[er]]],
                          "pred_4class": names4[fs4.oof[rep[er], row[er]]]})
    transition = (pd.crosstab([trans["true_3class"], trans["pred_3class"]], trans["pred_4class"])
                  .reindex(columns=list(classes4), fill_value=0).reset_index())
    transition.columns.name = None

    n_emb = int(emb.sum())
    wrong3 = trans["pred_3class"] != trans["true_3class"]
    to_emb = float(np.mean(trans.loc[wrong3, "pred_4class"] == label)) if wrong3.any() else np.nan
    ne_row, ov_row = summary.iloc[0], summary.iloc[1]
    sig_ne = is_significant(ne_row["p"], params.alpha)
    verdict = (
        f"{n_emb} rows are flagged '{params.embedded_column}'. In the 3-class run {wrong3.mean():.1%} of their "
        f"out-of-fold predictions were wrong; of those, {to_emb:.1%} are predicted '{label}' by the 4-class run. "
        f"Recall of '{label}': {rec4[label]:.1%}. Accuracy on the non-embedded rows changes by "
        f"{ne_row['difference']:+.4f} (corrected t-test p = {ne_row['p']:.3g}: "
        f"{'significant' if sig_ne else 'not significant'} at {params.alpha:g}); overall accuracy (each run on its own labels) "
        f"{ov_row['three_class']:.4f} -> {ov_row['four_class']:.4f} (p = {ov_row['p']:.3g}); kappa "
        f"{summary.iloc[2]['three_class']:.3f} -> {summary.iloc[2]['four_class']:.3f}. McNemar on pooled "
        "out-of-fold correctness counts each row once per repeat, so its p-value is optimistic."
    )
    return EmbeddingComparison(n_emb, classes3, classes4, fs4, conf3, conf4, per_class, transition, summary,
                               mcnemar, verdict)


@stage("error_analysis", version=1, params=ErrorAnalysisParams)
def error_analysis(ctx: StageContext, params: ErrorAnalysisParams, *, decision: DecisionResult,
                   significance: ScoredModels | None = None,
                   baselines: ScoredModels | None = None) -> ErrorAnalysisResult:
    """Confusions, error vs slip, most-misclassified rows, LightSide feature contrasts, embedding class."""
    ds = ctx.dataset
    if ds.task != "classification" or not ds.classes:
        raise ConfigError("stage 'error_analysis' needs a classification study (data.labels); this one is "
                          f"'{ds.task}'")
    classes = tuple(ds.classes)
    final = decision.chosen
    fs = decision.fold_scores
    y_codes = class_codes(ds.y, classes)
    notes: list[str] = []

    models: dict[str, FoldScores] = {final: fs}
    others = (significance.scores if significance is not None else None) or (
        baselines.scores if baselines is not None else None) or {}
    for lab, other in others.items():
        if lab not in models and other.oof is not None:
            models[lab] = other
    confusion = {lab: pooled_confusion(m, y_codes, classes) for lab, m in models.items()}

    slip = ds.y_continuous
    if slip is not None:
        slip_bins, slip_summary, slip_verdict = _slip_analysis(fs, y_codes, slip, classes, params)
    else:
        slip_bins, slip_summary = None, {}
        slip_verdict = "No continuous slip column in the data: error rate against slip cannot be computed."

    misclassified = _misclassified(models, y_codes, ds, classes, params.top_n)
    contrast = _contrast(fs, y_codes, ds, classes, params.normalise)

    embedding = None
    if params.embedded_column not in ds.frame:
        note = (f"No '{params.embedded_column}' column in the data: the embedding-class comparison (paper 001's "
                "proposed fourth class) is skipped.")
    elif fs.spec.task != "classification":
        note = (f"The final model '{final}' is a regressor discretised by class edges; it cannot predict an "
                "'embedded' class, so the 4-class comparison is skipped.")
    elif not ds.frame[params.embedded_column].fillna(False).astype(bool).any():
        note = f"No row is flagged '{params.embedded_column}': the 4-class comparison is skipped."
    else:
        embedding = embedding_comparison(ctx, fs, params)
        note = (f"Reran '{final}' with a fourth class '{params.embedded_label}' for the {embedding.n_embedded} rows "
                f"flagged '{params.embedded_column}', on the same shared folds.")
    return ErrorAnalysisResult(final=final, classes=classes, confusion=confusion, slip_bins=slip_bins,
                               slip_summary=slip_summary, slip_verdict=slip_verdict, misclassified=misclassified,
                               misclassified_models=tuple(models), contrast=contrast, embedding=embedding,
                               embedding_note=note, notes=tuple(notes))


STAGE = error_analysis
