"""Random forests grown by oneDAL, held as plain scikit-learn forests.

Why not scikit-learn's own forest: on the single-wheel table (12,576 rows x 4 features, 3 classes)
a 100-tree forest is ~2.5 CPU s per fit and was two thirds of the workbench's time in the Weka
comparison of issue #22. Intel's ``scikit-learn-intelex`` (``sklearnex``, Apache-2.0) grows the
same kind of forest (bootstrap samples, ``max_features`` candidate features per split, fully grown
Gini/MSE trees) in oneDAL; its one difference is that split thresholds are searched on at most
``max_bins`` = 256 quantile bins per feature instead of every distinct value, so the trees and
their predictions differ from scikit-learn's on the same seed, while the accuracy stays within
fold noise (``tests/bench/bench_weka.py`` puts it beside Weka's RandomForest).

The fitted estimator is nevertheless an ordinary :class:`sklearn.ensemble.RandomForestClassifier`
(a subclass that only overrides ``fit``): oneDAL's model is converted to scikit-learn
``DecisionTree*`` estimators once, after the fit, and the oneDAL object is dropped. Everything
downstream -- ``predict_proba`` (the mean of the trees' class frequencies, equal to oneDAL's own
prediction to rounding: tested), feature importances, the safe model file (skops), the online
fast path and the ONNX export -- sees scikit-learn trees only, and no oneDAL state is ever
serialised. ``sklearnex`` is imported directly (no ``patch_sklearn``): nothing else in the
process changes.

Parameters are scikit-learn's; any setting oneDAL does not support makes ``sklearnex`` fall back
to scikit-learn's own algorithm (documented behaviour of ``sklearnex``), so a fit never fails
because of the accelerator.
"""

from __future__ import annotations

from typing import Any

from sklearn.ensemble import RandomForestClassifier, RandomForestRegressor

__all__ = ["OneDALRandomForestClassifier", "OneDALRandomForestRegressor"]

#: Fitted attributes copied from the ``sklearnex`` forest (its ``estimators_`` property performs
#: the conversion to scikit-learn trees).
_SHARED = ("estimators_", "estimator_", "n_outputs_", "n_features_in_", "feature_names_in_",
           "oob_score_", "oob_prediction_", "oob_decision_function_")
_CLASSIFIER = ("classes_", "n_classes_")


def _copy_fitted(target: Any, fast: Any, names: tuple[str, ...]) -> None:
    for name in names:
        if hasattr(fast, name):
            setattr(target, name, getattr(fast, name))


class OneDALRandomForestClassifier(RandomForestClassifier):
    """:class:`~sklearn.ensemble.RandomForestClassifier` whose trees oneDAL grows (see module doc).

    Same parameters as scikit-learn's; ``n_jobs`` bounds oneDAL's threads as it does
    scikit-learn's workers.
    """

    def fit(self, X: Any, y: Any, sample_weight: Any = None) -> OneDALRandomForestClassifier:
        from sklearnex.ensemble import RandomForestClassifier as FastForest  # import cost: only when fitting

        fast = FastForest(**self.get_params()).fit(X, y, sample_weight=sample_weight)
        _copy_fitted(self, fast, _SHARED + _CLASSIFIER)
        return self


class OneDALRandomForestRegressor(RandomForestRegressor):
    """:class:`~sklearn.ensemble.RandomForestRegressor` whose trees oneDAL grows (see module doc)."""

    def fit(self, X: Any, y: Any, sample_weight: Any = None) -> OneDALRandomForestRegressor:
        shape = getattr(y, "shape", ())  # no array function on array-likes (scikit-learn's estimator checks)
        if len(shape) == 2 and shape[1] > 1:
            # oneDAL grows single-output forests only: sklearnex falls back to scikit-learn's own fit for a
            # multi-output target (the rover study's slip_x, slip_y). Going there directly gives the same
            # forest (tested) without sklearnex's import (~0.5 s per worker process) and dispatch.
            return super().fit(X, y, sample_weight=sample_weight)
        from sklearnex.ensemble import RandomForestRegressor as FastForest

        fast = FastForest(**self.get_params()).fit(X, y, sample_weight=sample_weight)
        _copy_fitted(self, fast, _SHARED)
        return self
