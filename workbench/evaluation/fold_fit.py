"""One fold fit: the work item of the cross-validation loop, its seed, its matrix and its worker.

A :class:`FitJob` is everything a worker needs to fit one model on one fold's training rows and
predict its test rows (:func:`run_fit_job`); it is planned by
:mod:`workbench.evaluation.cross_validation` and scored by :mod:`workbench.evaluation.fold_scoring`.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
import pandas as pd

from workbench.engine.seeds import Seeds
from workbench.errors import ConfigError, UserError
from workbench.evaluation.fit_store import FitStore, StoredFit
from workbench.evaluation.models import ModelSpec, build_model, model_input, model_label, training_rows


@dataclass(frozen=True)
class FitJob:
    spec: ModelSpec
    X: np.ndarray
    y_fit: np.ndarray
    train: np.ndarray
    test: np.ndarray
    seed: int
    n_classes: int
    decode: np.ndarray | None = None
    """Sorted class labels when ``y_fit`` holds their integer codes (see :attr:`~workbench.data.dataset.Dataset.sorted_label_codes`)."""
    classes: tuple[str, ...] | None = None
    """Declared class order (ZeroR/OneR tie-breaks, see :func:`build_model`)."""
    window: tuple[int, int] | None = None
    """``(n_channels, length)`` of the raw window ending every row of ``X`` (raw-window models)."""
    where: str = ""
    """The fit in words (model, repeat, fold, test runs), for an error raised by the fit."""
    store_root: str | None = None
    """Fit store folder the worker writes the finished fit to (None: not stored)."""
    fit_key: str | None = None


def fold_seed(study_seed: int, identity: str, fold_index: int) -> int:
    """Seed of one fit: a function of the study seed, the model's identity and the fold only.

    ``identity`` is the model's spec hash (:func:`~workbench.evaluation.models.model_identity`),
    never its display label; the derivation is the seed service's (:meth:`Seeds.model`).
    """
    return Seeds(study_seed).model(identity, fold_index)


def run_fit_job(job: FitJob) -> tuple[np.ndarray, float, float]:
    try:
        est = build_model(job.spec, n_features=job.X.shape[1], n_classes=job.n_classes, seed=job.seed,
                          classes=job.classes, window=job.window)
        rows = training_rows(job.spec, job.train, job.seed)
        t0 = time.perf_counter()
        est.fit(job.X[rows], job.y_fit[rows])
        t1 = time.perf_counter()
        pred = np.asarray(est.predict(job.X[job.test]))
        t2 = time.perf_counter()
    except (UserError, MemoryError):
        raise
    except Exception as exc:
        # Every fit finished before this one is already in the fit store: the re-run refits none.
        raise UserError(f"{job.where}: the fit failed ({type(exc).__name__}: {exc}). Fits finished before "
                        "this one are kept in the cache; re-running after a fix refits none of them.") from exc
    if job.decode is not None:
        pred = job.decode[pred]
    if job.store_root is not None and job.fit_key is not None:
        try:
            FitStore(job.store_root).put(job.fit_key, StoredFit(pred, t1 - t0, t2 - t1), {"model": job.where})
        except OSError:  # a remote (Dask) worker without the study's folder: the caller stores it
            pass
    return pred, t1 - t0, t2 - t1


#: The workbench's own classifiers: their tie-breaks may depend on the label values, so they are
#: fitted on the labels themselves rather than on integer codes.
OWN_ESTIMATORS: tuple[str, ...] = ("zero_r", "one_r", "c45", "weka_mlp")


def model_matrix(spec: ModelSpec, dataset, features: tuple[str, ...]
                 ) -> tuple[np.ndarray, tuple[str, ...], tuple[int, int] | None]:
    """``(X, feature columns used, window layout)`` of ``spec`` on ``dataset``.

    Feature models read the ``features`` columns (float64). Raw-window models
    (:func:`~workbench.evaluation.models.model_input`) read the dataset's window tensor flattened
    channel-major (float32; :mod:`workbench.data.window_tensor`), after the ``features`` columns
    for ``"features+window"`` models -- the columns used are then those features, none for a
    pure window model.
    """
    kind = model_input(spec)
    if kind == "features":
        return dataset.frame.loc[:, list(features)].to_numpy(dtype=np.float64), tuple(features), None
    tensor = getattr(dataset, "windows", None)
    if tensor is None:
        raise ConfigError(f"model '{model_label(spec)}' reads raw windows, and this study's data ({dataset.source}) "
                          "has none: raw windows come with the raw_runs and simulated_single_wheel sources")
    window = (tensor.n_channels, tensor.length)
    if kind == "window":
        return tensor.flat(), (), window
    tab = dataset.frame.loc[:, list(features)].to_numpy(dtype=np.float32)
    return np.hstack([tab, tensor.flat()]), tuple(features), window


@dataclass
class FitPlan:
    """One model's fold fits: its jobs and what scoring them needs (:func:`~workbench.evaluation.fold_scoring.score_folds`)."""

    spec: ModelSpec
    label: str
    feats: tuple[str, ...]
    labels: tuple[str, ...] | None
    regressor_on_classes: bool
    y_fit: np.ndarray
    fold_ids: tuple[int, ...]
    jobs: list[FitJob]


def describe_fit(label: str, fold, groups: np.ndarray | None, group: str | None) -> str:
    """``model 'X', repeat r, fold k (test runs a, b)``: the fit named for an error message."""
    text = f"model '{label}', repeat {fold.repeat + 1}, fold {fold.fold + 1}"
    if groups is not None:
        # pandas' hash-based unique, then sort the few names: np.unique sorts every test row's
        # (string) group, which was most of the cost of the wrapper's hundreds of small CV calls.
        names = sorted(str(g) for g in pd.unique(np.asarray(groups[fold.test]).ravel()))
        shown = ", ".join(names[:6]) + (f" and {len(names) - 6} more" if len(names) > 6 else "")
        text += f" (test {group or 'group'}{'s' if len(names) > 1 else ''} {shown})"
    return text
