"""The model zoo: short names for the estimators the studies compare, with paper-faithful defaults.

A study names a model by a string (``j48``) or a mapping
``{name: j48, label: "entropy tree leaf 3", params: {min_samples_leaf: 3}}``; ``params`` go to the final
estimator through ``set_params``. Defaults follow Weka where paper 001 used Weka:

- ``j48``: an **entropy tree (J48 stand-in)**: scikit-learn's CART with the entropy criterion and
  at least 2 instances per leaf (Weka's -M 2). It is *not* Weka's J48: no gain ratio, no C4.5
  error-based pruning (confidence 0.25), no subtree raising, binary splits only. The zoo key stays
  ``j48`` so study files keep working; reports say what it is (:data:`STAND_INS`).
- ``c45``: **C4.5 as Weka's J48 builds it** (``-C 0.25 -M 2``: gain ratio with the average-gain
  filter, MDL-corrected binary numeric splits, error-based pruning with subtree raising;
  :class:`~workbench.estimators.c45.C45Classifier`), numeric features, no missing values. Tunable
  ``min_obj`` (``-M``) and ``confidence`` (``-C``). It is fitted on the labels with the study's
  declared class order (:data:`~workbench.evaluation.fold_fit.OWN_ESTIMATORS`), so a tie between
  classes at a leaf goes to the first declared class, as in Weka.
- ``svm`` (SMO-like): Weka's SMO default is a linear (degree-1 polynomial) kernel, C = 1, on
  attributes normalised to [0, 1], pairwise multi-class: one liblinear hinge-loss SVM per pair
  of classes (:class:`~workbench.estimators.pairwise_svm.PairwiseLinearSVC`) after MinMaxScaler.
  It solves SMO's problem except for a small penalty on the bias (see that module), at a
  fraction of libsvm's cost (``SVC(kernel="linear")``, whose kernel solver grows with rows
  squared; it was this key's model before): same decisions on 99.9 % of rows under random
  10-fold CV of the single-wheel table, with libsvm's pairwise vote and tie rule (ties to the
  first sorted class; Weka's SMO: the first declared class, which matters on the grouped folds'
  three-way ties).
- ``mlp``: one hidden layer of (n_features + n_classes) / 2 sigmoid units on standardised inputs
  (Weka's 'a' default). Trained with Adam and early stopping rather than Weka's 500 epochs of
  plain back-propagation, to keep 10x10 CV affordable; mini-batches of 1,000 rows at learning
  rate 0.05 (on the single-wheel table, 3 folds: 0.29 CPU s per fit against 1.02 s with
  batches of 200 at 0.01, accuracy 79.28 % against 79.25 %); smaller tables train in one batch
  (:class:`~workbench.estimators.batched_mlp.BatchedMLPClassifier`).
- ``weka_mlp``: **Weka's MultilayerPerceptron** at its defaults (``-L 0.3 -M 0.2 -N 500 -H a``: 500 epochs
  of per-row back-propagation on [-1, 1]-normalised inputs, rows shuffled and weights drawn by
  ``java.util.Random(seed)``; :class:`~workbench.estimators.weka_mlp.WekaMLPClassifier`), seeded by the fold
  seed, fitted on the labels in declared class order as ``c45``; 0.7 CPU s per single-wheel fit (``mlp``: 0.3).
- ``random_forest``: 100 trees (Weka 3.8's default), sqrt(p) candidate features per split, grown by
  oneDAL on 256 quantile bins per feature and held as a scikit-learn forest
  (:class:`~workbench.estimators.onedal_forest.OneDALRandomForestClassifier`; ~3x less CPU per fit
  than scikit-learn's exact splitter). ``random_forest_regressor`` likewise.
- ``zero_r_regressor`` / ``median_regressor``: the regression baselines, predicting the training
  fold's mean (Weka's ZeroR for a numeric class) or median (the MAE-optimal constant):
  ``sklearn.dummy.DummyRegressor``.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, field_validator, model_validator
from sklearn.base import BaseEstimator, clone
from sklearn.dummy import DummyRegressor
from sklearn.ensemble import HistGradientBoostingClassifier
from sklearn.linear_model import LogisticRegression, Ridge
from sklearn.naive_bayes import GaussianNB
from sklearn.neighbors import KNeighborsClassifier, KNeighborsRegressor
from sklearn.neural_network import MLPRegressor
from sklearn.pipeline import Pipeline
from sklearn.preprocessing import MinMaxScaler, StandardScaler
from sklearn.svm import SVC, SVR
from sklearn.tree import DecisionTreeClassifier, DecisionTreeRegressor

from workbench.config_errors import did_you_mean, known_name
from workbench.engine.fingerprint import hash_json
from workbench.errors import ConfigError
from workbench.estimators.batched_mlp import BatchedMLPClassifier
from workbench.estimators.bp import BPRegressor, GABPRegressor
from workbench.estimators.one_r import OneRClassifier
from workbench.estimators.onedal_forest import OneDALRandomForestClassifier, OneDALRandomForestRegressor
from workbench.estimators.pairwise_svm import PairwiseLinearSVC
from workbench.estimators.zero_r import ZeroRClassifier


def _scaled(est: BaseEstimator, scaler: BaseEstimator | None = None) -> Pipeline:
    return Pipeline([("scale", scaler or StandardScaler()), ("model", est)])


def _zero_r(n_features: int, n_classes: int, seed: int) -> BaseEstimator:
    return ZeroRClassifier()


def _one_r(n_features: int, n_classes: int, seed: int) -> BaseEstimator:
    return OneRClassifier()


def _c45(n_features: int, n_classes: int, seed: int) -> BaseEstimator:
    from workbench.estimators.c45 import C45Classifier

    return C45Classifier()


def _weka_mlp(n_features: int, n_classes: int, seed: int) -> BaseEstimator:
    from workbench.estimators.weka_mlp import WekaMLPClassifier  # lazy: numba, only when the model is used

    return WekaMLPClassifier(random_state=seed)


def _pairwise_linear_svc(seed: int) -> BaseEstimator:
    return PairwiseLinearSVC(C=1.0, random_state=seed)


def _batched_mlp() -> type:
    return BatchedMLPClassifier


def _gpr(n_features: int, n_classes: int, seed: int) -> BaseEstimator:
    from sklearn.gaussian_process import GaussianProcessRegressor
    from sklearn.gaussian_process.kernels import RBF, ConstantKernel, WhiteKernel

    kernel = ConstantKernel(1.0) * RBF(length_scale=[1.0] * n_features) + WhiteKernel(0.1)
    return _scaled(GaussianProcessRegressor(kernel=kernel, normalize_y=True, random_state=seed))


def _krr(n_features: int, n_classes: int, seed: int) -> BaseEstimator:
    from workbench.estimators.kernel_ridge import KernelRidge

    return _scaled(KernelRidge(kernel="rbf", alpha=0.1, gamma=1.0 / max(n_features, 1)))


def _rocket(kind: str, task: str, n_kernels: int) -> Callable[[int, int, int], BaseEstimator]:
    def factory(n_features: int, n_classes: int, seed: int) -> BaseEstimator:
        # lazy: workbench.estimators.rocket imports aeon (~1 s); only a Rocket model pays it
        from workbench.estimators.rocket import rocket_pipeline

        return rocket_pipeline(kind, task=task, n_kernels=n_kernels, random_state=seed)

    return factory


def _bp(genetic: bool, seed: int) -> BaseEstimator:
    return GABPRegressor(random_state=seed) if genetic else BPRegressor(random_state=seed)


#: name -> (factory(n_features, n_classes, seed), task)
ZOO: dict[str, tuple[Callable[[int, int, int], BaseEstimator], str]] = {
    "zero_r": (_zero_r, "classification"),
    "one_r": (_one_r, "classification"),
    "j48": (
        lambda p, k, s: DecisionTreeClassifier(criterion="entropy", min_samples_leaf=2, random_state=s),
        "classification",
    ),
    "c45": (_c45, "classification"),
    "decision_tree": (lambda p, k, s: DecisionTreeClassifier(random_state=s), "classification"),
    "random_forest": (lambda p, k, s: OneDALRandomForestClassifier(n_estimators=100, random_state=s, n_jobs=1),
                      "classification"),
    "svm": (lambda p, k, s: _scaled(_pairwise_linear_svc(s), MinMaxScaler()), "classification"),
    "svm_rbf": (lambda p, k, s: _scaled(SVC(kernel="rbf", C=1.0, gamma="scale", random_state=s)), "classification"),
    "mlp": (
        lambda p, k, s: _scaled(
            _batched_mlp()(
                hidden_layer_sizes=(max(1, (p + k) // 2),),
                activation="logistic",
                learning_rate_init=0.05,
                batch_size=1000,
                early_stopping=True,
                max_iter=300,
                random_state=s,
            )
        ),
        "classification",
    ),
    "weka_mlp": (_weka_mlp, "classification"),
    "gradient_boosting": (lambda p, k, s: HistGradientBoostingClassifier(random_state=s), "classification"),
    "knn": (lambda p, k, s: _scaled(KNeighborsClassifier(n_neighbors=5)), "classification"),
    "logistic": (lambda p, k, s: _scaled(LogisticRegression(max_iter=1000)), "classification"),
    "naive_bayes": (lambda p, k, s: GaussianNB(), "classification"),
    # regressors (continuous slip); the two constant predictors are the regression baselines
    "zero_r_regressor": (lambda p, k, s: DummyRegressor(strategy="mean"), "regression"),
    "median_regressor": (lambda p, k, s: DummyRegressor(strategy="median"), "regression"),
    "gpr": (_gpr, "regression"),
    "svr": (lambda p, k, s: _scaled(SVR(kernel="rbf", C=10.0, epsilon=1.0)), "regression"),
    "krr": (_krr, "regression"),
    "ridge": (lambda p, k, s: _scaled(Ridge(alpha=1.0)), "regression"),
    "random_forest_regressor": (
        lambda p, k, s: OneDALRandomForestRegressor(n_estimators=100, random_state=s, n_jobs=1),
        "regression",
    ),
    "tree_regressor": (lambda p, k, s: DecisionTreeRegressor(min_samples_leaf=5, random_state=s), "regression"),
    # paper 002's multi-output networks (they standardise inputs and outputs themselves)
    "bp": (lambda p, k, s: _bp(False, s), "regression"),
    "ga_bp": (lambda p, k, s: _bp(True, s), "regression"),
    "knn_regressor": (lambda p, k, s: _scaled(KNeighborsRegressor(n_neighbors=10)), "regression"),
    "mlp_regressor": (
        lambda p, k, s: _scaled(MLPRegressor(hidden_layer_sizes=(16,), early_stopping=True, max_iter=500, random_state=s)),
        "regression",
    ),
    # raw-window models (workbench.estimators.rocket; input per MODEL_INPUTS)
    "minirocket": (_rocket("minirocket", "classification", 10_000), "classification"),
    "multirocket": (_rocket("multirocket", "classification", 2_500), "classification"),
    "minirocket_features": (_rocket("minirocket", "classification", 10_000), "classification"),
    "minirocket_regressor": (_rocket("minirocket", "regression", 10_000), "regression"),
}

#: What a zoo model reads, when not the study's feature columns: ``"window"`` (the raw window
#: tensor, flattened: :mod:`workbench.data.window_tensor`) or ``"features+window"`` (the feature
#: columns followed by the flattened window).
MODEL_INPUTS: dict[str, str] = {
    "minirocket": "window",
    "multirocket": "window",
    "minirocket_features": "features+window",
    "minirocket_regressor": "window",
}


def model_input(spec: ModelSpec | str) -> str:
    """``"features"``, ``"window"`` or ``"features+window"`` (see :data:`MODEL_INPUTS`)."""
    name = spec if isinstance(spec, str) else spec.name
    return MODEL_INPUTS.get(name, "features")


#: The regression baselines every regression table shows (mean = Weka's ZeroR for a numeric class).
REGRESSION_BASELINES: tuple[str, ...] = ("zero_r_regressor", "median_regressor")


#: Zoo names that stand in for a Weka learner they do not reproduce: what reports call them.
STAND_INS: dict[str, str] = {
    "j48": "entropy tree (J48 stand-in): scikit-learn CART, entropy criterion, >= 2 rows per leaf; "
           "not Weka's J48 (no gain ratio, no C4.5 pruning or subtree raising)",
}


def stand_in_note(specs) -> str:
    """One sentence naming the stand-ins among ``specs`` (empty when there are none)."""
    names = sorted({ModelSpec.coerce(s).name for s in specs} & set(STAND_INS))
    return " ".join(f"'{n}' is an {STAND_INS[n]}." for n in names)


class ModelSpec(BaseModel):
    """One model of a study: a zoo name, an optional display label, and parameter overrides."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    name: str
    label: str | None = None
    params: dict[str, Any] = Field(default_factory=dict)
    max_train_rows: int | None = Field(None, ge=10)
    """Fit on at most this many training rows (a seeded random subsample of each training fold).

    For learners whose cost grows super-linearly with rows (exact GPR O(n^3), kernel SVM ~O(n^2))
    in large-data mode; declared in the study so the report can say it. Test rows are never
    subsampled."""

    @field_validator("name")
    @classmethod
    def _known(cls, v: str) -> str:
        return known_name(v, ZOO, "model")

    @model_validator(mode="after")
    def _params_accepted(self) -> ModelSpec:
        problem = param_problem(self.name, self.params) if self.params and self.name in ZOO else None
        if problem:
            raise ValueError(f"params of model {self.name!r}: {problem}")
        return self

    @property
    def identity(self) -> str:
        """The model's identity: SHA-256 of its zoo name, params and row cap -- not its display label.

        Seeds are keyed on it (:func:`model_identity`), so renaming a label changes no result.
        """
        return hash_json({"name": self.name, "params": self.params, "max_train_rows": self.max_train_rows})

    @classmethod
    def coerce(cls, value: Any) -> ModelSpec:
        """A spec from a zoo name, a ``{name, label, params}`` mapping or a spec.

        Raises ``ValueError`` (which pydantic reports with the key path) for anything else.
        """
        if isinstance(value, ModelSpec):
            return value
        if isinstance(value, str):
            return cls(name=value)
        if isinstance(value, dict):
            return cls(**value)
        raise ValueError(
            f"a model is a zoo name (e.g. 'j48') or a mapping {{name, label, params}}, got {value!r}"
        )

    @property
    def task(self) -> str:
        return ZOO[self.name][1]


def coerce_models(value: Any) -> tuple[ModelSpec, ...]:
    """A tuple of specs from one model or a list of them (study-file ``models:`` keys)."""
    if isinstance(value, str | dict | ModelSpec):
        value = [value]
    if not isinstance(value, list | tuple):
        raise ValueError(f"expected a list of models (zoo names or {{name, label, params}} mappings), got {value!r}")
    return tuple(ModelSpec.coerce(m) for m in value)


def model_label(spec: ModelSpec) -> str:
    """The display name: the label, else the zoo name with its overrides (``j48[min_samples_leaf=3]``)."""
    if spec.label:
        return spec.label
    cap = f" (fit on <= {spec.max_train_rows} rows)" if spec.max_train_rows else ""
    if not spec.params:
        return spec.name + cap
    return spec.name + "[" + ",".join(f"{k}={v}" for k, v in sorted(spec.params.items())) + "]" + cap


def training_rows(spec: ModelSpec, train: np.ndarray, seed: int) -> np.ndarray:
    """The rows a fit uses: all of ``train``, or a seeded subsample of ``spec.max_train_rows``."""
    cap = spec.max_train_rows
    if cap is None or len(train) <= cap:
        return train
    return np.sort(np.random.default_rng(seed).choice(train, size=cap, replace=False))


def _set_final(est: BaseEstimator, params: dict[str, Any]) -> BaseEstimator:
    target = est.steps[-1][1] if isinstance(est, Pipeline) else est
    valid = target.get_params(deep=False)
    nested = {k: v for k, v in params.items() if isinstance(est, Pipeline) and "__" in k}
    if nested:  # ``step__param`` reaches an inner step of a pipeline (e.g. rocket__n_kernels)
        known = est.get_params(deep=True)
        for key in nested:
            if key not in known:
                raise ConfigError(f"model parameter {key!r} is not a parameter of this pipeline"
                                  + did_you_mean(key, [k for k in known if "__" in k]))
        est.set_params(**nested)
        params = {k: v for k, v in params.items() if k not in nested}
    for key in params:
        if key not in valid:

            raise ConfigError(
                f"model parameter {key!r} is not a parameter of {type(target).__name__}"
                + did_you_mean(key, list(valid))
            )
    target.set_params(**params)
    return est


def param_problem(name: str, params: dict[str, Any], *, known_only: bool = False) -> str | None:
    """Why zoo model ``name`` would refuse ``params`` when fitted, or None -- asked before any fit.

    The estimator itself is asked: ``set_params`` (is each a parameter?) and, where the class
    declares them, its scikit-learn ``_parameter_constraints`` (type and range of each value,
    ``BaseEstimator._validate_params``), so a study file's out-of-range value is refused at
    ``workbench validate`` rather than as a traceback minutes into a run. With ``known_only``,
    names that are not parameters of the model are left out (their caller reports them).
    """
    from sklearn.utils._param_validation import InvalidParameterError

    factory, _ = ZOO[name]
    est = factory(2, 2, 0)
    if known_only:
        final = est.steps[-1][1] if isinstance(est, Pipeline) else est
        params = {k: v for k, v in params.items() if k in final.get_params(deep=False)}
    try:
        est = _set_final(est, dict(params))
    except (ConfigError, ValueError, TypeError) as exc:
        return str(exc)
    target = est.steps[-1][1] if isinstance(est, Pipeline) else est
    if hasattr(type(target), "_parameter_constraints"):
        try:
            target._validate_params()
        except InvalidParameterError as exc:
            return str(exc)
    return None


def build_model(spec: ModelSpec | str, *, n_features: int, n_classes: int = 0, seed: int = 0,
                classes: tuple[str, ...] | None = None, window: tuple[int, int] | None = None) -> BaseEstimator:
    """A fresh, unfitted estimator for ``spec`` (seeded).

    ``classes`` is the study's declared class order (``Dataset.classes``); estimators with a
    ``class_order`` parameter (ZeroR, OneR) get it unless the spec sets it, so their ties go to
    the first class in declared order as in Weka, not to the alphabetically first label.
    ``window`` is ``(n_channels, length)`` of the raw window a raw-window model reads
    (:data:`MODEL_INPUTS`); such a model cannot be built without it.
    """
    spec = ModelSpec.coerce(spec)
    factory, _ = ZOO[spec.name]
    est = factory(n_features, n_classes, seed)
    if model_input(spec) != "features":
        from workbench.estimators.rocket import configure_window  # lazy: aeon (~1 s), raw-window models only

        if window is None:
            raise ConfigError(f"model {spec.name!r} reads raw windows, and this data has none (raw windows come with "
                              "the raw_runs and simulated_single_wheel sources)")
        configure_window(est, *window)
    params = dict(spec.params)
    target = est.steps[-1][1] if isinstance(est, Pipeline) else est
    if classes and "class_order" not in params and "class_order" in target.get_params(deep=False):
        params["class_order"] = tuple(classes)
    return clone(_set_final(est, params))


def model_identity(spec: Any) -> str:
    """What a model's seeds are keyed on: the hash of its spec without the display label.

    :attr:`ModelSpec.identity` for a zoo spec; for another pydantic spec (a stage's own model
    spec, e.g. the regressors of the regression-vs-classification stage) the hash of its fields
    except ``label``.
    """
    if isinstance(spec, ModelSpec):
        return spec.identity
    return hash_json(spec.model_dump(mode="json", exclude={"label"}))
