"""When a p-value counts as significant: ``p <= alpha``, as Weka decides it.

References
----------
.. [Weka] ``weka.experiment.PairedStats.calculateDerived`` / ``PairedStatsCorrected`` (Weka 3.6):
   ``if (differencesProbability <= sigLevel)`` marks a difference significant. A test of size
   ``alpha`` rejects when ``P(T >= t_obs) <= alpha`` (Lehmann & Romano, *Testing Statistical
   Hypotheses*, 3rd ed., 2005, sec. 3.3), so the boundary p = alpha is a rejection.

Every significance verdict of the workbench goes through :func:`is_significant` so that the
boundary is defined once.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike


def is_significant(p: ArrayLike, alpha: float):
    """``p <= alpha`` element-wise; a NaN p-value (no test) is never significant.

    Parameters
    ----------
    p : float or array-like
        (Adjusted) p-values.
    alpha : float
        Significance level.

    Returns
    -------
    bool or ndarray of bool
        Same shape as ``p`` (a Python ``bool`` for a scalar).

    Examples
    --------
    >>> is_significant(0.05, 0.05), is_significant(0.0500001, 0.05), is_significant(float("nan"), 0.05)
    (True, False, False)
    """
    values = np.asarray(p, dtype=float)
    out = values <= alpha  # NaN compares False
    return bool(out) if out.ndim == 0 else out
