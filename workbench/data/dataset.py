"""Dataset: the one validated modelling table every stage of a study reads."""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
import pandas as pd

from workbench.data.window_tensor import WindowTensor


@dataclass(frozen=True)
class Dataset:
    """A modelling table with its roles.

    Attributes
    ----------
    frame
        All columns: features, target, and kept context (``run``, ``t``, continuous ``slip``).
    features
        Names of the feature columns (float64).
    target
        Name of the target column (class labels, or a continuous value for regression).
    task
        ``"classification"`` or ``"regression"``.
    classes
        Ordered class labels (the slip classes are ordered low < moderate < high).
    continuous
        Column with the continuous quantity behind the classes (slip %), when there is one.
    group
        Column naming runs (for group-aware splits), when there is one.
    fingerprint
        SHA-256 of the content; part of every cache key.
    source
        Human-readable origin (file path, or "simulated single-wheel testbed").
    simulated
        True when the data comes from the built-in simulator; every report says so.
    notes
        What cleaning did (e.g. rows dropped with slip outside [0, 100] %), shown in the report.
    windows
        The raw window of every row (:class:`~workbench.data.window_tensor.WindowTensor`,
        channels x samples on the reference grid), for models that read raw windows; None when
        the source has no raw signals (a user's feature table).
    """

    frame: pd.DataFrame
    features: tuple[str, ...]
    target: str
    task: str
    fingerprint: str
    source: str
    classes: tuple[str, ...] | None = None
    continuous: str | None = None
    group: str | None = None
    time: str | None = None
    simulated: bool = False
    class_edges: tuple[float, ...] | None = None
    notes: tuple[str, ...] = field(default=())
    extra: dict = field(default_factory=dict)
    windows: WindowTensor | None = field(default=None, repr=False)

    @property
    def X(self) -> np.ndarray:  # noqa: N802 - the conventional name
        return self.frame.loc[:, list(self.features)].to_numpy(dtype=np.float64)

    @cached_property
    def y(self) -> np.ndarray:
        """The target column as an array, read once (read-only: a dataset is not edited in place)."""
        y = self.frame[self.target].to_numpy()
        y.flags.writeable = False
        return y

    @cached_property
    def sorted_label_codes(self) -> tuple[np.ndarray, np.ndarray]:
        """``(codes, decode)``: ``y`` as indices into its sorted distinct values (``np.unique``'s
        inverse), computed once per dataset -- a wrapper search cross-validates hundreds of times.

        The cross-validation loop fits scikit-learn classifiers on these codes: they encode labels
        with ``np.unique`` (sorted) on every fit, which on string labels is a large part of a small
        tree's fit, and an object array cannot be memory-mapped by joblib (it would be pickled into
        every work item). Codes of the sorted labels encode to the same class indices, so the fitted
        model, its random draws and its predictions are identical; predictions are decoded back to
        labels with ``decode`` in the worker.
        """
        decode, codes = np.unique(self.y, return_inverse=True)
        codes = codes.astype(np.int16 if len(decode) < 2**15 else np.int64)
        codes.flags.writeable = False
        return codes, decode

    @cached_property
    def groups(self) -> np.ndarray | None:
        """The group column as an array (None without one), read once and read-only."""
        if self.group is None or self.group not in self.frame:
            return None
        g = self.frame[self.group].to_numpy()
        g.flags.writeable = False
        return g

    @property
    def y_continuous(self) -> np.ndarray | None:
        if self.continuous is None or self.continuous not in self.frame:
            return None
        return self.frame[self.continuous].to_numpy(dtype=np.float64)

    @property
    def n_rows(self) -> int:
        return len(self.frame)
