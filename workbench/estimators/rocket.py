"""Random-convolution features of raw multichannel windows: MiniRocket and MultiRocket (aeon).

The Rocket family (Dempster et al.: ROCKET 2020, MiniRocket 2021; Tan et al.: MultiRocket 2022)
convolves each window with thousands of random dilated kernels and pools every convolution to
one or four numbers (the proportion of positive values, PPV; MultiRocket adds the mean, the
mean of the positive values and the longest positive stretch). A linear head on those features
matches deep CNNs on many multivariate series benchmarks at a fraction of the cost.

The transforms come from ``aeon`` (:class:`aeon.transformations.collection.convolution_based.MiniRocket`
and ``MultiRocket``); this module makes them scikit-learn steps on the workbench's 2-D inputs:

- a model's ``X`` is ``[tabular columns | flattened window]``: the last ``n_channels * length``
  columns are the raw window, channel-major (:mod:`workbench.data.window_tensor`), the leading
  columns (none, or the window features for the combined candidate) pass through;
- :class:`ChannelScaler` standardises each channel of the window with the mean and standard
  deviation over *every sample of every training window* of that channel, ``z = (x - m_c) / s_c``
  (and each tabular column by its own mean and std). Multivariate MiniRocket sums the convolutions
  of several channels in one kernel, so channels on different scales (rad/s beside amperes)
  must be brought to one scale first -- and, as every scaler here, on training rows only: the
  step is fitted inside the model's pipeline, on each fold's training rows;
- :class:`RocketTransform` reshapes the window columns to ``(n, n_channels, length)``, fits the
  kernels' dilations and biases on the training windows (biases are quantiles of training
  convolution outputs) and returns ``[tabular | rocket features]``.

:func:`rocket_pipeline` assembles ``ChannelScaler -> RocketTransform -> StandardScaler -> head``
with a ridge head, its penalty chosen among ``10^-3..10^3`` by efficient leave-one-out as the
Rocket papers do: :class:`~workbench.estimators.ridge_loo.RidgeLOOClassifier` (the same choice
and coefficients as :class:`~sklearn.linear_model.RidgeClassifierCV`, from the Gram matrix
instead of an SVD of the design matrix: 9.6 s instead of 47.9 s CPU on a BorealTC-sized fold
of 14,000 windows x 2,016 features) or :class:`~sklearn.linear_model.RidgeCV` for regression.
Hydra is not offered: aeon's Hydra needs PyTorch, and the workbench has no deep-learning backend.
"""

from __future__ import annotations

import numpy as np
from sklearn.base import BaseEstimator, TransformerMixin
from sklearn.linear_model import RidgeCV
from sklearn.pipeline import Pipeline
from sklearn.preprocessing import StandardScaler
from sklearn.utils.validation import check_is_fitted, validate_data

from workbench.estimators.ridge_loo import RidgeLOOClassifier

KINDS: tuple[str, ...] = ("minirocket", "multirocket")
#: Ridge penalties searched by the heads (Dempster et al. 2020, section 4).
RIDGE_ALPHAS: tuple[float, ...] = tuple(float(a) for a in np.logspace(-3, 3, 10))


def _check_layout(est, n_columns: int) -> tuple[int, int]:
    """``(n_tabular, window_columns)`` of an input with ``n_columns``, from the step's parameters."""
    c, w = est.n_channels, est.length
    if not (isinstance(c, int | np.integer) and c >= 1 and isinstance(w, int | np.integer) and w >= 1):
        raise ValueError(f"{type(est).__name__}: n_channels and length must be positive integers; received "
                         f"n_channels={c!r}, length={w!r}")
    window = int(c) * int(w)
    if n_columns < window:
        raise ValueError(f"{type(est).__name__}: X has {n_columns} columns, fewer than one window of "
                         f"n_channels * length = {c} * {w} = {window}")
    return n_columns - window, window


class ChannelScaler(TransformerMixin, BaseEstimator):
    """Standardise each window channel over all its training samples, and each tabular column.

    Parameters
    ----------
    n_channels, length : int
        Layout of the window part (the last ``n_channels * length`` columns of ``X``).

    Attributes
    ----------
    mean_, scale_ : ndarray of shape (n_tabular + n_channels,)
        Tabular columns first, then one entry per channel; a zero spread is replaced by 1.
    n_tabular_ : int
    n_features_in_ : int
    """

    def __init__(self, n_channels: int = 1, length: int = 1):
        self.n_channels = n_channels
        self.length = length

    def fit(self, X, y=None):
        """Learn the per-channel (and per-tabular-column) mean and standard deviation."""
        X = validate_data(self, X, dtype=[np.float32, np.float64])
        p, _ = _check_layout(self, X.shape[1])
        win = X[:, p:].reshape(X.shape[0], self.n_channels, self.length)
        mean = np.concatenate([X[:, :p].mean(axis=0), win.mean(axis=(0, 2), dtype=np.float64)])
        std = np.concatenate([X[:, :p].std(axis=0), win.std(axis=(0, 2), dtype=np.float64)])
        self.mean_ = mean
        self.scale_ = np.where(std > 0, std, 1.0)
        self.n_tabular_ = p
        return self

    def transform(self, X):
        """``(x - mean) / scale``, per tabular column and per window channel (float32)."""
        check_is_fitted(self)
        X = validate_data(self, X, dtype=[np.float32, np.float64], reset=False)
        p = self.n_tabular_
        out = np.empty(X.shape, np.float32)
        out[:, :p] = (X[:, :p] - self.mean_[:p]) / self.scale_[:p]
        win = X[:, p:].reshape(X.shape[0], self.n_channels, self.length)
        m = self.mean_[p:].astype(np.float32)[None, :, None]
        s = self.scale_[p:].astype(np.float32)[None, :, None]
        out[:, p:] = ((win - m) / s).reshape(X.shape[0], -1)
        return out


def _aeon_transform(kind: str, n_kernels: int, max_dilations: int, seed):
    from aeon.transformations.collection.convolution_based import MiniRocket, MultiRocket

    if kind == "minirocket":
        return MiniRocket(n_kernels=n_kernels, max_dilations_per_kernel=max_dilations, n_jobs=1, random_state=seed)
    return MultiRocket(n_kernels=n_kernels, max_dilations_per_kernel=max_dilations, n_jobs=1, random_state=seed)


class RocketTransform(TransformerMixin, BaseEstimator):
    """MiniRocket / MultiRocket features of the window part of ``X``; tabular columns pass through.

    Parameters
    ----------
    kind : {"minirocket", "multirocket"}, default="minirocket"
    n_kernels : int, default=10000
        aeon's ``n_kernels`` (MiniRocket: features, rounded down to a multiple of 84; MultiRocket:
        kernels, each giving 4 pooled features per representation, on the series and its first
        difference).
    max_dilations_per_kernel : int, default=32
    n_channels, length : int
        Layout of the window part (the last ``n_channels * length`` columns).
    random_state : int or None
        Seed of the kernels' channel choices and bias quantiles.

    Attributes
    ----------
    transformer_ : aeon MiniRocket or MultiRocket
        Fitted on the training windows (``(n, n_channels, length)``, float32).
    n_tabular_, n_features_in_ : int
    n_features_out_ : int
    """

    def __init__(self, kind: str = "minirocket", n_kernels: int = 10000, max_dilations_per_kernel: int = 32,
                 n_channels: int = 1, length: int = 1, random_state=None):
        self.kind = kind
        self.n_kernels = n_kernels
        self.max_dilations_per_kernel = max_dilations_per_kernel
        self.n_channels = n_channels
        self.length = length
        self.random_state = random_state

    def _windows(self, X: np.ndarray) -> np.ndarray:
        return np.ascontiguousarray(X[:, self.n_tabular_:], dtype=np.float32).reshape(
            X.shape[0], self.n_channels, self.length)

    def fit(self, X, y=None):
        """Draw the kernels and fit their biases on the training windows."""
        if self.kind not in KINDS:
            raise ValueError(f"kind must be one of {', '.join(KINDS)}; received {self.kind!r}")
        if not isinstance(self.n_kernels, int | np.integer) or self.n_kernels < 84:
            raise ValueError(f"n_kernels must be an integer >= 84; received {self.n_kernels!r}")
        X = validate_data(self, X, dtype=[np.float32, np.float64])
        p, _ = _check_layout(self, X.shape[1])
        if self.length < 9:
            raise ValueError(f"length must be at least 9 samples (the Rocket kernels' length); received {self.length}")
        self.n_tabular_ = p
        seed = None if self.random_state is None else int(np.random.default_rng(self.random_state).integers(2**31 - 1))
        self.transformer_ = _aeon_transform(self.kind, int(self.n_kernels), int(self.max_dilations_per_kernel), seed)
        self.transformer_.fit(self._windows(X))
        self.n_features_out_ = p + int(self.transformer_.transform(self._windows(X[:1])).shape[1])
        return self

    def transform(self, X):
        """``[tabular columns | rocket features]`` (float32)."""
        check_is_fitted(self)
        X = validate_data(self, X, dtype=[np.float32, np.float64], reset=False)
        feats = np.asarray(self.transformer_.transform(self._windows(X)), dtype=np.float32)
        if self.n_tabular_ == 0:
            return feats
        return np.hstack([np.asarray(X[:, :self.n_tabular_], np.float32), feats])


def rocket_pipeline(kind: str = "minirocket", *, task: str = "classification", n_kernels: int = 10000,
                    random_state=None) -> Pipeline:
    """``ChannelScaler -> RocketTransform -> StandardScaler -> ridge head`` (unconfigured window layout).

    The window layout is set by :func:`configure_window` once the data's channels and window
    length are known.
    """
    head = (RidgeLOOClassifier(alphas=RIDGE_ALPHAS) if task == "classification"
            else RidgeCV(alphas=RIDGE_ALPHAS))
    return Pipeline([
        ("channels", ChannelScaler()),
        ("rocket", RocketTransform(kind=kind, n_kernels=n_kernels, random_state=random_state)),
        ("scale", StandardScaler()),
        ("model", head),
    ])


def configure_window(est, n_channels: int, length: int):
    """Set the window layout of every window step of ``est`` (a pipeline or a single step); returns ``est``."""
    steps = est.steps if isinstance(est, Pipeline) else [("", est)]
    for _, step in steps:
        if isinstance(step, ChannelScaler | RocketTransform):
            step.set_params(n_channels=int(n_channels), length=int(length))
    return est


def reads_windows(est) -> bool:
    """Whether ``est`` has a window step (its input ends with a flattened raw window)."""
    steps = est.steps if isinstance(est, Pipeline) else [("", est)]
    return any(isinstance(s, ChannelScaler | RocketTransform) for _, s in steps)
