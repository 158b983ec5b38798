"""Feature extraction from raw runs: paper 000 eq. 23-26 plus general window statistics.

Windows are *trailing*: the feature at sample ``i`` uses samples ``i - N_w + 1 .. i`` of the same
run (causal, as an on-board estimator would compute it). Windows never cross run boundaries:
everything is computed per run. The first ``N_w - 1`` samples of each run have no full window and
are **dropped** from the feature table (not padded, not NaN-filled).

Variances are population variances (``ddof = 0``), matching paper 000 eq. 24-26,
``var(x) = E[(x - E[x])^2]`` over the window.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
from numpy.lib.stride_tricks import sliding_window_view

from workbench.data.labels import LabelSpec, add_labels
from workbench.data.recipe import FeatureRecipe, variance_column
from workbench.errors import ConfigError, DataError

WINDOW_STATS: tuple[str, ...] = ("mean", "std", "min", "max", "skew", "kurtosis", "rms", "band_energy")


def sliding_variance(x: np.ndarray, n_window: int) -> np.ndarray:
    """Population variance of every trailing window of ``n_window`` samples, vectorised.

    Returns an array of length ``len(x) - n_window + 1``; element ``k`` is ``np.var(x[k:k + n_window])``.

    Parameters
    ----------
    x : array_like, 1-D
        Signal (any float dtype; computed in float64).
    n_window : int
        Window length N_w >= 1 (paper 000 eq. 24-26).

    Notes
    -----
    The textbook running-sum formula ``var = E[x^2] - E[x]^2`` over global cumulative sums loses
    precision twice: when the signal's offset is large against its spread (accel-z sits at 9.81 m/s^2
    with a spread of ~0.1) and as the cumulative sums grow along a long record. Here the signal is
    cut into blocks of ``n_window`` samples; each block is shifted by its own first value and its
    cumulative sums restart, so every sum only covers deviations from a nearby reference over at
    most ``2 n_window`` samples. A window spans at most two blocks; the tail of the previous block
    is re-referenced exactly with ``sum (x - c')^2 = sum (x - c)^2 + 2 d sum (x - c) + m d^2``,
    ``d = c - c'``. Cost: a handful of passes over the data, O(n) independent of ``n_window``.
    """
    x = np.asarray(x, dtype=np.float64)
    if x.ndim != 1:
        raise DataError(f"sliding_variance expects a 1-D signal, got shape {x.shape}")
    n = int(n_window)
    if n < 1:
        raise ConfigError(f"n_window must be >= 1, got {n_window!r}", location="n_window")
    m = len(x)
    if m < n:
        return np.empty(0)
    if n == 1:
        return np.zeros(m)
    n_blocks = -(-m // n)
    pad = n_blocks * n - m
    xb = np.concatenate([x, np.full(pad, x[-1])]).reshape(n_blocks, n) if pad else x.reshape(n_blocks, n)
    out = np.empty(n_blocks * n - (n - 1))
    n_tail = (n - 1 - np.arange(n, dtype=np.float64))[None, :]
    # Work through chunks of blocks that fit in cache (each chunk re-reads its predecessor block):
    # the arithmetic is memory-bound, so this is what brings throughput above 20 M samples/s.
    rows = max(2, _CHUNK_SAMPLES // n)
    for k0 in range(0, n_blocks, rows - 1):
        k1 = min(n_blocks, k0 + rows)
        _block_variances(xb[k0:k1], n, n_tail, out, k0)
        if k1 == n_blocks:
            break
    out = out[: m - n + 1]
    np.maximum(out, 0.0, out=out)  # rounding can leave -1e-18 for constant windows
    return out


_CHUNK_SAMPLES = 1 << 15


def _block_variances(xb: np.ndarray, n: int, n_tail: np.ndarray, out: np.ndarray, k0: int) -> None:
    """Variances of the windows ending in blocks ``k0 + 1 ..`` of the chunk ``xb`` (and block 0 if ``k0 == 0``)."""
    c = xb[:, :1].copy()  # per-block reference
    d = xb - c
    p1 = np.cumsum(d, axis=1)
    np.multiply(d, d, out=d)
    p2 = np.cumsum(d, axis=1)
    inv_n = 1.0 / n
    if k0 == 0:
        # The window ending at the last sample of block 0 lies wholly in block 0.
        out[0] = (p2[0, -1] - p1[0, -1] ** 2 * inv_n) * inv_n
    if len(xb) < 2:
        return
    # Window ending at position p of block k: head = block k[0..p], tail = block k-1[p+1..n-1].
    t1 = p1[:-1, -1:] - p1[:-1]
    delta = c[:-1] - c[1:]  # re-reference the tail from c[k-1] to c[k]
    s2 = p2[:-1, -1:] - p2[:-1]
    s2 += p2[1:]
    s2 += (2.0 * delta) * t1
    s2 += n_tail * (delta * delta)
    s1 = t1
    s1 += p1[1:]
    s1 += n_tail * delta
    s1 *= s1
    s1 *= inv_n
    s2 -= s1
    s2 *= inv_n
    out[1 + k0 * n: 1 + (k0 + len(xb) - 1) * n] = s2.ravel()


def window_statistics(x: np.ndarray, n_window: int, stats: tuple[str, ...] = WINDOW_STATS, *,
                      fs: float = 100.0, band: tuple[float, float] = (2.0, 15.0)) -> dict[str, np.ndarray]:
    """Trailing-window statistics of one signal (length ``len(x) - n_window + 1`` each).

    ``mean``, ``std`` (population), ``min``, ``max``, ``skew`` (Fisher, biased), ``kurtosis``
    (excess, biased), ``rms``, and ``band_energy``: the mean of ``|X_k|^2 / n`` over FFT bins with
    ``band[0] <= f_k < band[1]`` Hz of the window after removing its mean (Parseval: the share of the
    window's variance in that band). Computed on a strided view (``sliding_window_view``), so it is
    meant for studies, not for the hot path that :func:`sliding_variance` serves.
    """
    unknown = set(stats) - set(WINDOW_STATS)
    if unknown:
        raise ConfigError(f"unknown window statistics {sorted(unknown)}; allowed: {list(WINDOW_STATS)}",
                          location="stats")
    x = np.asarray(x, dtype=np.float64)
    if len(x) < n_window:
        return {s: np.empty(0) for s in stats}
    w = sliding_window_view(x, n_window)
    out: dict[str, np.ndarray] = {}
    mean = w.mean(axis=1)
    var = sliding_variance(x, n_window)
    std = np.sqrt(var)
    if "mean" in stats:
        out["mean"] = mean
    if "std" in stats:
        out["std"] = std
    if "min" in stats:
        out["min"] = w.min(axis=1)
    if "max" in stats:
        out["max"] = w.max(axis=1)
    if "rms" in stats:
        out["rms"] = np.sqrt(np.mean(w * w, axis=1))
    if "skew" in stats or "kurtosis" in stats:
        dev = w - mean[:, None]
        safe = np.where(std > 0, std, 1.0)
        z = dev / safe[:, None]
        if "skew" in stats:
            out["skew"] = np.where(std > 0, np.mean(z ** 3, axis=1), 0.0)
        if "kurtosis" in stats:
            out["kurtosis"] = np.where(std > 0, np.mean(z ** 4, axis=1) - 3.0, 0.0)
    if "band_energy" in stats:
        spec = np.fft.rfft(w - mean[:, None], axis=1)
        f = np.fft.rfftfreq(n_window, d=1.0 / fs)
        sel = (f >= band[0]) & (f < band[1])
        # One-sided spectrum: interior bins stand for two two-sided bins.
        weight = np.where((f > 0) & (f < fs / 2), 2.0, 1.0)[sel]
        out["band_energy"] = (np.abs(spec[:, sel]) ** 2 * weight).sum(axis=1) / n_window ** 2
    return {s: out[s] for s in stats}


def build_feature_table(
    runs: list[pd.DataFrame] | pd.DataFrame,
    recipe: FeatureRecipe | None = None,
    labels: LabelSpec | None = None,
    *,
    stats_signals: tuple[str, ...] = (),
    stats: tuple[str, ...] = WINDOW_STATS,
    band: tuple[float, float] = (2.0, 15.0),
) -> pd.DataFrame:
    """Modelling table from raw runs: one row per sample with a full window.

    Parameters
    ----------
    runs : list of DataFrame or DataFrame
        Raw runs (columns ``run``, ``t``, ``torque``, ``slip``, the IMU columns...), e.g. from
        :func:`workbench.sim.single_wheel.simulate_runs`; a single concatenated frame is split by ``run``.
    recipe : FeatureRecipe, optional
        Window N_w, ``|T|`` and the sliding-variance signals (paper 000 eq. 23-26 by default).
    labels : LabelSpec, optional
        Class edges / names and whether to derive the ``embedded`` class.
    stats_signals, stats : tuple of str
        Optional window statistics, columns ``<col>_<stat>`` (see :func:`window_statistics`).
    band : (float, float)
        The band (Hz) of ``band_energy``, at the recipe's sampling rate.

    Returns
    -------
    DataFrame
        Columns ``run``, ``t``, the features (:meth:`FeatureRecipe.batch_names`, then the window
        statistics), ``slip`` (percent, as logged) and ``label`` (categorical; see
        :mod:`workbench.data.labels`). The first ``n_window - 1`` samples of every run are dropped.
        Labels are derived on the *full* raw run (the embedding rule looks back in time) before the
        drop. No cleaning is applied here: use :func:`workbench.data.cleaning.drop_out_of_range_slip`.
    """
    cfg = recipe if recipe is not None else FeatureRecipe()
    spec = labels if labels is not None else LabelSpec()
    frames = _split_runs(runs)
    needed = {"run", "t", "slip"} | ({"torque"} if cfg.abs_torque else set())
    needed |= set(cfg.variance_signals) | set(stats_signals)
    n = cfg.n_window
    parts = []
    for df in frames:
        missing = sorted(needed - set(df.columns))
        if missing:
            raise DataError(f"raw run is missing column(s) {missing}", location=f"run {df['run'].iloc[0] if 'run' in df else '?'}")
        if len(df) < n:
            continue  # a run shorter than one window contributes no rows
        row_labels = add_labels(df, spec)
        cols: dict[str, np.ndarray] = {"run": df["run"].to_numpy()[n - 1:], "t": df["t"].to_numpy()[n - 1:]}
        if cfg.abs_torque:
            cols["torque_abs"] = np.abs(df["torque"].to_numpy(dtype=float))[n - 1:]
        for c in cfg.variance_signals:
            cols[variance_column(c)] = sliding_variance(df[c].to_numpy(dtype=float), n)
        for c in stats_signals:
            for s, v in window_statistics(df[c].to_numpy(), n, stats, fs=cfg.fs, band=band).items():
                cols[f"{c}_{s}"] = v
        cols["slip"] = df["slip"].to_numpy(dtype=float)[n - 1:]
        cols["label"] = row_labels.to_numpy()[n - 1:]
        parts.append(pd.DataFrame(cols))
    if not parts:
        raise DataError(f"no run has at least n_window={n} samples")
    table = pd.concat(parts, ignore_index=True)
    table["label"] = pd.Categorical(table["label"], categories=spec.class_names())
    return table


def _split_runs(runs: list[pd.DataFrame] | pd.DataFrame) -> list[pd.DataFrame]:
    if isinstance(runs, pd.DataFrame):
        if "run" not in runs.columns:
            raise DataError("raw table has no 'run' column")
        return [g.reset_index(drop=True) for _, g in runs.groupby("run", sort=True)]
    out = []
    for df in runs:
        if "run" in df.columns and df["run"].nunique() > 1:
            out += _split_runs(df)
        else:
            out.append(df.reset_index(drop=True))
    return out
