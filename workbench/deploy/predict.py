"""Predicting with a deployed model: feature tables, raw runs, and a fast single-row path.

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

:func:`compile_row_predictor` builds the per-sample path the online estimator uses. It is
hand-written for latency: a single-row ``estimator.predict`` spends ~50-100 us in scikit-learn's
input validation (and a forest adds joblib dispatch), more than the arithmetic itself. The fast
path reads the fitted arrays (``tree_.children_left/right, feature, threshold, value``; the GP's
``X_train_``, ``alpha_``, ``L_``) and reproduces scikit-learn's arithmetic operation for operation
(tree inputs cast to float32 as scikit-learn does; forest sums in tree order), so its outputs
equal ``estimator.predict`` -- tested in ``tests/deploy/test_predict.py``. Estimators it does not
recognise fall back to the estimator's own methods (correct, just slower).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd
from scipy.linalg import solve_triangular
from scipy.special import ndtr

from workbench.deploy.artefact import FeatureRecipeSpec, ModelSchema
from workbench.errors import ArtefactError, DataError

#: Columns carried from the input to the output when present (identify the sample).
PASSTHROUGH = ("run", "t")


def final_step(estimator: Any) -> Any:
    """The last step of a Pipeline (recursively), else the estimator itself."""
    from sklearn.pipeline import Pipeline

    while isinstance(estimator, Pipeline):
        estimator = estimator.steps[-1][1]
    return estimator


def is_gp(estimator: Any) -> bool:
    """A Gaussian-process regressor (scikit-learn's or :class:`~workbench.estimators.gpr.FastGPRegressor`)."""
    from sklearn.gaussian_process import GaussianProcessRegressor

    return isinstance(estimator, GaussianProcessRegressor) or type(estimator).__name__ == "FastGPRegressor"


def gaussian_class_probabilities(mean: np.ndarray, std: np.ndarray, edges: Sequence[float]) -> np.ndarray:
    """P(slip in class i) under N(mean, std^2), classes cut by ``edges``; shape (n, len(edges) + 1).

    A zero std puts all mass on the class of the mean (same edge convention as :func:`numpy.digitize`).
    """
    mean = np.asarray(mean, float)[:, None]
    std = np.asarray(std, float)[:, None]
    e = np.concatenate([[-np.inf], np.asarray(edges, float), [np.inf]])[None, :]
    with np.errstate(divide="ignore", invalid="ignore"):
        z = (e - mean) / std
    cdf = ndtr(z)
    degenerate = (std <= 0)[:, 0]
    if degenerate.any():
        # the class of v is i with e_i <= v < e_i+1: P(v < e) = [v < e]
        cdf[degenerate] = (mean[degenerate] < e).astype(float)
    return np.diff(cdf, axis=1)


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

    @property
    def class_edges(self) -> tuple[float, ...] | None:
        if self.kind == "discretised":  # the wrapper's own edges decide its classes
            return tuple(float(v) for v in final_step(self.estimator).edges_)
        e = self.manifest.get("class_edges")
        return tuple(float(v) for v in e) if e is not None else None

    @property
    def task(self) -> str:
        return self.manifest["task"]

    @property
    def kind(self) -> str:
        """``classifier``, ``regressor``, ``gpr`` or ``discretised``."""
        return self.manifest["kind"]

    @property
    def recipe(self) -> FeatureRecipeSpec | None:
        r = self.manifest.get("recipe")
        return FeatureRecipeSpec.from_dict(r) if r else None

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
        return self.kind in ("classifier", "discretised") or (self.class_edges is not None and self.classes is not None)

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
        return tuple(self.classes or ())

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
            codes = np.digitize(out["value"], np.asarray(self.class_edges, float), right=False)
            out["class"] = np.asarray(self.classes, dtype=object)[codes]
        if self.has_std and self.gives_class:
            out["proba"] = gaussian_class_probabilities(out["value"], out["std"], self.class_edges)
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
        from workbench.data.validation import closest_names, describe_columns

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
        from workbench.data.features import FeatureConfig, build_feature_table
        from workbench.data.labels import LabelConfig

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
        cfg = FeatureConfig(n_window=recipe.n_window, abs_torque=recipe.abs_torque,
                            variance_signals=recipe.variance_signals, labels=LabelConfig())
        try:
            table = build_feature_table(prepared, cfg)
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


# --------------------------------------------------------------------------- fast single-row path


RowFn = Callable[[np.ndarray], tuple[Any, ...]]


def _scaler_fn(step: Any) -> Callable[[np.ndarray], np.ndarray] | None:
    """A scaler's transform as plain arithmetic in scikit-learn's order (None if not recognised)."""
    from sklearn.preprocessing import MinMaxScaler, StandardScaler

    if type(step) is StandardScaler:
        mean = step.mean_ if step.with_mean else None
        scale = step.scale_ if step.with_std else None

        def standard(x: np.ndarray) -> np.ndarray:
            if mean is not None:
                x = x - mean
            if scale is not None:
                x = x / scale
            return x

        return standard
    if type(step) is MinMaxScaler and not step.clip:
        scale, low = step.scale_, step.min_
        return lambda x: x * scale + low
    if step == "passthrough" or step is None:
        return lambda x: x
    return None


class _Tree:
    """One fitted scikit-learn tree as Python lists (list indexing beats NumPy scalar indexing)."""

    __slots__ = ("left", "right", "feature", "threshold", "leaf_value")

    def __init__(self, tree, leaf_value: list) -> None:
        self.left = tree.children_left.tolist()
        self.right = tree.children_right.tolist()
        self.feature = tree.feature.tolist()
        self.threshold = tree.threshold.tolist()
        self.leaf_value = leaf_value

    def leaf(self, x: list) -> int:
        # scikit-learn: go left when X[i, feature] <= threshold, X cast to float32 (x is already).
        left, right, feature, threshold = self.left, self.right, self.feature, self.threshold
        node = 0
        while left[node] != -1:
            node = left[node] if x[feature[node]] <= threshold[node] else right[node]
        return node


def _tree_parts(est: Any) -> tuple[str, list[_Tree]] | None:
    from sklearn.ensemble import (
        ExtraTreesClassifier,
        ExtraTreesRegressor,
        RandomForestClassifier,
        RandomForestRegressor,
    )
    from sklearn.tree import (
        DecisionTreeClassifier,
        DecisionTreeRegressor,
        ExtraTreeClassifier,
        ExtraTreeRegressor,
    )

    def classifier_tree(t):
        n_classes = int(np.atleast_1d(t.n_classes_)[0])
        if t.n_outputs_ != 1:
            return None
        value = t.tree_.value[:, 0, :n_classes].astype(np.float64)
        norm = value.sum(axis=1)
        norm[norm == 0.0] = 1.0
        return _Tree(t.tree_, list(value / norm[:, None]))  # predict_proba's normalisation

    def regressor_tree(t):
        if t.n_outputs_ != 1:
            return None
        return _Tree(t.tree_, t.tree_.value[:, 0, 0].tolist())

    if type(est) in (DecisionTreeClassifier, ExtraTreeClassifier):
        tree = classifier_tree(est)
        return ("tree_classifier", [tree]) if tree else None
    if type(est) in (DecisionTreeRegressor, ExtraTreeRegressor):
        tree = regressor_tree(est)
        return ("tree_regressor", [tree]) if tree else None
    if type(est) in (RandomForestClassifier, ExtraTreesClassifier) and est.n_outputs_ == 1:
        trees = [classifier_tree(t) for t in est.estimators_]
        return ("forest_classifier", trees) if all(trees) else None
    if type(est) in (RandomForestRegressor, ExtraTreesRegressor) and est.n_outputs_ == 1:
        trees = [regressor_tree(t) for t in est.estimators_]
        return ("forest_regressor", trees) if all(trees) else None
    return None


def _core_fn(est: Any, want_std: bool) -> tuple[str, RowFn] | None:
    """Fast function of a final estimator on one preprocessed row.

    Returns ("proba", f) with f(x) -> (class index, proba row), or ("value", f) with
    f(x) -> (value, std or None); None when the estimator is not recognised.
    """
    parts = _tree_parts(est)
    if parts is not None:
        kind, trees = parts
        f32 = np.float32
        if kind == "tree_classifier":
            tree = trees[0]

            def tree_cls(x):
                p = tree.leaf_value[tree.leaf(x.astype(f32).tolist())]
                return int(np.argmax(p)), p

            return "proba", tree_cls
        if kind == "tree_regressor":
            tree = trees[0]
            return "value", lambda x: (tree.leaf_value[tree.leaf(x.astype(f32).tolist())], None)
        n = len(trees)
        if kind == "forest_classifier":
            leaf_rows = [[tuple(v.tolist()) for v in t.leaf_value] for t in trees]
            k = len(leaf_rows[0][0])

            def forest_cls(x):
                xs = x.astype(f32).tolist()
                # Python floats summed in tree order: the same IEEE additions as scikit-learn's
                # forest, which accumulates predict_proba tree by tree, then divides by n_trees.
                acc = [0.0] * k
                for rows, t in zip(leaf_rows, trees, strict=True):
                    row = rows[t.leaf(xs)]
                    for c in range(k):
                        acc[c] += row[c]
                p = np.array(acc) / n
                return int(np.argmax(p)), p

            return "proba", forest_cls

        def forest_reg(x):
            xs = x.astype(f32).tolist()
            total = 0.0
            for t in trees:
                total += t.leaf_value[t.leaf(xs)]
            return total / n, None

        return "value", forest_reg
    if is_gp(est):
        gpr = est.gpr_ if hasattr(est, "gpr_") else est
        return "value", _gp_fn(gpr, want_std)
    return None


def _gp_fn(gpr: Any, want_std: bool) -> RowFn:
    """GP posterior mean (and std) of one row: scikit-learn's Alg. 2.1 without its input checks.

    ``k* = kernel_(x, X_train_)`` (the kernel's own code), ``mean = k* . alpha_`` un-normalised,
    ``v = L_ \\ k*`` by a triangular solve (O(n^2) per row: the cost that bounds the training-set
    size a 100 Hz GP can afford), ``var = kernel_.diag(x) - v . v``.
    """
    kernel, X_train, alpha = gpr.kernel_, gpr.X_train_, gpr.alpha_
    # scikit-learn's GaussianProcessRegressor and FastGPRegressor name the target scaling differently.
    if hasattr(gpr, "_y_train_std"):
        y_std, y_mean = gpr._y_train_std, gpr._y_train_mean
    else:
        y_std, y_mean = gpr._y_scale, gpr._y_mean
    L = gpr.L_

    def gp(x):
        xr = x[None, :]
        k = kernel(xr, X_train)
        mean = float(np.squeeze(y_std * (k @ alpha) + y_mean))
        if not want_std:
            return mean, None
        v = solve_triangular(L, k.T, lower=True, check_finite=False)
        var = kernel.diag(xr).copy()
        var -= np.einsum("ij,ji->i", v.T, v)
        var[var < 0] = 0.0
        return mean, float(np.sqrt(np.squeeze(np.outer(var, y_std**2))))

    return gp


def compile_row_predictor(model: DeployedModel) -> Callable[[np.ndarray], tuple[str | None, float | None,
                                                                                  float | None, np.ndarray | None]]:
    """A function of one feature row (float64, :attr:`DeployedModel.features` order) to
    ``(class, slip_estimate, slip_std, proba)`` equal to :meth:`DeployedModel.predict_array`.

    Unavailable outputs are None. Recognised: StandardScaler / MinMaxScaler pipelines ending in a
    decision tree, a random forest / extra-trees (classifier or regressor), a GP regressor
    (scikit-learn's or FastGPRegressor), each possibly inside a DiscretisedRegressor; anything
    else uses :meth:`DeployedModel.predict_array` on a 1-row matrix.
    """
    from sklearn.pipeline import Pipeline

    def generic(x: np.ndarray):
        o = model.predict_array(x[None, :])
        cls = o["class"][0] if "class" in o else None
        return (cls, float(o["value"][0]) if "value" in o else None, float(o["std"][0]) if "std" in o else None,
                o["proba"][0] if "proba" in o else None)

    def flatten(est) -> tuple[list, Any]:
        pre = []
        while isinstance(est, Pipeline):
            pre += [s for _, s in est.steps[:-1]]
            est = est.steps[-1][1]
        return pre, est

    if model.kind == "discretised":
        outer_pre, disc = flatten(model.estimator)
        inner_pre, core = flatten(disc.regressor_)
        pre = outer_pre + inner_pre
    else:
        pre, core = flatten(model.estimator)
    fns = [_scaler_fn(s) for s in pre]
    if any(f is None for f in fns):
        return generic
    compiled = _core_fn(core, want_std=model.has_std)
    if compiled is None:
        return generic
    what, fn = compiled

    def transform(x):
        for f in fns:
            x = f(x)
        return x

    if what == "proba":
        if model.kind != "classifier":
            return generic
        labels = [str(c) for c in core.classes_]
        with_proba = model.has_proba

        def classify(x):
            i, p = fn(transform(x))
            return labels[i], None, None, (p if with_proba else None)

        return classify

    edges = np.asarray(model.class_edges, float) if model.class_edges is not None else None
    classes = list(model.classes) if model.classes is not None else None
    gives_class, has_proba = model.gives_class, model.has_proba

    def regress(x):
        value, std = fn(transform(x))
        cls = classes[int(np.searchsorted(edges, value, side="right"))] if gives_class else None
        proba = gaussian_class_probabilities(np.array([value]), np.array([std]), edges)[0] if has_proba else None
        return cls, value, std, proba

    return regress
