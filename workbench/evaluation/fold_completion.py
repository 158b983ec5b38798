"""Extending a model's per-fold scores to every shared fold, fitting only the folds it lacks.

A stage may score models on part of the shared folds (e.g. baselines on the first repetition,
like Weka's Explorer) and a later stage on all of them (the 10 x 10 of Weka's Experimenter):
per-fold seeds depend on the fold index only, so the merged result equals a run over all folds
at once (:func:`complete_folds`).
"""

from __future__ import annotations

import numpy as np

from workbench.data.splits import Splits
from workbench.errors import UserError
from workbench.evaluation.cross_validation import CVRequest, FoldScores, cross_validate_many
from workbench.evaluation.fit_store import FitStore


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
                        on_done=None, fits: FitStore | None = None) -> list[FoldScores]:
    """:func:`complete_folds` for several models, with every missing fold fit in one executor map."""
    missing = [_missing_folds(fs, splits) for fs in many]
    todo = [k for k, m in enumerate(missing) if m]
    extras = cross_validate_many(
        [CVRequest(many[k].spec, many[k].features, missing[k]) for k in todo], dataset, splits,
        executor=executor, seed=seed, on_done=on_done, fits=fits,
    )
    out = list(many)
    for k, extra in zip(todo, extras, strict=True):
        out[k] = _merge_folds(many[k], extra, missing[k])
    return out


def complete_folds(scores: FoldScores, dataset, splits: Splits, *, executor=None, seed: int = 0,
                   on_done=None, fits: FitStore | None = None) -> FoldScores:
    """``scores`` extended to every shared fold: the folds it lacks are fitted, the rest reused.

    A stage may score models on part of the shared folds (e.g. baselines on the first
    repetition, like Weka's Explorer) and a later stage on all of them (the 10 x 10 of Weka's
    Experimenter) without refitting: per-fold seeds depend on the fold index only, so the merged
    result equals a run over all folds at once.
    """
    return complete_folds_many([scores], dataset, splits, executor=executor, seed=seed, on_done=on_done,
                               fits=fits)[0]
