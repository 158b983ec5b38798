"""The candidates of the significance stage (:mod:`workbench.stages.significance`): their scores on the shared folds.

Upstream scores are reused as they are (:func:`upstream_scores`); a partially scored candidate
is completed from the wrapper's identical computation where there is one
(:func:`reuse_wrapper_scores`); every candidate must have been scored on the same folds
(:func:`check_same_folds`), since the paired tests are only valid then.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from workbench.data.splits import Splits
from workbench.engine.contracts import ScoredSpecs
from workbench.errors import ConfigError, DataError
from workbench.evaluation import FoldScores, ModelSpec


def upstream_scores(upstream: ScoredSpecs | None, name: str) -> tuple[dict[str, FoldScores], dict[str, ModelSpec]]:
    """Label -> FoldScores and label -> ModelSpec of an upstream result.

    Reads ``upstream.scores`` and ``upstream.specs`` (the inputs are typed
    :class:`~workbench.engine.contracts.ScoredSpecs`, checked at validate); a label missing from
    ``specs`` takes its FoldScores' own ``spec`` (the spec it was cross-validated with).
    """
    if upstream is None:
        return {}, {}
    scores = upstream.scores
    if not isinstance(scores, Mapping):
        raise ConfigError(
            f"stage 'significance': upstream '{name}' result has no 'scores' mapping (label -> FoldScores); "
            f"got {type(upstream).__name__}"
        )
    specs = upstream.specs
    return dict(scores), {k: specs.get(k, scores[k].spec) for k in scores}


def check_same_folds(label: str, fs: FoldScores, splits: Splits, metric: str) -> None:
    """Refuse a candidate not scored on the shared folds (another fold count or other test sizes)."""
    n = len(splits.folds)
    values = fs.metrics.get(metric)
    if values is not None and len(values) != n:
        raise DataError(
            f"stage 'significance': model '{label}' has {len(values)} per-fold scores, the shared folds number {n}; "
            "paired tests need every model on the same folds (was it evaluated with other splits?)"
        )
    if fs.n_test is not None and not np.array_equal(np.asarray(fs.n_test), [len(f.test) for f in splits.folds]):
        raise DataError(
            f"stage 'significance': model '{label}' was scored on folds whose test sizes differ from the shared "
            "folds; paired tests need every model on the same folds"
        )


def reuse_wrapper_scores(scores: dict[str, FoldScores], specs: dict[str, ModelSpec], partial: list[str],
                          wrapper: Any, splits: Splits) -> list[str]:
    """Complete partial candidates from the wrapper's scores where they are the same computation.

    The wrapper scores its model on every shared fold for every feature subset; a partially
    scored candidate (e.g. baselines' J48 on the first repetition) with the same ModelSpec (hence
    label and per-fold seeds) and the same feature tuple is exactly that subset's FoldScores
    (the wrapper scores through :func:`~workbench.evaluation.cross_validate`), so it is reused
    instead of refitting the missing folds. Only subsets kept with their out-of-fold predictions
    qualify (the all-feature subset always is).
    """
    if wrapper is None or not partial:
        return []
    wscores, wspec = wrapper.scores, wrapper.spec
    if not isinstance(wscores, Mapping) or wspec is None:
        return []
    n = len(splits.folds)
    reused = []
    for label in partial:
        fs = scores[label]
        cand = wscores.get(tuple(fs.features))
        if (cand is None or specs.get(label) != wspec or cand.spec != fs.spec or cand.oof is None
                or tuple(cand.fold_ids) != tuple(range(n)) or cand.oof.shape != (fs.oof.shape if fs.oof is not None
                                                                                 else None)):
            continue
        # Belt and braces: the folds both scored must agree exactly (same fits).
        common = {i: k for k, i in enumerate(cand.fold_ids)}
        same = all(np.array_equal(fs.metrics[m], cand.metrics[m][[common[i] for i in fs.fold_ids]])
                   for m in fs.metrics if m in cand.metrics)
        if same:
            scores[label] = cand
            reused.append(label)
    return reused
