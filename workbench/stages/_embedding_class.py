"""The embedding class of paper 001 (sec. V.B.3, VI) for :mod:`workbench.stages.error_analysis`.

The final model is rerun on the same shared folds with a fourth class for the rows flagged
``embedded`` (their logged slip reads ~0 %, :mod:`workbench.data.labels`), and the 3- and
4-class runs are compared: recall per class, where the embedded rows went, corrected resampled
t-tests on per-fold accuracy and kappa (Nadeau & Bengio), and McNemar on pooled correctness.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd

from workbench.engine.fingerprint import hash_frame
from workbench.errors import ConfigError
from workbench.evaluation import FitStore, FoldScores, cross_validate
from workbench.stages._error_tables import ConfusionInfo, class_codes, pooled_confusion
from workbench.stats import TTestResult, corrected_ttest, kappa_from_confusion, mcnemar_test
from workbench.stats.significance_rule import is_significant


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



def _ttest_row(name: str, a3: np.ndarray, a4: np.ndarray, ratio: float) -> dict[str, Any]:
    res: TTestResult = corrected_ttest(a4, a3, test_train_ratio=ratio)
    return {"comparison": name, "three_class": float(np.mean(a3)), "four_class": float(np.mean(a4)),
            "difference": res.mean_diff, "t": res.t, "p": res.p_value}


def embedding_comparison(ctx: Any, fs3: FoldScores, *, embedded_column: str, embedded_label: str,
                         alpha: float) -> EmbeddingComparison:
    """Rerun ``fs3``'s model with a class ``embedded_label`` on the same folds and compare (see module docs).

    Rows whose ``embedded_column`` is true get the new class; ``alpha`` is the significance
    level of the verdict.
    """
    ds, splits = ctx.dataset, ctx.splits
    classes3 = tuple(ds.classes)
    label = embedded_label
    if label in classes3:
        raise ConfigError(f"error_analysis.embedded_label: {label!r} is already one of the classes {list(classes3)}")
    emb = ds.frame[embedded_column].fillna(False).astype(bool).to_numpy()
    target4 = f"{ds.target}_with_{label}"
    frame4 = ds.frame.copy()
    frame4[target4] = np.where(emb, label, ds.frame[ds.target].astype(object).to_numpy())
    classes4 = (*classes3, label)
    # Same rows, same order: the shared folds (row positions) stay valid for the derived dataset.
    ds4 = dataclasses.replace(ds, frame=frame4, target=target4, classes=classes4, class_edges=None,
                              fingerprint=hash_frame(frame4))
    fs4 = cross_validate(fs3.spec, ds4, splits, executor=ctx.executor, seed=ctx.seed, features=fs3.features,
                         fits=FitStore.of(ctx.workdir))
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
    sig_ne = is_significant(ne_row["p"], alpha)
    verdict = (
        f"{n_emb} rows are flagged '{embedded_column}'. In the 3-class run {wrong3.mean():.1%} of their "
        f"out-of-fold predictions were wrong; of those, {to_emb:.1%} are predicted '{label}' by the 4-class run. "
        f"Recall of '{label}': {rec4[label]:.1%}. Accuracy on the non-embedded rows changes by "
        f"{ne_row['difference']:+.4f} (corrected t-test p = {ne_row['p']:.3g}: "
        f"{'significant' if sig_ne else 'not significant'} at {alpha:g}); overall accuracy (each run on its own labels) "
        f"{ov_row['three_class']:.4f} -> {ov_row['four_class']:.4f} (p = {ov_row['p']:.3g}); kappa "
        f"{summary.iloc[2]['three_class']:.3f} -> {summary.iloc[2]['four_class']:.3f}. McNemar on pooled "
        "out-of-fold correctness counts each row once per repeat, so its p-value is optimistic."
    )
    return EmbeddingComparison(n_emb, classes3, classes4, fs4, conf3, conf4, per_class, transition, summary,
                               mcnemar, verdict)
