"""A deployed model: predicting feature tables and raw runs with the fitted estimator.

:class:`DeployedModel` (returned by :func:`workbench.deploy.artefact.load_model`) turns the fitted
estimator's outputs into the columns a rover team reads:

``class``
    the slip class. A classifier's own prediction; for a regressor, its slip estimate cut by the
    class edges (``edges[i-1] <= v < edges[i]``, :func:`numpy.digitize`, as the studies score it).
``slip_estimate``
    the regressor's slip (percent); absent for a classifier.
``slip_std``
    GPR only: the predictive standard deviation of a new observation (latent + noise).
``p_<class>``
    class probabilities: a classifier's ``predict_proba``; for GPR the probability that slip falls
    in each class under the predictive Gaussian, ``Phi((e_i+1 - mu)/s) - Phi((e_i - mu)/s)`` with
    ``e_0 = -inf``, ``e_k = +inf``. The ``class`` column of a GPR is still the one its *mean* gives
    (what it was scored on), which is not always the most probable class.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import Any

import numpy as np
import pandas as pd

from workbench.data.features import build_feature_table
from workbench.data.labels import LabelSpec
from workbench.data.recipe import FeatureRecipe
from workbench.data.validation import closest_names, describe_columns
from workbench.deploy.schema import ModelSchema
from workbench.errors import ArtefactError, DataError
from workbench.estimators.introspection import final_step, is_gp

#: Columns carried from the input to the output when present (identify the sample).
PASSTHROUGH = ("run", "t")


@dataclass
class DeployedModel:
    """A verified, loaded model artefact (see :func:`workbench.deploy.artefact.load_model`).

    Attributes
    ----------
    estimator : fitted scikit-learn estimator
    manifest : dict
        The artefact's manifest (features, classes, edges, recipe, metrics, provenance).
    source : str
        The file it was loaded from.
    file_sha256 : str
        SHA-256 of the whole file.
    """

    estimator: Any
    manifest: dict
    source: str = "<memory>"
    file_sha256: str | None = None

    # ------------------------------------------------------------------ metadata

    @property
    def features(self) -> tuple[str, ...]:
        return tuple(self.manifest["features"])

    @property
    def classes(self) -> tuple[str, ...] | None:
        if self.kind == "discretised":
            return tuple(str(c) for c in final_step(self.estimator).classes_)
        c = self.manifest.get("classes")
        return tuple(c) if c is not None else None

    @cached_property
    def labels(self) -> LabelSpec | None:
        """The slip classes the model's slip estimate is cut into (:class:`~workbench.data.labels.LabelSpec`).

        A DiscretisedRegressor's own edges and classes; otherwise the manifest's ``classes`` and
        ``class_edges`` (:meth:`LabelSpec.from_classes`, so a four-class file reads as
        ``embedding``). None without edges or classes, and for a classifier whose classes are not cut by the
        edges (it predicts its own ``classes_``; the edges are then provenance only).

        Raises
        ------
        ArtefactError
            A regressor whose manifest classes do not fit its edges (it could not give a class).
        """
        if self.kind == "discretised":  # the wrapper's own edges decide its classes
            step = final_step(self.estimator)
            return LabelSpec(edges=tuple(float(v) for v in step.edges_), names=tuple(str(c) for c in step.classes_))
        edges, classes = self.manifest.get("class_edges"), self.manifest.get("classes")
        if edges is None or classes is None:
            return None
        try:
            return LabelSpec.from_classes(classes, edges)
        except ValueError:
            if self.kind == "classifier":
                return None
            raise ArtefactError(f"the manifest's classes {classes!r} do not fit its class edges {edges!r}",
                                source=self.source) from None

    @property
    def task(self) -> str:
        return self.manifest["task"]

    @property
    def kind(self) -> str:
        """``classifier``, ``regressor``, ``gpr`` or ``discretised``."""
        return self.manifest["kind"]

    @property
    def recipe(self) -> FeatureRecipe | None:
        """How raw streams become the model's features (None: the model reads feature tables only)."""
        r = self.manifest.get("recipe")
        return FeatureRecipe.from_dict(r) if r else None

    @property
    def metrics(self) -> dict:
        return dict(self.manifest.get("metrics") or {})

    @property
    def regressor(self) -> Any:
        """The regression model behind a regressor or a DiscretisedRegressor (else None)."""
        if self.kind == "discretised":
            return final_step(self.estimator).regressor_
        return self.estimator if self.kind in ("regressor", "gpr") else None

    @property
    def has_std(self) -> bool:
        reg = self.regressor
        return reg is not None and is_gp(final_step(reg))

    @property
    def gives_class(self) -> bool:
        return self.kind in ("classifier", "discretised") or self.labels is not None

    @property
    def has_proba(self) -> bool:
        if self.kind == "classifier":
            return hasattr(self.estimator, "predict_proba") and self.classes is not None
        return self.has_std and self.gives_class

    @property
    def proba_classes(self) -> tuple[str, ...]:
        """Class order of the ``p_<class>`` columns (the model's ``classes_`` for a classifier)."""
        if self.kind == "classifier":
            return tuple(str(c) for c in final_step(self.estimator).classes_)
        return tuple(self.labels.names) if self.labels is not None else ()

    @property
    def schema(self) -> ModelSchema:
        outputs = []
        if self.gives_class:
            outputs.append("class")
        if self.regressor is not None:
            outputs.append("slip_estimate")
        if self.has_std:
            outputs.append("slip_std")
        if self.has_proba:
            outputs += [f"p_{c}" for c in self.proba_classes]
        r = self.recipe
        return ModelSchema(features=self.features, raw_columns=r.raw_columns() if r else None,
                           n_window=r.n_window if r else None, outputs=tuple(outputs))

    # ------------------------------------------------------------------ batch prediction

    def predict_array(self, X: np.ndarray) -> dict[str, np.ndarray]:
        """Outputs for a float matrix in :attr:`features` order: keys ``class``, ``value``, ``std``, ``proba``."""
        X = np.asarray(X, dtype=np.float64)
        out: dict[str, np.ndarray] = {}
        est = self.estimator
        if self.kind == "classifier":
            out["class"] = np.asarray(est.predict(X)).astype(str).astype(object)
            if self.has_proba:
                try:
                    out["proba"] = np.asarray(est.predict_proba(X), float)
                except (AttributeError, NotImplementedError):
                    pass
            return out
        reg = self.regressor
        if self.has_std:
            mean, std = reg.predict(X, return_std=True)
            out["value"], out["std"] = np.asarray(mean, float), np.asarray(std, float)
        else:
            out["value"] = np.asarray(reg.predict(X), float)
        if self.kind == "discretised":
            out["class"] = np.asarray(est.predict(X)).astype(str).astype(object)
        elif self.gives_class:
            out["class"] = self.labels.classes_of(out["value"])
        if self.has_std and self.gives_class:
            out["proba"] = self.labels.class_probabilities(out["value"], out["std"])
        return out

    def _frame(self, outputs: dict[str, np.ndarray], index: pd.Index) -> pd.DataFrame:
        cols: dict[str, Any] = {}
        if "class" in outputs:
            cols["class"] = outputs["class"]
        if "value" in outputs:
            cols["slip_estimate"] = outputs["value"]
        if "std" in outputs:
            cols["slip_std"] = outputs["std"]
        if "proba" in outputs:
            for j, c in enumerate(self.proba_classes):
                cols[f"p_{c}"] = outputs["proba"][:, j]
        return pd.DataFrame(cols, index=index)

    def check_table(self, frame: pd.DataFrame, *, source: str | None = None, strict: bool = False) -> np.ndarray:
        """Validate a feature table against :attr:`schema`; returns the feature matrix.

        Raises
        ------
        DataError
            Naming the missing feature columns (with close names), with ``strict`` the extra
            columns too, and the first non-numeric / missing / infinite cell.
        """
        columns = [str(c) for c in frame.columns]
        missing = [f for f in self.features if f not in columns]
        if missing:
            hints = [f"{m!r} -> {' or '.join(map(repr, near))}" for m in missing if (near := closest_names(m, columns))]
            raise DataError(
                f"missing feature column(s) {', '.join(map(repr, missing))} that the model needs "
                f"(it reads {list(self.features)})" + (f"; did you mean {'; '.join(hints)}?" if hints else "")
                + f"; columns are {describe_columns(columns)}", source=source)
        if strict:
            extra = [c for c in columns if c not in self.features and c not in PASSTHROUGH]
            if extra:
                raise DataError(f"extra column(s) {', '.join(map(repr, extra))} not in the model's schema "
                                f"(features {list(self.features)} plus {list(PASSTHROUGH)})", source=source)
        X = np.empty((len(frame), len(self.features)))
        for j, f in enumerate(self.features):
            col = pd.to_numeric(frame[f], errors="coerce").to_numpy(dtype=float)
            bad = ~np.isfinite(col)
            if bad.any():
                i = int(np.flatnonzero(bad)[0])
                raise DataError(f"value {frame[f].iloc[i]!r} is not a finite number; the model needs a number in "
                                "every feature cell", source=source, location=f"column {f!r}, row {i + 1}")
            X[:, j] = col
        return X

    def predict_table(self, frame: pd.DataFrame, *, source: str | None = None, strict: bool = False) -> pd.DataFrame:
        """Predict every row of a feature table (columns :attr:`features`; extras ignored unless ``strict``).

        Returns ``run``/``t`` when present, then the output columns of :attr:`schema`.
        """
        X = self.check_table(frame, source=source, strict=strict)
        out = self._frame(self.predict_array(X), frame.index)
        keep = [c for c in PASSTHROUGH if c in frame.columns]
        return pd.concat([frame[keep], out], axis=1).reset_index(drop=True)

    def features_from_raw(self, runs: pd.DataFrame | list[pd.DataFrame], *, source: str | None = None) -> pd.DataFrame:
        """The model's feature table computed from raw runs with its own recipe.

        Uses :func:`workbench.data.features.build_feature_table` (the same code the training
        table came from). Columns ``run`` and ``t`` are optional (one run, 100 Hz assumed); a
        logged ``slip`` column, when present, is kept as ``slip_logged``.
        """
        recipe = self.recipe
        if recipe is None:
            raise ArtefactError("this model was trained on a feature table without a feature recipe; it cannot "
                                "compute features from raw runs (give it a feature table)", source=self.source)
        frames = [runs] if isinstance(runs, pd.DataFrame) else list(runs)
        prepared = []
        for k, df in enumerate(frames):
            missing = [c for c in recipe.raw_columns() if c not in df.columns]
            if missing:
                raise DataError(f"raw run is missing column(s) {', '.join(map(repr, missing))}; the model's recipe "
                                f"reads {list(recipe.raw_columns())}", source=source)
            df = df.copy()
            if "run" not in df.columns:
                df["run"] = k
            if "t" not in df.columns:
                df["t"] = np.arange(len(df)) / recipe.fs
            df["slip_logged"] = df["slip"] if "slip" in df.columns else np.nan
            # build_feature_table labels rows from the logged slip; the labels are not used here.
            df["slip"] = 0.0
            prepared.append(df)
        try:
            table = build_feature_table(prepared, recipe)
        except DataError as exc:
            raise DataError(str(exc), source=source) from None
        logged = np.concatenate([df["slip_logged"].to_numpy(float)[recipe.n_window - 1:] for df in prepared
                                 if len(df) >= recipe.n_window])
        table = table.rename(columns={b: recipe.feature_name(b) for b in recipe.batch_names()})
        table = table.drop(columns=["slip", "label"])
        if not np.isnan(logged).all():
            table["slip_logged"] = logged
        return table

    def predict_raw(self, runs: pd.DataFrame | list[pd.DataFrame], *, source: str | None = None) -> pd.DataFrame:
        """Predict from raw runs: features by the model's recipe, then :meth:`predict_table`.

        One output row per sample with a full window (the first ``n_window - 1`` samples of each
        run have none), with ``run``, ``t``, the outputs, and ``slip_logged`` when the runs log slip.
        """
        table = self.features_from_raw(runs, source=source)
        out = self.predict_table(table, source=source)
        if "slip_logged" in table:
            out["slip_logged"] = table["slip_logged"].to_numpy()
        return out
