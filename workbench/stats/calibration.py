"""Calibration of a Gaussian predictive distribution ``N(mu, sigma^2)`` against observed values.

Pure functions of arrays (used for the GPR of paper 000 in the regression-vs-classification
stage, valid for any regressor with a predictive standard deviation):

- central-interval coverage: the fraction of ``y`` within ``mu +/- z sigma``,
  ``z = Phi^-1((1 + level) / 2)``;
- mean negative log predictive density ``0.5 log(2 pi sigma^2) + (y - mu)^2 / (2 sigma^2)``
  (Gneiting & Raftery 2007, the logarithmic score);
- class probabilities of a cut of the target, ``P(lo <= y < hi) = Phi((hi - mu) / sigma) -
  Phi((lo - mu) / sigma)``;
- a one-vs-rest reliability table on equal-width probability bins and the expected calibration
  error ``ECE = sum_b n_b |o_b - p_b| / sum_b n_b`` over the bins of all classes (Naeini et al.
  2015; Guo et al. 2017 eq. 3, here pooled over the one-vs-rest classes).

References
----------
.. [GR2007] T. Gneiting and A. E. Raftery, "Strictly proper scoring rules, prediction, and
   estimation", *JASA* 102(477), 2007.
.. [Guo2017] C. Guo, G. Pleiss, Y. Sun and K. Q. Weinberger, "On calibration of modern neural
   networks", ICML 2017.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
from scipy.stats import norm

from workbench.stats.gaussian import gaussian_class_probabilities

RELIABILITY_COLUMNS = ["class", "bin", "lo", "hi", "count", "mean_predicted", "observed_frequency"]


def interval_z(level: float) -> float:
    """Half-width in standard deviations of the central ``level`` interval, ``Phi^-1((1 + level) / 2)``."""
    return float(norm.ppf(0.5 + level / 2.0))


def interval_coverage(y: np.ndarray, mu: np.ndarray, sigma: np.ndarray, level: float) -> float:
    """Fraction of ``y`` inside the central ``level`` interval ``mu +/- Phi^-1((1 + level)/2) sigma``."""
    z = norm.ppf(0.5 + level / 2.0)
    return float(np.mean(np.abs(np.asarray(y) - mu) <= z * np.asarray(sigma)))


def mean_nlpd(y: np.ndarray, mu: np.ndarray, sigma: np.ndarray) -> float:
    """Mean negative log predictive density of ``y`` under ``N(mu, sigma^2)`` (nats).

    ``mean(0.5 log(2 pi sigma^2) + (y - mu)^2 / (2 sigma^2))``; ``sigma^2`` is floored at 1e-300.
    """
    var = np.maximum(np.asarray(sigma, float) ** 2, 1e-300)
    return float(np.mean(0.5 * np.log(2 * np.pi * var) + (np.asarray(y) - mu) ** 2 / (2 * var)))


def class_probabilities(mu: np.ndarray, sigma: np.ndarray, edges: tuple[float, ...]) -> np.ndarray:
    """``P[i, c] = Phi((hi_c - mu_i) / sigma_i) - Phi((lo_c - mu_i) / sigma_i)``; the outer edges are +/-inf.

    The one implementation is :func:`workbench.stats.gaussian.gaussian_class_probabilities` (rows sum
    to one; a zero ``sigma`` gives the indicator of the class ``mu`` falls in, lower edge inclusive).
    """
    return gaussian_class_probabilities(mu, sigma, edges)


def reliability_table(prob: np.ndarray, observed: np.ndarray, labels: tuple[str, ...], n_bins: int) -> pd.DataFrame:
    """One-vs-rest reliability: per class and probability bin, mean predicted vs observed frequency.

    ``observed`` holds class codes. Bins are ``[b/n, (b+1)/n)`` (the last includes 1). Returns
    columns ``class``, ``bin``, ``lo``, ``hi``, ``count``, ``mean_predicted``, ``observed_frequency``
    (empty bins omitted).
    """
    rows = []
    for c, lab in enumerate(labels):
        p = prob[:, c]
        hit = (observed == c).astype(float)
        b = np.minimum((p * n_bins).astype(int), n_bins - 1)
        for k in range(n_bins):
            m = b == k
            if m.any():
                rows.append({"class": lab, "bin": k, "lo": k / n_bins, "hi": (k + 1) / n_bins, "count": int(m.sum()),
                             "mean_predicted": float(p[m].mean()), "observed_frequency": float(hit[m].mean())})
    return pd.DataFrame(rows, columns=RELIABILITY_COLUMNS)


def expected_calibration_error(table: pd.DataFrame) -> float:
    """Count-weighted mean ``|observed frequency - mean predicted|`` over the bins of all classes (NaN if empty)."""
    if table.empty:
        return float("nan")
    w = table["count"].to_numpy(float)
    return float(np.sum(w * np.abs(table["observed_frequency"] - table["mean_predicted"])) / w.sum())


def brier_score(prob: np.ndarray, observed: np.ndarray) -> float:
    """Multi-class Brier score ``mean_i sum_c (P[i, c] - [observed_i == c])^2`` (Brier 1950)."""
    onehot = np.eye(prob.shape[1])[observed]
    return float(np.mean(np.sum((prob - onehot) ** 2, axis=1)))
