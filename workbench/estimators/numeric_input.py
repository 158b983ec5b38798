"""The numeric-only input check of the Weka-faithful estimators (``c45``, ``weka_mlp``)."""

from __future__ import annotations

import pandas as pd


def refuse_non_numeric(X, estimator: str) -> None:
    """Refuse a pandas column that is not numeric, by name (Weka would binarise a nominal one; these do not).

    Raises
    ------
    ValueError
        Naming the estimator, the column and its dtype.
    """
    dtypes = getattr(X, "dtypes", None)
    if dtypes is None or not hasattr(dtypes, "items"):
        return
    for name, dtype in dtypes.items():
        if not (pd.api.types.is_numeric_dtype(dtype) or pd.api.types.is_bool_dtype(dtype)):
            raise ValueError(f"{estimator} takes numeric features only; column {name!r} has dtype {dtype}")
