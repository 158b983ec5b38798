"""Data cleaning as in paper 001 sec. IV.B: remove samples whose slip is outside [0, 100] %."""

from __future__ import annotations

import numpy as np
import pandas as pd

from workbench.errors import DataError


def drop_out_of_range_slip(table: pd.DataFrame, low: float = 0.0, high: float = 100.0,
                           column: str = "slip") -> tuple[pd.DataFrame, int]:
    """Drop rows with ``column`` outside the closed interval ``[low, high]`` (or NaN).

    Returns
    -------
    (DataFrame, int)
        The kept rows (index reset) and how many were dropped -- callers report the count rather
        than dropping silently.
    """
    if column not in table.columns:
        raise DataError(f"no {column!r} column to clean", location=column)
    s = table[column].to_numpy(dtype=float)
    keep = (s >= low) & (s <= high)  # NaN compares False: dropped too
    n_dropped = int(np.count_nonzero(~keep))
    return table.loc[keep].reset_index(drop=True), n_dropped
