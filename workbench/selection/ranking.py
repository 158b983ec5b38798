"""Side-by-side filter rankings (Sarkar, section V: Pearson and OneR scoring, threshold 0.2)."""

from __future__ import annotations

from collections.abc import Sequence

import pandas as pd

from workbench.selection._tidy import as_labels, as_matrix
from workbench.selection.info_gain import info_gain_ranking
from workbench.selection.mutual_info import mutual_info_ranking
from workbench.selection.one_r_ranking import one_r_ranking
from workbench.selection.pearson import pearson_ranking

METHODS = ("pearson", "info_gain", "one_r", "mutual_info")


def rank_features(
    X: pd.DataFrame,
    y,
    methods: Sequence[str] = ("pearson", "info_gain", "one_r"),
    threshold_pearson: float = 0.2,
    *,
    class_order: Sequence | None = None,
    seed: int = 1,
) -> pd.DataFrame:
    """One row per feature with each method's score and rank side by side.

    Parameters
    ----------
    X : DataFrame of shape (n_samples, n_features)
    y : array-like of shape (n_samples,)
        Class labels.
    methods : sequence of {"pearson", "info_gain", "one_r", "mutual_info"}
        ``one_r`` uses Weka's default 10-fold CV with ``seed``; ``mutual_info`` the classification
        estimator with ``random_state=seed``.
    threshold_pearson : float, default=0.2
        A feature whose Pearson merit is below it is flagged ``irrelevant`` (Sarkar's threshold).
    class_order : sequence or None
        Class tie-break order for OneR.

    Returns
    -------
    DataFrame indexed by feature (column order of ``X``) with ``<method>_score``, ``<method>_rank``
    per method and, when Pearson is among the methods, the boolean ``irrelevant``.
    """
    unknown = [m for m in methods if m not in METHODS]
    if unknown or not methods:
        raise ValueError(f"methods must be a non-empty selection of {METHODS}; received {list(methods)!r}")
    values, names = as_matrix(X)
    labels = as_labels(y, values.shape[0])
    out = pd.DataFrame(index=pd.Index(names, name="feature"))
    for method in methods:
        if method == "pearson":
            table = pearson_ranking(values, labels, names)
        elif method == "info_gain":
            table = info_gain_ranking(values, labels, names)
        elif method == "one_r":
            table = one_r_ranking(values, labels, names, seed=seed, class_order=class_order)
        else:
            table = mutual_info_ranking(values, labels, names, task="classification", random_state=seed)
        table = table.set_index("feature")
        out[f"{method}_score"] = table["score"]
        out[f"{method}_rank"] = table["rank"]
    if "pearson" in methods:
        out["irrelevant"] = out["pearson_score"] < threshold_pearson
    return out
