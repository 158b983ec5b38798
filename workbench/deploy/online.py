"""Online slip estimation: raw 100 Hz samples in, slip class / estimate / uncertainty out.

:class:`OnlineSlipEstimator` computes the deployed model's features incrementally -- the same
trailing windows as :func:`workbench.data.features.build_feature_table` (paper 000 eqs. 23-26:
``|T|`` of the current sample, population variances over the last ``N_w`` samples) -- and predicts
through :func:`workbench.deploy.fast_path.compile_row_predictor`. Once a run has ``N_w`` samples, every
new sample yields an :class:`Estimate`; the estimates equal the batch predictions on the same run
(``tests/test_online.py``: features to 1e-9, classes exactly).

Sample format: a mapping ``{column: value}`` (extra keys ignored; a ``run`` key that changes
starts a new window, as batch windows never cross runs) or a 1-D sequence in the order of
:attr:`OnlineSlipEstimator.columns` (= ``model.schema.raw_columns``: ``torque`` when the model uses
``|T|``, then the variance signals, e.g. ``(torque, accel_x, gyro_y, accel_z)``).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from workbench.data.recipe import TORQUE_ABS, FeatureRecipe, variance_column
from workbench.deploy.fast_path import compile_row_predictor
from workbench.errors import ArtefactError, DataError


@dataclass(frozen=True, slots=True)
class Estimate:
    """One online estimate.

    Attributes
    ----------
    index : int
        Sample number within the current run (0-based); the first estimate has ``n_window - 1``.
    features : ndarray
        Feature row in the model's feature order.
    slip_class : str or None
    slip : float or None
        Slip estimate in percent (regressors).
    slip_std : float or None
        Predictive standard deviation (GPR).
    proba : dict or None
        Class -> probability.
    t : float or None
        The sample's ``t`` when the mapping carried one.
    """

    index: int
    features: np.ndarray
    slip_class: str | None
    slip: float | None
    slip_std: float | None
    proba: dict[str, float] | None
    t: float | None = None


class _WindowVariance:
    """Population variance of the last ``n`` samples in O(1) per sample.

    Ring buffer plus *shifted* running sums ``S1 = sum(x - K)``, ``S2 = sum((x - K)^2)`` with
    ``var = (S2 - S1^2 / n) / n``. Why shifted: the plain ``E[x^2] - E[x]^2`` cancels
    catastrophically when the offset dwarfs the spread (accel-z sits at 9.81 m/s^2 with a spread of
    ~0.1: the two terms agree to ~4 digits before they are subtracted). With ``K`` a recent sample
    the sums hold deviations of the size of the spread. Why re-anchor: add/subtract updates
    accumulate rounding (a random walk of ~eps per update) and ``K`` drifts away from the signal
    over a long run; every ``n`` samples the sums are recomputed from the buffer with ``K`` = the
    oldest buffered sample, so the error never builds over more than ``n`` updates -- O(n) work once
    per ``n`` samples, still O(1) amortised. (Welford's sliding update would also be stable; the
    shifted sums with re-anchoring are as accurate here, cheaper per sample, and bounded in error
    by construction.)
    """

    __slots__ = ("n", "inv_n", "buf", "pos", "count", "k", "s1", "s2")

    def __init__(self, n: int) -> None:
        self.n = n
        self.inv_n = 1.0 / n
        self.reset()

    def reset(self) -> None:
        self.buf = [0.0] * self.n
        self.pos = 0
        self.count = 0
        self.k = 0.0
        self.s1 = 0.0
        self.s2 = 0.0

    def push(self, x: float) -> None:
        n, buf, pos = self.n, self.buf, self.pos
        if self.count == 0:
            self.k = x
        if self.count >= n:
            old = buf[pos] - self.k
            self.s1 -= old
            self.s2 -= old * old
        d = x - self.k
        self.s1 += d
        self.s2 += d * d
        buf[pos] = x
        pos += 1
        self.pos = 0 if pos == n else pos
        self.count += 1
        if self.count >= n and self.count % n == 0:
            self._reanchor()

    def _reanchor(self) -> None:
        buf = self.buf
        k = buf[self.pos]  # oldest sample in the full window
        s1 = s2 = 0.0
        for v in buf:
            d = v - k
            s1 += d
            s2 += d * d
        self.k, self.s1, self.s2 = k, s1, s2

    def variance(self) -> float:
        s1 = self.s1
        v = (self.s2 - s1 * s1 * self.inv_n) * self.inv_n
        return v if v > 0.0 else 0.0  # rounding can leave -1e-18 for a constant window


class OnlineSlipEstimator:
    """Feed raw samples one at a time (or in small chunks) and get slip estimates at 100 Hz.

    Parameters
    ----------
    model : DeployedModel
        A loaded artefact (:func:`workbench.deploy.load_model`) whose manifest has a feature recipe.

    Examples
    --------
    >>> est = OnlineSlipEstimator(load_model("slip.wbm"))          # doctest: +SKIP
    >>> for sample in stream:                                        # doctest: +SKIP
    ...     e = est.update(sample)          # None until the window is full
    ...     if e is not None: publish(e.slip_class, e.slip, e.slip_std)
    """

    def __init__(self, model) -> None:
        recipe = model.recipe
        if recipe is None:
            if any("@" in f for f in model.features):
                raise ArtefactError("the model reads raw windows (<channel>@<k> columns): stream it with "
                                    "workbench.deploy.window_stream.OnlineWindowEstimator", source=model.source)
            raise ArtefactError("the model has no feature recipe (it was trained on a feature table), so raw samples "
                                "cannot be turned into its features", source=model.source)
        self.model = model
        self.recipe: FeatureRecipe = recipe
        self.columns: tuple[str, ...] = recipe.raw_columns()
        self.n_window = recipe.n_window
        self._predict = compile_row_predictor(model)
        self._proba_classes = model.proba_classes if model.has_proba else None
        # For each model feature: ("torque", 0) for |T| or ("var", j) for the j-th variance signal.
        slots = {}
        if recipe.abs_torque:
            slots[recipe.feature_name(TORQUE_ABS)] = ("torque", 0)
        for j, sig in enumerate(recipe.variance_signals):
            slots[recipe.feature_name(variance_column(sig))] = ("var", j)
        missing = [f for f in model.features if f not in slots]
        if missing:
            raise ArtefactError(f"the model's recipe does not produce feature(s) {missing}", source=model.source)
        self._slots = [slots[f] for f in model.features]
        self._offset = 1 if recipe.abs_torque else 0
        self._windows = [_WindowVariance(self.n_window) for _ in recipe.variance_signals]
        self._feat = np.empty(len(model.features))
        self._run: Any = None
        self.index = 0

    def reset(self) -> None:
        """Forget the current window (start of a new run)."""
        for w in self._windows:
            w.reset()
        self.index = 0

    def _values(self, sample: Mapping[str, Any] | Sequence[float] | np.ndarray) -> list[float]:
        if isinstance(sample, Mapping):
            if "run" in sample:
                run = sample["run"]
                if self._run is not None and run != self._run:
                    self.reset()
                self._run = run
            try:
                return [float(sample[c]) for c in self.columns]
            except KeyError as exc:
                raise DataError(f"sample has no column {exc.args[0]!r}; the online estimator reads "
                                f"{list(self.columns)}") from None
        values = sample.tolist() if isinstance(sample, np.ndarray) else list(sample)
        if len(values) != len(self.columns):
            raise DataError(f"sample has {len(values)} values; expected {len(self.columns)} in the order "
                            f"{list(self.columns)}")
        return [float(v) for v in values]

    def update(self, sample: Mapping[str, Any] | Sequence[float] | np.ndarray) -> Estimate | None:
        """Add one sample; return the estimate for it once the window is full, else None."""
        values = self._values(sample)
        off = self._offset
        for w, v in zip(self._windows, values[off:], strict=True):
            w.push(v)
        i = self.index
        self.index = i + 1
        if i + 1 < self.n_window:
            return None
        feat = self._feat
        for j, (what, k) in enumerate(self._slots):
            feat[j] = abs(values[0]) if what == "torque" else self._windows[k].variance()
        cls, slip, std, proba = self._predict(feat)
        t = sample.get("t") if isinstance(sample, Mapping) else None
        return Estimate(
            index=i, features=feat.copy(), slip_class=cls, slip=slip, slip_std=std,
            proba=dict(zip(self._proba_classes, map(float, proba), strict=True)) if proba is not None else None,
            t=float(t) if t is not None else None,
        )

    def update_many(self, samples: np.ndarray | Sequence) -> list[Estimate]:
        """Add consecutive samples (rows in :attr:`columns` order, or a DataFrame); the estimates they yield."""
        import pandas as pd

        if isinstance(samples, pd.DataFrame):
            rows = samples.to_dict("records")
        else:
            arr = np.asarray(samples, dtype=float)
            if arr.ndim != 2 or arr.shape[1] != len(self.columns):
                raise DataError(f"expected a 2-D array with {len(self.columns)} columns {list(self.columns)}, "
                                f"got shape {arr.shape}")
            rows = arr
        out = []
        for row in rows:
            e = self.update(row)
            if e is not None:
                out.append(e)
        return out
