"""The fast single-row path of a deployed model (what the online estimator calls per sample).

It is
hand-written for latency: a single-row ``estimator.predict`` spends ~50-100 us in scikit-learn's
input validation (and a forest adds joblib dispatch), more than the arithmetic itself. The fast
path reads the fitted arrays (``tree_.children_left/right, feature, threshold, value``; the GP's
``X_train_``, ``alpha_``, ``L_``) and reproduces scikit-learn's arithmetic operation for operation
(tree inputs cast to float32 as scikit-learn does; forest sums in tree order), so its outputs
equal ``estimator.predict`` -- tested in ``tests/deploy/test_predict.py``. Estimators it does not
recognise fall back to the estimator's own methods (correct, just slower).
"""


from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np

from workbench.estimators.gpr_likelihood import se_white_matrix
from workbench.estimators.introspection import is_gp
from workbench.estimators.spd_solve import lower_solve

if TYPE_CHECKING:
    from workbench.deploy.model import DeployedModel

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

    # lazy: onedal_forest imports sklearnex (~0.15 s), which `workbench --help` (it loads deploy) need not pay
    from workbench.estimators.onedal_forest import OneDALRandomForestClassifier, OneDALRandomForestRegressor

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
    if type(est) in (RandomForestClassifier, OneDALRandomForestClassifier, ExtraTreesClassifier) and est.n_outputs_ == 1:
        trees = [classifier_tree(t) for t in est.estimators_]
        return ("forest_classifier", trees) if all(trees) else None
    if type(est) in (RandomForestRegressor, OneDALRandomForestRegressor, ExtraTreesRegressor) and est.n_outputs_ == 1:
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
    # FastGPRegressor builds its default kernel family's matrices itself (one buffer): the same
    # function here, so a row gives the estimator's own numbers, not scikit-learn's to rounding
    parts, center = getattr(gpr, "_se_parts", None), getattr(gpr, "_center", None)

    def k_row(xr):
        return kernel(xr, X_train) if parts is None else se_white_matrix(parts, xr, X_train, center=center)

    def gp(x):
        xr = x[None, :]
        k = k_row(xr)
        mean = float(np.squeeze(y_std * (k @ alpha) + y_mean))
        if not want_std:
            return mean, None
        v = lower_solve(L, k.T)  # the estimator's own precision (a float32 factor solves in float32)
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

    labels = model.labels if model.gives_class else None
    has_proba = model.has_proba

    def regress(x):
        value, std = fn(transform(x))
        cls = labels.class_of(value) if labels is not None else None
        proba = labels.class_probabilities(np.array([value]), np.array([std]))[0] if has_proba else None
        return cls, value, std, proba

    return regress
