"""C4.5 as Weka 3.6's J48 builds it (defaults ``-C 0.25 -M 2``), for numeric features.

Growing uses the gain ratio with C4.5's average-gain filter and binary numeric splits with the
MDL correction (:mod:`workbench.estimators.c45_split`); the grown tree is collapsed, then pruned
with the pessimistic error estimate and subtree raising (:mod:`workbench.estimators.c45_tree`).
A leaf predicts from its training class distribution. Checked row by row against the real Weka
J48 (``tests/estimators/test_c45_weka.py``).

What differs from J48:

- numeric features only (a non-numeric column is refused);
- no missing values: Weka sends an instance with a missing value down every branch with
  fractional weights; this estimator refuses NaN in ``fit`` and ``predict`` instead (ValueError
  naming the column);
- no sample weights, no ``-U`` / ``-R`` / ``-B`` / ``-A`` options.

The class order breaks ties the way Weka's declared (ARFF) order does: ``class_order`` gives it
(default: sorted labels, scikit-learn's order).
"""

from __future__ import annotations

from collections.abc import Sequence
from numbers import Integral, Real

import numpy as np
from sklearn.base import BaseEstimator, ClassifierMixin
from sklearn.utils.multiclass import check_classification_targets
from sklearn.utils.validation import check_is_fitted, validate_data

from workbench.estimators._classes import encode_classes
from workbench.estimators.c45_split import SMALL, goes_left
from workbench.estimators.c45_tree import GrowSettings, Node, collapse, count_nodes, grow, prune
from workbench.estimators.numeric_input import refuse_non_numeric


class C45Classifier(ClassifierMixin, BaseEstimator):
    """C4.5 decision tree, as Weka's J48 (``weka.classifiers.trees.J48``) builds it.

    Parameters
    ----------
    confidence : float, default 0.25
        Pruning confidence (J48's ``-C``), in (0, 0.5]; smaller prunes more.
    min_obj : int, default 2
        Minimum instances per branch of a split (J48's ``-M``), >= 1.
    subtree_raising : bool, default True
        Consider replacing a node by its largest branch while pruning (J48 without ``-S``).
    collapse : bool, default True
        Collapse subtrees that do not reduce the training error before pruning.
    class_order : sequence, optional
        Class order for tie-breaks (Weka's declared order); default: sorted labels.

    Attributes
    ----------
    classes_ : ndarray of shape (n_classes,)
    n_features_in_ : int
    tree_size_ : int
        Nodes of the pruned tree (Weka's "Size of the tree").
    n_leaves_ : int
        Leaves of the pruned tree (Weka's "Number of Leaves").
    feature_, threshold_, left_, right_ : ndarray of shape (tree_size_,)
        The tree in arrays: split column (-1 at a leaf), threshold (``<=`` goes left) and children.
    leaf_proba_ : ndarray of shape (tree_size_, n_classes)
        Class probabilities a leaf predicts (its training distribution; an empty leaf answers with
        its parent's).
    node_counts_ : ndarray of shape (tree_size_, n_classes)
        Training class counts at each node of the pruned tree (after subtree raising, the counts of
        the rows that now reach it), as Weka prints them at the leaves.

    References
    ----------
    J. R. Quinlan, *C4.5: Programs for Machine Learning*, Morgan Kaufmann, 1993.
    """

    def __init__(self, confidence: float = 0.25, min_obj: int = 2, subtree_raising: bool = True,
                 collapse: bool = True, class_order: Sequence | None = None):
        self.confidence = confidence
        self.min_obj = min_obj
        self.subtree_raising = subtree_raising
        self.collapse = collapse
        self.class_order = class_order

    def _check_params(self) -> None:
        if not isinstance(self.confidence, Real) or isinstance(self.confidence, bool) or not (
                0 < self.confidence <= 0.5):
            raise ValueError(f"confidence must be a number in (0, 0.5]; received {self.confidence!r}")
        if not isinstance(self.min_obj, Integral) or isinstance(self.min_obj, bool) or self.min_obj < 1:
            raise ValueError(f"min_obj must be an integer >= 1; received {self.min_obj!r}")

    def fit(self, X, y):
        """Grow, collapse and prune the tree on ``X`` (numeric, no NaN) and ``y``."""
        self._check_params()
        refuse_non_numeric(X, "C45Classifier")
        X, y = validate_data(self, X, y, dtype=np.float64, ensure_all_finite="allow-nan")
        _refuse_nan(X, self)
        check_classification_targets(y)
        self.classes_, codes = encode_classes(y, self.class_order)
        n_classes = len(self.classes_)
        codes = np.asarray(codes, dtype=np.intp)
        settings = GrowSettings(X=X, codes=codes, n_classes=n_classes, min_obj=int(self.min_obj),
                                distinct=tuple(np.unique(X[:, j]) for j in range(X.shape[1])))
        root = grow(settings, np.arange(len(y)))
        if self.collapse:
            collapse(root)
        prune(root, X, codes, n_classes, float(self.confidence), bool(self.subtree_raising))
        self.tree_size_, self.n_leaves_ = count_nodes(root)
        self._flatten(root, n_classes)
        return self

    def _flatten(self, root: Node, n_classes: int) -> None:
        feature, threshold, left, right, proba, counts = [], [], [], [], [], []
        ids: dict[int, int] = {}
        stack: list[tuple[Node, Node | None, int]] = [(root, None, -1)]
        while stack:
            node, parent, slot = stack.pop()
            index = len(feature)
            if slot >= 0:
                (left if slot == 0 else right)[ids[id(parent)]] = index
            ids[id(node)] = index
            feature.append(node.feature if not node.is_leaf else -1)
            threshold.append(node.threshold)
            left.append(-1)
            right.append(-1)
            counts.append(node.counts)
            source = parent.counts if (node.empty and parent is not None) else node.counts
            total = float(source.sum())
            proba.append(source / total if abs(total) >= SMALL else np.zeros(n_classes))
            for i in (1, 0):
                if not node.is_leaf:
                    stack.append((node.children[i], node, i))
        self.feature_ = np.asarray(feature, dtype=np.intp)
        self.threshold_ = np.asarray(threshold, dtype=np.float64)
        self.left_ = np.asarray(left, dtype=np.intp)
        self.right_ = np.asarray(right, dtype=np.intp)
        self.leaf_proba_ = np.asarray(proba, dtype=np.float64).reshape(-1, n_classes)
        self.node_counts_ = np.asarray(counts, dtype=np.float64).reshape(-1, n_classes)

    def apply(self, X) -> np.ndarray:
        """Index (into :attr:`feature_` ...) of the leaf each row of ``X`` reaches."""
        check_is_fitted(self)
        refuse_non_numeric(X, "C45Classifier")
        X = validate_data(self, X, reset=False, dtype=np.float64, ensure_all_finite="allow-nan")
        _refuse_nan(X, self)
        node = np.zeros(len(X), dtype=np.intp)
        rows = np.arange(len(X))
        while len(rows):
            f = self.feature_[node[rows]]
            inner = f >= 0
            rows, f = rows[inner], f[inner]
            here = node[rows]
            go_left = goes_left(X[rows, f], self.threshold_[here])
            node[rows] = np.where(go_left, self.left_[here], self.right_[here])
        return node

    def predict_proba(self, X) -> np.ndarray:
        """Class distribution of the leaf each row reaches."""
        leaves = self.apply(X)  # checks the fit first
        return self.leaf_proba_[leaves]

    def predict(self, X):
        """The first class whose leaf probability exceeds the others by > 1e-6 (Weka's choice)."""
        proba = self.predict_proba(X)
        best = np.zeros(len(proba), dtype=np.intp)
        top = np.full(len(proba), -1.0)
        for c in range(proba.shape[1]):
            better = proba[:, c] - top > SMALL
            best[better], top[better] = c, proba[better, c]
        return self.classes_[best]

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        tags.input_tags.allow_nan = False
        return tags


def _refuse_nan(X: np.ndarray, estimator: C45Classifier) -> None:
    """NaN is refused, naming the first column with one (J48's fractional instances are not done)."""
    bad = np.flatnonzero(np.isnan(X).any(axis=0))
    if len(bad):
        names = getattr(estimator, "feature_names_in_", None)
        name = str(names[bad[0]]) if names is not None else f"x{bad[0]}"
        raise ValueError(
            f"C45Classifier does not take missing values (NaN): column {name!r} has "
            f"{int(np.isnan(X[:, bad[0]]).sum())}; impute or drop them first (Weka's J48 would split "
            "such rows fractionally, which this implementation does not do)")
