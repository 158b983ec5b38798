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
99.89 % of test rows (``s = 1``: 99.70 %), at about a tenth of the cost. Larger ``s`` slows the
coordinate descent (``s = 100`` did not converge in 10,000 passes).

On folds that hold out whole runs (the single-wheel study's grouped CV) the problem is badly
conditioned and the solvers part more: on one such fold this model, libsvm and Weka's SMO
itself agree on only ~92 % of test rows, and neither ``intercept_scaling`` (1 to 30) nor a
tenfold tighter ``tol`` changes this model's predictions there -- the differences come from
where libsvm and Weka stop (their 1e-3 KKT tolerance), not from the bias penalty.

References
----------
J. Platt, "Fast training of support vector machines using sequential minimal optimization",
in Advances in Kernel Methods, MIT Press, 1998.
C.-J. Hsieh, K.-W. Chang, C.-J. Lin, S. S. Keerthi, S. Sundararajan, "A dual coordinate descent
method for large-scale linear SVM", ICML 2008.
"""

from __future__ import annotations

from numbers import Integral, Real

from sklearn.multiclass import OneVsOneClassifier
from sklearn.svm import LinearSVC
from sklearn.utils._param_validation import Interval


class PairwiseLinearSVC(OneVsOneClassifier):
    """One linear hinge-loss SVM per pair of classes (liblinear), voting like Weka's SMO.

    A :class:`sklearn.multiclass.OneVsOneClassifier` of
    ``LinearSVC(loss="hinge", dual=True)`` whose parameters are those of the binary SVMs, so a
    study can set ``C`` directly (``{name: svm, params: {C: 10}}``) and the tuning stage can search
    it. Prediction is scikit-learn's one-vs-one rule: most pairwise votes, ties broken by the
    summed (normalised) decision values.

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
        return self

    @property
    def estimator(self) -> LinearSVC:
        """The binary SVM every pair gets (a fresh, unfitted ``LinearSVC``)."""
        return LinearSVC(C=self.C, loss="hinge", dual=True, intercept_scaling=self.intercept_scaling, tol=self.tol,
                         max_iter=self.max_iter, random_state=self.random_state)
