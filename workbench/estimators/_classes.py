"""Class-label encoding shared by the Weka-style rule learners.

Weka breaks ties between classes by the order in which the ARFF header declares them ("first
class wins"). scikit-learn orders classes by sorting. Both learners accept ``class_order`` so a
study can ask for Weka's order (e.g. ``("low", "moderate", "high")``) while the default keeps the
scikit-learn convention.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np


def encode_classes(y: np.ndarray, class_order: Sequence | None) -> tuple[np.ndarray, np.ndarray]:
    """Return ``(classes, y_index)`` with ``classes[y_index] == y``.

    Parameters
    ----------
    y : ndarray of shape (n_samples,)
        Class labels.
    class_order : sequence or None
        The order of the classes (their index is the tie-break priority). ``None`` sorts them.
        Every label present in ``y`` must appear; labels absent from ``y`` are kept (Weka also
        knows classes that have no training instance).

    Raises
    ------
    ValueError
        If ``class_order`` has duplicates or lacks a label present in ``y``.
    """
    if class_order is None:
        return np.unique(y, return_inverse=True)
    classes = np.asarray(list(class_order), dtype=object if y.dtype == object else None)
    if len(set(classes.tolist())) != len(classes):
        raise ValueError(f"class_order must list each class once; received {list(class_order)!r}")
    lookup = {label: i for i, label in enumerate(classes.tolist())}
    try:
        y_index = np.fromiter((lookup[label] for label in y.tolist()), dtype=np.intp, count=len(y))
    except KeyError as exc:
        raise ValueError(
            f"class_order must contain every label of y; allowed labels {list(lookup)!r}, "
            f"label {exc.args[0]!r} received in y"
        ) from None
    return classes, y_index
