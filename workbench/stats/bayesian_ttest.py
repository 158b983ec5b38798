"""Bayesian correlated t-test for repeated cross-validation, with a region of practical equivalence.

References
----------
.. [CB2015] G. Corani and A. Benavoli, "A Bayesian approach for comparing cross-validated
   algorithms on multiple data sets", Machine Learning 100(2):285-304, 2015 (section 3, the
   correlated t-test on one data set).
.. [BCDZ2017] A. Benavoli, G. Corani, J. Demsar and M. Zaffalon, "Time for a change: a tutorial
   for comparing multiple classifiers through Bayesian analysis", JMLR 18(77):1-36, 2017
   (section 3.1).
.. [baycomp] ``baycomp`` 1.0.3 (``two_on_single`` / ``CorrelatedTTest``), the authors' Python
   implementation: the tests check this function against its outputs to 1e-6. It is not a
   dependency: its wheel installs a top-level ``tests`` package into site-packages, which shadows
   this repository's ``tests`` in subprocesses, and it pulls in matplotlib for plotting only.
.. [NB2003] C. Nadeau and Y. Bengio, "Inference for the generalization error", Machine Learning
   52(3):239-281, 2003.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike
from scipy import stats

from workbench.errors import UserError
from workbench.stats._checks import paired_vectors, rounding_tolerance


@dataclass(frozen=True)
class BayesianTTestResult:
    """Posterior of the mean difference ``a - b`` and its mass left of, inside and right of the ROPE.

    Attributes
    ----------
    mean_diff : float
        Location of the posterior: the mean of ``d = a - b``.
    scale : float
        Scale of the posterior Student t: ``sqrt((1/n + n_test/n_train) * s_d^2)``.
    df : int
        Degrees of freedom, ``n - 1``.
    rope : float
        Half-width of the region of practical equivalence ``[-rope, rope]``.
    p_a_better : float
        Posterior probability that ``a - b > rope`` (``a`` practically better).
    p_rope : float
        Posterior probability that ``|a - b| <= rope`` (practically equivalent).
    p_b_better : float
        Posterior probability that ``a - b < -rope`` (``b`` practically better).
    n : int
        Number of paired scores.
    correction : float
        ``n_test / n_train``, the Nadeau-Bengio correlation term.
    """

    mean_diff: float
    scale: float
    df: int
    rope: float
    p_a_better: float
    p_rope: float
    p_b_better: float
    n: int
    correction: float


def bayesian_correlated_ttest(a: ArrayLike, b: ArrayLike, *, rope: float,
                              test_train_ratio: float) -> BayesianTTestResult:
    r"""Bayesian correlated t-test of per-fold scores of two models on the same folds [CB2015]_.

    With ``d_j = a_j - b_j`` over the ``n`` folds of (repeated) cross-validation, the folds'
    correlation is ``rho = n_test / (n_test + n_train)``. Under a Normal model of correlated
    ``d_j`` and the matching non-informative prior, the posterior of the mean difference ``mu``
    is a Student t [CB2015]_ (their eq. 7; [BCDZ2017]_, section 3.1):

    .. math::

        \mu \mid d \sim t\!\left(n - 1,\; \bar d,\;
        \left(\frac{1}{n} + \frac{\rho}{1 - \rho}\right)\hat\sigma^2_d\right),
        \qquad \frac{\rho}{1-\rho} = \frac{n_{test}}{n_{train}},
        \qquad \hat\sigma^2_d = \frac{1}{n-1}\sum_j (d_j - \bar d)^2,

    the Nadeau-Bengio corrected variance [NB2003]_ of the frequentist corrected t-test. The
    probabilities ``P(mu > rope)``, ``P(|mu| <= rope)`` and ``P(mu < -rope)`` are that t's
    distribution function at ``+/-rope`` (:data:`scipy.stats.t`). ``baycomp.two_on_single(x, y,
    rope, runs)`` [baycomp]_ is the same test with ``n_test / n_train = 1 / (k - 1)`` for ``runs``
    repetitions of ``k``-fold CV; here the ratio is passed in, so hold-out repetitions and unequal
    group folds are sized exactly.

    Parameters
    ----------
    a, b : array-like, shape (n,) or (r, k)
        Per-fold scores of two models on the same folds, in the same order.
    rope : float
        Half-width of the region of practical equivalence, in the units of the scores
        (0.01 = one accuracy point). ``0`` gives no equivalence region.
    test_train_ratio : float
        ``n_test / n_train`` of the folds (``1/(k-1)`` for k-fold CV).

    Returns
    -------
    BayesianTTestResult

    Notes
    -----
    When every difference is the same (to the rounding of the scores) the posterior is a point
    mass at ``mean_diff`` (as in ``baycomp``): the probabilities are 0 or 1.
    """
    x, y = paired_vectors(a, b)
    rope = float(rope)
    if not (math.isfinite(rope) and rope >= 0):
        raise UserError(f"parameter 'rope': expected a finite half-width >= 0, got {rope!r}")
    ratio = float(test_train_ratio)
    if not (math.isfinite(ratio) and ratio >= 0):
        raise UserError(f"parameter 'test_train_ratio': expected a finite number >= 0, got {test_train_ratio!r}")
    d = x - y
    n = d.size
    mean = float(d.mean())
    # Differences equal up to the rounding of the scores: a point mass, as in corrected_ttest.
    spread = 0.0 if float(np.ptp(d)) <= rounding_tolerance(x, y) else float(d.var(ddof=1))
    var = spread * (1.0 / n + ratio)
    if var == 0.0:
        p_left, p_right = float(mean < -rope), float(mean > rope)
    else:
        scale = math.sqrt(var)
        p_left = float(stats.t.cdf(-rope, n - 1, loc=mean, scale=scale))
        p_right = float(stats.t.sf(rope, n - 1, loc=mean, scale=scale))
    p_in = max(1.0 - p_left - p_right, 0.0)
    return BayesianTTestResult(mean, math.sqrt(var), n - 1, rope, p_right, p_in, p_left, n, ratio)


def probability_not_worse(best: ArrayLike, other: ArrayLike, *, rope: float, test_train_ratio: float,
                          higher_is_better: bool = True) -> BayesianTTestResult:
    """The Bayesian correlated t-test oriented so that ``p_a_better`` is "``best`` practically better".

    ``1 - result.p_a_better`` is then the posterior probability that ``other`` is *not practically
    worse* than ``best`` (equivalent within ``rope`` or better). For an error metric
    (``higher_is_better=False``) both score vectors are negated first.
    """
    sign = 1.0 if higher_is_better else -1.0
    return bayesian_correlated_ttest(sign * np.asarray(best, dtype=float), sign * np.asarray(other, dtype=float),
                                     rope=rope, test_train_ratio=test_train_ratio)
