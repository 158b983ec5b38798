"""ZeroR: the majority-class baseline (Weka's ``weka.classifiers.rules.ZeroR``)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from sklearn.base import BaseEstimator, ClassifierMixin
from sklearn.utils.multiclass import check_classification_targets
from sklearn.utils.validation import _check_sample_weight, check_is_fitted, validate_data

from workbench.estimators._classes import encode_classes


class ZeroRClassifier(ClassifierMixin, BaseEstimator):
    """Predict the most frequent training class, whatever the features say.

    The baseline every learner must beat for a problem to count as learnable (Sarkar, Table I).

    Parameters
    ----------
    class_order : sequence or None, default=None
        Order of the classes; the majority tie is broken in favour of the first class in this
        order, as Weka does with the ARFF declaration order (``Utils.maxIndex``). ``None`` uses
        the sorted labels (the scikit-learn convention).
    laplace : bool, default=False
        ``False``: ``predict_proba`` returns the training class frequencies ``n_k / n``.
        ``True``: returns Weka's Laplace-smoothed estimate ``(n_k + 1) / (n + K)`` (Weka's ZeroR
        starts every class count at 1). The predicted class is the same either way.

    Attributes
    ----------
    classes_ : ndarray of shape (n_classes,)
    class_counts_ : ndarray of shape (n_classes,)
        (Weighted) training count per class, without smoothing.
    class_prior_ : ndarray of shape (n_classes,)
        What ``predict_proba`` returns for every row.
    majority_class_ : label
    n_features_in_ : int
    feature_names_in_ : ndarray of str, only when X had string column names
    """

    def __init__(self, class_order: Sequence | None = None, laplace: bool = False):
        self.class_order = class_order
        self.laplace = laplace

    def fit(self, X, y, sample_weight=None):
        """Count the classes of ``y``; ``X`` is only validated (ZeroR ignores it)."""
        if not isinstance(self.laplace, bool | np.bool_):
            raise ValueError(f"laplace must be True or False; received {self.laplace!r}")
        X, y = validate_data(self, X, y, ensure_all_finite="allow-nan")
        check_classification_targets(y)
        sample_weight = _check_sample_weight(sample_weight, X)
        self.classes_, y_index = encode_classes(y, self.class_order)
        self.class_counts_ = np.bincount(y_index, weights=sample_weight, minlength=len(self.classes_))
        counts = self.class_counts_ + 1.0 if self.laplace else self.class_counts_
        self.class_prior_ = counts / counts.sum()
        # np.argmax returns the first maximum: Weka's "first class in order" tie-break.
        self.majority_class_ = self.classes_[int(np.argmax(self.class_counts_))]
        return self

    def predict(self, X):
        """Return the majority class for every row of ``X``."""
        check_is_fitted(self)
        X = validate_data(self, X, reset=False, ensure_all_finite="allow-nan")
        return np.full(X.shape[0], self.majority_class_, dtype=self.classes_.dtype)

    def predict_proba(self, X):
        """Return ``class_prior_`` for every row of ``X``."""
        check_is_fitted(self)
        X = validate_data(self, X, reset=False, ensure_all_finite="allow-nan")
        return np.tile(self.class_prior_, (X.shape[0], 1))

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        tags.input_tags.allow_nan = True
        # The majority-class baseline ignores X by design; sklearn's accuracy bar cannot apply.
        tags.classifier_tags.poor_score = True
        return tags
