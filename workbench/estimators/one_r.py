"""OneR: Holte's one-attribute rule learner, as Weka's ``weka.classifiers.rules.OneR`` builds it.

References
----------
R. C. Holte, "Very simple classification rules perform well on most commonly used datasets",
Machine Learning 11:63-91, 1993 (the 1R algorithm and its minimum bucket size, ``SMALL``).

Weka 3.6 ``OneR.newNumericRule`` / ``OneR.newRule`` / ``OneR.buildClassifier`` — the behaviour
matched here (checked against Weka 3.6.14 output, see ``tests/fixtures/weka/README.md``):

1. Instances with a missing value of the attribute are set aside; their class counts form the
   ``?`` branch, whose class is the first most frequent one (no branch if there are none).
2. The others are sorted by value (stable sort). A bucket is grown one instance at a time until
   the class of the instance just added has ``min_bucket_size`` members in the bucket (or the data
   runs out); it then keeps growing while the next instance has that same class, and then while
   the next value equals the last one (a break point never splits tied values).
3. The bucket's class is its most frequent class; a tie is won by the class that closed the
   bucket, otherwise by the first class in order. If the previous bucket's class is also a
   most-frequent class of this bucket, the two buckets merge (the previous class is kept).
4. Break points are midpoints between the last value of a bucket and the first of the next;
   a value ``v`` falls in bucket ``i`` when ``breakpoints[i-1] <= v < breakpoints[i]``.
5. The rule's score is its number of correctly classified training instances (bucket majorities
   plus the ``?`` branch majority). The attribute with the highest score wins; ties go to the
   first attribute.
"""

from __future__ import annotations

from bisect import bisect_left
from collections.abc import Sequence
from dataclasses import dataclass
from numbers import Integral

import numpy as np
from sklearn.base import BaseEstimator, ClassifierMixin
from sklearn.utils.multiclass import check_classification_targets
from sklearn.utils.validation import check_is_fitted, validate_data

from workbench.estimators._classes import encode_classes


@dataclass(frozen=True)
class OneRRule:
    """The one-attribute rule a :class:`OneRClassifier` learned (or would learn) for one feature.

    Attributes
    ----------
    feature : str
        Name of the attribute (``x<j>`` when the training data had no column names).
    feature_index : int
        Column index of the attribute.
    breakpoints : ndarray of shape (n_buckets - 1,)
        Increasing break points; bucket ``i`` holds ``breakpoints[i-1] <= v < breakpoints[i]``.
    bucket_classes : ndarray of shape (n_buckets,)
        Class label predicted by each bucket.
    missing_class : label or None
        Class predicted for a missing value; ``None`` when training had no missing value (a
        missing value then gets the first class, as Weka does).
    n_correct : int
        Training instances the rule classifies correctly.
    n_samples : int
        Training instances seen.
    """

    feature: str
    feature_index: int
    breakpoints: np.ndarray
    bucket_classes: np.ndarray
    missing_class: object
    n_correct: int
    n_samples: int

    @property
    def accuracy(self) -> float:
        """Training accuracy ``n_correct / n_samples``."""
        return self.n_correct / self.n_samples

    def __str__(self) -> str:
        """Weka's layout: ``name:`` then one ``\\t< b\\t-> class`` line per bucket."""
        lines = [f"{self.feature}:"]
        n_buckets = len(self.bucket_classes)
        for v, label in enumerate(self.bucket_classes):
            if v < n_buckets - 1:
                condition = f"< {java_double_str(self.breakpoints[v])}"
            elif v > 0:
                condition = f">= {java_double_str(self.breakpoints[v - 1])}"
            else:
                condition = "not ?"
            lines.append(f"\t{condition}\t-> {label}")
        if self.missing_class is not None:
            lines.append(f"\t?\t-> {self.missing_class}")
        lines.append(f"({self.n_correct}/{self.n_samples} instances correct)")
        return "\n".join(lines) + "\n"


def java_double_str(value: float) -> str:
    """Format a float as Java's ``Double.toString`` does (how Weka prints break points)."""
    value = float(value)
    if value == 0.0 or 1e-3 <= abs(value) < 1e7:
        return repr(value)
    shortest = np.format_float_scientific(value, unique=True, trim="0", exp_digits=1)
    mantissa, exponent = shortest.split("e")
    if "." not in mantissa:
        mantissa += ".0"
    elif mantissa.endswith("."):
        mantissa += "0"
    return f"{mantissa}E{int(exponent)}"


@dataclass(frozen=True)
class _IndexedRule:
    """A rule in class-index space (what the fitting loop produces)."""

    breakpoints: np.ndarray
    bucket_classes: np.ndarray  # class indices
    missing_class: int  # -1: no missing value seen
    n_correct: int


def _numeric_rule(x: np.ndarray, y: np.ndarray, n_classes: int, min_bucket_size: int) -> _IndexedRule | None:
    """Build Weka's OneR rule for one numeric attribute (``None`` if every value is missing).

    ``y`` holds class indices. Runs one Python iteration per bucket (not per instance): the end
    of each growth phase is found with precomputed occurrence positions, runs and tie groups.
    """
    missing = np.isnan(x)
    missing_counts = np.bincount(y[missing], minlength=n_classes)
    x_valid = x[~missing]
    order = np.argsort(x_valid, kind="stable")
    xs = x_valid[order]
    ys = y[~missing][order]
    n = len(xs)
    if n == 0:
        return None

    # Plain Python lists: the loop below does a few scalar look-ups per bucket, where numpy's
    # per-call overhead would dominate.
    one_hot = np.zeros((n + 1, n_classes), dtype=np.int64)
    np.cumsum(np.eye(n_classes, dtype=np.int64)[ys], axis=0, out=one_hot[1:])
    cum = [one_hot[:, k].tolist() for k in range(n_classes)]
    positions = [np.flatnonzero(ys == k).tolist() for k in range(n_classes)]
    # run_end[p]: first index after the run of equal classes containing p; same for tied values.
    class_change = np.flatnonzero(ys[1:] != ys[:-1]) + 1
    value_change = np.flatnonzero(xs[1:] != xs[:-1]) + 1
    run_end = np.repeat(
        np.append(class_change, n), np.diff(np.concatenate(([0], class_change, [n])))
    ).tolist()
    value_end = np.repeat(
        np.append(value_change, n), np.diff(np.concatenate(([0], value_change, [n])))
    ).tolist()
    ys_list = ys.tolist()
    xs_list = xs.tolist()
    m = min_bucket_size
    classes = range(n_classes)

    bucket_classes: list[int] = []
    breakpoints: list[float] = []
    correct = 0
    i = 0
    while i < n:
        start = i
        # Growth phase 1: stop after the instance whose class reaches m members in the bucket.
        stop = n
        for pos in positions:
            k = bisect_left(pos, start) + m - 1
            if k < len(pos) and pos[k] < stop:
                stop = pos[k]
        i = stop + 1 if stop < n else n
        closing = ys_list[i - 1]
        # Phase 2: keep going while the class stays the same; phase 3: while the value is tied.
        if i < n and ys_list[i] == closing:
            i = run_end[i]
        if i < n and xs_list[i] == xs_list[i - 1]:
            i = value_end[i - 1]
        counts = [cum[k][i] - cum[k][start] for k in classes]
        top = max(counts)
        best = closing if counts[closing] == top else counts.index(top)
        merge = False
        if bucket_classes:
            previous = bucket_classes[-1]
            if counts[previous] == top:
                best = previous
            merge = best == previous
        correct += top
        point = (xs_list[i - 1] + xs_list[i]) / 2 if i < n else np.nan
        if merge:
            breakpoints[-1] = point
        else:
            bucket_classes.append(best)
            breakpoints.append(point)

    missing_class = int(np.argmax(missing_counts))
    if missing_counts[missing_class] == 0:
        missing_class = -1
    else:
        correct += int(missing_counts[missing_class])
    return _IndexedRule(
        breakpoints=np.asarray(breakpoints[:-1], dtype=float),
        bucket_classes=np.asarray(bucket_classes, dtype=np.intp),
        missing_class=missing_class,
        n_correct=correct,
    )


def _apply_rule(rule: _IndexedRule, x: np.ndarray) -> np.ndarray:
    """Class indices the rule predicts for the values ``x``."""
    bucket = np.searchsorted(rule.breakpoints, x, side="right")
    bucket = np.minimum(bucket, len(rule.bucket_classes) - 1)  # NaN sorts past the end
    predicted = rule.bucket_classes[bucket]
    # Weka predicts the first class for a missing value when training had none.
    predicted[np.isnan(x)] = max(rule.missing_class, 0)
    return predicted


class OneRClassifier(ClassifierMixin, BaseEstimator):
    """Holte's 1R: the best single-attribute rule over numeric features, as Weka builds it.

    Every feature is treated as numeric; ``NaN`` marks a missing value and gets its own ``?``
    branch. See the module docstring for the exact (Weka 3.6) bucketing procedure.

    Parameters
    ----------
    min_bucket_size : int, default=6
        Minimum number of instances of the majority class in a bucket (Weka's ``-B``, Holte's
        ``SMALL``). Must be >= 1.
    class_order : sequence or None, default=None
        Class order used for tie-breaks (Weka uses the ARFF declaration order). ``None`` sorts the
        labels, the scikit-learn convention.

    Attributes
    ----------
    classes_ : ndarray of shape (n_classes,)
    rule_ : OneRRule
        The chosen rule; ``str(rule_)`` prints it as Weka does.
    rules_ : list of OneRRule or None
        The rule built for every feature (``None`` for a feature whose training values are all
        missing; Weka skips such attributes).
    attribute_scores_ : ndarray of shape (n_features_in_,)
        Training accuracy of each feature's rule (``NaN`` for skipped features); the ranking
        Weka's ``OneRAttributeEval -D`` reports (as a percentage there).
    best_feature_index_ : int
    n_features_in_ : int
    feature_names_in_ : ndarray of str, only when X had string column names
    """

    def __init__(self, min_bucket_size: int = 6, class_order: Sequence | None = None):
        self.min_bucket_size = min_bucket_size
        self.class_order = class_order

    def fit(self, X, y):
        """Build one rule per feature and keep the most accurate on the training data."""
        if (
            not isinstance(self.min_bucket_size, Integral)
            or isinstance(self.min_bucket_size, bool)
            or self.min_bucket_size < 1
        ):
            raise ValueError(f"min_bucket_size must be an integer >= 1; received {self.min_bucket_size!r}")
        X, y = validate_data(self, X, y, ensure_all_finite="allow-nan", dtype=np.float64)
        check_classification_targets(y)
        self.classes_, y_index = encode_classes(y, self.class_order)
        n_classes = len(self.classes_)
        names = (
            [str(name) for name in self.feature_names_in_]
            if hasattr(self, "feature_names_in_")
            else [f"x{j}" for j in range(X.shape[1])]
        )
        indexed: list[_IndexedRule | None] = []
        self.rules_ = []
        for j in range(X.shape[1]):
            rule = _numeric_rule(X[:, j], y_index, n_classes, int(self.min_bucket_size))
            indexed.append(rule)
            self.rules_.append(None if rule is None else self._public_rule(rule, names[j], j, len(y)))
        scores = np.array([np.nan if r is None else r.n_correct for r in indexed], dtype=float)
        if np.all(np.isnan(scores)):
            raise ValueError("X has no feature with a non-missing value; OneR needs at least one")
        # First attribute with the highest score wins (Weka replaces the rule only on '>').
        self.best_feature_index_ = int(np.nanargmax(scores))
        self.attribute_scores_ = scores / len(y)
        self._indexed_rule = indexed[self.best_feature_index_]
        self.rule_ = self.rules_[self.best_feature_index_]
        return self

    def _public_rule(self, rule: _IndexedRule, name: str, index: int, n_samples: int) -> OneRRule:
        return OneRRule(
            feature=name,
            feature_index=index,
            breakpoints=rule.breakpoints,
            bucket_classes=self.classes_[rule.bucket_classes],
            missing_class=None if rule.missing_class < 0 else self.classes_[rule.missing_class],
            n_correct=rule.n_correct,
            n_samples=n_samples,
        )

    def _predict_index(self, X) -> np.ndarray:
        check_is_fitted(self)
        X = validate_data(self, X, reset=False, ensure_all_finite="allow-nan", dtype=np.float64)
        return _apply_rule(self._indexed_rule, X[:, self.best_feature_index_])

    def predict(self, X):
        """Apply the chosen rule to ``X``."""
        index = self._predict_index(X)
        return self.classes_[index]

    def predict_proba(self, X):
        """One-hot probabilities of :meth:`predict` (a rule gives no graded confidence)."""
        index = self._predict_index(X)
        proba = np.zeros((len(index), len(self.classes_)))
        proba[np.arange(len(index)), index] = 1.0
        return proba

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        tags.input_tags.allow_nan = True
        # A single-attribute rule is a baseline; sklearn's generic accuracy bar does not apply.
        tags.classifier_tags.poor_score = True
        return tags
