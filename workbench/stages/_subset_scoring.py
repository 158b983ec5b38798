"""How the wrapper stage (:mod:`workbench.stages.wrapper_selection`) scores feature subsets on the shared folds.

The fold fits of all subsets of one search step go to ``ctx.executor`` in one batched ``map``:
each work item (:class:`SubsetBatch`) is a chunk of folds x a chunk of subsets and carries the
feature matrix once, instead of one pickled matrix per (subset, fold). The fits use the same
estimator (:func:`~workbench.evaluation.build_model`) and the same per-fold seeds
(:func:`~workbench.evaluation.cross_validation.fold_seed`) as
:func:`~workbench.evaluation.cross_validate`, and the predictions are then scored *by*
``cross_validate`` itself (through an executor that replays them), so each subset's
:class:`~workbench.evaluation.FoldScores` is exactly what a direct ``cross_validate`` call gives.
A plain Gaussian NB is scored in closed form (:class:`~workbench.selection.naive_bayes_subsets.GaussianNBSubsets`).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from workbench.errors import ConfigError
from workbench.evaluation import FoldScores, ModelSpec, build_model, cross_validate, model_label
from workbench.evaluation.cross_validation import fold_seed
from workbench.evaluation.models import model_identity, model_input
from workbench.selection.naive_bayes_subsets import GaussianNBSubsets


@dataclass(frozen=True)
class SubsetBatch:
    """A chunk of folds x a chunk of subsets; ``X`` holds every candidate column once."""

    spec: ModelSpec
    X: np.ndarray
    y_fit: np.ndarray
    n_classes: int
    subsets: tuple[tuple[int, ...], ...]
    folds: tuple[tuple[np.ndarray, np.ndarray, int], ...]
    """(train rows, test rows, seed) per fold."""
    decode: np.ndarray | None = None
    """Sorted class labels when ``y_fit`` holds their integer codes (see :class:`SubsetEvaluator`)."""
    classes: tuple[str, ...] | None = None
    """Declared class order (ZeroR/OneR tie-breaks)."""


def fit_batch(batch: SubsetBatch) -> list[list[tuple[np.ndarray, float, float]]]:
    """Fit and predict every (subset, fold) of ``batch``; ``out[s][f] = (pred, fit_s, predict_s)``.

    Mirrors :func:`workbench.evaluation.cross_validation._run_job` (same estimator factory, seeds
    and row order), so the predictions are those ``cross_validate`` would make.
    """
    out = []
    for cols in batch.subsets:
        Xs = np.ascontiguousarray(batch.X[:, list(cols)])
        per_fold = []
        for train, test, seed in batch.folds:
            est = build_model(batch.spec, n_features=len(cols), n_classes=batch.n_classes, seed=seed,
                              classes=batch.classes)
            t0 = time.perf_counter()
            est.fit(Xs[train], batch.y_fit[train])
            t1 = time.perf_counter()
            pred = np.asarray(est.predict(Xs[test]))
            t2 = time.perf_counter()
            per_fold.append((batch.decode[pred] if batch.decode is not None else pred, t1 - t0, t2 - t1))
        out.append(per_fold)
    return out


class _Replay:
    """An executor that returns precomputed fold outputs: lets ``cross_validate`` do the scoring."""

    n_workers = 1

    def __init__(self, outputs: list, seeds: list[int]):
        self.outputs = outputs
        self.seeds = seeds

    def map(self, fn, items, on_done=None):
        items = list(items)
        got = [getattr(it, "seed", s) for it, s in zip(items, self.seeds, strict=True)]
        if got != self.seeds:  # pragma: no cover - guards against a change in cross_validate's seeding
            raise RuntimeError("wrapper_selection: fold seeds differ from cross_validate's; cannot replay")
        return list(self.outputs)


def _closed_form_nb(spec: ModelSpec) -> bool:
    """Whether ``spec`` is a plain Gaussian NB (on every training row) that :class:`GaussianNBSubsets` reproduces."""
    return (spec.name == "naive_bayes" and spec.max_train_rows is None and set(spec.params) <= {"var_smoothing"}
            and model_input(spec) == "features")


#: The workbench's own classifiers: their tie-breaks may depend on the label values, so they get
#: the labels themselves rather than integer codes.
_OWN_ESTIMATORS = ("zero_r", "one_r", "c45", "weka_mlp")


class SubsetEvaluator:
    """Scores subsets on the shared folds, batching all new subsets of a call into one executor map."""

    def __init__(self, ctx, spec: ModelSpec, candidates: tuple[str, ...]):
        ds = ctx.dataset
        self.ctx, self.spec, self.candidates = ctx, spec, candidates
        self.label = model_label(spec)
        self.X = ds.frame.loc[:, list(candidates)].to_numpy(dtype=np.float64)
        regressor_on_classes = ds.task == "classification" and spec.task == "regression"
        if regressor_on_classes and (ds.y_continuous is None or ds.class_edges is None):
            raise ConfigError(
                f"wrapper_selection.model: '{self.label}' is a regressor; a classification study needs a "
                "continuous target (data.continuous_target) and class edges (data.labels.edges) to score it"
            )
        self.y_fit = ds.y_continuous if regressor_on_classes else ds.y
        self.decode = None
        if spec.task == "classification" and spec.name not in _OWN_ESTIMATORS:
            # scikit-learn classifiers encode labels with np.unique (sorted) on every fit, which on
            # string labels is ~30% of a tree fit here. Codes of the sorted labels are encoded to the
            # same class indices, so the fitted model and its predictions are identical (checked
            # against direct cross_validate calls in the tests).
            self.decode, self.y_fit = np.unique(self.y_fit, return_inverse=True)
        self.n_classes = len(ds.classes or ())
        self.classes = tuple(ds.classes) if ds.classes else None
        self.seeds = [fold_seed(ctx.seed, model_identity(spec), i) for i in range(len(ctx.splits.folds))]
        self.cache: dict[tuple[str, ...], FoldScores] = {}
        self.n_fits = 0
        self.nb = None
        if _closed_form_nb(spec):
            # Gaussian NB's subset scores follow from per-fold, per-column class statistics: no
            # fit per subset (workbench.selection.naive_bayes_subsets; same predictions).
            self.nb = GaussianNBSubsets(self.X, self.y_fit, [(f.train, f.test) for f in ctx.splits.folds],
                                        var_smoothing=spec.params.get("var_smoothing", 1e-9))

    def _closed_form(self, todo: list[tuple[str, ...]]) -> list[list]:
        col = {f: j for j, f in enumerate(self.candidates)}
        outputs = []
        for subset in todo:
            cols = [col[f] for f in subset]
            per_fold = []
            for i in range(len(self.ctx.splits.folds)):
                t0 = time.perf_counter()
                pred = self.nb.predict(i, cols)
                per_fold.append((self.decode[pred] if self.decode is not None else pred, 0.0,
                                 time.perf_counter() - t0))
            outputs.append(per_fold)
        return outputs

    def evaluate(self, subsets: list[tuple[str, ...]]) -> None:
        todo = list(dict.fromkeys(s for s in subsets if s not in self.cache))
        if not todo:
            return
        ctx, folds = self.ctx, self.ctx.splits.folds
        if self.nb is not None:
            self._score(todo, self._closed_form(todo))
            return
        col = {f: j for j, f in enumerate(self.candidates)}
        n_target = 4 * max(1, int(getattr(ctx.executor, "n_workers", 1)))
        n_fold_chunks = min(len(folds), n_target)
        n_subset_chunks = min(len(todo), math.ceil(n_target / n_fold_chunks))
        fold_chunks = [c for c in np.array_split(np.arange(len(folds)), n_fold_chunks) if len(c)]
        subset_chunks = [c for c in np.array_split(np.arange(len(todo)), n_subset_chunks) if len(c)]
        batches, where = [], []
        for sc in subset_chunks:
            for fc in fold_chunks:
                batches.append(SubsetBatch(
                    self.spec, self.X, self.y_fit, self.n_classes,
                    tuple(tuple(col[f] for f in todo[s]) for s in sc),
                    tuple((folds[i].train, folds[i].test, self.seeds[i]) for i in fc),
                    self.decode, self.classes,
                ))
                where.append((sc, fc))
        # The bar counts batches (several subset x fold fits each): say so, so the count matches its label.
        with ctx.progress.task(f"wrapper: {len(todo)} subsets x {len(folds)} folds, in {len(batches)} batches",
                               total=len(batches)) as advance:
            results = ctx.executor.map(fit_batch, batches, on_done=advance)
        outputs: list[list] = [[None] * len(folds) for _ in todo]
        for (sc, fc), res in zip(where, results, strict=True):
            for s, per_fold in zip(sc, res, strict=True):
                for i, o in zip(fc, per_fold, strict=True):
                    outputs[s][i] = o
        self._score(todo, outputs)

    def _score(self, todo: list[tuple[str, ...]], outputs: list[list]) -> None:
        ctx, folds = self.ctx, self.ctx.splits.folds
        for s, subset in enumerate(todo):
            self.cache[subset] = cross_validate(
                self.spec, ctx.dataset, ctx.splits, executor=_Replay(outputs[s], self.seeds),
                seed=ctx.seed, features=subset,
            )
        self.n_fits += len(todo) * len(folds)
