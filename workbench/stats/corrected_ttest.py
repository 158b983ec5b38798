"""Corrected resampled (repeated cross-validation) paired t-test.

References
----------
.. [NB2003] C. Nadeau and Y. Bengio, "Inference for the generalization error",
   Machine Learning 52(3):239-281, 2003.
.. [BF2004] R. R. Bouckaert and E. Frank, "Evaluating the replicability of significance tests
   for comparing learning algorithms", PAKDD 2004, LNAI 3056, pp. 3-12.
.. [Weka] ``weka.experiment.PairedCorrectedTTester`` / ``PairedStatsCorrected`` (Weka Experimenter).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike
from scipy import stats

from workbench.errors import UserError
from workbench.stats._checks import check_alpha, paired_vectors, rounding_tolerance


@dataclass(frozen=True)
class TTestResult:
    """Outcome of a (corrected) paired t-test on per-fold scores.

    Attributes
    ----------
    t : float
        Test statistic; ``+inf``/``-inf`` when all differences are equal and non-zero.
    df : int
        Degrees of freedom, ``n - 1``.
    p_value : float
        Two-sided p-value from Student's t with ``df`` degrees of freedom.
    mean_diff : float
        Mean of ``d = a - b``; positive means ``a`` scored higher.
    std_diff : float
        Sample standard deviation of ``d`` (``ddof=1``), *uncorrected*.
    ci_low, ci_high : float
        Two-sided ``confidence`` interval for the mean difference, using the same (corrected
        or plain) standard error as ``t``.
    n : int
        Number of paired differences (``r * k`` for ``r`` repeats of ``k``-fold CV).
    correction : float
        The variance inflation term ``n_test / n_train`` that was added to ``1/n``; ``0.0`` for
        the ordinary paired t-test.
    confidence : float
        Confidence level of ``ci_low``/``ci_high``.
    """

    t: float
    df: int
    p_value: float
    mean_diff: float
    std_diff: float
    ci_low: float
    ci_high: float
    n: int
    correction: float
    confidence: float = 0.95

    @property
    def statistic(self) -> float:
        """Alias of :attr:`t`, so every paired test result exposes ``statistic`` and ``p_value``."""
        return self.t


def _test_train_ratio(
    test_train_ratio: float | None,
    n_train: ArrayLike | None,
    n_test: ArrayLike | None,
    n_folds: int | None,
) -> float:
    given = [
        name
        for name, value in (
            ("test_train_ratio", test_train_ratio),
            ("n_train/n_test", n_train),
            ("n_folds", n_folds),
        )
        if value is not None
    ]
    if n_test is not None and n_train is None:
        given.append("n_train/n_test")
    if len(set(given)) != 1:
        raise UserError(
            "corrected_ttest: expected exactly one of 'test_train_ratio', 'n_train' and 'n_test' "
            f"(together), or 'n_folds' to size the correction term, got {sorted(set(given)) or 'none'}; "
            "pass corrected=False for the ordinary paired t-test"
        )
    if test_train_ratio is not None:
        ratio = float(test_train_ratio)
        if not (math.isfinite(ratio) and ratio > 0):
            raise UserError(
                f"parameter 'test_train_ratio': expected a positive finite number, got {test_train_ratio!r}"
            )
        return ratio
    if n_folds is not None:
        if isinstance(n_folds, bool) or not isinstance(n_folds, int | np.integer) or n_folds < 2:
            raise UserError(
                f"parameter 'n_folds': expected an integer >= 2 (k of k-fold CV), got {n_folds!r}"
            )
        return 1.0 / (int(n_folds) - 1)
    if n_train is None or n_test is None:
        raise UserError(
            "parameters 'n_train' and 'n_test': expected both (training and test set sizes), got only one"
        )
    train = np.asarray(n_train, dtype=float).ravel()
    test = np.asarray(n_test, dtype=float).ravel()
    if train.shape != test.shape:
        raise UserError(
            f"parameters 'n_train' and 'n_test': expected the same number of entries (one per fold, or one each), "
            f"got {train.size} and {test.size}"
        )
    if not (
        np.all(np.isfinite(train)) and np.all(train > 0) and np.all(np.isfinite(test)) and np.all(test > 0)
    ):
        raise UserError("parameters 'n_train' and 'n_test': expected positive set sizes")
    # Weka's PairedCorrectedTTester divides the summed test sizes by the summed train sizes.
    return float(test.sum() / train.sum())


def corrected_ttest(
    a: ArrayLike,
    b: ArrayLike,
    *,
    test_train_ratio: float | None = None,
    n_train: ArrayLike | None = None,
    n_test: ArrayLike | None = None,
    n_folds: int | None = None,
    corrected: bool = True,
    confidence: float = 0.95,
) -> TTestResult:
    r"""Corrected resampled paired t-test of per-fold scores (Nadeau & Bengio 2003).

    With ``d_j = a_j - b_j`` for the ``n`` paired results of ``r`` repeats of ``k``-fold
    cross-validation on the *same* folds (``n = r * k``, e.g. 100 for 10 x 10-fold CV),

    .. math::

        t = \frac{\bar d}{\sqrt{\left(\frac{1}{n} + \frac{n_2}{n_1}\right)\hat\sigma^2_d}},
        \qquad \hat\sigma^2_d = \frac{1}{n-1}\sum_j (d_j - \bar d)^2,

    compared with Student's t with ``n - 1`` degrees of freedom, two-sided. ``n_2/n_1`` is the
    ratio of test-set size to training-set size; for k-fold CV it is ``1/(k-1)``. The term
    accounts for the overlap of training sets between folds, which makes the ordinary paired
    t-test (the same formula without ``n_2/n_1``) badly anti-conservative [NB2003]_, [BF2004]_.

    A note on notation: the formula is often written with "``1/k`` and ``k - 1`` degrees of
    freedom" where ``k`` is the *number of resamples*. That ``k`` is our ``n`` (the total count
    of paired differences, ``r * k_folds``), not the fold count. This matches Weka's
    ``PairedCorrectedTTester``, which uses the number of paired results (100 for 10 x 10 CV),
    ``df = n - 1`` and ``n_test/n_train`` from the summed set sizes [Weka]_.

    Parameters
    ----------
    a, b : array-like, shape (n,) or (r, k)
        Per-fold scores of two models on the same folds, in the same order. A 2-D ``(r, k)``
        matrix is flattened; both must have the same shape. At least two pairs, all finite.
    test_train_ratio : float, optional
        ``n_test / n_train``.
    n_train, n_test : int or array-like of int, optional
        Training and test set sizes (one each, or one per fold); the ratio is
        ``sum(n_test) / sum(n_train)``, as Weka computes it.
    n_folds : int, optional
        ``k`` of k-fold CV; the ratio is taken as ``1/(k-1)`` (exact only for equal folds).
    corrected : bool, default True
        ``False`` gives the ordinary paired t-test (identical to :func:`scipy.stats.ttest_rel`);
        the sizing arguments are then ignored. With ``True`` exactly one way of sizing the
        correction must be given.
    confidence : float, default 0.95
        Level of the returned confidence interval for the mean difference.

    Returns
    -------
    TTestResult

    Notes
    -----
    Zero variance: if every difference is the same (to floating-point rounding of the scores),
    the statistic is undefined. Following Weka's ``PairedStatsCorrected``: when all differences
    are zero, ``t = 0`` and ``p = 1``; otherwise ``t = ±inf`` (sign of the mean) and ``p = 0``.

    Examples
    --------
    Two repeats of 2-fold CV (four paired results, ``n_test/n_train = 1``):

    >>> res = corrected_ttest([0.81, 0.84, 0.79, 0.83], [0.78, 0.80, 0.80, 0.79], n_folds=2)
    >>> res.n, res.df, res.correction
    (4, 3, 1.0)
    """
    x, y = paired_vectors(a, b)
    level = check_alpha(confidence, "confidence")
    ratio = _test_train_ratio(test_train_ratio, n_train, n_test, n_folds) if corrected else 0.0

    d = x - y
    n = d.size
    df = n - 1
    mean = float(d.mean())
    tol = rounding_tolerance(x, y)
    if float(np.ptp(d)) <= tol:
        # Zero variance: Weka's PairedStatsCorrected gives p = 1 when every difference is zero
        # and p = 0 otherwise; we do the same and make t match (0 or signed infinity).
        if abs(mean) <= tol:
            return TTestResult(0.0, df, 1.0, 0.0, 0.0, 0.0, 0.0, n, ratio, level)
        return TTestResult(math.copysign(math.inf, mean), df, 0.0, mean, 0.0, mean, mean, n, ratio, level)
    var = float(d.var(ddof=1))

    # var / n (not var * (1/n)) keeps the uncorrected case bit-identical to scipy.stats.ttest_rel.
    se = math.sqrt(var / n + ratio * var)
    t = mean / se
    p = float(2.0 * stats.t.sf(abs(t), df))
    half = float(stats.t.ppf(0.5 + level / 2.0, df)) * se
    return TTestResult(
        float(t), df, min(p, 1.0), mean, math.sqrt(var), mean - half, mean + half, n, ratio, level
    )
