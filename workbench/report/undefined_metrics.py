"""Which folds a metric was undefined on, for the report (the rule is :data:`workbench.stats.metrics.UNDEFINED_KAPPA`).

Kappa is undefined on a test fold whose rows are all one class when a model predicts only that
class there (chance agreement is 1). Such a fold scores :data:`~workbench.stats.metrics.UNDEFINED_KAPPA`
instead of NaN; this module finds those folds from the shared folds, the dataset and the models'
out-of-fold predictions (nothing is refitted), so a section can name them.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from workbench.report.model import Text
from workbench.stats.metrics import UNDEFINED_KAPPA


@dataclass(frozen=True)
class UndefinedFold:
    """One fold on which kappa was undefined for some models."""

    index: int
    repeat: int
    fold: int
    cls: str
    n_test: int
    runs: tuple[str, ...]
    models: tuple[str, ...]

    def describe(self) -> str:
        where = f" (run{'s' if len(self.runs) > 1 else ''} {', '.join(self.runs)})" if self.runs else ""
        return (f"repeat {self.repeat + 1}, fold {self.fold + 1}{where}: all {self.n_test} test rows are "
                f"'{self.cls}'; kappa undefined for {', '.join(self.models)}")


def undefined_kappa_folds(scores: dict, splits, dataset) -> list[UndefinedFold]:
    """Folds with a single-class test set on which at least one model predicted only that class.

    Parameters
    ----------
    scores : dict of str -> FoldScores
        Per-fold scores with out-of-fold class codes (``oof``) of the models.
    splits : Splits
    dataset : Dataset
        A classification dataset (any other returns ``[]``).
    """
    if dataset is None or splits is None or not dataset.classes:
        return []
    y = np.asarray(dataset.y).astype(str)
    groups = dataset.groups
    classes = list(dataset.classes)
    fold_ids = sorted({i for fs in scores.values() for i in (fs.fold_ids or ())})
    out: list[UndefinedFold] = []
    for i in fold_ids:
        fold = splits.folds[i]
        present = np.unique(y[fold.test])
        if len(present) != 1:
            continue
        code = classes.index(present[0]) if present[0] in classes else -1
        models = tuple(label for label, fs in scores.items()
                       if fs.oof is not None and i in fs.fold_ids
                       and np.all(fs.oof[fold.repeat, fold.test] == code))
        if not models:
            continue
        runs = tuple(sorted({str(g) for g in groups[fold.test]}))[:5] if groups is not None else ()
        out.append(UndefinedFold(i, fold.repeat, fold.fold, str(present[0]), len(fold.test), runs, models))
    return out


def undefined_kappa_note(scores: dict, splits, dataset, limit: int = 10) -> Text | None:
    """A warning naming the folds where the undefined-kappa rule applied, or None when there are none."""
    found = undefined_kappa_folds(scores, splits, dataset)
    if not found:
        return None
    listed = "; ".join(f.describe() for f in found[:limit])
    more = f"; and {len(found) - limit} more fold(s)" if len(found) > limit else ""
    return Text(
        f"Kappa (and the weighted kappas) were undefined on {len(found)} fold(s): {listed}{more}. Rule: such a "
        f"fold scores {UNDEFINED_KAPPA:g} (chance agreement is already 1, so there is no agreement beyond chance "
        "to measure; the fold adds nothing to a paired difference) instead of NaN.", "warning")
