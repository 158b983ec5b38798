"""C4.5's tree: growing, collapsing and pessimistic pruning with subtree raising, as Weka's J48.

The growing, collapsing and pruning steps of :class:`workbench.estimators.c45.C45Classifier`
(Weka 3.6: ``C45ModelSelection.selectModel``, ``ClassifierTree.buildTree``,
``C45PruneableClassifierTree.collapse`` / ``prune`` / ``newDistribution``):

- **Growing.** A node becomes a leaf when it holds fewer than ``2 * min_obj`` instances or one
  class only. Otherwise every column's best binary split is found
  (:func:`~workbench.estimators.c45_split.best_numeric_split`); among the columns whose gain is
  at least the average gain minus 1e-3, the first with the largest gain ratio (larger by more
  than 1e-6) wins, and no split is made when that ratio is 0. The threshold is then moved down
  to the largest value of the column in the *whole* training set that does not exceed it
  (``C45Split.setSplitPoint``); ``x <= threshold`` goes left.
- **Collapsing.** A subtree whose leaves misclassify no fewer training instances (within 1e-3)
  than its root would as a leaf becomes that leaf.
- **Pruning**, bottom-up: with ``E(n, e) = e + added_errors(n, e, CF)`` summed over leaves, a node
  becomes a leaf when ``E(leaf) <= E(subtree) + 0.1`` and ``E(leaf) <= E(largest branch) + 0.1``,
  where the largest branch (the son with most instances, the last one on a tie) is evaluated on
  *all* the node's instances. Else, when ``E(largest branch) <= E(subtree) + 0.1``, that branch
  replaces the node (subtree raising), its class counts are recomputed from the node's instances
  and the node is pruned again.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from workbench.estimators.c45_errors import added_errors
from workbench.estimators.c45_split import (
    SMALL,
    best_sorted_split,
    goes_left,
    n_log_n_table,
    prior_entropy,
    weka_split_point,
)


@dataclass
class Node:
    """One node of the tree; ``rows`` are the training rows that reach it (``m_train``).

    Attributes
    ----------
    rows : ndarray of int
        Training row indices at the node.
    counts : ndarray of shape (n_classes,)
        Class counts of those rows (the node's distribution).
    feature : int
        Split column; -1 for a leaf.
    threshold : float
        ``x[feature] <= threshold`` goes to ``children[0]``.
    children : list of Node
        Empty for a leaf.
    empty : bool
        Weka's ``m_isEmpty``: a leaf grown from no instance (its parent's distribution answers).
    estimate : float or None
        Cached pessimistic error estimate of the node as a leaf (``None``: not computed yet).
    """

    rows: np.ndarray
    counts: np.ndarray
    feature: int = -1
    threshold: float = 0.0
    children: list[Node] = field(default_factory=list)
    empty: bool = False
    estimate: float | None = None

    @property
    def is_leaf(self) -> bool:
        return not self.children


def _counts(codes: np.ndarray, n_classes: int) -> np.ndarray:
    return np.bincount(codes, minlength=n_classes).astype(np.float64)


def _n_incorrect(counts: np.ndarray) -> float:
    # Distribution.maxClass keeps the first class exceeding the running max by > 1e-6; for whole
    # counts (no instance weights here) that is the first maximum.
    return float(counts.sum() - counts.max())


@dataclass(frozen=True)
class GrowSettings:
    """What growing needs besides the rows: the training data (in training order), each column's
    distinct values (sorted) and ``-M``."""

    X: np.ndarray
    codes: np.ndarray
    n_classes: int
    min_obj: int
    distinct: tuple[np.ndarray, ...]


def grow(settings: GrowSettings, rows: np.ndarray) -> Node:
    """Grow the unpruned tree on ``rows`` (``ClassifierTree.buildTree``, iteratively).

    Each column is sorted once, at the root; a node holds, per column, its rows in that column's
    order with their values and class codes, and a split partitions them (stably), so no node
    sorts or gathers from the full table again.
    """
    X, codes, k = settings.X, settings.codes, settings.n_classes
    nlogn = n_log_n_table(len(rows))
    columns = []
    for j in range(X.shape[1]):
        ordered = rows[np.argsort(X[rows, j], kind="stable")]
        columns.append((ordered, np.ascontiguousarray(X[ordered, j]), codes[ordered]))
    root = Node(rows=rows, counts=_counts(codes[rows], k))
    side = np.zeros(len(X), dtype=bool)
    stack = [(root, columns)]
    while stack:
        node, columns = stack.pop()
        split = _select(settings, node, columns, nlogn)
        if split is None:
            node.empty = abs(float(node.counts.sum())) < SMALL
            continue
        node.feature, node.threshold = split
        ordered, values, _ = columns[node.feature]
        side[ordered] = goes_left(values, node.threshold)
        halves: list[list[tuple[np.ndarray, np.ndarray, np.ndarray]]] = [[], []]
        for ordered, values, column_codes in columns:
            left = side[ordered]
            right = ~left
            halves[0].append((ordered[left], values[left], column_codes[left]))
            halves[1].append((ordered[right], values[right], column_codes[right]))
        for half in halves:
            child = Node(rows=half[0][0], counts=_counts(half[0][2], k))
            node.children.append(child)
            stack.append((child, half))
    return root


def _select(settings: GrowSettings, node: Node, columns: list[tuple[np.ndarray, np.ndarray, np.ndarray]],
            nlogn: np.ndarray) -> tuple[int, float] | None:
    """``C45ModelSelection.selectModel`` for numeric columns without missing values."""
    total = float(node.counts.sum())
    if 2 * settings.min_obj - total > SMALL or abs(total - node.counts.max()) < SMALL:
        return None
    whole = node.counts.astype(np.intp)
    prior = prior_entropy(node.counts)
    splits = [best_sorted_split(values, column_codes, settings.n_classes, settings.min_obj, nlogn, whole, prior)
              for _, values, column_codes in columns]
    found = [s for s in splits if s is not None]
    if not found:
        return None
    average = 0.0
    for s in found:
        average += s.gain
    average /= len(found)
    best_j, best_ratio = -1, 0.0
    for j, s in enumerate(splits):
        if s is not None and s.gain >= average - 1e-3 and s.ratio - best_ratio > SMALL:
            best_j, best_ratio = j, s.ratio
    if best_j < 0 or abs(best_ratio) < SMALL:
        return None
    return best_j, weka_split_point(settings.X[:, best_j], splits[best_j].threshold, settings.distinct[best_j])


def collapse(node: Node) -> None:
    """Turn subtrees that do not reduce the training errors into leaves (``collapse``).

    Top-down, as Weka: a subtree's training errors do not change when another branch collapses,
    so they are summed once, bottom-up, before the pass.
    """
    errors: dict[int, float] = {}

    def subtree_errors(n: Node) -> float:  # getTrainingErrors
        errors[id(n)] = (_n_incorrect(n.counts) if n.is_leaf
                         else sum(subtree_errors(child) for child in n.children))
        return errors[id(n)]

    subtree_errors(node)
    stack = [node]
    while stack:
        n = stack.pop()
        if n.is_leaf:
            continue
        if errors[id(n)] >= _n_incorrect(n.counts) - 1e-3:
            _make_leaf(n)
        else:
            stack.extend(n.children)


def _make_leaf(node: Node) -> None:
    node.children = []
    node.feature = -1
    node.threshold = 0.0


def estimated_errors_for(counts: np.ndarray, confidence: float) -> float:
    """``e + added_errors(n, e, CF)`` of a class distribution; 0 when it is empty."""
    total = float(counts.sum())
    if abs(total) < SMALL:
        return 0.0
    wrong = _n_incorrect(counts)
    return wrong + added_errors(total, wrong, confidence)


def estimated_errors(node: Node, confidence: float) -> float:
    """Pessimistic errors of the subtree: the sum over its leaves (``getEstimatedErrors``)."""
    if node.is_leaf:
        if node.estimate is None:  # cached until redistribute changes the counts
            node.estimate = estimated_errors_for(node.counts, confidence)
        return node.estimate
    return sum(estimated_errors(child, confidence) for child in node.children)


def branch_errors(node: Node, rows: np.ndarray, X: np.ndarray, codes: np.ndarray, n_classes: int,
                  confidence: float) -> float:
    """Pessimistic errors of the subtree if ``rows`` went down it (``getEstimatedErrorsForBranch``)."""
    if node.is_leaf:
        return estimated_errors_for(_counts(codes[rows], n_classes), confidence)
    go_left = goes_left(X[rows, node.feature], node.threshold)
    return (branch_errors(node.children[0], rows[go_left], X, codes, n_classes, confidence)
            + branch_errors(node.children[1], rows[~go_left], X, codes, n_classes, confidence))


def redistribute(node: Node, rows: np.ndarray, X: np.ndarray, codes: np.ndarray, n_classes: int) -> None:
    """Send ``rows`` down the subtree and recompute every node's counts (``newDistribution``)."""
    node.rows = rows
    node.counts = _counts(codes[rows], n_classes)
    node.estimate = None
    if node.is_leaf:
        if abs(float(node.counts.sum())) >= SMALL:
            node.empty = False
        return
    go_left = goes_left(X[rows, node.feature], node.threshold)
    redistribute(node.children[0], rows[go_left], X, codes, n_classes)
    redistribute(node.children[1], rows[~go_left], X, codes, n_classes)


def prune(node: Node, X: np.ndarray, codes: np.ndarray, n_classes: int, confidence: float,
          subtree_raising: bool) -> None:
    """C4.5's pessimistic pruning with (optional) subtree raising (``prune``)."""
    if node.is_leaf:
        return
    for child in node.children:
        prune(child, X, codes, n_classes, confidence, subtree_raising)
    sizes = [float(child.counts.sum()) for child in node.children]
    largest, top = -1, 0.0
    for i, size in enumerate(sizes):  # Distribution.maxBag: the last maximum (grOrEq)
        if top - size < SMALL or size >= top:
            largest, top = i, size
    if subtree_raising:
        err_branch = branch_errors(node.children[largest], node.rows, X, codes, n_classes, confidence)
    else:
        err_branch = np.finfo(np.float64).max
    err_leaf = estimated_errors_for(node.counts, confidence)
    err_tree = estimated_errors(node, confidence)
    if _sm_or_eq(err_leaf, err_tree + 0.1) and _sm_or_eq(err_leaf, err_branch + 0.1):
        _make_leaf(node)
        return
    if _sm_or_eq(err_branch, err_tree + 0.1):
        raised = node.children[largest]
        node.children, node.feature, node.threshold = raised.children, raised.feature, raised.threshold
        redistribute(node, node.rows, X, codes, n_classes)
        prune(node, X, codes, n_classes, confidence, subtree_raising)


def _sm_or_eq(a: float, b: float) -> bool:
    return a - b < SMALL or a <= b


def count_nodes(node: Node) -> tuple[int, int]:
    """``(size, leaves)`` as Weka prints them (``Size of the tree``, ``Number of Leaves``)."""
    if node.is_leaf:
        return 1, 1
    size, leaves = 1, 0
    for child in node.children:
        s, n_leaves = count_nodes(child)
        size, leaves = size + s, leaves + n_leaves
    return size, leaves
