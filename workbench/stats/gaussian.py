"""Class probabilities of a Gaussian predictive distribution over classes cut by edges."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from scipy.special import ndtr


def gaussian_class_probabilities(mean: np.ndarray, std: np.ndarray, edges: Sequence[float]) -> np.ndarray:
    """P(value in class c) under N(mean, std^2), the classes cut by ``edges``.

    .. math::

        P_{ic} = \\Phi\\left(\\frac{e_{c+1} - \\mu_i}{\\sigma_i}\\right)
               - \\Phi\\left(\\frac{e_c - \\mu_i}{\\sigma_i}\\right),
        \\qquad e_0 = -\\infty,\\ e_K = +\\infty,

    with :math:`\\Phi` the standard normal CDF (paper 000: the GP's predictive Gaussian read as a
    class distribution). Class ``c`` holds :math:`e_c \\le v < e_{c+1}` (lower edge inclusive,
    the convention of :func:`numpy.digitize` and of the discretised regressors).

    Parameters
    ----------
    mean, std : array of shape (n,)
        Predictive mean and standard deviation of each row.
    edges : sequence of float, increasing
        The K - 1 inner class edges.

    Returns
    -------
    ndarray of shape (n, K)
        Rows sum to one. ``std == 0`` is a point mass: probability 1 for the class the mean
        falls in (the limit of the formula as sigma -> 0, with the lower edge inclusive). A row
        whose mean or std is NaN is all NaN (nothing is known; no class is made certain).

    Raises
    ------
    ValueError
        A negative ``std`` (not a standard deviation), naming the first bad row.
    """
    mean = np.asarray(mean, dtype=float).reshape(-1, 1)
    std = np.asarray(std, dtype=float).reshape(-1, 1)
    negative = np.flatnonzero(std[:, 0] < 0)
    if negative.size:
        i = int(negative[0])
        raise ValueError(f"std must be >= 0; received {float(std[i, 0])!r} at row {i}")
    cuts = np.concatenate([[-np.inf], np.asarray(edges, dtype=float), [np.inf]])[None, :]
    with np.errstate(divide="ignore", invalid="ignore"):
        cdf = ndtr((cuts - mean) / std)
    cdf = np.where(std == 0, (mean < cuts).astype(float), cdf)  # P(v < cut) of a point mass at the mean
    cdf[:, 0], cdf[:, -1] = 0.0, 1.0  # P(v < -inf), P(v < +inf), also for an infinite mean
    out = np.diff(cdf, axis=1)
    out[np.isnan(mean[:, 0]) | np.isnan(std[:, 0])] = np.nan
    return out
