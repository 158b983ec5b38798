"""A pairwise (one-vs-one) linear SVM with Weka SMO's defaults, on liblinear instead of libsvm.

Weka's ``weka.classifiers.functions.SMO`` (Platt 1998) trains, for a K-class problem, one binary
soft-margin SVM per pair of classes on the rows of those two classes, with a linear kernel
(``PolyKernel -E 1``), ``C = 1``, tolerance ``1e-3``, on attributes normalised to [0, 1] over the
training set (its default filter; the workbench's ``svm`` pipeline puts a ``MinMaxScaler`` in
front), and predicts by pairwise votes. Each binary problem is

.. math::

    \\min_{w, b} \\; \\tfrac12 \\lVert w \\rVert^2 + C \\sum_i \\max(0,\\, 1 - y_i (w^\\top x_i + b))

(hinge loss, the bias ``b`` unpenalised). scikit-learn's ``SVC(kernel="linear")`` solves the
same problem with libsvm's kernel SMO, whose cost grows with rows squared; liblinear's dual
coordinate descent (Hsieh et al. 2008, ``LinearSVC(loss="hinge", dual=True)``) solves it in
time linear in the rows, except that it treats the bias as the weight of a constant feature of
value ``intercept_scaling``: the penalty on ``b`` is ``(b / s)^2 / 2`` instead of 0. With
``s = 3`` on [0, 1] features the bias is penalised 1/9 as much as a weight; on the default
single-wheel table (12,576 rows, 5 folds) the predictions agree with ``SVC(kernel="linear")`` on
99.89 % of test rows (``s = 1``: 99.70 %; both with scikit-learn's tie rule, below), at about a tenth of the cost. Larger ``s`` slows the
coordinate descent (``s = 100`` did not converge in 10,000 passes).

On folds that hold out whole runs (the single-wheel study's grouped CV) many test rows lie
where the three pairwise SVMs give one vote each (a three-way tie; ~8 % of one such fold). The
binary SVMs of this model and of libsvm agree there too (>= 99.96 % of signs); only the tie rule
decides, so this model uses libsvm's (see :class:`PairwiseLinearSVC`): with scikit-learn's
``OneVsOneClassifier`` rule (summed confidences) it disagreed with ``SVC(kernel="linear")`` on
193 rows of that fold, all of them ties, and on 0 with the vote rule. Weka's SMO sends a tie to
the first class in the ARFF's declared order, not the sorted one, so on such folds its class
differs from both on the tied rows.

References
----------
J. Platt, "Fast training of support vector machines using sequential minimal optimization",
in Advances in Kernel Methods, MIT Press, 1998.
C.-J. Hsieh, K.-W. Chang, C.-J. Lin, S. S. Keerthi, S. Sundararajan, "A dual coordinate descent
method for large-scale linear SVM", ICML 2008.
"""

from __future__ import annotations

from numbers import Integral, Real

import numpy as np
from sklearn.multiclass import OneVsOneClassifier
from sklearn.svm import LinearSVC
from sklearn.utils._param_validation import Interval
from sklearn.utils.validation import check_is_fitted, validate_data


class PairwiseLinearSVC(OneVsOneClassifier):
    """One linear hinge-loss SVM per pair of classes (liblinear), voting like Weka's SMO.

    A :class:`sklearn.multiclass.OneVsOneClassifier` of
    ``LinearSVC(loss="hinge", dual=True)`` whose parameters are those of the binary SVMs, so a
    study can set ``C`` directly (``{name: svm, params: {C: 10}}``) and the tuning stage can search
    it. Prediction is the pairwise vote of libsvm and Weka's SMO: each pair ``(i, j)`` votes ``j``
    when its decision value is positive, else ``i``; the class with most votes wins, a tie goes
    to the first of the tied classes in ``classes_`` (libsvm's rule; Weka's SMO takes the first in
    the ARFF's declared order). scikit-learn's ``OneVsOneClassifier`` instead breaks ties by summed
    decision values, which on three classes decides every three-way tie (one vote each) -- on
    folds that extrapolate to unseen runs those are up to 8 % of the rows.

    Parameters
    ----------
    C : float, default=1.0
        Soft-margin penalty of every binary SVM (Weka SMO's ``-C 1``).
    intercept_scaling : float, default=3.0
        Value of the constant feature whose weight is the bias; the bias is penalised by
        ``(b / intercept_scaling)^2 / 2`` (SMO: not at all). See the module docstring.
    tol : float, default=1e-3
        Stopping tolerance of the coordinate descent (Weka SMO's ``-L 0.001``).
    max_iter : int, default=10000
        Passes over the rows per binary SVM.
    random_state : int, RandomState instance or None, default=None
        Seeds the order of the coordinate descent.

    Attributes
    ----------
    estimators_ : list of LinearSVC
        The ``K (K - 1) / 2`` binary SVMs, pairs in the order of ``classes_``.
    classes_ : ndarray of shape (n_classes,)
    pairwise_indices_ : None
    n_features_in_ : int
    vote_matrix_, vote_offset_ : ndarray
        ``votes = (decision values > 0) @ vote_matrix_ + vote_offset_`` (with the tie-break).
    n_iter_ : int
        Most coordinate-descent passes any binary SVM took (``max_iter``: it stopped before
        meeting ``tol``; scikit-learn then warns).
    """

    _parameter_constraints: dict = {
        "C": [Interval(Real, 0.0, None, closed="neither")],
        "intercept_scaling": [Interval(Real, 0.0, None, closed="neither")],
        "tol": [Interval(Real, 0.0, None, closed="neither")],
        "max_iter": [Interval(Integral, 1, None, closed="left")],
        "random_state": ["random_state"],
    }

    #: One process: the study's executor already parallelises over folds.
    n_jobs = None

    def __init__(self, C: float = 1.0, intercept_scaling: float = 3.0, tol: float = 1e-3, max_iter: int = 10_000,
                 random_state=None):
        self.C = C
        self.intercept_scaling = intercept_scaling
        self.tol = tol
        self.max_iter = max_iter
        self.random_state = random_state

    def fit(self, X, y, **fit_params) -> PairwiseLinearSVC:
        """Fit one binary SVM per pair of classes on the rows of those two classes.

        Parameters
        ----------
        X : array-like of shape (n_samples, n_features)
        y : array-like of shape (n_samples,)
        **fit_params
            Passed to each binary SVM's ``fit``.

        Returns
        -------
        self
        """
        super().fit(X, y, **fit_params)
        self.n_iter_ = int(max(int(est.n_iter_) for est in self.estimators_))
        # votes = wins @ vote_matrix_ + vote_offset_: pair (i, j) gives j a vote on a win, else i.
        n_classes = len(self.classes_)
        pairs = [(i, j) for i in range(n_classes) for j in range(i + 1, n_classes)]
        matrix = np.zeros((len(pairs), n_classes))
        offset = (n_classes - np.arange(n_classes)) / (n_classes + 1.0)  # tie-break: first class first
        for k, (i, j) in enumerate(pairs):
            matrix[k, j] += 1.0
            matrix[k, i] -= 1.0
            offset[i] += 1.0
        self.vote_matrix_, self.vote_offset_ = matrix, offset
        return self

    def decision_function(self, X) -> np.ndarray:
        """Votes per class plus a tie-break below one vote: ``votes_k + (K - k) / (K + 1)``.

        Parameters
        ----------
        X : array-like of shape (n_samples, n_features)

        Returns
        -------
        ndarray of shape (n_samples, n_classes), or (n_samples,) for two classes
            Its arg-max is :meth:`predict` (the integer part is the number of pairwise votes).
            Two classes: the one SVM's decision value (positive: the second class), the
            scikit-learn convention.
        """
        check_is_fitted(self)
        X = validate_data(self, X, reset=False)
        if len(self.classes_) == 2:
            return self.estimators_[0].decision_function(X)
        wins = np.column_stack([est.decision_function(X) > 0 for est in self.estimators_]).astype(float)
        return wins @ self.vote_matrix_ + self.vote_offset_

    def predict(self, X) -> np.ndarray:
        """The class with most pairwise votes (ties: the first in ``classes_``).

        Parameters
        ----------
        X : array-like of shape (n_samples, n_features)

        Returns
        -------
        ndarray of shape (n_samples,)
        """
        scores = self.decision_function(X)
        if scores.ndim == 1:
            return self.classes_[(scores > 0).astype(int)]
        return self.classes_[np.argmax(scores, axis=1)]

    @property
    def estimator(self) -> LinearSVC:
        """The binary SVM every pair gets (a fresh, unfitted ``LinearSVC``)."""
        return LinearSVC(C=self.C, loss="hinge", dual=True, intercept_scaling=self.intercept_scaling, tol=self.tol,
                         max_iter=self.max_iter, random_state=self.random_state)
