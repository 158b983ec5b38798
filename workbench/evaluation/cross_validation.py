"""Fit a model on every shared fold and keep per-fold scores and out-of-fold predictions.

Every stage that scores a model goes through :func:`cross_validate`, so every model sees the
same folds (the precondition of the paired tests) and per-fold seeds are derived from the
study seed, the model and the fold index only — results do not depend on the backend or on
the number of workers.

A regressor evaluated on a classification study is fitted on the continuous target (slip %)
and its predictions are discretised by the study's class edges (paper 000's protocol), so it
enters the same leaderboard and tests as the classifiers.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from workbench.data.splits import Splits
from workbench.engine.executor import SerialExecutor
from workbench.errors import ConfigError
from workbench.evaluation.fit_store import FitStore, StoredFit
from workbench.evaluation.fold_fit import (
    OWN_ESTIMATORS,
    FitJob,
    FitPlan,
    describe_fit,
    fold_seed,
    model_matrix,
    run_fit_job,
)
from workbench.evaluation.fold_scores import FoldScores
from workbench.evaluation.fold_scoring import discretise_codes, score_folds
from workbench.evaluation.models import (
    ModelSpec,
    build_model,
    model_identity,
    model_input,
    model_label,
    training_rows,
)

__all__ = ["CVRequest", "FoldScores", "HoldoutJob", "cost_rank", "cross_validate", "cross_validate_many",
           "discretise_codes", "fit_predict_holdout", "fold_seed", "model_matrix", "run_holdout_job"]


@dataclass(frozen=True)
class CVRequest:
    """One model to cross-validate in a batch (:func:`cross_validate_many`)."""

    spec: ModelSpec | str
    features: tuple[str, ...] | None = None
    folds: tuple[int, ...] | None = None


def _plan(spec, dataset, splits: Splits, seed: int, features, folds, matrices: dict, targets: dict,
          fits: FitStore | None = None) -> FitPlan:
    spec = ModelSpec.coerce(spec)
    label = model_label(spec)
    feats = tuple(features) if features is not None else tuple(dataset.features)
    key = (feats, model_input(spec))
    if key not in matrices:
        # One matrix per feature set (and input kind), shared by every job of a batch: pickle
        # memoises it within a dispatched batch and loky memory-maps it when it is large.
        matrices[key] = model_matrix(spec, dataset, feats)
    X, feats, window = matrices[key]
    labels = tuple(dataset.classes) if dataset.classes else None
    regressor_on_classes = dataset.task == "classification" and spec.task == "regression"
    if regressor_on_classes:
        if dataset.y_continuous is None or dataset.class_edges is None:
            raise ConfigError(
                f"model '{label}' is a regressor; a classification study needs a continuous target "
                "(data.continuous_target) and class edges (data.labels.edges) to compare it with classifiers"
            )
        y_fit = dataset.y_continuous
        fit_y, decode = y_fit, None
        ykind = "continuous"
    else:
        y_fit = dataset.y
        encode = dataset.task == "classification"
        key = "codes" if (encode and spec.task == "classification" and spec.name not in OWN_ESTIMATORS) else "raw"
        if key not in targets:
            targets[key] = dataset.sorted_label_codes if key == "codes" else (y_fit, None)
        fit_y, decode = targets[key]
        ykind = key
    fold_ids = tuple(range(len(splits.folds))) if folds is None else tuple(folds)
    groups = getattr(dataset, "groups", None)
    group = getattr(dataset, "group", None)
    matrix_key = None
    if fits is not None:
        mkey = ("hash", feats, model_input(spec), ykind)
        if mkey not in matrices:
            matrices[mkey] = fits.matrix_key(X, fit_y, decode)
        matrix_key = matrices[mkey]
    jobs = []
    for i in fold_ids:
        fold = splits.folds[i]
        identity = model_identity(spec)
        fseed = fold_seed(seed, identity, i)
        fit_key = (fits.key(identity, matrix_key, fold.train, fold.test, fseed, labels, window)
                   if fits is not None else None)
        jobs.append(FitJob(spec, X, fit_y, fold.train, fold.test, fseed, len(labels or ()), decode, labels, window,
                         describe_fit(label, fold, groups, group), str(fits.root) if fits is not None else None, fit_key))
    return FitPlan(spec, label, feats, labels, regressor_on_classes, y_fit, fold_ids, jobs)


def _run_stored(jobs: list[FitJob], executor, fits: FitStore | None, on_done) -> list:
    """Outputs of ``jobs``: read from the fit store where a fit already ran, else fitted (and stored)."""
    outputs: list = [None] * len(jobs)
    todo = []
    for k, job in enumerate(jobs):
        hit = fits.get(job.fit_key) if fits is not None and job.fit_key is not None else None
        if hit is None:
            todo.append(k)
        else:
            outputs[k] = (hit.predictions, hit.fit_seconds, hit.predict_seconds)
            if on_done:
                on_done()
    done = executor.map(run_fit_job, [jobs[k] for k in todo], on_done=on_done) if todo else []
    for k, out in zip(todo, done, strict=True):
        outputs[k] = out
        if fits is not None and jobs[k].fit_key is not None:  # a remote (Dask) worker's store is not this one
            fits.put(jobs[k].fit_key, StoredFit(*out), {"model": jobs[k].where})
    return outputs


def cross_validate_many(
    requests: list[CVRequest],
    dataset,
    splits: Splits,
    *,
    executor=None,
    seed: int = 0,
    on_done=None,
    fits: FitStore | None = None,
) -> list[FoldScores]:
    """:func:`cross_validate` for several models at once: every fold fit of every model in one map.

    One ``executor.map`` over all (model, fold) jobs instead of one per model keeps every worker
    busy until the last fit (no idle cores at the tail of each model, no per-map dispatch
    warm-up); results are exactly those of separate :func:`cross_validate` calls (same jobs, same
    seeds), in the order of ``requests``. Jobs are submitted costliest model first (by zoo name)
    so the long fits do not end up alone at the tail.
    """
    matrices: dict = {}
    targets: dict = {}
    plans = [_plan(r.spec, dataset, splits, seed, r.features, r.folds, matrices, targets, fits) for r in requests]
    flat = [(p, j) for p, plan in enumerate(plans) for j in range(len(plan.jobs))]
    order = sorted(range(len(flat)), key=lambda k: -_COST_RANK.get(plans[flat[k][0]].spec.name, 1))
    executor = executor or SerialExecutor()
    outputs = _run_stored([plans[flat[k][0]].jobs[flat[k][1]] for k in order], executor, fits, on_done)
    per_plan: list[list] = [[None] * len(plan.jobs) for plan in plans]
    for k, out in zip(order, outputs, strict=True):
        p, j = flat[k]
        per_plan[p][j] = out
    return [score_folds(plan, outs, dataset, splits) for plan, outs in zip(plans, per_plan, strict=True)]


#: Rough relative cost of one fit by zoo name (only the submission order depends on it).
_COST_RANK: dict[str, int] = {
    "gpr": 9, "svm": 8, "svm_rbf": 8, "svr": 8, "krr": 8, "mlp": 7, "weka_mlp": 8, "mlp_regressor": 7, "bp": 7, "ga_bp": 9,
    "random_forest": 6, "random_forest_regressor": 6, "gradient_boosting": 6, "knn": 4, "knn_regressor": 4,
    "logistic": 3, "j48": 2, "decision_tree": 2, "tree_regressor": 2, "one_r": 2,
    "minirocket": 9, "multirocket": 9, "minirocket_features": 9, "minirocket_regressor": 9,
}


def cost_rank(name: str) -> int:
    """Rough relative cost of one fit of zoo model ``name`` (for ordering work costliest first)."""
    return _COST_RANK.get(name, 1)


def cross_validate(
    spec: ModelSpec | str,
    dataset,
    splits: Splits,
    *,
    executor=None,
    seed: int = 0,
    features: tuple[str, ...] | None = None,
    folds: tuple[int, ...] | None = None,
    on_done=None,
    fits: FitStore | None = None,
) -> FoldScores:
    """Fit ``spec`` on each shared fold of ``splits`` and score it on the fold's test rows.

    Parameters
    ----------
    spec
        Zoo model (name or :class:`ModelSpec`).
    dataset
        The study's :class:`~workbench.data.dataset.Dataset`.
    features
        Feature subset (default: all of the dataset's features).
    folds
        Indices of the folds to use (default: all).
    fits
        The study's :class:`~workbench.evaluation.fit_store.FitStore`: a fit that already ran
        (same model, parameters, rows, data and seed) is read from it instead of refitted, and
        every finished fit is written to it as it finishes. None: nothing stored.

    Returns
    -------
    FoldScores
        Classification studies: accuracy, kappa, weighted kappa, balanced accuracy, macro F1
        per fold (plus MAE/RMSE when the model is a regressor on the continuous target).
        Regression studies: MAE, RMSE, R^2.

    See Also
    --------
    cross_validate_many : several models in one executor map.
    """
    plan = _plan(spec, dataset, splits, seed, features, folds, {}, {}, fits)
    executor = executor or SerialExecutor()
    outputs = _run_stored(plan.jobs, executor, fits, on_done)
    return score_folds(plan, outputs, dataset, splits)


def fit_predict_holdout(spec: ModelSpec | str, dataset, train: np.ndarray, test: np.ndarray, *, seed: int = 0,
                        features: tuple[str, ...] | None = None):
    """Fit once on ``train`` rows and predict ``test`` rows; returns (fitted estimator, predictions, seconds)."""
    spec = ModelSpec.coerce(spec)
    feats = tuple(features) if features is not None else tuple(dataset.features)
    X, _, window = model_matrix(spec, dataset, feats)
    regressor_on_classes = dataset.task == "classification" and spec.task == "regression"
    y_fit = dataset.y_continuous if regressor_on_classes else dataset.y
    est = build_model(spec, n_features=X.shape[1], n_classes=len(dataset.classes or ()), seed=seed,
                      classes=tuple(dataset.classes) if dataset.classes else None, window=window)
    rows = training_rows(spec, np.asarray(train), seed)
    t0 = time.perf_counter()
    est.fit(X[rows], y_fit[rows])
    t1 = time.perf_counter()
    pred = est.predict(X[test])
    t2 = time.perf_counter()
    if regressor_on_classes:
        value = pred
        pred = np.asarray(dataset.classes, object)[discretise_codes(pred, dataset.class_edges)]
        return est, pred, value, (t1 - t0, t2 - t1)
    return est, np.asarray(pred), None, (t1 - t0, t2 - t1)


@dataclass(frozen=True)
class HoldoutJob:
    """One :func:`fit_predict_holdout` call as a picklable work item (for ``executor.map``)."""

    spec: ModelSpec
    dataset: object
    train: np.ndarray
    test: np.ndarray
    seed: int
    features: tuple[str, ...]


def run_holdout_job(job: HoldoutJob):
    """:func:`fit_predict_holdout` of ``job`` (runs in a worker): (estimator, predictions, values, seconds)."""
    return fit_predict_holdout(job.spec, job.dataset, job.train, job.test, seed=job.seed, features=job.features)
