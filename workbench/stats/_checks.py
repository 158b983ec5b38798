"""Input checks shared by the paired tests.

Every test in this package receives user-facing numbers (per-fold scores, predictions); a bad
input must fail with a :class:`~workbench.errors.UserError` that names the parameter and says
what was expected, never with a numpy broadcasting error or a silent NaN result.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from workbench.errors import UserError


def as_finite_vector(values: ArrayLike, name: str) -> np.ndarray:
    """Return ``values`` as a float vector, flattening an ``r x k`` score matrix row by row."""
    try:
        arr = np.asarray(values, dtype=float)
    except (TypeError, ValueError) as exc:
        raise UserError(f"parameter {name!r}: expected numeric scores, got {values!r:.80}") from exc
    if arr.ndim == 0:
        raise UserError(
            f"parameter {name!r}: expected a sequence of per-fold scores, got the scalar {arr.item()!r}"
        )
    if arr.ndim > 2:
        raise UserError(
            f"parameter {name!r}: expected a 1-D vector or an (repeats x folds) matrix of scores, "
            f"got an array with shape {arr.shape}"
        )
    arr = arr.ravel()
    bad = ~np.isfinite(arr)
    if bad.any():
        first = int(np.flatnonzero(bad)[0])
        raise UserError(
            f"parameter {name!r}: expected finite scores, got {arr[first]!r} at position {first} "
            f"({int(bad.sum())} non-finite value(s) in total)"
        )
    return arr


def paired_vectors(
    a: ArrayLike, b: ArrayLike, *, name_a: str = "a", name_b: str = "b", min_n: int = 2
) -> tuple[np.ndarray, np.ndarray]:
    """Validate two paired score vectors: same shape, finite, at least ``min_n`` pairs."""
    shape_a = np.shape(a)
    shape_b = np.shape(b)
    x = as_finite_vector(a, name_a)
    y = as_finite_vector(b, name_b)
    if shape_a != shape_b:
        raise UserError(
            f"parameters {name_a!r} and {name_b!r}: expected paired scores of the same shape "
            f"(one per fold, same folds), got shapes {shape_a} and {shape_b}"
        )
    if x.size < min_n:
        raise UserError(
            f"parameters {name_a!r} and {name_b!r}: expected at least {min_n} paired fold scores, got {x.size}"
        )
    return x, y


def check_alpha(alpha: float, name: str = "alpha") -> float:
    """``alpha`` must be a probability strictly between 0 and 1."""
    try:
        value = float(alpha)
    except (TypeError, ValueError) as exc:
        raise UserError(f"parameter {name!r}: expected a number in (0, 1), got {alpha!r}") from exc
    if not 0.0 < value < 1.0:
        raise UserError(f"parameter {name!r}: expected a number in (0, 1), got {alpha!r}")
    return value


def rounding_tolerance(*arrays: np.ndarray) -> float:
    """Absolute size of floating-point rounding noise in differences of scores like ``arrays``.

    Subtracting two scores such as 0.9 - 0.8 and 0.8 - 0.7 gives values that differ in the
    last bits; their "variance" (~1e-32) is rounding noise, and dividing by it would report a
    t of 1e15. Spreads (or means) within a few ulps of the score magnitude are treated as zero.
    """
    scale = max((float(np.abs(a).max()) for a in arrays if a.size), default=0.0)
    return 8.0 * np.finfo(float).eps * scale
