"""Per-fit store of fold predictions: every finished fit is kept, and identical work is never redone.

One *fit* is one model fitted on one fold's training rows and asked for that fold's test rows. Its
key is the hash of everything its predictions are a function of:

* the model's identity (zoo name, parameters and row cap: :attr:`ModelSpec.identity`; not its
  display label, which changes no prediction -- so a protocol comparison's "gradient boosting
  (all window features)" reads the baselines' ``gradient_boosting`` fits on the same folds),
* the content of the model matrix (the feature columns, or the raw windows) and of the fitted target,
* the fold's training and test row indices,
* the fit seed (:func:`~workbench.evaluation.cross_validation.fold_seed`), the class order and
  the window layout,
* the library versions (:func:`~workbench.engine.fingerprint.library_versions`) and the code
  fingerprint of the fit loop and everything it imports (model zoo, estimators, data modules;
  :func:`~workbench.engine.fingerprint.code_fingerprint`), so an edited estimator refits while an
  edit of an unrelated stage does not.

The value is the test-row predictions with the fit and predict seconds measured when it ran. It
goes into the study's content-addressed :class:`~workbench.engine.store.ResultStore` (atomic
writes) from the worker as soon as the fit finishes, so

* a later stage (or the nested estimate, or a re-run) asking for the same fit reads it instead of
  refitting -- the predictions, and so every table computed from them, are the same bytes;
* a study that fails late (a fit that raises, a metric that is undefined) keeps every fit finished
  before the failure: the re-run after the fix refits none of them.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from workbench.engine.fingerprint import code_fingerprint, hash_arrays, hash_json, library_versions
from workbench.engine.store import ResultStore

#: Bump when the meaning of a stored fit changes (its key or value layout).
FIT_VERSION = 1


@dataclass(frozen=True)
class StoredFit:
    """What one finished fit left: its test-row predictions and its timings."""

    predictions: np.ndarray
    fit_seconds: float
    predict_seconds: float


class FitStore:
    """Fold predictions of finished fits, keyed by the fit's full identity (module docstring).

    Parameters
    ----------
    root
        The study's cache folder (``<workdir>/cache``): fits live beside the stage results, in
        the same content-addressed store.
    """

    def __init__(self, root: str | Path):
        self.root = Path(root)
        self._store = ResultStore(self.root)
        self._libraries: str | None = None  # computed on the first key (workers only put)

    @classmethod
    def of(cls, workdir: str | Path) -> FitStore:
        """The fit store of a study working in ``workdir`` (``ctx.workdir``)."""
        return cls(Path(workdir) / "cache")

    def matrix_key(self, X: np.ndarray, y: np.ndarray, decode: np.ndarray | None) -> str:
        """Hash of a model matrix and its fitted target (computed once per matrix, not per fold)."""
        parts = [np.asarray(X), np.asarray(y)]
        if decode is not None:
            parts.append(np.asarray(decode))
        return hash_arrays(*parts)

    def key(self, identity: str, matrix_key: str, train: np.ndarray, test: np.ndarray, seed: int,
            classes: tuple[str, ...] | None, window: tuple[int, int] | None) -> str:
        """Key of one fit (see the module docstring for what it covers)."""
        if self._libraries is None:
            versions = {k: v for k, v in library_versions().items() if k != "workbench_source"}
            self._libraries = hash_json({**versions, "code": code_fingerprint("workbench.evaluation.cross_validation")})
        return hash_json({"kind": "fit", "version": FIT_VERSION, "model": identity, "matrix": matrix_key,
                          "rows": hash_arrays(np.asarray(train, np.int64), np.asarray(test, np.int64)),
                          "seed": int(seed), "classes": list(classes) if classes else None,
                          "window": list(window) if window else None, "libraries": self._libraries})

    def get(self, key: str) -> StoredFit | None:
        """The stored fit, or None when it has not run (or its entry is not whole)."""
        try:
            value = self._store.get(key)
        except KeyError:
            return None
        return value if isinstance(value, StoredFit) else None

    def put(self, key: str, fit: StoredFit, meta: dict[str, Any] | None = None) -> None:
        """Store one finished fit (atomic; a second writer of the same key is a no-op)."""
        self._store.put(key, fit, {"stage": "fit", **(meta or {})})


__all__ = ["FIT_VERSION", "FitStore", "StoredFit"]
