"""95 % intervals for headline figures: repeated CV, a test set, outer folds of a nested estimate.

Three estimators, each for the resampling scheme it is valid for:

* :func:`corrected_cv_interval` -- the mean of ``r x k`` cross-validation scores. The folds share
  training rows, so the plain standard error ``s / sqrt(n)`` is far too small; Nadeau and Bengio
  replace ``1/n`` by ``1/n + n_test/n_train`` ([NB2003]_, eq. for the corrected resampled t; the
  same variance as :func:`workbench.stats.corrected_ttest`, which Weka's PairedCorrectedTTester
  uses [BF2004]_):

  ``mean +/- t_{n-1, 1-a/2} * sqrt((1/n + n_test/n_train) * s^2)``

* :func:`wilson_interval` -- a proportion (accuracy) on one untouched test set: the Wilson score
  interval [Wilson1927]_, computed by statsmodels (``proportion_confint(method="wilson")``)
  rather than by hand.
* :func:`t_interval` -- the mean of ``K`` independent-ish outer-fold scores of a nested estimate
  (disjoint test folds): ``mean +/- t_{K-1, 1-a/2} * s / sqrt(K)``. Outer training sets overlap,
  so this is the usual (slightly optimistic) nested-CV interval; Bates, Hastie and Tibshirani
  (2021, "Cross-validation: what does it estimate and how well does it do it?") discuss why.

References
----------
.. [NB2003] C. Nadeau and Y. Bengio, "Inference for the generalization error", Machine Learning
   52(3):239-281, 2003.
.. [BF2004] R. R. Bouckaert and E. Frank, "Evaluating the replicability of significance tests for
   comparing learning algorithms", PAKDD 2004.
.. [Wilson1927] E. B. Wilson, "Probable inference, the law of succession, and statistical
   inference", JASA 22(158):209-212, 1927.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike
from scipy import stats
from statsmodels.stats.proportion import proportion_confint

from workbench.errors import UserError
from workbench.stats.metrics import METRIC_RANGE


@dataclass(frozen=True)
class Interval:
    """A point estimate with a two-sided interval.

    Attributes
    ----------
    estimate, low, high
        The figure and its interval (``low <= estimate <= high`` unless the interval is NaN).
    level
        Confidence level, e.g. 0.95.
    method
        How the interval was computed ("corrected repeated-CV t (Nadeau-Bengio)", "Wilson", ...).
    n
        Number of values (scores or test rows) it rests on.
    """

    estimate: float
    low: float
    high: float
    level: float
    method: str
    n: int

    def as_list(self) -> list[float]:
        """``[low, high]`` as plain floats (for JSON)."""
        return [float(self.low), float(self.high)]


def _check_level(level: float) -> None:
    if not 0.0 < level < 1.0:
        raise UserError(f"level: expected a confidence level strictly between 0 and 1, got {level!r}")


def _finite(values: ArrayLike, what: str) -> np.ndarray:
    x = np.asarray(values, dtype=float).ravel()
    if x.size == 0:
        raise UserError(f"{what}: expected at least one score, got none")
    if not np.all(np.isfinite(x)):
        raise UserError(f"{what}: expected finite scores, got {x[~np.isfinite(x)][:3].tolist()}")
    return x


def _t_half_width(x: np.ndarray, variance_factor: float, level: float) -> float:
    n = x.size
    if n < 2:
        return math.nan
    s2 = float(np.var(x, ddof=1))
    return float(stats.t.ppf(0.5 + level / 2.0, n - 1) * math.sqrt(variance_factor * s2))


def range_cut(low: float, high: float, metric: str) -> tuple[float, float, tuple[str, ...]]:
    """``(low, high)`` cut at ``metric``'s range (:data:`~workbench.stats.metrics.METRIC_RANGE`), and the ends cut.

    A symmetric t interval of a bounded score can reach past its bound (an MAE below 0, an accuracy
    above 1) when the scores are few and spread; the cut ends are named (``("lower",)``, ...).
    """
    lo, hi = METRIC_RANGE.get(metric, (-math.inf, math.inf))
    cut = tuple(name for name, bad in (("lower", low < lo), ("upper", high > hi)) if bad)
    return max(low, lo), min(high, hi), cut


def corrected_cv_interval(scores: ArrayLike, test_train_ratio: float, level: float = 0.95) -> Interval:
    """Nadeau-Bengio corrected interval for the mean of repeated cross-validation scores.

    Parameters
    ----------
    scores
        The ``n = r * k`` per-fold scores of one model (or paired differences of two).
    test_train_ratio
        ``n_test / n_train``; Weka's PairedCorrectedTTester takes total test rows over total
        train rows across the folds. ``0`` gives the ordinary (uncorrected) t interval.
    level
        Confidence level.
    """
    _check_level(level)
    if not (math.isfinite(test_train_ratio) and test_train_ratio >= 0):
        raise UserError(f"test_train_ratio: expected a finite number >= 0, got {test_train_ratio!r}")
    x = _finite(scores, "scores")
    half = _t_half_width(x, 1.0 / x.size + test_train_ratio, level)
    mean = float(x.mean())
    return Interval(mean, mean - half, mean + half, level, "corrected repeated-CV t (Nadeau-Bengio)", x.size)


def t_interval(values: ArrayLike, level: float = 0.95) -> Interval:
    """Student-t interval for the mean of outer-fold scores (nested estimate)."""
    _check_level(level)
    x = _finite(values, "values")
    half = _t_half_width(x, 1.0 / x.size, level)
    mean = float(x.mean())
    return Interval(mean, mean - half, mean + half, level, "t over outer folds", x.size)


def wilson_interval(successes: int, n: int, level: float = 0.95) -> Interval:
    """Wilson score interval for a proportion, e.g. test-set accuracy ``successes / n``."""
    _check_level(level)
    if n <= 0 or successes < 0 or successes > n:
        raise UserError(f"wilson_interval: expected 0 <= successes <= n and n > 0, got {successes} of {n}")
    low, high = proportion_confint(successes, n, alpha=1.0 - level, method="wilson")
    return Interval(successes / n, float(low), float(high), level, "Wilson", int(n))
