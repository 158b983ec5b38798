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
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from workbench.data.splits import Splits
from workbench.engine.seeds import Seeds
from workbench.estimators.discretised import class_codes
from workbench.evaluation.models import (
    ModelSpec,
    build_model,
    model_identity,
    model_input,
    model_label,
    training_rows,
)


@dataclass(frozen=True)
class FoldScores:
    """Per-fold results of one model on the shared folds.

    ``oof[r, i]`` is the class code (index into ``labels``) predicted for row ``i`` in repeat
    ``r`` when row ``i`` was in a test fold of that repeat, else -1. ``oof_value`` holds the
    continuous prediction of regressors (NaN elsewhere).
    """

    label: str
    spec: ModelSpec
    metrics: dict[str, np.ndarray]
    fit_seconds: np.ndarray
    predict_seconds: np.ndarray
    oof: np.ndarray | None
    oof_value: np.ndarray | None
    labels: tuple[str, ...] | None
    features: tuple[str, ...]
    n_train: np.ndarray = field(repr=False, default=None)
    n_test: np.ndarray = field(repr=False, default=None)
    fold_ids: tuple[int, ...] = ()
    """Indices into ``splits.folds`` of the folds scored, in the order of the per-fold arrays."""

    def mean(self, metric: str) -> float:
        return float(np.mean(self.metrics[metric]))

    def std(self, metric: str) -> float:
        return float(np.std(self.metrics[metric], ddof=1)) if len(self.metrics[metric]) > 1 else 0.0

    def summary(self, metrics: tuple[str, ...] | None = None) -> dict[str, Any]:
        names = metrics or tuple(self.metrics)
        out: dict[str, Any] = {"model": self.label}
        for m in names:
            out[f"{m}_mean"] = self.mean(m)
            out[f"{m}_std"] = self.std(m)
        out["fit_seconds"] = float(np.mean(self.fit_seconds))
        out["predict_seconds"] = float(np.mean(self.predict_seconds))
        return out


@dataclass(frozen=True)
class _Job:
    spec: ModelSpec
    X: np.ndarray
    y_fit: np.ndarray
    train: np.ndarray
    test: np.ndarray
    seed: int
    n_classes: int
    decode: np.ndarray | None = None
    """Sorted class labels when ``y_fit`` holds their integer codes (see :func:`_fit_target`)."""
    classes: tuple[str, ...] | None = None
    """Declared class order (ZeroR/OneR tie-breaks, see :func:`build_model`)."""
    window: tuple[int, int] | None = None
    """``(n_channels, length)`` of the raw window ending every row of ``X`` (raw-window models)."""


def fold_seed(study_seed: int, identity: str, fold_index: int) -> int:
    """Seed of one fit: a function of the study seed, the model's identity and the fold only.

    ``identity`` is the model's spec hash (:func:`~workbench.evaluation.models.model_identity`),
    never its display label; the derivation is the seed service's (:meth:`Seeds.model`).
    """
    return Seeds(study_seed).model(identity, fold_index)


def _run_job(job: _Job) -> tuple[np.ndarray, float, float]:
    est = build_model(job.spec, n_features=job.X.shape[1], n_classes=job.n_classes, seed=job.seed,
                      classes=job.classes, window=job.window)
    rows = training_rows(job.spec, job.train, job.seed)
    t0 = time.perf_counter()
    est.fit(job.X[rows], job.y_fit[rows])
    t1 = time.perf_counter()
    pred = np.asarray(est.predict(job.X[job.test]))
    t2 = time.perf_counter()
    if job.decode is not None:
        pred = job.decode[pred]
    return pred, t1 - t0, t2 - t1


#: The workbench's own classifiers: their tie-breaks may depend on the label values, so they are
#: fitted on the labels themselves rather than on integer codes.
OWN_ESTIMATORS: tuple[str, ...] = ("zero_r", "one_r")


def _fit_target(spec: ModelSpec, y_fit: np.ndarray, encode: bool) -> tuple[np.ndarray, np.ndarray | None]:
    """``(y, decode)``: scikit-learn classifiers get integer codes of the sorted labels.

    scikit-learn classifiers encode labels with ``np.unique`` (sorted) on every fit; on string
    labels that is a large part of a small tree's fit, and an object array cannot be memory-mapped
    by joblib (it is pickled into every work item). Codes of the sorted labels are encoded to the
    same class indices, so the fitted model, its random draws and its predictions are identical;
    predictions are decoded back to labels in the worker.
    """
    if not encode or spec.task != "classification" or spec.name in OWN_ESTIMATORS:
        return y_fit, None
    decode, codes = np.unique(y_fit, return_inverse=True)
    return codes.astype(np.int16 if len(decode) < 2**15 else np.int64), decode


def _codes(values: np.ndarray, labels: tuple[str, ...]) -> np.ndarray:
    lookup = {lab: i for i, lab in enumerate(labels)}
    return np.fromiter((lookup.get(v, -1) for v in values.tolist()), dtype=np.int16, count=len(values))


#: Class code of each continuous value (the workbench's one edge convention).
discretise_codes = class_codes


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
        from workbench.errors import ConfigError

        raise ConfigError(f"model '{model_label(spec)}' reads raw windows, and this study's data ({dataset.source}) "
                          "has none: raw windows come with the raw_runs and simulated_single_wheel sources")
    window = (tensor.n_channels, tensor.length)
    if kind == "window":
        return tensor.flat(), (), window
    tab = dataset.frame.loc[:, list(features)].to_numpy(dtype=np.float32)
    return np.hstack([tab, tensor.flat()]), tuple(features), window


@dataclass(frozen=True)
class CVRequest:
    """One model to cross-validate in a batch (:func:`cross_validate_many`)."""

    spec: ModelSpec | str
    features: tuple[str, ...] | None = None
    folds: tuple[int, ...] | None = None


@dataclass
class _Plan:
    spec: ModelSpec
    label: str
    feats: tuple[str, ...]
    labels: tuple[str, ...] | None
    regressor_on_classes: bool
    y_fit: np.ndarray
    fold_ids: tuple[int, ...]
    jobs: list[_Job]


def _plan(spec, dataset, splits: Splits, seed: int, features, folds, matrices: dict, targets: dict) -> _Plan:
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
            from workbench.errors import ConfigError

            raise ConfigError(
                f"model '{label}' is a regressor; a classification study needs a continuous target "
                "(data.continuous_target) and class edges (data.labels.edges) to compare it with classifiers"
            )
        y_fit = dataset.y_continuous
        fit_y, decode = y_fit, None
    else:
        y_fit = dataset.y
        encode = dataset.task == "classification"
        key = "codes" if (encode and spec.task == "classification" and spec.name not in OWN_ESTIMATORS) else "raw"
        if key not in targets:
            targets[key] = _fit_target(spec, y_fit, encode)
        fit_y, decode = targets[key]
    fold_ids = tuple(range(len(splits.folds))) if folds is None else tuple(folds)
    jobs = [
        _Job(spec, X, fit_y, splits.folds[i].train, splits.folds[i].test, fold_seed(seed, model_identity(spec), i),
             len(labels or ()), decode, labels, window)
        for i in fold_ids
    ]
    return _Plan(spec, label, feats, labels, regressor_on_classes, y_fit, fold_ids, jobs)


def _assemble(plan: _Plan, outputs: list, dataset, splits: Splits) -> FoldScores:
    from workbench.stats.metrics import UNDEFINED_KAPPA, classification_scores, regression_scores

    labels, fold_ids, y_fit = plan.labels, plan.fold_ids, plan.y_fit
    y_true = dataset.y
    n_rep = max(f.repeat for f in splits.folds) + 1
    metrics: dict[str, list[float]] = {}
    oof = np.full((n_rep, splits.n_rows), -1, np.int16) if labels else None
    oof_value = (np.full((n_rep, splits.n_rows), np.nan, np.float32)
                 if (plan.regressor_on_classes or not labels) else None)
    for i, (pred, _, _) in zip(fold_ids, outputs, strict=True):
        fold = splits.folds[i]
        if labels:
            if plan.regressor_on_classes:
                codes = discretise_codes(pred, dataset.class_edges)
                oof_value[fold.repeat, fold.test] = pred
                scores = classification_scores(y_true[fold.test], np.asarray(labels, object)[codes], labels,
                                               kappa_undefined=UNDEFINED_KAPPA)
                scores.update(regression_scores(y_fit[fold.test], pred))
            else:
                codes = _codes(pred, labels)
                scores = classification_scores(y_true[fold.test], pred, labels, kappa_undefined=UNDEFINED_KAPPA)
            oof[fold.repeat, fold.test] = codes
        else:
            oof_value[fold.repeat, fold.test] = pred
            scores = regression_scores(y_true[fold.test], pred)
        for k, v in scores.items():
            metrics.setdefault(k, []).append(float(v))
    return FoldScores(
        label=plan.label,
        spec=plan.spec,
        metrics={k: np.asarray(v) for k, v in metrics.items()},
        fit_seconds=np.asarray([o[1] for o in outputs]),
        predict_seconds=np.asarray([o[2] for o in outputs]),
        oof=oof,
        oof_value=oof_value,
        labels=labels,
        features=plan.feats,
        n_train=np.asarray([len(splits.folds[i].train) for i in fold_ids]),
        n_test=np.asarray([len(splits.folds[i].test) for i in fold_ids]),
        fold_ids=fold_ids,
    )


def cross_validate_many(
    requests: list[CVRequest],
    dataset,
    splits: Splits,
    *,
    executor=None,
    seed: int = 0,
    on_done=None,
) -> list[FoldScores]:
    """:func:`cross_validate` for several models at once: every fold fit of every model in one map.

    One ``executor.map`` over all (model, fold) jobs instead of one per model keeps every worker
    busy until the last fit (no idle cores at the tail of each model, no per-map dispatch
    warm-up); results are exactly those of separate :func:`cross_validate` calls (same jobs, same
    seeds), in the order of ``requests``. Jobs are submitted costliest model first (by zoo name)
    so the long fits do not end up alone at the tail.
    """
    from workbench.engine.executor import SerialExecutor

    matrices: dict = {}
    targets: dict = {}
    plans = [_plan(r.spec, dataset, splits, seed, r.features, r.folds, matrices, targets) for r in requests]
    flat = [(p, j) for p, plan in enumerate(plans) for j in range(len(plan.jobs))]
    order = sorted(range(len(flat)), key=lambda k: -_COST_RANK.get(plans[flat[k][0]].spec.name, 1))
    executor = executor or SerialExecutor()
    outputs = executor.map(_run_job, [plans[flat[k][0]].jobs[flat[k][1]] for k in order], on_done=on_done)
    per_plan: list[list] = [[None] * len(plan.jobs) for plan in plans]
    for k, out in zip(order, outputs, strict=True):
        p, j = flat[k]
        per_plan[p][j] = out
    return [_assemble(plan, outs, dataset, splits) for plan, outs in zip(plans, per_plan, strict=True)]


#: Rough relative cost of one fit by zoo name (only the submission order depends on it).
_COST_RANK: dict[str, int] = {
    "gpr": 9, "svm": 8, "svm_rbf": 8, "svr": 8, "krr": 8, "mlp": 7, "mlp_regressor": 7, "bp": 7, "ga_bp": 7,
    "random_forest": 6, "random_forest_regressor": 6, "gradient_boosting": 6, "knn": 4, "knn_regressor": 4,
    "logistic": 3, "j48": 2, "decision_tree": 2, "tree_regressor": 2, "one_r": 2,
    "minirocket": 9, "multirocket": 9, "minirocket_features": 9, "minirocket_regressor": 9,
}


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
    from workbench.engine.executor import SerialExecutor

    plan = _plan(spec, dataset, splits, seed, features, folds, {}, {})
    executor = executor or SerialExecutor()
    outputs = executor.map(_run_job, plan.jobs, on_done=on_done)
    return _assemble(plan, outputs, dataset, splits)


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


def _missing_folds(scores: FoldScores, splits: Splits) -> tuple[int, ...]:
    """Shared folds ``scores`` lacks (empty when complete); errors when it was scored on other folds."""
    all_ids = tuple(range(len(splits.folds)))
    if tuple(scores.fold_ids) == all_ids or not scores.fold_ids:
        return ()
    ids = np.asarray(scores.fold_ids)
    sizes = np.asarray([len(splits.folds[i].test) for i in ids if i < len(splits.folds)])
    if ids.max() >= len(splits.folds) or (scores.n_test is not None and not np.array_equal(sizes, scores.n_test)) or (
        scores.oof is not None and scores.oof.shape[1] != splits.n_rows
    ):
        from workbench.errors import UserError

        raise UserError(
            f"model '{scores.label}' was scored on folds that are not these shared folds; paired tests need every "
            "model on the same folds"
        )
    have = set(scores.fold_ids)
    return tuple(i for i in all_ids if i not in have)


def _merge_folds(scores: FoldScores, extra: FoldScores, missing: tuple[int, ...]) -> FoldScores:
    order = np.argsort(np.asarray(scores.fold_ids + missing))

    def merge(a: np.ndarray, b: np.ndarray) -> np.ndarray:
        return np.concatenate([np.asarray(a), np.asarray(b)])[order]

    def merge_oof(a, b):
        if a is None:
            return None
        out = a.copy()
        fill = b >= 0 if b.dtype.kind == "i" else ~np.isnan(b)
        out[fill] = b[fill]
        return out

    return FoldScores(
        label=scores.label,
        spec=scores.spec,
        metrics={k: merge(v, extra.metrics[k]) for k, v in scores.metrics.items()},
        fit_seconds=merge(scores.fit_seconds, extra.fit_seconds),
        predict_seconds=merge(scores.predict_seconds, extra.predict_seconds),
        oof=merge_oof(scores.oof, extra.oof),
        oof_value=merge_oof(scores.oof_value, extra.oof_value),
        labels=scores.labels,
        features=scores.features,
        n_train=merge(scores.n_train, extra.n_train),
        n_test=merge(scores.n_test, extra.n_test),
        fold_ids=tuple(sorted(scores.fold_ids + missing)),
    )


def complete_folds_many(many: list[FoldScores], dataset, splits: Splits, *, executor=None, seed: int = 0,
                        on_done=None) -> list[FoldScores]:
    """:func:`complete_folds` for several models, with every missing fold fit in one executor map."""
    missing = [_missing_folds(fs, splits) for fs in many]
    todo = [k for k, m in enumerate(missing) if m]
    extras = cross_validate_many(
        [CVRequest(many[k].spec, many[k].features, missing[k]) for k in todo], dataset, splits,
        executor=executor, seed=seed, on_done=on_done,
    )
    out = list(many)
    for k, extra in zip(todo, extras, strict=True):
        out[k] = _merge_folds(many[k], extra, missing[k])
    return out


def complete_folds(scores: FoldScores, dataset, splits: Splits, *, executor=None, seed: int = 0,
                   on_done=None) -> FoldScores:
    """``scores`` extended to every shared fold: the folds it lacks are fitted, the rest reused.

    A stage may score models on part of the shared folds (e.g. baselines on the first
    repetition, like Weka's Explorer) and a later stage on all of them (the 10 x 10 of Weka's
    Experimenter) without refitting: per-fold seeds depend on the fold index only, so the merged
    result equals a run over all folds at once.
    """
    return complete_folds_many([scores], dataset, splits, executor=executor, seed=seed, on_done=on_done)[0]
