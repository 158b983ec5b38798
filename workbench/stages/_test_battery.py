"""The test battery of the significance stage (:mod:`workbench.stages.significance`) on paired per-fold scores.

- :func:`compare_metric`: the corrected resampled t-test [NB2003]_ on every pair, with its 95 %
  interval of the mean difference, Holm-corrected (or as asked) as one family; the win/tie/loss
  matrix, the ranking with the best group and each mean's corrected interval; Weka's ``v``/``*``
  marks against a baseline.
- :func:`five_by_two_splits`: the 5 x 2-fold CV of the pool rows Alpaydin's F-test [Alp1999]_ needs.

References
----------
.. [NB2003] C. Nadeau and Y. Bengio, "Inference for the generalization error", Machine
   Learning 52(3):239-281, 2003.
.. [Alp1999] E. Alpaydin, "Combined 5 x 2 cv F test for comparing supervised classification
   learning algorithms", Neural Computation 11(8):1885-1892, 1999.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd
from sklearn.model_selection import RepeatedKFold, RepeatedStratifiedKFold, StratifiedGroupKFold

from workbench.data.splits import Fold, Splits
from workbench.errors import ConfigError
from workbench.evaluation import FoldScores
from workbench.stats import (
    HIGHER_IS_BETTER,
    WinTieLoss,
    all_pairs,
    baseline_marks,
    corrected_ttest,
    rank_models,
    win_tie_loss_from_pairs,
)
from workbench.stats.intervals import corrected_cv_interval


@dataclass(frozen=True)
class MetricComparison:
    """All-pairs comparison of the candidates on one metric.

    Attributes
    ----------
    metric, higher_is_better
        The per-fold score compared and its direction.
    pairs
        :func:`~workbench.stats.all_pairs` table (corrected t-test, adjusted p, winner) with the 95 %
        corrected interval of ``mean_diff`` (``ci_low``, ``ci_high``) beside ``p``.
    wtl
        Win/tie/loss matrix and counts built from ``pairs``.
    ranking
        :func:`~workbench.stats.rank_models` table (best first; ``mean`` with its corrected 95 %
        interval ``ci_low``/``ci_high``; ``p_vs_best`` adjusted over the ``m - 1`` comparisons with
        the best; ``in_best_group``; ``letters``).
    marks
        Weka-style marks against ``baseline``: ``"v"`` significantly better, ``"*"`` worse.
    best
        Label with the best mean.
    best_group
        Labels statistically indistinguishable from the best (best included).
    """

    metric: str
    higher_is_better: bool
    pairs: pd.DataFrame
    wtl: WinTieLoss
    ranking: pd.DataFrame
    marks: pd.Series
    baseline: str
    best: str
    best_group: tuple[str, ...]



def compare_metric(scores: dict[str, FoldScores], metric: str, *, alpha: float, correction: str, ratio: float,
                   baseline: str) -> MetricComparison:
    """All pairs (corrected t-test, ``correction`` as one family) with intervals, win/tie/loss, ranking, marks.

    ``ratio`` is ``n_test / n_train`` of the shared folds (the correction of [NB2003]_).
    """
    hib = HIGHER_IS_BETTER.get(metric, True)
    per_fold = {label: fs.metrics[metric] for label, fs in scores.items()}
    kw = dict(test_train_ratio=ratio)
    pairs = _with_intervals(all_pairs(per_fold, corrected_ttest, alpha, correction, hib, **kw),
                            per_fold, ratio)
    wtl = win_tie_loss_from_pairs(pairs, list(per_fold))
    ranking = rank_models(per_fold, corrected_ttest, alpha, correction, hib, **kw)
    ci = {m: corrected_cv_interval(per_fold[m], ratio) for m in ranking.index}
    ranking.insert(ranking.columns.get_loc("mean") + 1, "ci_low", [ci[m].low for m in ranking.index])
    ranking.insert(ranking.columns.get_loc("ci_low") + 1, "ci_high", [ci[m].high for m in ranking.index])
    marks = baseline_marks(per_fold, baseline, corrected_ttest, alpha, correction, hib, **kw)
    best = str(ranking.index[0])
    group = tuple(str(m) for m in ranking.index[ranking["in_best_group"].to_numpy()])
    return MetricComparison(metric, hib, pairs, wtl, ranking, marks, baseline, best, group)


def _with_intervals(pairs: pd.DataFrame, per_fold: Mapping[str, np.ndarray], ratio: float) -> pd.DataFrame:
    """``ci_low``/``ci_high``: the corrected t-test's 95 % interval of ``mean(a - b)``, placed beside ``mean_diff``."""
    lows, highs = [], []
    for a, b in zip(pairs["model_a"], pairs["model_b"], strict=True):
        res = corrected_ttest(per_fold[a], per_fold[b], test_train_ratio=ratio)
        lows.append(res.ci_low)
        highs.append(res.ci_high)
    out = pairs.copy()
    at = out.columns.get_loc("mean_diff") + 1
    out.insert(at, "ci_low", lows)
    out.insert(at + 1, "ci_high", highs)
    return out


def five_by_two_splits(ctx: Any) -> Splits:
    """Five repetitions of stratified 2-fold CV over the pool rows, seeded by ``ctx.seed_for("five_by_two")``.

    Alpaydin's test needs exactly 5 x 2 folds, which the study's shared folds generally are not;
    these folds are shared by every model of this test. With a group-aware protocol whole runs
    stay together (StratifiedGroupKFold), since row-level halves of autocorrelated runs leak.
    """
    ds, splits = ctx.dataset, ctx.splits
    pool = np.asarray(splits.pool)
    y = ds.y[pool]
    seed = ctx.seed_for("five_by_two")
    folds: list[Fold] = []
    if splits.grouped and ds.groups is not None:
        groups = ds.groups[pool]
        if len(np.unique(groups)) < 2:
            raise ConfigError("significance.five_by_two: grouped 2-fold CV needs at least 2 groups in the pool")
        for r in range(5):
            cv = StratifiedGroupKFold(n_splits=2, shuffle=True, random_state=(seed + r) % (2**32))
            for k, (tr, te) in enumerate(cv.split(pool, y if ds.task == "classification" else None, groups)):
                folds.append(Fold(r, k, pool[tr], pool[te]))
    else:
        cv = (RepeatedStratifiedKFold if ds.task == "classification" else RepeatedKFold)(
            n_splits=2, n_repeats=5, random_state=seed % (2**32))
        for i, (tr, te) in enumerate(cv.split(np.zeros(len(pool)), y)):
            folds.append(Fold(i // 2, i % 2, pool[tr], pool[te]))
    return Splits("5x2cv", tuple(folds), splits.n_rows, 2, 5, pool, grouped=splits.grouped)
