"""Regressors vs classifiers on the same slip classes (paper 000, Gonzalez et al.; issue #6).

Regressors (GPR with predictive variance, SVR, KRR, and any scikit-learn regressor a study
names) are fitted on the continuous slip and their predictions are cut into the study's classes
(lower edge inclusive: ``low < 30 <= moderate < 60 <= high``), so they enter the same leaderboard,
confusion matrices and paired tests as the classifiers (SVC by default), on the same partitions.

Three protocols, reported side by side:

``holdout``
    one fit on a stratified 70/30 split (paper 000: 9,235 / 3,958 rows). The study's hold-out
    when its ``splits.protocol`` has a test part, else a seeded in-stage split.
``repeated_cv``
    the study's shared repeated k-fold (over its hold-out pool when the study is ``holdout``),
    else seeded in-stage ``repeated_kfold`` folds.
``leave_runs_out``
    whole runs held out (``group_kfold`` with ``runs_splits`` folds, or one fold per run when
    ``runs_splits`` is None): the study's folds when they are grouped, else seeded in-stage.

In-stage partitions come from :func:`workbench.data.splits.make_splits` with ``ctx.seed``, so
they are deterministic but independent of ``ctx.splits``. Paired tests are only done *within*
a protocol (corrected resampled t-test on per-fold scores for the fold protocols, McNemar's
test on the single hold-out), never across protocols. 100 Hz samples of a run are strongly
autocorrelated, so the random-split protocols put near-copies of test rows into training: the
result states how much they flatter each model against leave-runs-out.

Model settings: SVR and KRR hyperparameters are tuned inside every fit by a small grid search
with inner CV on a seeded subsample of that fit's training rows (no test row is seen); GPR
hyperparameters by marginal likelihood through :class:`~workbench.estimators.gpr.FastGPRegressor`
(fast path above ``gpr_exact_threshold`` training rows: a start on ``gpr_subsample`` rows refined on
the block composite likelihood of all rows, blocks of at most ``gpr_block_size``; then the exact
posterior on all rows; the path, method, rows and blocks of every fit are reported).
Train/test times are wall-clock per fit, measured in the run, tuning included.

Calibration of the GPR predictive Gaussian ``N(mu, sigma^2)``: coverage of central intervals
``mu +/- z sigma`` with ``z = Phi^-1((1 + level) / 2)``; mean negative log predictive density
``0.5 log(2 pi sigma^2) + (y - mu)^2 / (2 sigma^2)``; class probabilities
``P(lo <= slip < hi) = Phi((hi - mu) / sigma) - Phi((lo - mu) / sigma)`` with a reliability
diagram (one-vs-rest, equal-width probability bins).
"""

from __future__ import annotations

import importlib
import itertools
import time
import warnings
from dataclasses import dataclass, field, replace
from typing import Any, Literal

import numpy as np
import pandas as pd
from pydantic import Field, field_validator, model_validator
from scipy.stats import norm
from sklearn.base import BaseEstimator, RegressorMixin, clone, is_regressor
from sklearn.exceptions import ConvergenceWarning
from sklearn.model_selection import GridSearchCV, KFold
from sklearn.pipeline import Pipeline
from sklearn.preprocessing import StandardScaler
from sklearn.utils.validation import check_is_fitted, validate_data

from workbench.data.splits import Fold, Splits, make_splits
from workbench.engine.stage import StageParams, stage
from workbench.errors import ConfigError
from workbench.evaluation import ModelSpec, build_model, cross_validate, model_label
from workbench.evaluation.cross_validation import discretise_codes, fold_seed
from workbench.evaluation.models import coerce_models, model_identity
from workbench.stages.context import StageContext
from workbench.stats import (
    adjust_pvalues,
    all_pairs,
    classification_scores,
    confusion_matrix,
    corrected_ttest,
    mcnemar_test,
    regression_scores,
)
from workbench.stats.gaussian import gaussian_class_probabilities
from workbench.stats.metrics import UNDEFINED_KAPPA
from workbench.stats.significance_rule import is_significant

PROTOCOLS = ("holdout", "repeated_cv", "leave_runs_out")
PROTOCOL_TITLES = {
    "holdout": "70/30 hold-out (random rows)",
    "repeated_cv": "repeated k-fold CV (random rows)",
    "leave_runs_out": "leave-runs-out (whole runs held out)",
}

# --------------------------------------------------------------------------- calibration maths


def interval_coverage(y: np.ndarray, mu: np.ndarray, sigma: np.ndarray, level: float) -> float:
    """Fraction of ``y`` inside the central ``level`` interval ``mu +/- Phi^-1((1 + level)/2) sigma``."""
    z = norm.ppf(0.5 + level / 2.0)
    return float(np.mean(np.abs(np.asarray(y) - mu) <= z * np.asarray(sigma)))


def mean_nlpd(y: np.ndarray, mu: np.ndarray, sigma: np.ndarray) -> float:
    """Mean negative log predictive density of ``y`` under ``N(mu, sigma^2)`` (nats)."""
    var = np.maximum(np.asarray(sigma, float) ** 2, 1e-300)
    return float(np.mean(0.5 * np.log(2 * np.pi * var) + (np.asarray(y) - mu) ** 2 / (2 * var)))


def class_probabilities(mu: np.ndarray, sigma: np.ndarray, edges: tuple[float, ...]) -> np.ndarray:
    """``P[i, c] = Phi((hi_c - mu_i) / sigma_i) - Phi((lo_c - mu_i) / sigma_i)``: :func:`workbench.stats.gaussian_class_probabilities`."""
    return gaussian_class_probabilities(mu, sigma, edges)


def reliability_table(prob: np.ndarray, observed: np.ndarray, labels: tuple[str, ...], n_bins: int) -> pd.DataFrame:
    """One-vs-rest reliability: per class and probability bin, mean predicted vs observed frequency.

    ``observed`` holds class codes. Bins are ``[b/n, (b+1)/n)`` (the last includes 1). Returns
    columns ``class``, ``bin``, ``lo``, ``hi``, ``count``, ``mean_predicted``, ``observed_frequency``
    (empty bins omitted).
    """
    rows = []
    for c, lab in enumerate(labels):
        p = prob[:, c]
        hit = (observed == c).astype(float)
        b = np.minimum((p * n_bins).astype(int), n_bins - 1)
        for k in range(n_bins):
            m = b == k
            if m.any():
                rows.append({"class": lab, "bin": k, "lo": k / n_bins, "hi": (k + 1) / n_bins, "count": int(m.sum()),
                             "mean_predicted": float(p[m].mean()), "observed_frequency": float(hit[m].mean())})
    return pd.DataFrame(rows, columns=["class", "bin", "lo", "hi", "count", "mean_predicted", "observed_frequency"])


def expected_calibration_error(table: pd.DataFrame) -> float:
    """Count-weighted mean |observed frequency - mean predicted| over the bins of all classes."""
    if table.empty:
        return float("nan")
    w = table["count"].to_numpy(float)
    return float(np.sum(w * np.abs(table["observed_frequency"] - table["mean_predicted"])) / w.sum())


# --------------------------------------------------------------------------- params


class KernelSpec(StageParams):
    """The GPR prior covariance: ``amplitude * base(length_scale) [+ WhiteKernel(noise_level)]``."""

    base: Literal["squared_exponential", "matern_1.5", "matern_2.5", "rational_quadratic"] = "squared_exponential"
    ard: bool = True
    """One length scale per feature (automatic relevance determination)."""
    white_noise: bool = True
    length_scale: float = Field(1.0, gt=0)
    noise_level: float = Field(0.1, gt=0)
    amplitude: float = Field(1.0, gt=0)

    def build(self, n_features: int):
        """The scikit-learn kernel (starting hyperparameters; bounds wide enough for standardised inputs)."""
        from sklearn.gaussian_process.kernels import (
            RBF,
            ConstantKernel,
            Matern,
            RationalQuadratic,
            WhiteKernel,
        )

        ls = np.full(n_features, self.length_scale) if self.ard and self.base != "rational_quadratic" else self.length_scale
        bounds = (1e-2, 1e3)
        if self.base == "squared_exponential":
            base = RBF(ls, bounds)
        elif self.base == "rational_quadratic":
            base = RationalQuadratic(self.length_scale, 1.0, bounds)
        else:
            base = Matern(ls, bounds, nu=float(self.base.split("_")[1]))
        kern = ConstantKernel(self.amplitude, (1e-3, 1e3)) * base
        return kern + WhiteKernel(self.noise_level, (1e-6, 1e1)) if self.white_noise else kern


_DEFAULT_GRIDS = {
    "svr": {"C": [10.0, 100.0], "epsilon": [1.0, 5.0], "gamma": [0.5, 2.0]},
    "krr": {"alpha": [0.01, 0.1], "gamma": [0.5, 2.0]},
}


class RegressorSpec(StageParams):
    """One regressor of the study.

    ``kind``: ``gpr`` (FastGPRegressor with the stage's ``kernel``), ``svr`` / ``krr`` (RBF kernel,
    ``grid`` tuned per fit; default grids in ``_DEFAULT_GRIDS``), ``sklearn`` (``estimator`` is a
    dotted path inside ``sklearn``, e.g. ``sklearn.ensemble.ExtraTreesRegressor``), or ``zoo``
    (``estimator`` is a zoo regressor name, e.g. ``ridge``). ``params`` go to the estimator.
    """

    kind: Literal["gpr", "svr", "krr", "sklearn", "zoo"]
    label: str | None = None
    estimator: str | None = None
    params: dict[str, Any] = Field(default_factory=dict)
    grid: dict[str, tuple[Any, ...]] | None = None

    @model_validator(mode="after")
    def _check(self) -> RegressorSpec:
        if self.kind in ("sklearn", "zoo") and not self.estimator:
            raise ValueError(f"regressors: kind '{self.kind}' needs 'estimator' (a dotted sklearn path or zoo name)")
        if self.kind == "sklearn" and not str(self.estimator).startswith("sklearn."):
            raise ValueError(f"regressors.estimator must be a path inside 'sklearn.', got {self.estimator!r}")
        if self.kind == "zoo":
            spec = ModelSpec(name=self.estimator, params=self.params)  # raises for an unknown name
            if spec.task != "regression":
                raise ValueError(f"regressors.estimator {self.estimator!r} is a zoo classifier, not a regressor")
        return self

    @property
    def display(self) -> str:
        if self.label:
            return self.label
        return {"gpr": "GPR", "svr": "SVR", "krr": "KRR"}.get(self.kind, str(self.estimator).rsplit(".", 1)[-1])


#: The regression baselines shown in every protocol's table (``baselines: true``), never in the tests.
BASELINE_REGRESSORS: tuple[RegressorSpec, ...] = (
    RegressorSpec(kind="zoo", estimator="zero_r_regressor", label="ZeroR (mean)"),
    RegressorSpec(kind="zoo", estimator="median_regressor", label="median (baseline)"),
)


def _default_regressors() -> tuple[RegressorSpec, ...]:
    return (RegressorSpec(kind="gpr"), RegressorSpec(kind="svr"), RegressorSpec(kind="krr"))


class RegressionVsClassificationParams(StageParams):
    """Parameters of the ``regression_vs_classification`` stage (see the module docstring)."""

    regressors: tuple[RegressorSpec, ...] = Field(default_factory=_default_regressors)
    classifiers: tuple[ModelSpec, ...] = Field(default_factory=lambda: (ModelSpec(name="svm_rbf", label="SVC"),))
    baselines: bool = True
    """Add the regression baselines (ZeroR = the training mean, and the median) to every protocol's table.
    They are scored like the regressors but left out of the paired tests (whose families stay as declared)."""
    kernel: KernelSpec = KernelSpec()
    gpr_exact_threshold: int = Field(2000, ge=0)
    """Above this many training rows GPR takes the fast path (FastGPRegressor.exact_threshold)."""
    gpr_subsample: int = Field(600, ge=10)
    """Rows of the fast path's starting hyperparameter fit."""
    gpr_hyperparameters: Literal["local_blocks", "subsample"] = "local_blocks"
    """Fast path: refine on the block composite likelihood of all rows, or keep the subsample's fit."""
    gpr_block_size: int = Field(1250, ge=50)
    """Largest block of the composite likelihood (FastGPRegressor.block_size)."""
    gpr_restarts: int = Field(1, ge=0, le=20)
    tune_subsample: int = Field(1500, ge=20)
    """Rows (seeded subsample of each fit's training rows) the SVR/KRR grid search runs on."""
    tune_folds: int = Field(3, ge=2, le=10)
    protocols: tuple[Literal["holdout", "repeated_cv", "leave_runs_out"], ...] = PROTOCOLS
    holdout_test_size: float = Field(0.3, gt=0, lt=1)
    cv_splits: int = Field(5, ge=2, le=50)
    cv_repeats: int = Field(2, ge=1, le=50)
    """Used only when the study's shared folds are not random-row k-fold."""
    runs_splits: int | None = Field(5, ge=2)
    """Grouped folds for leave-runs-out; None: one fold per run."""
    ablation: bool = True
    ablation_max_features: int = Field(4, ge=1, le=8)
    """Every non-empty feature subset is tried when there are at most this many features."""
    torque_features: tuple[str, ...] = ("torque_abs",)
    ablation_max_train: int | None = Field(3000, ge=50)
    """Ablation fits use a seeded subsample of this many hold-out training rows (None: all)."""
    calibration_levels: tuple[float, ...] = (0.68, 0.95)
    reliability_bins: int = Field(10, ge=2, le=50)
    band_sigma: float = Field(2.0, gt=0)
    class_edges: tuple[float, ...] | None = None
    """Only for regression tables without classes: edges to discretise the target (default 30, 60)."""
    class_names: tuple[str, ...] | None = None
    test_metrics: tuple[str, ...] = ("accuracy", "kappa")
    alpha: float = Field(0.05, gt=0, lt=1)
    correction: Literal["holm", "bonferroni", "bh", "none"] = "holm"

    @field_validator("classifiers", mode="before")
    @classmethod
    def _coerce(cls, v):
        return coerce_models(v)

    @field_validator("calibration_levels")
    @classmethod
    def _levels(cls, v):
        if any(not 0 < x < 1 for x in v):
            raise ValueError(f"calibration_levels must be in (0, 1), got {list(v)}")
        return v

    @model_validator(mode="after")
    def _check(self) -> RegressionVsClassificationParams:
        for spec in self.classifiers:
            if spec.task != "classification":
                raise ValueError(f"classifiers: {spec.name!r} is a regressor; list it under 'regressors' (kind: zoo)")
        labels = ([r.display for r in self.regressors] + [model_label(c) for c in self.classifiers]
                  + ([b.display for b in BASELINE_REGRESSORS] if self.baselines else []))
        dup = sorted({x for x in labels if labels.count(x) > 1})
        if dup:
            raise ValueError(f"two models share the label {dup[0]!r}; give one a distinct 'label'")
        if not self.regressors:
            raise ValueError("regressors: expected at least one regressor")
        if not self.protocols:
            raise ValueError("protocols: expected at least one of " + ", ".join(PROTOCOLS))
        return self


# --------------------------------------------------------------------------- estimators


class SubsampleGridSearchRegressor(RegressorMixin, BaseEstimator):
    """Grid search with inner K-fold CV (MAE) on a seeded subsample, then a refit on all rows.

    Keeps kernel-method tuning affordable on ~10^4 rows: SVR/KRR fits are O(n^2)-O(n^3).

    Parameters
    ----------
    estimator : regressor (e.g. a scaler + SVR pipeline)
    grid : dict of parameter name -> list of values
    subsample : int
    cv : int
    random_state : int or None
    """

    def __init__(self, estimator, grid, subsample: int = 1500, cv: int = 3, random_state=None):
        self.estimator = estimator
        self.grid = grid
        self.subsample = subsample
        self.cv = cv
        self.random_state = random_state

    def fit(self, X, y):
        X, y = validate_data(self, X, y, y_numeric=True)
        rng = np.random.default_rng(self.random_state)
        rows = np.arange(len(y)) if len(y) <= self.subsample else rng.choice(len(y), self.subsample, replace=False)
        search = GridSearchCV(
            clone(self.estimator), {k: list(v) for k, v in self.grid.items()}, scoring="neg_mean_absolute_error",
            cv=KFold(self.cv, shuffle=True, random_state=int(rng.integers(2**31 - 1))), n_jobs=1, refit=False,
        ).fit(X[rows], y[rows])
        self.best_params_ = search.best_params_
        self.n_tune_ = len(rows)
        self.best_estimator_ = clone(self.estimator).set_params(**search.best_params_).fit(X, y)
        return self

    def predict(self, X):
        check_is_fitted(self)
        return self.best_estimator_.predict(validate_data(self, X, reset=False))


def build_regressor(spec: RegressorSpec, params: RegressionVsClassificationParams, n_features: int, seed: int):
    """A fresh, seeded, unfitted estimator for one regressor spec (standardised inputs)."""
    if spec.kind == "gpr":
        from workbench.estimators.gpr import FastGPRegressor

        gpr = FastGPRegressor(params.kernel.build(n_features), exact_threshold=params.gpr_exact_threshold,
                              subsample_size=params.gpr_subsample, n_restarts_optimizer=params.gpr_restarts,
                              hyperparameters=params.gpr_hyperparameters, block_size=params.gpr_block_size,
                              random_state=seed)
        return Pipeline([("scale", StandardScaler()), ("model", gpr.set_params(**spec.params))])
    if spec.kind in ("svr", "krr"):
        if spec.kind == "svr":
            from sklearn.svm import SVR

            base = SVR(kernel="rbf")
        else:
            from sklearn.kernel_ridge import KernelRidge

            base = KernelRidge(kernel="rbf")
        base.set_params(**spec.params)
        grid = spec.grid if spec.grid is not None else _DEFAULT_GRIDS[spec.kind]
        pipe = Pipeline([("scale", StandardScaler()), ("model", base)])
        return SubsampleGridSearchRegressor(pipe, {f"model__{k}": v for k, v in grid.items()},
                                            params.tune_subsample, params.tune_folds, seed)
    if spec.kind == "zoo":
        return build_model(ModelSpec(name=spec.estimator, params=spec.params), n_features=n_features, seed=seed)
    module, _, name = spec.estimator.rpartition(".")
    try:
        cls = getattr(importlib.import_module(module), name)
    except (ImportError, AttributeError):
        raise ConfigError(f"stages.regression_vs_classification.regressors: no estimator {spec.estimator!r}") from None
    est = cls()
    if not is_regressor(est):
        raise ConfigError(f"stages.regression_vs_classification.regressors: {spec.estimator!r} is not a regressor")
    extra = {"random_state": seed} if "random_state" in est.get_params() and "random_state" not in spec.params else {}
    return Pipeline([("scale", StandardScaler()), ("model", est.set_params(**spec.params, **extra))])


@dataclass(frozen=True)
class _RegJob:
    spec: RegressorSpec
    params: RegressionVsClassificationParams
    X: np.ndarray
    y: np.ndarray
    train: np.ndarray
    test: np.ndarray
    seed: int
    want_std: bool


def _run_regressor(job: _RegJob) -> dict[str, Any]:
    est = build_regressor(job.spec, job.params, job.X.shape[1], job.seed)
    t0 = time.perf_counter()
    with warnings.catch_warnings():
        # A length scale at its upper bound means "feature irrelevant": recorded in the kernel string.
        warnings.simplefilter("ignore", ConvergenceWarning)
        est.fit(job.X[job.train], job.y[job.train])
    t1 = time.perf_counter()
    std = None
    if job.spec.kind == "gpr" and job.want_std:
        Xt = est.named_steps["scale"].transform(job.X[job.test])
        pred, std = est.named_steps["model"].predict(Xt, return_std=True)
    else:
        pred = est.predict(job.X[job.test])
    t2 = time.perf_counter()
    info: dict[str, Any] = {}
    final = est.named_steps["model"] if isinstance(est, Pipeline) else est
    if job.spec.kind == "gpr":
        info = {"path": final.path_, "hyperparameter_method": final.hyperparameter_method_,
                "n_hyperparameter": final.n_hyperparameter_, "n_blocks": final.n_blocks_, "kernel": str(final.kernel_)}
    elif isinstance(final, SubsampleGridSearchRegressor):
        info = {"best_params": {k.removeprefix("model__"): v for k, v in final.best_params_.items()},
                "n_tune": final.n_tune_}
    return {"pred": np.asarray(pred, float), "std": None if std is None else np.asarray(std, float),
            "fit": t1 - t0, "predict": t2 - t1, "info": info, "n_train": len(job.train)}


# --------------------------------------------------------------------------- results


@dataclass(frozen=True)
class ModelRun:
    """One model under one protocol: per-fold scores, timings, out-of-fold predictions."""

    label: str
    kind: Literal["regressor", "classifier"]
    metrics: dict[str, np.ndarray]
    fit_seconds: np.ndarray
    predict_seconds: np.ndarray
    confusion: np.ndarray
    """Summed over the folds (rows: truth, columns: prediction, in class order)."""
    pred_code: np.ndarray
    """(n_repeats, n_rows) predicted class code, -1 where the row was not tested."""
    value: np.ndarray | None = None
    """(n_repeats, n_rows) continuous prediction of regressors (NaN where not tested)."""
    std: np.ndarray | None = None
    """GPR predictive standard deviation, same layout as ``value``."""
    fold_info: tuple[dict, ...] = ()

    def mean(self, m: str) -> float:
        return float(np.mean(self.metrics[m]))

    def std_of(self, m: str) -> float:
        v = self.metrics[m]
        return float(np.std(v, ddof=1)) if len(v) > 1 else 0.0


@dataclass(frozen=True)
class Calibration:
    """Calibration of the GPR predictive Gaussian on one protocol's out-of-fold predictions."""

    coverage: pd.DataFrame
    """Columns level, z, empirical (fraction of truths inside mu +/- z sigma)."""
    nlpd: float
    reliability: pd.DataFrame
    ece: float
    brier: float
    mean_sigma: float
    n: int


@dataclass(frozen=True)
class ProtocolResult:
    name: str
    title: str
    source: str
    """'study splits' or 'in-stage (make_splits, seed N)'."""
    n_folds: int
    n_train_mean: float
    n_test_mean: float
    test_train_ratio: float
    models: dict[str, ModelRun]
    table: pd.DataFrame
    tests: pd.DataFrame
    test_kind: str
    calibration: Calibration | None
    gpr_label: str | None


@dataclass(frozen=True)
class RegressionVsClassificationResult:
    """Everything the report section shows (see the module docstring)."""

    protocols: dict[str, ProtocolResult]
    regressors: tuple[str, ...]
    classifiers: tuple[str, ...]
    labels: tuple[str, ...]
    edges: tuple[float, ...]
    features: tuple[str, ...]
    ablation: pd.DataFrame
    """Long table: regressor, subset, n_features, is_full, is_torque_only, mae, rmse, r2, accuracy, kappa."""
    ablation_note: str
    flattery: pd.DataFrame
    """Per model and metric: the value under each protocol and the random-split minus leave-runs-out gap."""
    gpr_fits: pd.DataFrame
    """Per GPR fit: protocol, fold, path, hyperparameter_method, n_train, n_hyperparameter, n_blocks, kernel."""
    tuning: pd.DataFrame
    series: pd.DataFrame | None
    """GPR test rows for the time plots: protocol, run, t, truth, mu, sigma."""
    simulated: bool
    notes: tuple[str, ...] = field(default=())


# --------------------------------------------------------------------------- helpers


def _class_dataset(ds, params: RegressionVsClassificationParams):
    """The dataset as a classification study with a continuous target, or a ConfigError."""
    if ds.task == "classification":
        if ds.y_continuous is None or ds.class_edges is None:
            raise ConfigError(
                "stages.regression_vs_classification: the regressors need a continuous target beside the classes "
                "(data.continuous_target) and class edges (data.labels.edges); this dataset has "
                f"continuous={ds.continuous!r}, class_edges={ds.class_edges!r}"
            )
        return ds
    edges = tuple(params.class_edges or ds.class_edges or (30.0, 60.0))
    names = tuple(params.class_names or (("low", "moderate", "high") if len(edges) == 2 else
                                         tuple(f"class_{i}" for i in range(len(edges) + 1))))
    if len(names) != len(edges) + 1:
        raise ConfigError(f"stages.regression_vs_classification.class_names: expected {len(edges) + 1} names "
                          f"for {len(edges)} edges, got {len(names)}")
    frame = ds.frame.copy()
    target = f"{ds.target}_class"
    codes = discretise_codes(frame[ds.target].to_numpy(float), edges)
    frame[target] = pd.Categorical(np.asarray(names, object)[codes], categories=list(names))
    return replace(ds, frame=frame, target=target, task="classification", classes=names, continuous=ds.target,
                   class_edges=edges)


def _one_fold(train: np.ndarray, test: np.ndarray, n_rows: int) -> Splits:
    return Splits("holdout", (Fold(0, 0, np.asarray(train), np.asarray(test)),), n_rows, 1, 1, np.asarray(train),
                  np.asarray(test))


def _protocol_splits(name: str, ctx, ds, params) -> tuple[Splits | None, str]:
    from workbench.config import SplitConfig

    shared = ctx.splits
    y, groups, seed = ds.y, ds.groups, ctx.seed
    in_stage = f"in-stage (make_splits, seed {seed})"
    if name == "holdout":
        if shared.test is not None:
            return _one_fold(shared.train, shared.test, shared.n_rows), "study splits"
        s = make_splits(SplitConfig(protocol="holdout", test_size=params.holdout_test_size, n_splits=2, n_repeats=1),
                        y, seed=seed, groups=groups)
        return _one_fold(s.train, s.test, s.n_rows), in_stage
    if name == "repeated_cv":
        if not shared.grouped and shared.protocol in ("repeated_kfold", "holdout", "dev_cv_test") and len(shared.folds) > 1:
            return shared, "study splits"
        cfg = SplitConfig(protocol="repeated_kfold", n_splits=params.cv_splits, n_repeats=params.cv_repeats)
        return make_splits(cfg, y, seed=seed, groups=groups), in_stage
    if groups is None:
        return None, "no group (run) column in the data"
    if shared.grouped:
        return shared, "study splits"
    if params.runs_splits is None:
        cfg = SplitConfig(protocol="leave_runs_out")
    else:
        n_groups = len(np.unique(groups))
        cfg = SplitConfig(protocol="group_kfold", n_splits=min(params.runs_splits, n_groups), n_repeats=1)
    return make_splits(cfg, y, seed=seed, groups=groups), in_stage


def _regressor_run(label, outputs, splits: Splits, ds, labels, edges, fold_ids) -> ModelRun:
    y_cont, y_true = ds.y_continuous, ds.y
    n_rep = max(f.repeat for f in splits.folds) + 1
    code = np.full((n_rep, splits.n_rows), -1, np.int16)
    value = np.full((n_rep, splits.n_rows), np.nan, np.float32)
    std = np.full((n_rep, splits.n_rows), np.nan, np.float32) if outputs[0]["std"] is not None else None
    metrics: dict[str, list[float]] = {}
    cm = np.zeros((len(labels), len(labels)), np.int64)
    for i, out in zip(fold_ids, outputs, strict=True):
        fold = splits.folds[i]
        c = discretise_codes(out["pred"], edges)
        pred_labels = np.asarray(labels, object)[c]
        scores = classification_scores(y_true[fold.test], pred_labels, labels, kappa_undefined=UNDEFINED_KAPPA)
        scores.update(regression_scores(y_cont[fold.test], out["pred"]))
        for k, v in scores.items():
            metrics.setdefault(k, []).append(float(v))
        cm += confusion_matrix(y_true[fold.test], pred_labels, labels)
        code[fold.repeat, fold.test] = c
        value[fold.repeat, fold.test] = out["pred"]
        if std is not None:
            std[fold.repeat, fold.test] = out["std"]
    return ModelRun(label, "regressor", {k: np.asarray(v) for k, v in metrics.items()},
                    np.asarray([o["fit"] for o in outputs]), np.asarray([o["predict"] for o in outputs]), cm, code,
                    value, std, tuple(o["info"] for o in outputs))


def _classifier_run(spec: ModelSpec, splits: Splits, ds, labels, ctx) -> ModelRun:
    fs = cross_validate(spec, ds, splits, executor=ctx.executor, seed=ctx.seed)
    cm = np.zeros((len(labels), len(labels)), np.int64)
    lookup = {lab: i for i, lab in enumerate(labels)}
    codes = np.fromiter((lookup[v] for v in ds.y.tolist()), np.int64, count=ds.n_rows)
    for fold in splits.folds:
        p = fs.oof[fold.repeat, fold.test]
        cm += np.bincount(codes[fold.test] * len(labels) + p, minlength=len(labels) ** 2).reshape(len(labels), -1)
    return ModelRun(fs.label, "classifier", dict(fs.metrics), fs.fit_seconds, fs.predict_seconds, cm, fs.oof)


def _leaderboard(models: dict[str, ModelRun]) -> pd.DataFrame:
    rows = []
    for label, run in models.items():
        row = {"model": label, "kind": run.kind}
        for m in ("mae", "rmse", "r2", "accuracy", "kappa", "weighted_kappa", "macro_f1"):
            if m in run.metrics:
                row[f"{m}_mean"], row[f"{m}_std"] = run.mean(m), run.std_of(m)
            else:
                row[f"{m}_mean"], row[f"{m}_std"] = np.nan, np.nan
        row["fit_seconds"] = float(np.mean(run.fit_seconds))
        row["predict_seconds"] = float(np.mean(run.predict_seconds))
        rows.append(row)
    return pd.DataFrame(rows)


def _tests(models: dict[str, ModelRun], splits: Splits, ds, labels, params) -> tuple[pd.DataFrame, str]:
    if len(models) < 2:
        return pd.DataFrame(), "none"
    frames = []
    if len(splits.folds) == 1:
        fold = splits.folds[0]
        truth = ds.y[fold.test]
        lab = np.asarray(labels, object)
        preds = {k: lab[r.pred_code[0, fold.test]] for k, r in models.items()}
        rows = []
        for a, b in itertools.combinations(models, 2):
            res = mcnemar_test(truth, preds[a], preds[b])
            diff = float(np.mean(preds[a] == truth) - np.mean(preds[b] == truth))
            rows.append({"metric": "accuracy", "model_a": a, "model_b": b, "mean_diff": diff,
                         "t": float(res.statistic), "p": float(res.p_value)})
        frame = pd.DataFrame(rows)
        frame["p_adjusted"] = adjust_pvalues(frame["p"].to_numpy(), params.correction)
        frame["significant"] = is_significant(frame["p_adjusted"].to_numpy(), params.alpha)
        frame["winner"] = [(r.model_a if r.mean_diff > 0 else r.model_b) if r.significant and r.mean_diff != 0
                           else None for r in frame.itertuples()]
        return frame, "McNemar (single hold-out test set)"
    for metric in params.test_metrics:
        scores = {k: r.metrics[metric] for k, r in models.items() if metric in r.metrics}
        if len(scores) < 2:
            continue
        frame = all_pairs(scores, corrected_ttest, alpha=params.alpha, correction=params.correction,
                          test_train_ratio=splits.test_train_ratio)
        frame.insert(0, "metric", metric)
        frames.append(frame)
    return (pd.concat(frames, ignore_index=True) if frames else pd.DataFrame()), "corrected resampled t-test"


def _calibration(run: ModelRun, ds, labels, edges, params) -> Calibration:
    m = np.isfinite(run.value) & np.isfinite(run.std)
    mu, sd = run.value[m].astype(float), run.std[m].astype(float)
    truth = np.broadcast_to(ds.y_continuous, run.value.shape)[m]
    cov = pd.DataFrame([{"level": lv, "z": float(norm.ppf(0.5 + lv / 2)),
                         "empirical": interval_coverage(truth, mu, sd, lv)} for lv in params.calibration_levels])
    prob = class_probabilities(mu, sd, edges)
    observed = discretise_codes(truth, edges)
    rel = reliability_table(prob, observed, labels, params.reliability_bins)
    onehot = np.eye(len(labels))[observed]
    return Calibration(cov, mean_nlpd(truth, mu, sd), rel, expected_calibration_error(rel),
                       float(np.mean(np.sum((prob - onehot) ** 2, axis=1))), float(np.mean(sd)), int(m.sum()))


def _subsets(features, params, wrapper) -> list[tuple[str, ...]]:
    subsets: list[tuple[str, ...]] = []
    if wrapper is not None:
        for attr in ("subsets", "selected_subsets"):
            found = getattr(wrapper, attr, None)
            if found:
                subsets = [tuple(s) for s in found]
                break
        if not subsets:
            sel = getattr(wrapper, "selected", None) or getattr(wrapper, "selected_features", None)
            if sel:
                subsets = [tuple(sel)]
        subsets = [s for s in subsets if s and all(f in features for f in s)]
    if not subsets and len(features) <= params.ablation_max_features:
        subsets = [c for r in range(1, len(features) + 1) for c in itertools.combinations(features, r)]
    torque = tuple(f for f in params.torque_features if f in features)
    for s in (tuple(features), torque):
        if s and s not in subsets:
            subsets.append(s)
    return subsets


# --------------------------------------------------------------------------- the stage


@stage("regression_vs_classification", version=1, params=RegressionVsClassificationParams)
def regression_vs_classification(ctx: StageContext, params: RegressionVsClassificationParams, *,
                                 wrapper_selection: Any = None) -> RegressionVsClassificationResult:
    """GPR/SVR/KRR discretised vs classifiers under hold-out, repeated CV and leave-runs-out (paper 000)."""
    ds = _class_dataset(ctx.dataset, params)
    labels, edges, features = tuple(ds.classes), tuple(ds.class_edges), tuple(ds.features)
    X = ds.frame.loc[:, list(features)].to_numpy(np.float64)
    y_cont = ds.y_continuous
    notes: list[str] = []

    plan: dict[str, tuple[Splits, str]] = {}
    for name in params.protocols:
        splits, source = _protocol_splits(name, ctx, ds, params)
        if splits is None:
            notes.append(f"protocol {name} skipped: {source}")
            continue
        plan[name] = (splits, source)

    # All regressor fits of every protocol (and the ablation) in one executor batch: better load balance.
    jobs: list[_RegJob] = []
    index: list[tuple[str, str, int]] = []
    main_specs = (*(BASELINE_REGRESSORS if params.baselines else ()), *params.regressors)
    baseline_labels = {b.display for b in BASELINE_REGRESSORS} if params.baselines else set()
    for pname, (splits, _) in plan.items():
        for spec in main_specs:
            for i, fold in enumerate(splits.folds):
                seed = fold_seed(ctx.seed, f"{pname}/{model_identity(spec)}", i)
                jobs.append(_RegJob(spec, params, X, y_cont, fold.train, fold.test, seed, True))
                index.append(("main", pname, i))
    ablation_jobs: list[tuple[str, tuple[str, ...]]] = []
    ablation_note = ""
    if params.ablation and "holdout" in plan:
        fold = plan["holdout"][0].folds[0]
        train = fold.train
        if params.ablation_max_train is not None and len(train) > params.ablation_max_train:
            train = np.sort(ctx.rng("regression_vs_classification", "ablation").choice(
                train, params.ablation_max_train, replace=False))
        subsets = _subsets(features, params, wrapper_selection)
        ablation_note = (f"hold-out test rows ({len(fold.test)}); models fitted on {len(train)} of the "
                         f"{len(fold.train)} hold-out training rows (seeded subsample) for every subset, "
                         f"{len(subsets)} subsets" + (" from the wrapper stage" if wrapper_selection is not None else ""))
        for spec in params.regressors:
            for subset in subsets:
                cols = [features.index(f) for f in subset]
                seed = fold_seed(ctx.seed, f"ablation/{model_identity(spec)}/{'+'.join(subset)}", 0)
                jobs.append(_RegJob(spec, params, X[:, cols], y_cont, train, fold.test, seed, False))
                index.append(("ablation", spec.display, len(ablation_jobs)))
                ablation_jobs.append((spec.display, subset))
    with ctx.progress.task("regression_vs_classification: regressor fits", total=len(jobs)) as advance:
        outputs = ctx.executor.map(_run_regressor, jobs, on_done=advance)

    protocols: dict[str, ProtocolResult] = {}
    gpr_rows, tune_rows = [], []
    for pname, (splits, source) in plan.items():
        models: dict[str, ModelRun] = {}
        for spec in main_specs:
            outs = [o for o, (kind, p, _), j in zip(outputs, index, jobs, strict=True)
                    if kind == "main" and p == pname and j.spec is spec]
            run = _regressor_run(spec.display, outs, splits, ds, labels, edges, range(len(splits.folds)))
            models[spec.display] = run
            for i, info in enumerate(run.fold_info):
                if spec.kind == "gpr":
                    gpr_rows.append({"protocol": pname, "model": spec.display, "fold": i,
                                     "n_train": outs[i]["n_train"], **info})
                elif "best_params" in info:
                    tune_rows.append({"protocol": pname, "model": spec.display, "fold": i, "n_tune": info["n_tune"],
                                      **{f"best_{k}": v for k, v in info["best_params"].items()}})
        for cspec in params.classifiers:
            with ctx.progress.task(f"regression_vs_classification: {model_label(cspec)} ({pname})",
                                   total=len(splits.folds)):
                models[model_label(cspec)] = _classifier_run(cspec, splits, ds, labels, ctx)
        tests, test_kind = _tests({k: v for k, v in models.items() if k not in baseline_labels}, splits, ds, labels,
                                  params)
        gpr = next((r.display for r in params.regressors if r.kind == "gpr"), None)
        calib = _calibration(models[gpr], ds, labels, edges, params) if gpr else None
        protocols[pname] = ProtocolResult(
            pname, PROTOCOL_TITLES[pname], source, len(splits.folds),
            float(np.mean([len(f.train) for f in splits.folds])), float(np.mean([len(f.test) for f in splits.folds])),
            splits.test_train_ratio, models, _leaderboard(models), tests, test_kind, calib, gpr)

    ab_rows = []
    torque = tuple(f for f in params.torque_features if f in features)
    for (kind, _, k), out in zip(index, outputs, strict=True):
        if kind != "ablation":
            continue
        label, subset = ablation_jobs[k]
        fold = plan["holdout"][0].folds[0]
        pred_labels = np.asarray(labels, object)[discretise_codes(out["pred"], edges)]
        sc = regression_scores(y_cont[fold.test], out["pred"])
        cl = classification_scores(ds.y[fold.test], pred_labels, labels, kappa_undefined=UNDEFINED_KAPPA)
        ab_rows.append({"regressor": label, "subset": " + ".join(subset), "n_features": len(subset),
                        "is_full": subset == features, "is_torque_only": bool(torque) and subset == torque,
                        "mae": sc["mae"], "rmse": sc["rmse"], "r2": sc["r2"], "accuracy": cl["accuracy"],
                        "kappa": cl["kappa"], "fit_seconds": out["fit"]})
    ablation = pd.DataFrame(ab_rows, columns=["regressor", "subset", "n_features", "is_full", "is_torque_only", "mae",
                                              "rmse", "r2", "accuracy", "kappa", "fit_seconds"])

    flattery = _flattery(protocols)
    series = _series(protocols, ds)
    if not ds.simulated:
        notes.append(f"data: {ds.source}")
    return RegressionVsClassificationResult(
        protocols=protocols, regressors=tuple(r.display for r in params.regressors),
        classifiers=tuple(model_label(c) for c in params.classifiers), labels=labels, edges=edges,
        features=features, ablation=ablation, ablation_note=ablation_note, flattery=flattery,
        gpr_fits=pd.DataFrame(gpr_rows), tuning=pd.DataFrame(tune_rows), series=series,
        simulated=bool(ds.simulated), notes=tuple(notes))


def _flattery(protocols: dict[str, ProtocolResult]) -> pd.DataFrame:
    """Per model and metric: value under each protocol and the gap of each random split to leave-runs-out."""
    rows = []
    if not protocols:
        return pd.DataFrame()
    models = next(iter(protocols.values())).models
    for label in models:
        for metric in ("accuracy", "kappa", "mae"):
            row: dict[str, Any] = {"model": label, "metric": metric}
            for pname, pr in protocols.items():
                run = pr.models.get(label)
                row[pname] = run.mean(metric) if run is not None and metric in run.metrics else np.nan
            if "leave_runs_out" in protocols:
                for rnd in ("holdout", "repeated_cv"):
                    if rnd in protocols:
                        row[f"{rnd}_minus_lro"] = row[rnd] - row["leave_runs_out"]
            if not all(np.isnan(v) for k, v in row.items() if k in protocols):
                rows.append(row)
    return pd.DataFrame(rows)


def _series(protocols: dict[str, ProtocolResult], ds) -> pd.DataFrame | None:
    """GPR test predictions with run and time (first repeat) for the Fig. 5b plots."""
    if ds.time is None or ds.group is None:
        return None
    frames = []
    for pname, pr in protocols.items():
        if pr.gpr_label is None or pname == "repeated_cv":
            continue
        run = pr.models[pr.gpr_label]
        m = np.isfinite(run.value[0]) & np.isfinite(run.std[0])
        frames.append(pd.DataFrame({"protocol": pname, "run": ds.frame[ds.group].to_numpy()[m],
                                    "t": ds.frame[ds.time].to_numpy(float)[m], "truth": ds.y_continuous[m],
                                    "mu": run.value[0][m].astype(float), "sigma": run.std[0][m].astype(float)}))
    return pd.concat(frames, ignore_index=True).sort_values(["protocol", "run", "t"]) if frames else None


STAGE = regression_vs_classification
