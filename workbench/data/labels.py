"""Slip class labels (papers 000/001) and the embedding class proposed by paper 001.

Three classes from the logged slip (percent) by edges ``(30, 60)`` (paper 000 sec. 2 and 5.2):
each bin is closed on the left and open on the right, so

* ``low``:      slip <  30
* ``moderate``: 30 <= slip < 60
* ``high``:     slip >= 60

(an edge value belongs to the class above it). Edges and names are configurable; ``k`` edges give
``k + 1`` classes.

Four-class variant: ``embedded`` (paper 001 sec. V.B.3 and VI) is derived from the raw streams of a
run, because the logged slip of an embedded wheel reads ~0 % (both velocities ~0). The rule:

1. *stall candidate* sample: ``|torque| >= torque_fraction * torque_ref`` and
   ``|omega_wheel| <= omega_stall`` -- the motor is at its limit and the wheel is not turning.
   ``torque_ref`` is ``torque_limit`` if given, otherwise the run's ``torque_quantile`` quantile
   of ``|torque|`` (the plateau a stall produces);
2. a contiguous stretch of candidates lasting at least ``min_duration`` seconds is *embedded* when
   the logged slip reached ``high_slip`` or more within ``lookback`` seconds before the stretch
   starts (the high-slip episode that precedes embedding);
3. embedded samples get the label ``embedded`` whatever their logged slip.
"""

from __future__ import annotations

from bisect import bisect_right
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pandas as pd
from pydantic import model_validator

from workbench.data.spec_model import SpecModel
from workbench.errors import ConfigError, DataError
from workbench.estimators.discretised import class_codes
from workbench.stats.gaussian import gaussian_class_probabilities


@dataclass(frozen=True)
class EmbeddingRule:
    """Parameters of the embedding rule (module docstring)."""

    torque_fraction: float = 0.9
    torque_limit: float | None = None
    torque_quantile: float = 0.99
    omega_stall: float = 0.05  # rad/s
    min_duration: float = 0.2  # s
    high_slip: float = 90.0  # percent
    lookback: float = 3.0  # s


class LabelSpec(SpecModel):
    """The slip classes: edges in percent, class names, and whether the ``embedded`` class is added.

    The one label specification of the workbench: ``labels`` of a study file, the labelling of raw
    runs (:func:`add_labels`), the classes a model file gives a slip estimate (``classes`` and
    ``class_edges`` of its manifest: :meth:`from_classes` / :meth:`manifest_fields`), and the
    class of a slip estimate in batch prediction, the online estimator and the fast path
    (:meth:`class_of`, :meth:`class_probabilities`).

    Attributes
    ----------
    edges : tuple of float
        Class edges in percent, strictly increasing; ``low < 30 <= moderate < 60 <= high`` by default.
    names : tuple of str
        ``len(edges) + 1`` class names.
    embedding : bool
        Add a fourth class ``embedded`` derived from the raw streams (stall detection; module docstring).
    """

    edges: tuple[float, ...] = (30.0, 60.0)
    names: tuple[str, ...] = ("low", "moderate", "high")
    embedding: bool = False
    """Add a fourth class ``embedded`` derived from the raw streams (stall detection)."""

    @model_validator(mode="after")
    def _names_match_edges(self) -> LabelSpec:
        if len(self.names) != len(self.edges) + 1:
            raise ValueError(
                f"labels.names must have one more entry than labels.edges "
                f"({len(self.edges)} edges -> {len(self.edges) + 1} names), got {len(self.names)}"
            )
        if list(self.edges) != sorted(self.edges) or len(set(self.edges)) != len(self.edges):
            raise ValueError(f"labels.edges must be strictly increasing, got {list(self.edges)}")
        if self.embedding and "embedded" in self.names:
            raise ValueError("labels.names: 'embedded' is reserved for the embedding class")
        return self

    def class_names(self) -> list[str]:
        """The class order: ``names``, then ``embedded`` when the embedding class is added."""
        return list(self.names) + (["embedded"] if self.embedding else [])

    def classify(self, slip: np.ndarray | pd.Series) -> np.ndarray:
        """Class name per slip value by the edges (:func:`slip_classes`; ``embedded`` is never given here)."""
        return slip_classes(slip, self.edges, self.names)

    def class_of(self, value: float) -> str:
        """Class name of one slip value: ``names[i]`` when ``edges[i-1] <= value < edges[i]``.

        The scalar form of :meth:`classify` for the per-sample fast path (same convention as
        :func:`~workbench.estimators.discretised.class_codes`; a NaN falls in the last class, as
        :func:`numpy.searchsorted` puts it). Never ``embedded``, which no slip value gives.
        """
        return self.names[bisect_right(self.edges, value)]

    def classes_of(self, values: np.ndarray) -> np.ndarray:
        """Class name (object array) of each slip estimate; vector form of :meth:`class_of` (NaN: last class)."""
        return np.asarray(self.names, dtype=object)[class_codes(values, self.edges)]

    def class_probabilities(self, mean: np.ndarray, std: np.ndarray) -> np.ndarray:
        """P(slip in each of :attr:`names`) under N(mean, std^2) (:func:`~workbench.stats.gaussian.gaussian_class_probabilities`)."""
        return gaussian_class_probabilities(mean, std, self.edges)

    @classmethod
    def from_classes(cls, classes: Sequence[str], class_edges: Sequence[float]) -> LabelSpec:
        """The spec of a class list and its inner edges, as a model file stores them.

        ``classes`` is :meth:`class_names`: ``len(class_edges) + 1`` names, followed by
        ``embedded`` when the embedding class was added (a four-class study).

        Raises
        ------
        ValueError
            (pydantic's ``ValidationError``) when the classes do not fit the edges.
        """
        names, cuts = tuple(str(c) for c in classes), tuple(float(e) for e in class_edges)
        embedding = len(names) == len(cuts) + 2 and names[-1] == "embedded"
        return cls(edges=cuts, names=names[:-1] if embedding else names, embedding=embedding)

    def manifest_fields(self) -> dict[str, list]:
        """``classes`` and ``class_edges`` of a model file's manifest (the inverse of :meth:`from_classes`)."""
        return {"classes": self.class_names(), "class_edges": [float(e) for e in self.edges]}


def slip_classes(slip: np.ndarray | pd.Series, edges: tuple[float, ...] = (30.0, 60.0),
                 names: tuple[str, ...] = ("low", "moderate", "high")) -> np.ndarray:
    """Class name per sample: bins closed on the left, ``[-inf, e1), [e1, e2), ..., [ek, inf)``.

    Parameters
    ----------
    slip : array_like
        Slip in percent.
    edges, names : tuple
        ``len(names) == len(edges) + 1``.
    """
    if len(names) != len(edges) + 1:
        raise ConfigError(f"{len(edges)} edges need {len(edges) + 1} names, got {list(names)}", location="labels")
    s = np.asarray(slip, dtype=float)
    if np.isnan(s).any():
        raise DataError(f"slip has {int(np.isnan(s).sum())} NaN value(s); clean the data first", location="slip")
    return np.asarray(names, dtype=object)[class_codes(s, edges)]


def embedded_mask(run: pd.DataFrame, rule: EmbeddingRule = EmbeddingRule()) -> np.ndarray:
    """Boolean mask of embedded samples of one raw run (rule in the module docstring).

    Needs columns ``t``, ``torque``, ``omega_wheel``, ``slip`` (percent).
    """
    missing = sorted({"t", "torque", "omega_wheel", "slip"} - set(run.columns))
    if missing:
        raise DataError(f"embedding rule needs column(s) {missing}")
    t = run["t"].to_numpy(dtype=float)
    tq = np.abs(run["torque"].to_numpy(dtype=float))
    om = np.abs(run["omega_wheel"].to_numpy(dtype=float))
    slip = run["slip"].to_numpy(dtype=float)
    if len(t) == 0:
        return np.zeros(0, dtype=bool)
    ref = rule.torque_limit if rule.torque_limit is not None else float(np.quantile(tq, rule.torque_quantile))
    cand = (tq >= rule.torque_fraction * ref) & (om <= rule.omega_stall)
    mask = np.zeros(len(t), dtype=bool)
    if not cand.any():
        return mask
    # Contiguous candidate stretches from the edges of the 0/1 sequence.
    edges = np.diff(np.concatenate([[0], cand.astype(np.int8), [0]]))
    starts, stops = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)
    for a, b in zip(starts, stops, strict=True):
        if t[b - 1] - t[a] + _dt(t) < rule.min_duration:
            continue
        before = (t >= t[a] - rule.lookback) & (t < t[a])
        if before.any() and slip[before].max() >= rule.high_slip:
            mask[a:b] = True
    return mask


def _dt(t: np.ndarray) -> float:
    return float(np.median(np.diff(t))) if len(t) > 1 else 0.0


def add_labels(run: pd.DataFrame, labels: LabelSpec | None = None, rule: EmbeddingRule = EmbeddingRule()) -> pd.Series:
    """Labels of one raw run: slip classes, overridden by ``embedded`` (by ``rule``) when ``labels.embedding``."""
    spec = labels if labels is not None else LabelSpec()
    out = spec.classify(run["slip"].to_numpy())
    if spec.embedding:
        out = np.where(embedded_mask(run, rule), "embedded", out)
    return pd.Series(out, index=run.index, name="label", dtype=object)
