"""OneR: Holte's one-attribute rule learner, as Weka's ``weka.classifiers.rules.OneR`` builds it.

References
----------
R. C. Holte, "Very simple classification rules perform well on most commonly used datasets",
Machine Learning 11:63-91, 1993 (the 1R algorithm and its minimum bucket size, ``SMALL``).

Weka 3.6.14 ``OneR.newNumericRule`` / ``OneR.newRule`` / ``OneR.buildClassifier`` (class revision
9918) — the procedure matched here, checked against the real Weka (``tests/selection/test_weka_*.py``):

1. Instances with a missing value of the attribute are set aside; their class counts form the
   ``?`` branch, whose class is the first most frequent one (no branch if there are none).
2. The rest is sorted by value and one class distribution is built per *distinct* value (so the
   result does not depend on row order or on how the sort orders ties).
3. First pass, left to right: the current interval absorbs the next distinct value when both
   have the same majority class (``Utils.maxIndex``: the first maximum in declared class order)
   or when the interval's majority count is below ``min_bucket_size`` (``-B``).
4. The rule's score is the sum of the first-pass intervals' majority counts (plus the ``?``
   branch majority). Second pass: adjacent intervals with the same majority class merge.
5. Break points are midpoints ``(a + b) / 2`` between the last value of an interval and the
   first of the next; a value ``v`` falls in interval ``i`` when
   ``breakpoints[i-1] <= v < breakpoints[i]``. The attribute with the highest score wins; ties
   go to the first attribute; an attribute whose values are all missing is skipped.

This differs from Holte's instance-by-instance bucket growth, which older project versions used.
"""

from __future__ import annotations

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
    """Build Weka 3.6's OneR rule for one numeric attribute (``None`` if every value is missing).

    ``y`` holds class indices. One compiled iteration per first-pass interval: the end of each
    interval is found on cumulative class counts over the distinct values (see module docstring).
    """
    missing = np.isnan(x)
    missing_counts = np.bincount(y[missing], minlength=n_classes)
    if missing.all():
        return None
    # One class distribution per distinct value, in increasing order of value.
    values, value_index = np.unique(x[~missing], return_inverse=True)
    n_values = len(values)
    cells = np.bincount(value_index * n_classes + y[~missing], minlength=n_values * n_classes)
    dist = cells.reshape(n_values, n_classes)
    cum = np.zeros((n_values + 1, n_classes), dtype=np.int64)
    np.cumsum(dist, axis=0, out=cum[1:])
    # Majority class of each single value (first maximum) and the last index of its run.
    value_class = dist.argmax(axis=1)
    change = np.flatnonzero(value_class[1:] != value_class[:-1])
    run_last = np.repeat(np.append(change, n_values - 1), np.diff(np.concatenate(([-1], change, [n_values - 1]))))
    # Pass 1: an interval absorbs the next value while its majority count is below B, then
    # while the next value has the same majority class (compiled: one_r_intervals' docstring).
    # lazy: numba's import (~0.4 s) is paid on the first OneR fit, not at start-up
    from workbench.estimators.one_r_intervals import first_pass

    ends_arr = first_pass(cum, value_class, run_last, min_bucket_size).astype(np.intp)
    starts_arr = np.concatenate(([0], ends_arr[:-1] + 1))
    interval_dist = cum[ends_arr + 1] - cum[starts_arr]
    interval_class = interval_dist.argmax(axis=1)
    correct = int(interval_dist.max(axis=1).sum())
    # Pass 2: adjacent intervals with the same majority class merge.
    keep = np.append(interval_class[1:] != interval_class[:-1], True)
    boundary = ends_arr[keep][:-1]
    breakpoints = (values[boundary] + values[boundary + 1]) / 2.0

    missing_class = int(np.argmax(missing_counts))
    if missing_counts[missing_class] == 0:
        missing_class = -1
    else:
        correct += int(missing_counts[missing_class])
    return _IndexedRule(
        breakpoints=breakpoints,
        bucket_classes=interval_class[keep].astype(np.intp),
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
        self._indexed_rules = indexed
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

    def predict_with_feature(self, X, feature_index: int):
        """Predict with the rule of feature ``feature_index`` instead of the chosen one.

        What OneR trained on that column alone would predict (the rule of a column depends on
        that column only); :func:`workbench.selection.one_r_scores` uses it to score every
        attribute with one fit per fold.
        """
        check_is_fitted(self)
        X = validate_data(self, X, reset=False, ensure_all_finite="allow-nan", dtype=np.float64)
        rule = self._indexed_rules[feature_index]
        if rule is None:
            raise ValueError(f"feature {feature_index} had only missing values in training; it has no rule")
        return self.classes_[_apply_rule(rule, X[:, feature_index])]

    def predict_each_feature(self, X) -> np.ndarray:
        """Labels each feature's own rule predicts, shape ``(n_samples, n_features_in_)``.

        Column ``j`` is :meth:`predict_with_feature` ``(X, j)``, with ``X`` validated once for
        all columns (:func:`workbench.selection.one_r_scores` scores every attribute per fold).
        """
        check_is_fitted(self)
        X = validate_data(self, X, reset=False, ensure_all_finite="allow-nan", dtype=np.float64)
        codes = np.empty(X.shape, dtype=np.intp)
        for j, rule in enumerate(self._indexed_rules):
            if rule is None:
                raise ValueError(f"feature {j} had only missing values in training; it has no rule")
            codes[:, j] = _apply_rule(rule, X[:, j])
        return self.classes_[codes]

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
