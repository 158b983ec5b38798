"""One regressor fit of the regression-vs-classification stage, and the GPR path choice over all of them.

A :class:`RegJob` is a picklable work item (the executor may run it in another process): spec,
factory settings, the data, one fold's rows and seed. :func:`run_regressor` fits, predicts (with
the GPR predictive standard deviation where wanted) and reports wall-clock fit and predict times,
tuning included, plus what the report shows per fit (GPR path and kernel; SVR/KRR best grid point).
"""

from __future__ import annotations

import time
import warnings
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
from sklearn.exceptions import ConvergenceWarning
from sklearn.pipeline import Pipeline

from workbench.errors import UserError
from workbench.estimators.gpr_cost import PathChoice, choose_path
from workbench.estimators.subsample_search import SubsampleGridSearchRegressor
from workbench.evaluation.regressors import RegressorSettings, RegressorSpec, build_regressor


@dataclass(frozen=True)
class RegJob:
    """One regressor on one fold (rows of ``X``/``y``); ``want_std``: also the GPR predictive deviation."""

    spec: RegressorSpec
    settings: RegressorSettings
    X: np.ndarray
    y: np.ndarray
    train: np.ndarray
    test: np.ndarray
    seed: int
    want_std: bool
    where: str = ""
    """The fit named for an error message: model, protocol, fold and test runs."""


def run_regressor(job: RegJob) -> dict[str, Any]:
    """Fit on ``job.train``, predict ``job.test``: ``pred``, ``std``, ``fit``/``predict`` seconds, ``info``."""
    est = build_regressor(job.spec, job.settings, job.X.shape[1], job.seed)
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
    _check_finite(job, np.asarray(pred, float), "prediction")
    if std is not None:
        _check_finite(job, np.asarray(std, float), "predictive standard deviation")
    info: dict[str, Any] = {}
    final = est.named_steps["model"] if isinstance(est, Pipeline) else est
    if job.spec.kind == "gpr":
        info = {"path": final.path_, "hyperparameter_method": final.hyperparameter_method_,
                "n_hyperparameter": final.n_hyperparameter_, "n_blocks": final.n_blocks_, "kernel": str(final.kernel_),
                "factor": final.factor_precision_}
    elif isinstance(final, SubsampleGridSearchRegressor):
        info = {"best_params": {k.removeprefix("model__"): v for k, v in final.best_params_.items()},
                "n_tune": final.n_tune_}
    return {"pred": np.asarray(pred, float), "std": None if std is None else np.asarray(std, float),
            "fit": t1 - t0, "predict": t2 - t1, "info": info, "n_train": len(job.train)}


def _check_finite(job: RegJob, values: np.ndarray, what: str) -> None:
    """A UserError naming the fit when a regressor returned a NaN or infinite ``what`` (issue #21).

    Raised in the worker as soon as the fit returns, not after every other fit of the stage: a model
    that cannot predict some test rows leaves its MAE, RMSE, R^2 and class accuracy undefined on that
    fold, and a mean or paired test over folds would hide it.
    """
    bad = ~np.isfinite(values)
    if not bad.any():
        return
    first = int(np.flatnonzero(bad)[0])
    raise UserError(
        f"stages.regression_vs_classification.regressors: {job.where or f'regressor {job.spec.display!r}'} "
        f"returned a non-finite {what} for {int(bad.sum())} of its {len(values)} test rows (first: "
        f"{values[first]!r} at data row {int(job.test[first])}), so its mae, rmse, r2 and accuracy are undefined on "
        "that fold; check the regressor's params (or its inputs) or remove it from 'regressors'"
    )


#: Relative cost of one fit per kind at the same training rows (profile of the default study, session 6:
#: one hold-out fold of 8,803 rows took GPR 38, KRR 15, SVR 6 CPU seconds); other regressors are cheap.
_KIND_COST = {"gpr": 6.0, "krr": 2.5, "svr": 1.0}


def job_cost(job: RegJob) -> float:
    """Rough relative cost of ``job`` (only the submission order depends on it): kind weight x ``n_train^2``.

    Kernel methods cost between ``O(n^2)`` (SVR, predictions) and ``O(n^3)`` (Cholesky); the square
    orders the default study's fits as their measured times do.
    """
    return _KIND_COST.get(job.spec.kind, 0.05) * (len(job.train) / 1000.0) ** 2


def gpr_path_choice(jobs: list[RegJob], settings: RegressorSettings, *, budget_seconds: float,
                    path: Literal["auto", "exact", "fast"]) -> PathChoice | None:
    """One exact-or-fast choice for every GPR job, by estimated cost (:func:`~workbench.estimators.gpr_cost.choose_path`).

    None when there is no GPR job. The hand-written gradient (cheaper fast-path start) applies to
    the squared-exponential kernel with white noise.
    """
    k = settings.kernel
    fits = [(len(j.train), len(j.test) if j.want_std else 0, j.X.shape[1], k.n_hyperparameters(j.X.shape[1]))
            for j in jobs if j.spec.kind == "gpr"]
    if not fits:
        return None
    return choose_path(fits, restarts=settings.gpr_restarts, subsample_size=settings.gpr_subsample,
                       hyperparameters=settings.gpr_hyperparameters, block_size=settings.gpr_block_size,
                       hand_gradient=k.base == "squared_exponential" and k.white_noise,
                       budget_seconds=budget_seconds, path=path)
