"""Per-channel features of the moving windows cut by :mod:`workbench.data.windows`.

Time-domain statistics go through the simulator's feature layer,
:func:`workbench.data.features.window_statistics` (same definitions everywhere in the
workbench: population ``std``, Fisher-biased ``skew``, excess ``kurtosis``, ``rms``, ``min``,
``max``, ``mean``). It computes every position of a sliding window over the signal it is
given, so it is called once per *block* on the samples the block's windows span, and the
windows' positions are picked from its output. (LaRocque et al.'s SVM used Pearson kurtosis,
``excess + 3``: a constant shift, the same feature after standardisation.)

Spectral features (not in the simulator's layer) use Welch's averaged periodogram
(``scipy.signal.welch``, Hann window, ``nperseg = min(64, W)``, 50 % overlap, mean removed):

``welch_bands``
    the power in each band ``[low, high)`` Hz of ``bands``: ``sum(P_k) * df`` over the bins in
    the band (one feature per band, ``<channel>_band_<low>_<high>``);
``spectral_centroid``
    ``sum(f_k P_k) / sum(P_k)`` Hz (0 for a constant window).

Spectral features are computed for the channels of ``spectral_streams`` only: a 6.5 Hz stream
held onto a 100 Hz grid has no content above 3.25 Hz worth describing.
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence

import numpy as np
import pandas as pd
import scipy.stats
from scipy.signal import welch

from workbench.data.features import WINDOW_STATS
from workbench.data.windows import WindowTable
from workbench.errors import ConfigError

SPECTRAL_FEATURES: tuple[str, ...] = ("welch_bands", "spectral_centroid")
#: Time-domain statistics this module takes from features.window_statistics.
TIME_FEATURES: tuple[str, ...] = tuple(s for s in WINDOW_STATS if s != "band_energy")
ALL_FEATURES: tuple[str, ...] = TIME_FEATURES + SPECTRAL_FEATURES
#: The published SVM's features (LaRocque et al., IROS 2024): the first four statistical moments.
MOMENT_FEATURES: tuple[str, ...] = ("mean", "std", "skew", "kurtosis")


def _band_name(lo: float, hi: float) -> str:
    return f"band_{lo:g}_{hi:g}".replace(".", "p")


def feature_names(channels: Sequence[str], features: Sequence[str], *, spectral_channels: Sequence[str] = (),
                  bands: Sequence[tuple[float, float]] = ()) -> list[str]:
    """Column names, channel-major: ``<channel>_<stat>``, then its spectral features."""
    names = []
    for c in channels:
        names += [f"{c}_{s}" for s in features if s in TIME_FEATURES]
        if c in spectral_channels:
            if "welch_bands" in features:
                names += [f"{c}_{_band_name(lo, hi)}" for lo, hi in bands]
            if "spectral_centroid" in features:
                names.append(f"{c}_spectral_centroid")
    return names


def check_features(features: Sequence[str]) -> tuple[str, ...]:
    unknown = [f for f in features if f not in ALL_FEATURES]
    if unknown or not features:
        raise ConfigError(
            f"data.features: unknown window feature(s) {unknown}; allowed: {', '.join(ALL_FEATURES)}"
            if unknown else "data.features: expected at least one window feature"
        )
    return tuple(features)


def _welch(windows: np.ndarray, fs: float, bands: Sequence[tuple[float, float]], want_bands: bool,
           want_centroid: bool) -> dict[str, np.ndarray]:
    nperseg = min(64, windows.shape[-1])
    f, p = welch(windows, fs=fs, nperseg=nperseg, detrend="constant", axis=-1)
    out: dict[str, np.ndarray] = {}
    df = f[1] - f[0] if len(f) > 1 else 1.0
    if want_bands:
        for lo, hi in bands:
            sel = (f >= lo) & (f < hi)
            out[_band_name(lo, hi)] = p[..., sel].sum(axis=-1) * df
    if want_centroid:
        total = p.sum(axis=-1)
        out["spectral_centroid"] = np.where(total > 0, (p * f).sum(axis=-1) / np.where(total > 0, total, 1.0), 0.0)
    return out


def _time_stats(mat: np.ndarray, stats: Sequence[str]) -> dict[str, np.ndarray]:
    """The :func:`~workbench.data.features.window_statistics` definitions on windows ``mat[..., k, :]``.

    ``mat`` has shape (n_windows, W, n_channels); each statistic is reduced over axis 1. Same
    conventions as the simulator's layer (population std; biased Fisher skew and excess
    kurtosis, 0 for a constant window) -- ``tests/data/test_windows.py`` checks the two agree.
    """
    out: dict[str, np.ndarray] = {}
    mean = mat.mean(axis=1)
    std = mat.std(axis=1)
    for s in stats:
        if s == "mean":
            out[s] = mean
        elif s == "std":
            out[s] = std
        elif s == "min":
            out[s] = mat.min(axis=1)
        elif s == "max":
            out[s] = mat.max(axis=1)
        elif s == "rms":
            out[s] = np.sqrt(np.mean(mat * mat, axis=1))
        elif s in ("skew", "kurtosis"):
            with np.errstate(invalid="ignore", divide="ignore"), warnings.catch_warnings():
                # scipy warns about (near-)constant windows, e.g. a wheel speed held constant.
                warnings.simplefilter("ignore", RuntimeWarning)
                v = (scipy.stats.skew(mat, axis=1, bias=True) if s == "skew"
                     else scipy.stats.kurtosis(mat, axis=1, fisher=True, bias=True))
            # A constant window has no shape; 0 as in features.window_statistics. The relative
            # threshold stops round-off in a near-constant window from producing huge moments.
            flat = std <= 1e-12 * np.maximum(np.abs(mean), 1.0)
            out[s] = np.where(flat | ~np.isfinite(v), 0.0, v)
    return out


def window_feature_table(runs, windows: WindowTable, features: Sequence[str], *,
                         spectral_channels: Sequence[str] = (), bands: Sequence[tuple[float, float]] = (),
                         ) -> pd.DataFrame:
    """One row per window of ``windows`` (same order), one column per :func:`feature_names`.

    Parameters
    ----------
    runs
        The aligned runs (:class:`~workbench.data.runs.AlignedRun`), any order; matched by key.
    windows
        Output of :func:`~workbench.data.windows.make_windows` over these runs.
    features
        Names from :data:`ALL_FEATURES`.

    Notes
    -----
    The windows of a run are gathered into one (n_windows, W, n_channels) array and reduced;
    :func:`~workbench.data.features.window_statistics` itself evaluates *every* sliding
    position (W / stride times the work here, ~200 s instead of ~5 s on BorealTC), so its
    definitions are reused through :func:`_time_stats` rather than the function itself.
    """
    features = check_features(features)
    time_stats = tuple(s for s in TIME_FEATURES if s in features)
    want_bands = "welch_bands" in features
    want_centroid = "spectral_centroid" in features
    by_key = {r.key: r for r in runs}
    first = next(iter(by_key.values()))
    channels = list(first.data.columns)
    spectral = [c for c in channels if c in spectral_channels]
    names = feature_names(channels, features, spectral_channels=spectral, bands=bands)
    W = windows.length
    frame = windows.frame
    run_col = frame["run"].to_numpy()
    start_col = frame["start"].to_numpy()
    columns: dict[str, np.ndarray] = {n: np.empty(len(frame)) for n in names}
    offsets = np.arange(W)
    for key in pd.unique(run_col):
        rows = np.flatnonzero(run_col == key)
        run = by_key[key]
        data = run.data.loc[:, channels].to_numpy(dtype=np.float64)
        mat = data[start_col[rows][:, None] + offsets[None, :]]  # (n, W, C)
        stats = _time_stats(mat, time_stats)
        for j, c in enumerate(channels):
            for s in time_stats:
                columns[f"{c}_{s}"][rows] = stats[s][:, j]
        if spectral and (want_bands or want_centroid):
            idx = [channels.index(c) for c in spectral]
            spec = _welch(np.moveaxis(mat[:, :, idx], 2, 1), run.rate, bands, want_bands, want_centroid)
            for name, v in spec.items():
                for jj, c in enumerate(spectral):
                    columns[f"{c}_{name}"][rows] = v[:, jj]
    return pd.DataFrame(columns, columns=names)
