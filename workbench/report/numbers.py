"""How a report shows a number, decided per table column by what the column holds.

* ``int``: a column whose values are all whole numbers (counts, sizes, seeds) shows integers,
  ``2515`` and not ``2515.0000``, even when pandas stored it as float;
* ``p``: a p-value column (named ``p``, ``p_value``, ``p_adjusted``, ``p_holm``, ``*_p``...) shows
  four decimals, and ``< 0.0001`` below 1e-4 (never ``5e-100``, never ``0.0000``);
* ``float``: ``decimals`` places (the table's setting), fewer for large magnitudes (one place
  from 1,000, none from 100,000), e-notation only for tiny non-zero values.

Sorting and the CSV download always use the full-precision value (``data-value``).
"""

from __future__ import annotations

import math
import numbers
import re

import numpy as np
import pandas as pd

P_FLOOR = 1e-4
_P_NAME = re.compile(r"^(p|pval|p_?value|p_adj(usted)?|p_holm|p_bh|p_corrected|p_raw)$|(^|_)p$|^p_", re.I)


def is_p_column(name: str) -> bool:
    """True for a column named like a p-value (``p``, ``p_value``, ``p_adjusted``, ``mcnemar_p``...)."""
    return bool(_P_NAME.search(str(name).strip()))


def column_kind(name: str, values: pd.Series) -> str:
    """``int``, ``p`` or ``float`` for a numeric column (``text`` for anything else)."""
    if pd.api.types.is_bool_dtype(values) or not pd.api.types.is_numeric_dtype(values):
        return "text"
    finite = pd.to_numeric(values, errors="coerce").to_numpy(dtype=float)
    finite = finite[np.isfinite(finite)]
    if is_p_column(name) and finite.size and finite.min() >= 0 and finite.max() <= 1:
        return "p"
    if pd.api.types.is_integer_dtype(values):
        return "int"
    if finite.size and np.all(finite == np.round(finite)) and np.abs(finite).max() < 1e15:
        return "int"
    return "float"


def format_p(p: float) -> str:
    """A p-value: ``< 0.0001`` below :data:`P_FLOOR`, else four decimals."""
    return f"< {P_FLOOR:.4f}" if p < P_FLOOR else f"{p:.4f}"


def format_float(f: float, decimals: int) -> str:
    """``decimals`` places; fewer for large magnitudes; e-notation for tiny non-zero values."""
    if math.isinf(f):
        return "inf" if f > 0 else "-inf"
    if f != 0 and abs(f) < 0.5 * 10.0 ** (-decimals):
        return f"{f:.{max(decimals - 2, 1)}e}"
    if abs(f) >= 1e5:
        return f"{f:,.0f}"
    if abs(f) >= 1e3:
        return f"{f:,.{min(decimals, 1)}f}"
    return f"{f:.{decimals}f}"


def format_number(v, kind: str, decimals: int) -> str | None:
    """The text of a numeric cell of a column of ``kind``, or None to use the generic formatter."""
    if not isinstance(v, numbers.Real) or isinstance(v, bool):
        return None
    f = float(v)
    if math.isnan(f):
        return ""
    if kind == "int" and not math.isinf(f):
        return str(int(round(f)))
    if kind == "p":
        return format_p(f)
    if kind == "float":
        return format_float(f, decimals)
    return None
