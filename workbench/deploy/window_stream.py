"""Raw-window models (the Rocket family) deployed: input layout, batch prediction and streaming.

A raw-window model reads ``[tabular columns | flattened window]`` (:mod:`workbench.estimators.rocket`);
its artefact names the window columns ``<channel>@<k>`` (:func:`workbench.data.window_tensor.flat_names`),
so the channels and the window length are read back from the manifest's feature list and nothing
beyond the ordinary artefact is needed.

:class:`OnlineWindowEstimator` keeps the last ``W`` samples of every channel in a ring buffer
(preallocated, ``2 W`` long so the current window is always one contiguous slice: each sample is
written twice, at ``i`` and ``i + W``) and, once ``W`` samples of a run are in, predicts on the
window ending at the newest sample: O(channels x W) copying plus the model's own transform of
one window (O(kernels x W) for MiniRocket) per sample -- O(window), independent of the run's
length. Only pure window models stream; a model that also reads window *features* predicts
feature tables.

The per-sample path (:func:`compile_window_predictor`) applies the fitted steps of the zoo's
pipeline (``ChannelScaler -> RocketTransform -> StandardScaler -> ridge``) to the one window
directly -- the scalers and the ridge head as NumPy arithmetic, the kernels through the fitted
aeon transform's ``_transform`` (its batch ``transform`` re-validates the collection on every
call, a millisecond per sample) -- and equals the pipeline's ``predict`` (tested); any other
estimator goes through :meth:`DeployedModel.predict_array`.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from workbench.deploy.online import Estimate
from workbench.errors import ArtefactError, DataError
from workbench.estimators.ridge_loo import RidgeLOOClassifier


def compile_window_predictor(model):
    """A function of one window ``(n_channels, length)`` to ``(class, value)`` equal to the model's predict."""
    from sklearn.linear_model import RidgeClassifierCV, RidgeCV
    from sklearn.pipeline import Pipeline
    from sklearn.preprocessing import StandardScaler

    # lazy: start-up time (workbench.estimators.rocket imports aeon, ~1 s)
    from workbench.estimators.rocket import ChannelScaler, RocketTransform

    est = model.estimator
    labels = model.labels

    def generic(window: np.ndarray):
        out = model.predict_array(window.reshape(1, -1))
        return (out["class"][0] if "class" in out else None), (float(out["value"][0]) if "value" in out else None)

    steps = [s for _, s in est.steps] if isinstance(est, Pipeline) else []
    if (len(steps) != 4 or not isinstance(steps[0], ChannelScaler) or not isinstance(steps[1], RocketTransform)
            or not isinstance(steps[2], StandardScaler)
            or not isinstance(steps[3], RidgeClassifierCV | RidgeLOOClassifier | RidgeCV)
            or steps[0].n_tabular_ or steps[1].n_tabular_):
        return generic
    chan, rocket, std, head = steps
    m = chan.mean_.astype(np.float32)[:, None]
    s = chan.scale_.astype(np.float32)[:, None]
    transform = rocket.transformer_._transform
    mu = std.mean_ if std.with_mean else 0.0
    sd = std.scale_ if std.with_std and std.scale_ is not None else 1.0
    coef, intercept = np.asarray(head.coef_, np.float64), np.asarray(head.intercept_, np.float64)
    buf = np.empty((1, chan.n_channels, chan.length), np.float32)
    if isinstance(head, RidgeClassifierCV | RidgeLOOClassifier):
        labels = [str(c) for c in head.classes_]

        def classify(window: np.ndarray):
            np.subtract(window, m, out=buf[0], casting="unsafe")
            buf[0] /= s
            z = (np.asarray(transform(buf), np.float64)[0] - mu) / sd
            d = coef @ z + intercept
            return labels[int(d[0] > 0) if len(labels) == 2 else int(np.argmax(d))], None

        return classify

    def regress(window: np.ndarray):
        np.subtract(window, m, out=buf[0], casting="unsafe")
        buf[0] /= s
        z = (np.asarray(transform(buf), np.float64)[0] - mu) / sd
        value = float(np.ravel(coef @ z + intercept)[0])
        cls = labels.class_of(value) if labels is not None else None
        return cls, value

    return regress


def window_layout(features: Sequence[str]) -> tuple[tuple[str, ...], int, int] | None:
    """``(channels, length, n_tabular)`` of a feature list ending in ``<channel>@<k>`` columns, else None.

    The window columns must be the trailing block, channel-major with ``k = 0 .. W-1`` per
    channel; anything else is not a raw-window layout (None).
    """
    feats = list(features)
    first = next((i for i, f in enumerate(feats) if "@" in f), None)
    if first is None:
        return None
    tail = feats[first:]
    channels: list[str] = []
    for f in tail:
        c, _, k = f.rpartition("@")
        if not k.isdigit():
            return None
        if not channels or channels[-1] != c:
            channels.append(c)
    length = len(tail) // len(channels)
    expected = [f"{c}@{k}" for c in channels for k in range(length)]
    if tail != expected:
        return None
    return tuple(channels), length, first


class OnlineWindowEstimator:
    """Feed raw samples of a window model one at a time; an estimate per sample once the window is full.

    Parameters
    ----------
    model : DeployedModel
        A loaded artefact of a pure raw-window model (features ``<channel>@<k>`` only).

    Attributes
    ----------
    columns : tuple of str
        The raw channels, in the order a sample sequence must follow.
    n_window : int
        Samples of a run before its first estimate.
    """

    def __init__(self, model) -> None:
        layout = window_layout(model.features)
        if layout is None:
            raise ArtefactError("the model does not read raw windows (its features are not <channel>@<k> columns)",
                                source=model.source)
        channels, length, n_tab = layout
        if n_tab:
            raise ArtefactError(f"the model reads {n_tab} window feature column(s) besides the raw window; only "
                                "pure raw-window models stream (predict a feature table instead)", source=model.source)
        self.model = model
        self.columns: tuple[str, ...] = channels
        self.n_window = length
        self._buf = np.zeros((len(channels), 2 * length), np.float64)
        self._predict = compile_window_predictor(model)
        self._run: Any = None
        self.index = 0

    def reset(self) -> None:
        """Forget the current window (start of a new run)."""
        self.index = 0

    def _values(self, sample: Mapping[str, Any] | Sequence[float] | np.ndarray) -> np.ndarray:
        if isinstance(sample, Mapping):
            if "run" in sample:
                if self._run is not None and sample["run"] != self._run:
                    self.reset()
                self._run = sample["run"]
            try:
                return np.array([float(sample[c]) for c in self.columns])
            except KeyError as exc:
                raise DataError(f"sample has no column {exc.args[0]!r}; the window model reads "
                                f"{list(self.columns)}") from None
        values = np.asarray(sample, dtype=np.float64).ravel()
        if len(values) != len(self.columns):
            raise DataError(f"sample has {len(values)} values; expected {len(self.columns)} in the order "
                            f"{list(self.columns)}")
        return values

    def update(self, sample: Mapping[str, Any] | Sequence[float] | np.ndarray):
        """Add one sample; the :class:`~workbench.deploy.online.Estimate` for it once the window is full, else None."""
        values = self._values(sample)
        W, i = self.n_window, self.index
        pos = i % W
        self._buf[:, pos] = values
        self._buf[:, pos + W] = values
        self.index = i + 1
        if i + 1 < W:
            return None
        start = (i + 1) % W  # oldest sample of the window
        cls, value = self._predict(self._buf[:, start:start + W])
        t = sample.get("t") if isinstance(sample, Mapping) else None
        return Estimate(index=i, features=values, slip_class=cls, slip=value, slip_std=None, proba=None,
                        t=float(t) if t is not None else None)


def window_feature_frame(model, runs) -> Any:
    """The model's input table (``<channel>@<k>`` columns) from raw runs: one row per full trailing window.

    ``runs`` is one DataFrame with the model's channels (and optionally ``run``, ``t``); windows
    never cross a change of ``run``. Rows keep ``run`` and ``t`` of the window's last sample.
    """
    import pandas as pd

    layout = window_layout(model.features)
    if layout is None or layout[2]:
        raise ArtefactError("the model is not a pure raw-window model", source=model.source)
    channels, W, _ = layout
    missing = [c for c in channels if c not in runs.columns]
    if missing:
        raise DataError(f"raw run is missing column(s) {', '.join(map(repr, missing))}; the window model reads "
                        f"{list(channels)}")
    run_ids = runs["run"].to_numpy() if "run" in runs else np.zeros(len(runs), int)
    parts, keys = [], []
    for rid in pd.unique(run_ids):
        sel = np.flatnonzero(run_ids == rid)
        if len(sel) < W:
            continue
        data = runs.iloc[sel][list(channels)].to_numpy(np.float64)
        view = np.lib.stride_tricks.sliding_window_view(data, W, axis=0)  # (n - W + 1, C, W)
        parts.append(view.reshape(view.shape[0], -1))
        keys.append(sel[W - 1:])
    if not parts:
        return pd.DataFrame(columns=list(model.features)), np.array([], int)
    return pd.DataFrame(np.concatenate(parts), columns=list(model.features)), np.concatenate(keys)
