"""Warnings where a figure would mislead: pure functions of the study, its data, folds and results.

Shown in the answer summary (and ``summary.json``), in the report and by ``workbench validate``.
Five situations, each a separate check:

``row_level_folds``
    The data has a run/group column but the folds are row-level (or cut runs into blocks that
    straddle folds): 100 Hz neighbours of every test row sit in training, so the figure flatters.
``single_run_class``
    Under a grouped protocol a class that occurs in one run only is absent from training whenever
    that run is held out: it can never be predicted there. The accuracy on the other classes is
    given beside it (:func:`accuracy_without`).
``above_nyquist``
    A spectral band reaching above the Nyquist rate (half the native sampling rate) of a stream
    whose channels it is computed on: the band holds no information about that stream.
``low_power``
    A paired test rests on fewer than 10 paired results: "not significantly different" then says
    little (the test would miss real differences).
``no_honest_figure``
    The study chose a model (``decision``) but has neither a nested estimate nor an untouched test
    set: its only figure is the chosen model's mean over the folds that chose it, which the
    selection flatters (the maximum of several noisy means is biased upwards; Cawley & Talbot 2010).
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from typing import Any

import numpy as np

#: Fewer paired results than this and a test's "no significant difference" is flagged.
MIN_PAIRED = 10

#: Stages whose figures rest on paired tests over the shared folds.
TESTING_STAGES = ("baselines", "wrapper_selection", "tuning", "significance", "decision", "multi_output_regression")


def warning(kind: str, message: str) -> dict[str, str]:
    """One warning as stored in ``summary.json``: ``{"kind": ..., "message": ...}``."""
    return {"kind": kind, "message": message}


def row_level_folds(groups: np.ndarray | None, group: str | None, protocol: str, grouped: bool) -> list[dict]:
    """Warn when the data has a group column with more than one group and the folds ignore it."""
    if groups is None or group is None:
        return []
    n = len(np.unique(np.asarray(groups)))
    if n < 2:
        return []
    if not grouped:
        return [warning("row_level_folds",
                        f"the data has a run column '{group}' ({n} runs) but the '{protocol}' folds are row-level: "
                        "test rows have 100 Hz neighbours from the same run in training, so cross-validated and "
                        "test figures are optimistic; the grouped (whole runs out) figure is the honest one.")]
    if protocol == "block_kfold":
        return [warning("row_level_folds",
                        f"'block_kfold' keeps blocks whole but puts blocks of one run ('{group}', {n} runs) in "
                        "training and test folds: run-level information leaks and the figure is optimistic.")]
    return []


def single_run_classes(y: np.ndarray, groups: np.ndarray, classes: Sequence[str]) -> dict[str, str]:
    """Class -> its only run, for every class present in exactly one group."""
    y = np.asarray(y).astype(str)
    groups = np.asarray(groups)
    out: dict[str, str] = {}
    for c in classes:
        runs = np.unique(groups[y == str(c)])
        if len(runs) == 1:
            out[str(c)] = str(runs[0])
    return out


def accuracy_without(confusion: np.ndarray, classes: Sequence[str], drop: Iterable[str]) -> float:
    """Accuracy over the rows whose true class is not in ``drop`` (confusion: rows = true class).

    ``sum_{i not in drop} C[i, i] / sum_{i not in drop} sum_j C[i, j]``; NaN when no row is left.
    """
    cm = np.asarray(confusion, float)
    keep = np.asarray([str(c) not in set(map(str, drop)) for c in classes])
    total = cm[keep].sum()
    return float(np.trace(cm[np.ix_(keep, keep)]) / total) if total > 0 else float("nan")


def single_run_class_warnings(only_in: Mapping[str, str], group: str, confusion: np.ndarray | None,
                              classes: Sequence[str]) -> list[dict]:
    """One warning per class found in a single run, with the accuracy on the other classes when known."""
    out = []
    for c, run in only_in.items():
        msg = (f"class '{c}' occurs only in run {run!r} of '{group}': under a grouped protocol it is absent from "
               "training whenever that run is held out, so it can never be predicted there")
        if confusion is not None:
            msg += f"; accuracy on the other classes: {accuracy_without(confusion, classes, [c]):.3f}"
        out.append(warning("single_run_class", msg + "."))
    return out


def above_nyquist(bands: Sequence[Sequence[float]], rates: Mapping[str, float],
                  spectral_streams: Sequence[str]) -> list[dict]:
    """Bands whose upper edge exceeds the Nyquist rate ``rate / 2`` of a spectral stream."""
    out = []
    for s in spectral_streams:
        rate = rates.get(s)
        if rate is None or not np.isfinite(rate) or rate <= 0:
            continue
        nyq = rate / 2.0
        bad = [b for b in bands if float(b[1]) > nyq * (1 + 1e-6)]
        if bad:
            shown = ", ".join(f"[{b[0]:g}, {b[1]:g}]" for b in bad)
            out.append(warning("above_nyquist",
                               f"frequency band(s) {shown} Hz reach above the Nyquist rate {nyq:.3g} Hz of stream "
                               f"'{s}' (sampled at {rate:.3g} Hz): those band powers carry no information about it."))
    return out


def low_power(n_paired: int, stages: Iterable[str]) -> list[dict]:
    """Warn when the stages' paired tests rest on fewer than :data:`MIN_PAIRED` results."""
    testing = [s for s in stages if s in TESTING_STAGES]
    if not testing or n_paired >= MIN_PAIRED:
        return []
    return [warning("low_power",
                    f"the paired tests ({', '.join(testing)}) rest on {n_paired} paired results (< {MIN_PAIRED}): "
                    "low power -- 'not significantly worse' is weak evidence of being as good.")]


def no_honest_figure(optimistic: Mapping[str, Any] | None) -> list[dict]:
    """The warning for a study whose only figure is the one its selection was made on."""
    shown = ""
    if optimistic and optimistic.get("value") is not None:
        shown = f" ({optimistic.get('metric', '')} {optimistic['value']:.3f})"
    return [warning("no_honest_figure",
                    f"no honest figure: the only estimate{shown} is the chosen model's mean over the folds that "
                    "also chose it, which the selection flatters (the best of several noisy means is biased "
                    "upwards). Add `nested_estimate: {}` to the study's stages for the estimate on data the "
                    "selection never saw (or hold out a test split).")]


def study_warnings(config: Any, dataset: Any, splits: Any, stages: Iterable[str],
                   confusion: np.ndarray | None = None, nested_grouped: bool = False) -> list[dict]:
    """Every warning for one study: its data, its shared folds and the stages it runs.

    Parameters
    ----------
    confusion
        A pooled confusion matrix of the chosen model under a grouped protocol (rows = true class),
        for the "accuracy on the other classes" beside a single-run class.
    nested_grouped
        The study's nested estimate holds whole runs out (so single-run classes matter even when
        the shared folds are row-level).
    """
    stages = list(stages)
    group = getattr(dataset, "group", None)
    groups = dataset.frame[group].to_numpy() if group and group in dataset.frame else None
    out = row_level_folds(groups, group, splits.protocol, bool(splits.grouped))
    if groups is not None and dataset.task == "classification" and dataset.classes and (
            splits.grouped or nested_grouped):
        only = single_run_classes(dataset.y, groups, dataset.classes)
        out += single_run_class_warnings(only, group, confusion, tuple(dataset.classes))
    data = config.data
    bands = getattr(data, "bands", None)
    rates = (getattr(dataset, "extra", None) or {}).get("stream_rates")
    if bands and rates:
        spectral = getattr(data, "spectral_streams", None) or (data.align.reference,)
        out += above_nyquist(bands, rates, spectral)
    out += low_power(len(splits.folds), stages)
    return out
