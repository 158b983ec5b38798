"""Drop stretches where a slow stream fluctuates too much to be interpolated onto a fast grid.

Paper 002 interpolated 1 Hz motor current and angular velocity onto a 0.05 s grid and "did not
select data segments with large angular velocity or current fluctuations". The rule here,
general for any low-rate channel: between two consecutive low-rate samples ``k`` and ``k+1``
the relative change is ``|v[k+1] - v[k]| / max(|v[k]|, |v[k+1]|, floor)``; when it exceeds
``max_relative_change`` for any of the given channels, every grid point in ``[t[k], t[k+1]]``
is dropped. ``floor`` keeps near-zero readings from producing huge relative changes.
"""

from __future__ import annotations

import numpy as np

from workbench.errors import DataError


def steady_mask(
    grid_t: np.ndarray,
    low_t: np.ndarray,
    low_values: np.ndarray,
    *,
    max_relative_change: float,
    floor: float = 1e-6,
) -> np.ndarray:
    """Boolean mask over ``grid_t``: True where every channel is steady enough to interpolate.

    Parameters
    ----------
    grid_t
        Times of the analysis grid (sorted).
    low_t, low_values
        Times (n,) and values (n,) or (n, k) of the low-rate channels.
    max_relative_change
        Threshold on the relative change between consecutive low-rate samples (e.g. 0.15).
    """
    if max_relative_change <= 0:
        raise DataError(f"max_relative_change must be > 0, got {max_relative_change}")
    low_t = np.asarray(low_t, float)
    v = np.asarray(low_values, float).reshape(len(low_t), -1)
    grid_t = np.asarray(grid_t, float)
    if len(low_t) < 2:
        return np.ones(len(grid_t), bool)
    denom = np.maximum(np.maximum(np.abs(v[:-1]), np.abs(v[1:])), floor)
    jumpy = (np.abs(np.diff(v, axis=0)) / denom > max_relative_change).any(axis=1)
    keep = np.ones(len(grid_t), bool)
    for k in np.flatnonzero(jumpy):
        keep[(grid_t >= low_t[k]) & (grid_t <= low_t[k + 1])] = False
    return keep
