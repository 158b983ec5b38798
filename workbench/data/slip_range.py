"""The declared slip-range policy of a table: what happens to target values outside ``slip_range``.

Real slip leaves [0, 100] % often (skid, braking, reversal: 23 % of one user's windows). The study
file declares what to do (``data.out_of_range``, ``data.slip_range``):

``keep`` (default)
    every row stays. The class bins of :func:`workbench.data.labels.slip_classes` are open-ended,
    ``(-inf, e1), [e1, e2), ..., [ek, inf)``, so negative slip is the first class and slip above
    100 % the last: the labels are defined for every value.
``clip``
    values are clamped to ``slip_range`` (a 130 % window becomes 100 %).
``drop``
    rows outside the range are removed (paper 001 sec. IV.B's cleaning).
``error``
    the table is refused, naming the first such row.

Whatever the policy, the report says how many rows were outside the range and what was done.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from workbench.errors import DataError

POLICIES = ("keep", "clip", "drop", "error")


def apply_range_policy(frame: pd.DataFrame, column: str, policy: str, slip_range: tuple[float, float], *,
                       source: str) -> tuple[pd.DataFrame, str | None]:
    """Apply ``policy`` to ``frame[column]`` and return the new frame and the note for the report.

    Parameters
    ----------
    frame : pandas.DataFrame
        The table (not modified).
    column : str
        The continuous slip column.
    policy : {"keep", "clip", "drop", "error"}
    slip_range : (float, float)
        Closed interval ``[low, high]``; values inside it are never touched.
    source : str
        File name for error messages.

    Returns
    -------
    (DataFrame, str or None)
        The table (index reset when rows were dropped) and a one-line note, or None when every
        value is inside the range.
    """
    if policy not in POLICIES:
        raise ValueError(f"policy must be one of {POLICIES}, got {policy!r}")
    lo, hi = (float(v) for v in slip_range)
    values = frame[column].to_numpy(dtype=float)
    below, above = values < lo, values > hi
    n_out = int(below.sum() + above.sum())
    if n_out == 0:
        return frame, None
    where = f"{int(below.sum())} below {lo:g}, {int(above.sum())} above {hi:g}"
    if policy == "error":
        first = int(np.flatnonzero(below | above)[0])
        raise DataError(
            f"value {values[first]:g} is outside [{lo:g}, {hi:g}] % ({n_out} such rows); set data.out_of_range to "
            "keep (the class bins are open-ended), clip or drop",
            source=source, location=f"column '{column}', row {first + 1}",
        )
    if policy == "keep":
        return frame, (f"{n_out} of {len(frame)} rows have '{column}' outside [{lo:g}, {hi:g}] % ({where}); "
                       "kept (data.out_of_range: keep)")
    if policy == "clip":
        out = frame.copy()
        out[column] = np.clip(values, lo, hi)
        return out, (f"{n_out} of {len(frame)} rows had '{column}' outside [{lo:g}, {hi:g}] % ({where}); "
                     "clipped to the range (data.out_of_range: clip)")
    keep = ~(below | above)
    if not keep.any():
        raise DataError(f"column '{column}': no row has a value in [{lo:g}, {hi:g}] %; every row would be dropped "
                        "(data.out_of_range: drop)", source=source)
    return (frame.loc[keep].reset_index(drop=True),
            f"dropped {n_out} of {len(frame)} rows with '{column}' outside [{lo:g}, {hi:g}] % ({where}; "
            "data.out_of_range: drop, paper 001's cleaning)")
