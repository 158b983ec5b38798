"""The raw window tensor: every modelling row's window as (channels x samples) on the reference grid.

Time-series models (the Rocket family, :mod:`workbench.estimators.rocket`) read the raw
multichannel window instead of its statistics. The tensor is built once per study, beside the
window features, and travels with the :class:`~workbench.data.dataset.Dataset` (so it is cached
with it in the result store):

``raw_runs``
    the windows cut by :func:`workbench.data.windows.make_windows` (same rows, same order as the
    window-feature table): ``values[i, c, k]`` is channel ``c`` of run ``frame.run[i]`` at grid
    sample ``frame.start[i] + k``.
``simulated_single_wheel``
    each row is one 100 Hz sample with a full trailing window of ``N_w`` samples (paper 000's
    variance window): ``values[i, c, k]`` is raw signal ``c`` at sample ``i - N_w + 1 + k`` of
    its run, so the last column is the row's own sample -- the window the online estimator
    holds when it emits that row's estimate.

Models get the tensor flattened channel-major, ``X[i, c * W + k] = values[i, c, k]`` (a 2-D
matrix, as scikit-learn expects; :func:`flat_names` names its columns ``<channel>@<k>``), and
reshape it back themselves. Stored as float32: the Rocket transforms compute in float32 anyway,
and the tensor is ~W times larger than the feature table.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pandas as pd

from workbench.errors import DataError


@dataclass(frozen=True)
class WindowTensor:
    """Raw windows of a dataset's rows.

    Attributes
    ----------
    values
        float32 array (n_rows, n_channels, length), rows in the dataset frame's order.
    channels
        Channel names (raw columns), in the tensor's channel order.
    rate
        Sampling rate of the grid (Hz).
    """

    values: np.ndarray
    channels: tuple[str, ...]
    rate: float

    @property
    def length(self) -> int:
        return int(self.values.shape[2])

    @property
    def n_channels(self) -> int:
        return int(self.values.shape[1])

    def flat(self) -> np.ndarray:
        """The tensor as a (n_rows, n_channels * length) matrix, channel-major (a view, no copy)."""
        n = self.values.shape[0]
        return self.values.reshape(n, self.n_channels * self.length)

    def names(self) -> tuple[str, ...]:
        """Column names of :meth:`flat`."""
        return flat_names(self.channels, self.length)


def flat_names(channels: Sequence[str], length: int) -> tuple[str, ...]:
    """``<channel>@<k>`` for every channel and sample ``k`` of the window, channel-major."""
    return tuple(f"{c}@{k}" for c in channels for k in range(length))


def tensor_from_windows(runs, windows) -> WindowTensor:
    """The tensor of the windows cut by :func:`~workbench.data.windows.make_windows` over ``runs``.

    Parameters
    ----------
    runs
        Aligned runs (:class:`~workbench.data.runs.AlignedRun`), any order; matched by key.
    windows
        The :class:`~workbench.data.windows.WindowTable` of these runs.
    """
    by_key = {r.key: r for r in runs}
    first = next(iter(by_key.values()))
    channels = tuple(str(c) for c in first.data.columns)
    frame = windows.frame
    W = windows.length
    run_col = frame["run"].to_numpy()
    start_col = frame["start"].to_numpy()
    out = np.empty((len(frame), len(channels), W), np.float32)
    offsets = np.arange(W)
    for key in pd.unique(run_col):
        rows = np.flatnonzero(run_col == key)
        data = by_key[key].data.loc[:, list(channels)].to_numpy(dtype=np.float64)
        mat = data[start_col[rows][:, None] + offsets[None, :]]  # (n, W, C)
        out[rows] = np.moveaxis(mat, 2, 1)
    return WindowTensor(out, channels, float(first.rate))


def trailing_tensor(runs: Sequence[pd.DataFrame], channels: Sequence[str], n_window: int, *, rate: float,
                    keep: np.ndarray | None = None) -> WindowTensor:
    """Trailing windows of every sample that has ``n_window - 1`` predecessors in its run.

    Rows come run by run (the order of ``runs``), sample by sample -- the order of
    :func:`workbench.data.features.build_feature_table` -- and ``keep`` (boolean, one entry per
    such row) drops rows as the dataset's cleaning did.
    """
    parts = []
    for df in runs:
        if len(df) < n_window:
            continue
        missing = [c for c in channels if c not in df.columns]
        if missing:
            raise DataError(f"raw run is missing column(s) {missing} for the raw windows")
        data = df.loc[:, list(channels)].to_numpy(dtype=np.float32)  # (n, C)
        view = np.lib.stride_tricks.sliding_window_view(data, n_window, axis=0)  # (n - W + 1, C, W)
        parts.append(view)
    if not parts:
        raise DataError(f"no run has at least {n_window} samples for one raw window")
    values = np.concatenate(parts, axis=0)
    if keep is not None:
        if len(keep) != len(values):
            raise DataError(f"cleaning mask has {len(keep)} rows, the raw windows {len(values)}")
        values = values[np.asarray(keep, bool)]
    return WindowTensor(np.ascontiguousarray(values, np.float32), tuple(channels), float(rate))
