"""Information gain of MDL-discretised attributes, as Weka's ``InfoGainAttributeEval`` computes it.

``IG(x) = H(class) - H(class | interval of x)`` in bits, where the intervals are the Fayyad-Irani
MDL discretisation of ``x`` (:func:`workbench.selection.mdl.mdl_cut_points`) with *better
encoding* on: ``InfoGainAttributeEval.buildEvaluator`` calls ``Discretize.setUseBetterEncoding(true)``
(the stand-alone ``Discretize`` filter defaults to off). An attribute with no accepted cut has a
single interval and IG 0 (unless missing values form their own interval, below).

Missing values (Weka default, i.e. without ``-M``): the missing instances of class ``j`` are
distributed over the intervals in proportion to the interval sizes before the entropies are taken
(``InfoGainAttributeEval.buildEvaluator``, "missing merge"). With ``missing="separate"`` they form
an interval of their own (Weka's ``-M``).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Literal

import numpy as np
import pandas as pd

from workbench.selection._tidy import as_labels, as_matrix, ranked
from workbench.selection.mdl import discretise_with_cuts, entropy, mdl_cut_points

_MISSING = ("merge", "separate")


def info_gain(
    x,
    y,
    *,
    missing: Literal["merge", "separate"] = "merge",
    better_encoding: bool = True,
) -> float:
    """Information gain (bits) of one attribute after MDL discretisation.

    Parameters
    ----------
    x : array-like of shape (n_samples,)
        Numeric values, ``NaN`` = missing.
    y : array-like of shape (n_samples,)
        Class labels.
    missing : {"merge", "separate"}, default="merge"
        How missing values enter the contingency table (see module docstring).
    better_encoding : bool, default=True
        Passed to :func:`mdl_cut_points`; ``True`` is what ``InfoGainAttributeEval`` uses.

    Returns
    -------
    float
        ``H(C) - H(C | intervals)``, >= 0.
    """
    return _gain_and_cuts(x, y, missing=missing, better_encoding=better_encoding)[0]


def _gain_and_cuts(x, y, *, missing: str, better_encoding: bool) -> tuple[float, int]:
    """``(information gain, number of MDL cut points)`` of one attribute (one discretisation)."""
    if missing not in _MISSING:
        raise ValueError(f"missing must be one of {_MISSING}; received {missing!r}")
    x = np.asarray(x, dtype=float)
    classes, y_index = np.unique(np.asarray(y), return_inverse=True)
    cuts = mdl_cut_points(x, y_index, better_encoding=better_encoding)
    interval = discretise_with_cuts(x, cuts)
    n_intervals = len(cuts) + 1
    table = np.zeros((n_intervals + 1, len(classes)))  # last row: missing values
    np.add.at(table, (np.where(interval < 0, n_intervals, interval), y_index), 1.0)
    known, missing_row = table[:n_intervals], table[n_intervals]
    if missing == "separate":
        table = table if missing_row.sum() > 0 else known
    else:
        total_known = known.sum()
        if total_known > 0:
            known = known + np.outer(known.sum(axis=1) / total_known, missing_row)
        table = known
    n = table.sum()
    if n == 0 or table.shape[0] == 1:  # a single interval carries no information
        return 0.0, len(cuts)
    h_class = float(entropy(table.sum(axis=0)))
    h_conditional = float((table.sum(axis=1) * entropy(table)).sum() / n)
    return max(h_class - h_conditional, 0.0), len(cuts)


def info_gain_ranking(
    X,
    y,
    feature_names: Sequence[str] | None = None,
    *,
    missing: Literal["merge", "separate"] = "merge",
    better_encoding: bool = True,
) -> pd.DataFrame:
    """Rank features by :func:`info_gain` (Weka ``InfoGainAttributeEval`` + ``Ranker``).

    Returns
    -------
    DataFrame with columns ``feature, score, rank`` (score in bits) plus ``n_cut_points``.
    """
    values, names = as_matrix(X, feature_names)
    labels = as_labels(y, values.shape[0])
    # One discretisation per attribute gives both its gain and its number of cut points.
    per_feature = [_gain_and_cuts(values[:, j], labels, missing=missing, better_encoding=better_encoding)
                   for j in range(values.shape[1])]
    table = ranked(names, np.array([g for g, _ in per_feature]))
    table["n_cut_points"] = table["feature"].map({names[j]: c for j, (_, c) in enumerate(per_feature)})
    return table
