"""The classes of a user's table: its target values as labels, their order, the rows of other classes.

Used by :func:`workbench.data.io.load_table` for a class target: labels as strings, the class
order (``data.classes``, else the ARFF/Parquet declaration, else numbers by value, else
alphabetical) and, with ``other_classes: drop``, the rows whose label is not listed.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pandas as pd

from workbench.data.readers import RawTable
from workbench.errors import DataError


def natural_order(labels: Sequence[str]) -> list[str]:
    """Numeric labels by value ("2" before "10"), otherwise lexicographic."""
    try:
        return sorted(labels, key=float)
    except ValueError:
        return sorted(labels)


def target_labels(series: pd.Series) -> np.ndarray:
    """Target values as str labels (integers without a trailing '.0' only if stored as integers)."""
    if pd.api.types.is_integer_dtype(series.dtype) or pd.api.types.is_bool_dtype(series.dtype):
        return np.asarray([str(v) for v in series.tolist()], dtype=object)
    if pd.api.types.is_float_dtype(series.dtype):
        return np.asarray([repr(float(v)) for v in series.tolist()], dtype=object)
    return np.asarray([str(v) for v in series.astype(object).tolist()], dtype=object)


def drop_other_classes(frame: pd.DataFrame, labels: np.ndarray, class_order: Sequence[str], target: str,
                        notes: list[str]) -> tuple[pd.DataFrame, np.ndarray, int]:
    """Remove the rows whose label is not in ``class_order``; one note counts them per label."""
    wanted = {str(c) for c in class_order}
    keep = np.asarray([lab in wanted for lab in labels], dtype=bool)
    n_dropped = int(np.count_nonzero(~keep))
    if n_dropped:
        removed = pd.Series(labels[~keep]).value_counts()
        listed = ", ".join(f"{lab!r} {int(n)}" for lab, n in removed.items())
        notes.append(f"data.classes keeps {len(wanted)} classes: removed {n_dropped} of {len(labels)} rows "
                     f"of other classes in column {target!r} ({listed})")
    return frame.loc[keep], labels[keep], n_dropped


def class_order_of(labels: np.ndarray, raw: RawTable, target: str, class_order: Sequence[str] | None,
                 source: str, notes: list[str]) -> tuple[str, ...]:
    present = pd.unique(labels)
    if class_order is not None:
        declared = [str(c) for c in class_order]
        origin = "class_order"
        dup = next((c for i, c in enumerate(declared) if c in declared[:i]), None)
        if dup is not None:
            raise DataError(f"class_order lists {dup!r} twice", source=source, location=f"column {target!r}")
    elif target in raw.nominal:
        declared = list(raw.nominal[target])
        origin = "the declared nominal values"
    else:
        return tuple(natural_order([str(c) for c in present]))
    allowed = set(declared)
    unknown = np.asarray([lab not in allowed for lab in labels])
    if unknown.any():
        i = int(np.flatnonzero(unknown)[0])
        raise DataError(
            f"label {labels[i]!r} is not in {origin} ({', '.join(map(repr, declared))})",
            source=source, location=f"column {target!r}, {raw.locate(i)}",
        )
    seen = set(present)
    absent = [c for c in declared if c not in seen]
    if absent:
        notes.append(f"class{'es' if len(absent) > 1 else ''} {', '.join(map(repr, absent))} from {origin} "
                     "have no rows; left out of the classes")
    return tuple(c for c in declared if c in seen)
