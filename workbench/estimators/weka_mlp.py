"""Weka 3.6's ``MultilayerPerceptron`` at its defaults (``-L 0.3 -M 0.2 -N 500 -V 0 -S 0 -E 20 -H a``).

What Weka's ``buildClassifier`` does, step by step, and so this estimator:

1. ``random = new java.util.Random(seed)`` (:class:`~workbench.estimators.java_random.JavaRandom`);
   the training rows are shuffled once with it (``Instances.randomize``) and trained in that order
   in every epoch.
2. Each attribute is normalised to [-1, 1] by the training range: ``(x - base) / range`` with
   ``base = (max + min) / 2`` and ``range = (max - min) / 2`` (``x - base`` for a constant
   column); a missing value (NaN) enters the network as 0. The same map is applied at prediction.
3. The network: one output sigmoid unit per declared class, then ``a = (attributes + classes) / 2``
   (integer division) hidden sigmoid units, every input to every hidden unit, every hidden unit to
   every output. Each weight starts at ``random.nextDouble() * 0.1 - 0.05``, drawn in Weka's order:
   the output units' biases, the hidden units' biases, then input by input its weights to each
   hidden unit, then hidden unit by hidden unit its weights to each output.
4. ``n_epochs`` passes of per-row back-propagation with learning rate 0.3 and momentum 0.2
   (:mod:`workbench.estimators.weka_mlp_kernel`, in Java's floating-point order). If an epoch's
   error becomes infinite or NaN, Weka restarts from step 1 with half the learning rate (``-R``
   off: it gives up); so does this estimator.
5. A row's class distribution is the output units' values divided by their sum (ZeroR's
   distribution -- class counts plus one -- when the sum is 0); the predicted class is the first
   largest.

So the same rows in the same order, the same seed and the same declared class order give Weka's
network: ``tests/estimators/test_weka_mlp_weka.py`` compares the trained weights with the ones the
real Weka prints (and the predictions, row by row). One source of difference remains: Java's
``Math.exp`` and the C library's ``exp`` may differ in the last bit on some arguments; such a
difference stays at the 1e-16 level per step, and the tests measure how far it carries.

Left out: numeric (regression) targets, nominal attributes (NominalToBinary; a non-numeric column
is refused), several hidden layers, the validation set (``-V``, ``-E``), the GUI, instance
weights. ``class_order`` gives Weka's declared class order (default: sorted labels); it decides
which output unit gets which random weights, so it matters beyond tie-breaks.
"""

from __future__ import annotations

from collections.abc import Sequence
from numbers import Integral, Real

import numpy as np
from sklearn.base import BaseEstimator, ClassifierMixin
from sklearn.utils._param_validation import Interval, StrOptions
from sklearn.utils.multiclass import check_classification_targets
from sklearn.utils.validation import check_is_fitted, validate_data

from workbench.estimators._classes import encode_classes
from workbench.estimators.java_random import JavaRandom
from workbench.estimators.numeric_input import refuse_non_numeric
from workbench.estimators.weka_mlp_kernel import outputs, train

#: Weka's wildcards for the hidden layer size (``-H``).
HIDDEN_WILDCARDS = ("a", "i", "o", "t")
#: Weka refuses to halve the learning rate below this (``Utils.SMALL``).
_SMALL = 1e-6


class WekaMLPClassifier(ClassifierMixin, BaseEstimator):
    """One-hidden-layer perceptron trained as Weka's ``MultilayerPerceptron`` trains it.

    Parameters
    ----------
    learning_rate : float, default 0.3
        Back-propagation learning rate (Weka's ``-L``), > 0.
    momentum : float, default 0.2
        Momentum (``-M``), in [0, 1).
    n_epochs : int, default 500
        Passes over the training rows (``-N``), >= 1.
    hidden : {"a", "i", "o", "t"} or int, default "a"
        Hidden units (``-H``, one layer): ``a`` = (attributes + classes) // 2, ``i`` = attributes,
        ``o`` = classes, ``t`` = attributes + classes, or a number >= 1.
    random_state : int, default 0
        Seed of the ``java.util.Random`` that shuffles the rows and draws the weights (``-S``).
    normalize_attributes : bool, default True
        Normalise the attributes to [-1, 1] (Weka without ``-I``).
    decay : bool, default False
        Divide the learning rate by the epoch number (``-D``).
    reset : bool, default True
        Restart with half the learning rate when training diverges (Weka without ``-R``).
    class_order : sequence, optional
        Declared class order (Weka's ARFF order): output unit ``c`` is class ``class_order[c]``;
        default: sorted labels.

    Attributes
    ----------
    classes_ : ndarray of shape (n_classes,)
    n_features_in_ : int
    attribute_base_, attribute_range_ : ndarray of shape (n_features_in_,)
        The normalisation (step 2 of the module docstring).
    hidden_weights_ : ndarray of shape (n_hidden, n_features_in_ + 1)
        Each hidden unit's weights, bias first (Weka's "Threshold"), then one per attribute.
    output_weights_ : ndarray of shape (n_classes, n_hidden + 1)
        Each output unit's weights, bias first, then one per hidden unit.
    learning_rate_ : float
        The learning rate the final network was trained with (lower than ``learning_rate``
        after a reset).
    zero_r_proba_ : ndarray of shape (n_classes,)
        ZeroR's distribution (class counts + 1, normalised), for rows whose outputs are all 0.
    """

    #: Checked by ``workbench validate`` before any fit (:func:`workbench.evaluation.models.param_problem`) and in ``fit``.
    _parameter_constraints: dict = {
        "learning_rate": [Interval(Real, 0.0, None, closed="neither")],
        "momentum": [Interval(Real, 0.0, 1.0, closed="left")],
        "n_epochs": [Interval(Integral, 1, None, closed="left")],
        "hidden": [StrOptions(set(HIDDEN_WILDCARDS)), Interval(Integral, 1, None, closed="left")],
        "random_state": [Interval(Integral, None, None, closed="neither")],
        "normalize_attributes": ["boolean"],
        "decay": ["boolean"],
        "reset": ["boolean"],
        "class_order": [None, "array-like"],
    }

    def __init__(self, learning_rate: float = 0.3, momentum: float = 0.2, n_epochs: int = 500,
                 hidden: str | int = "a", random_state: int = 0, normalize_attributes: bool = True,
                 decay: bool = False, reset: bool = True, class_order: Sequence | None = None):
        self.learning_rate = learning_rate
        self.momentum = momentum
        self.n_epochs = n_epochs
        self.hidden = hidden
        self.random_state = random_state
        self.normalize_attributes = normalize_attributes
        self.decay = decay
        self.reset = reset
        self.class_order = class_order

    def _check_params(self) -> None:
        self._validate_params()  # the interval (0, inf) also keeps out an infinite rate Weka would halve forever

    def _n_hidden(self, n_attributes: int, n_classes: int) -> int:
        sizes = {"a": (n_attributes + n_classes) // 2, "i": n_attributes, "o": n_classes,
                 "t": n_attributes + n_classes}
        return sizes[self.hidden] if isinstance(self.hidden, str) else int(self.hidden)

    def fit(self, X, y):
        """Shuffle, normalise, initialise and train the network on ``X`` (numeric) and ``y``."""
        self._check_params()
        refuse_non_numeric(X, "WekaMLPClassifier")
        X, y = validate_data(self, X, y, dtype=np.float64, ensure_all_finite="allow-nan")
        check_classification_targets(y)
        self.classes_, codes = encode_classes(y, self.class_order)
        n_classes = len(self.classes_)
        counts = np.bincount(codes, minlength=n_classes) + 1.0
        self.zero_r_proba_ = counts / counts.sum()
        rate = float(self.learning_rate)
        while True:
            random = JavaRandom(int(self.random_state))
            order = random.shuffle_order(len(X))
            rows, row_codes = X[order], np.ascontiguousarray(codes[order], dtype=np.int64)
            self._normalisation(rows)
            inputs = self._normalised(rows)
            n_hidden = self._n_hidden(X.shape[1], n_classes)
            w_hidden, w_out = _initial_weights(random, X.shape[1], n_hidden, n_classes)
            if train(inputs, row_codes, w_hidden, w_out, rate, float(self.momentum), int(self.n_epochs),
                     bool(self.decay)):
                break
            if not self.reset:
                raise ValueError("the network cannot train (its error diverged); try a smaller learning_rate")
            if rate <= _SMALL:
                raise ValueError(f"the learning rate got too small ({rate} <= {_SMALL}) while restarting "
                                 "a diverging network")
            rate /= 2
        self.hidden_weights_, self.output_weights_, self.learning_rate_ = w_hidden, w_out, rate
        return self

    def _normalisation(self, X: np.ndarray) -> None:
        with np.errstate(invalid="ignore"):  # an all-NaN column: Weka's bounds are inf, its rows missing
            low = np.where(np.isnan(X), np.inf, X).min(axis=0)
            high = np.where(np.isnan(X), -np.inf, X).max(axis=0)
            self.attribute_range_ = (high - low) / 2
            self.attribute_base_ = (high + low) / 2

    def _normalised(self, X: np.ndarray) -> np.ndarray:
        if self.normalize_attributes:
            with np.errstate(invalid="ignore", divide="ignore"):
                shifted = X - self.attribute_base_
                X = np.where(self.attribute_range_ != 0, shifted / np.where(self.attribute_range_ != 0,
                                                                            self.attribute_range_, 1.0), shifted)
        return np.ascontiguousarray(np.where(np.isnan(X), 0.0, X))  # Weka: a missing input is 0

    def output_values(self, X) -> np.ndarray:
        """The output units' values (each in [0, 1]) for each row, before the normalisation to a distribution."""
        check_is_fitted(self)
        refuse_non_numeric(X, "WekaMLPClassifier")
        X = validate_data(self, X, reset=False, dtype=np.float64, ensure_all_finite="allow-nan")
        return outputs(self._normalised(X), self.hidden_weights_, self.output_weights_)

    def predict_proba(self, X) -> np.ndarray:
        """Weka's distribution: the output values over their sum (ZeroR's where the sum is 0)."""
        values = self.output_values(X)
        total = np.zeros(len(values))
        for c in range(values.shape[1]):  # summed left to right, as Weka does
            total += values[:, c]
        proba = np.empty_like(values)
        positive = total > 0
        proba[positive] = values[positive] / total[positive, None]
        proba[~positive] = self.zero_r_proba_
        return proba

    def predict(self, X):
        """The first class of largest probability (Weka's ``classifyInstance``)."""
        proba = self.predict_proba(X)  # checks the fit first
        return self.classes_[np.argmax(proba, axis=1)]

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        tags.input_tags.allow_nan = True
        return tags


def _initial_weights(random: JavaRandom, n_in: int, n_hidden: int, n_classes: int) -> tuple[np.ndarray, np.ndarray]:
    """Weka's initial weights, drawn in the order its ``setupOutputs`` and ``setupHiddenLayer`` draw them."""
    def draw() -> float:
        return random.next_double() * 0.1 - 0.05

    w_out = np.empty((n_classes, n_hidden + 1))
    w_hidden = np.empty((n_hidden, n_in + 1))
    for c in range(n_classes):  # an output unit's bias, when the unit is made
        w_out[c, 0] = draw()
    for h in range(n_hidden):  # a hidden unit's bias
        w_hidden[h, 0] = draw()
    for a in range(n_in):  # connecting input a to each hidden unit
        for h in range(n_hidden):
            w_hidden[h, a + 1] = draw()
    for h in range(n_hidden):  # connecting hidden unit h to each output
        for c in range(n_classes):
            w_out[c, h + 1] = draw()
    return w_hidden, w_out


__all__ = ["HIDDEN_WILDCARDS", "WekaMLPClassifier"]
