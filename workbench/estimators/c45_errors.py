"""C4.5's pessimistic error estimate (``Stats.addErrs`` of Weka 3.6's J48), used in pruning.

References
----------
J. R. Quinlan, *C4.5: Programs for Machine Learning*, Morgan Kaufmann, 1993, section 4.2.
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np
from scipy.special import ndtri


@lru_cache(maxsize=16)
def _z(cf: float) -> float:
    return float(ndtri(1 - cf))


def added_errors(n: float, e: float, confidence: float) -> float:
    """Errors to add to ``e`` observed in ``n`` for C4.5's pessimistic estimate (``Stats.addErrs``).

    The upper limit of the binomial's ``confidence`` interval (Quinlan 1993, section 4.2), as
    Weka 3.6 computes it: with ``z = Phi^-1(1 - CF)`` and ``f = (e + 0.5) / n``,

    ``r = (f + z^2 / 2n + z sqrt(f/n - f^2/n + z^2 / 4n^2)) / (1 + z^2 / n)``, returning ``r n - e``;

    for ``e = 0``: ``n (1 - CF^(1/n))``; for ``0 < e < 1``: linear between that and the value at
    ``e = 1``; for ``e + 0.5 >= n``: ``max(n - e, 0)``.

    Parameters
    ----------
    n : float
        Instances at the leaf.
    e : float
        Misclassified instances at the leaf.
    confidence : float
        J48's ``-C`` (the pruning confidence; Weka holds it as a 32-bit float).

    Returns
    -------
    float
    """
    cf = float(np.float32(confidence))
    if cf > 0.5:
        return 0.0
    if e < 1:
        base = n * (1 - cf ** (1 / n))
        if e == 0:
            return base
        return base + e * (added_errors(n, 1, confidence) - base)
    if e + 0.5 >= n:
        return max(n - e, 0.0)
    z = _z(cf)
    f = (e + 0.5) / n
    r = (f + (z * z) / (2 * n) + z * math.sqrt((f / n) - (f * f / n) + (z * z / (4 * n * n)))) / (1 + (z * z) / n)
    return (r * n) - e
