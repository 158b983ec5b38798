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
hyperparameters by marginal likelihood through :class:`~workbench.estimators.gpr.FastGPRegressor`.
Exact or fast path is chosen once for all GPR fits by their estimated cost
(:func:`~workbench.estimators.gpr.choose_path`: rows x dimensions x restarts x fits, a model of the
``O(n^3)`` work in CPU seconds, so the choice does not depend on the core count): exact when the
estimate is within ``gpr_exact_budget``, else the fast path (a start on ``gpr_subsample`` rows refined on
the block composite likelihood of all rows, blocks of at most ``gpr_block_size``; then the exact
posterior on all rows). The choice and its reason are in the result's ``gpr_choice`` and notes; the
path, method, rows and blocks of every fit are reported. A stage estimated to take over
``estimate_announce_seconds`` (20 s) announces it through the progress display first.
Train/test times are wall-clock per fit, measured in the run, tuning included.

Calibration of the GPR predictive Gaussian ``N(mu, sigma^2)``: coverage of central intervals
``mu +/- z sigma`` with ``z = Phi^-1((1 + level) / 2)``; mean negative log predictive density
``0.5 log(2 pi sigma^2) + (y - mu)^2 / (2 sigma^2)``; class probabilities
``P(lo <= slip < hi) = Phi((hi - mu) / sigma) - Phi((lo - mu) / sigma)`` with a reliability
diagram (one-vs-rest, equal-width probability bins).
"""


from __future__ import annotations

import itertools
from dataclasses import replace
from typing import Literal

import numpy as np
import pandas as pd
from pydantic import Field, field_validator, model_validator

from workbench.data.protocol_sets import (
    PROTOCOL_TITLES,
    PROTOCOLS,
    ProtocolOptions,
    cap_training_rows,
    protocol_splits,
)
from workbench.data.splits import Splits
from workbench.engine.contracts import SubsetSearch
from workbench.engine.stage import StageParams, stage
from workbench.errors import ConfigError
from workbench.evaluation import ModelSpec, model_label
from workbench.evaluation.cross_validation import discretise_codes, fold_seed
from workbench.evaluation.fold_fit import describe_fit
from workbench.evaluation.models import coerce_models, model_identity
from workbench.evaluation.regressors import (
    BASELINE_REGRESSORS,
    KernelSpec,
    RegressorSettings,
    RegressorSpec,
)
from workbench.stages._regcls_fit import RegJob, gpr_path_choice, job_cost, run_regressor
from workbench.stages._regcls_results import (
    ModelRun,
    ProtocolResult,
    RegressionVsClassificationResult,
    classifier_run,
    flattery,
    fold_regression_scores,
    gpr_calibration,
    gpr_series,
    leaderboard,
    paired_tests,
    regressor_run,
)
from workbench.stages.context import StageContext
from workbench.stats import classification_scores
from workbench.stats.metrics import UNDEFINED_KAPPA

#: Wall seconds (estimated, on the executor's workers) from which the stage announces its estimate.
ESTIMATE_SECONDS = 20.0

__all__ = ["STAGE", "ModelRun", "RegressionVsClassificationParams", "RegressionVsClassificationResult",
           "RegressorSpec", "regression_vs_classification"]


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
    gpr_path: Literal["auto", "exact", "fast"] = "auto"
    """``auto``: exact GPR when all its fits are estimated within ``gpr_exact_budget``, else the fast path."""
    gpr_exact_budget: float = Field(120.0, gt=0)
    """CPU seconds (all GPR fits of the stage, estimated) up to which ``auto`` takes the exact path."""
    max_train_rows: int | None = Field(None, ge=50)
    """Cap on every fit's training rows (a seeded subsample per fold, the same for every model; test rows
    unchanged). None: all rows. GPR and KRR cost ``O(n^3)`` in them (see the study file for the default's cost)."""
    estimate_announce_seconds: float = Field(ESTIMATE_SECONDS, ge=0)
    """Announce the stage's estimate through the progress display when it is at least this many wall seconds."""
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

    def regressor_settings(self) -> RegressorSettings:
        """The factory's settings (kernel, GPR fast path, SVR/KRR tuning) from these params."""
        return RegressorSettings(kernel=self.kernel,
                                 gpr_subsample=self.gpr_subsample, gpr_restarts=self.gpr_restarts,
                                 gpr_hyperparameters=self.gpr_hyperparameters, gpr_block_size=self.gpr_block_size,
                                 tune_subsample=self.tune_subsample, tune_folds=self.tune_folds)

    def protocol_options(self) -> ProtocolOptions:
        """How the in-stage partitions are made (:func:`workbench.data.protocol_sets.protocol_splits`)."""
        return ProtocolOptions(holdout_test_size=self.holdout_test_size, cv_splits=self.cv_splits,
                               cv_repeats=self.cv_repeats, runs_splits=self.runs_splits)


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



def _subsets(features, params, wrapper: SubsetSearch | None) -> list[tuple[str, ...]]:
    subsets: list[tuple[str, ...]] = []
    if wrapper is not None:  # every subset the wrapper evaluated
        subsets = [tuple(s) for s in wrapper.subsets]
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
                                 wrapper_selection: SubsetSearch | None = None) -> RegressionVsClassificationResult:
    """GPR/SVR/KRR discretised vs classifiers under hold-out, repeated CV and leave-runs-out (paper 000)."""
    ds = _class_dataset(ctx.dataset, params)
    labels, edges, features = tuple(ds.classes), tuple(ds.class_edges), tuple(ds.features)
    X = ds.frame.loc[:, list(features)].to_numpy(np.float64)
    y_cont = ds.y_continuous
    notes: list[str] = []
    settings = params.regressor_settings()

    plan: dict[str, tuple[Splits, str]] = {}
    for name in params.protocols:
        splits, source = protocol_splits(name, ctx.splits, ds.y, ds.groups, ctx.seed, params.protocol_options())
        if splits is None:
            notes.append(f"protocol {name} skipped: {source}")
            continue
        if params.max_train_rows is not None and max(len(f.train) for f in splits.folds) > params.max_train_rows:
            splits = cap_training_rows(splits, params.max_train_rows, ctx.seed_for("regression_vs_classification", name))
            source += f"; training rows capped at {params.max_train_rows} per fit (seeded subsample)"
        plan[name] = (splits, source)

    # All regressor fits of every protocol (and the ablation) in one executor batch: better load balance.
    jobs: list[RegJob] = []
    index: list[tuple[str, str, int]] = []
    main_specs = (*(BASELINE_REGRESSORS if params.baselines else ()), *params.regressors)
    baseline_labels = {b.display for b in BASELINE_REGRESSORS} if params.baselines else set()
    for pname, (splits, _) in plan.items():
        for spec in main_specs:
            for i, fold in enumerate(splits.folds):
                seed = fold_seed(ctx.seed, f"{pname}/{model_identity(spec)}", i)
                where = f"{describe_fit(spec.display, fold, ds.groups, ds.group)} under protocol {pname}"
                jobs.append(RegJob(spec, settings, X, y_cont, fold.train, fold.test, seed, True, where))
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
                where = f"model '{spec.display}' on features {' + '.join(subset)} (ablation, hold-out test rows)"
                jobs.append(RegJob(spec, settings, X[:, cols], y_cont, train, fold.test, seed, False, where))
                index.append(("ablation", spec.display, len(ablation_jobs)))
                ablation_jobs.append((spec.display, subset))
    choice = gpr_path_choice(jobs, settings, budget_seconds=params.gpr_exact_budget, path=params.gpr_path)
    if choice is not None:
        settings = replace(settings, gpr_fast=choice.path == "fast")
        jobs = [replace(j, settings=settings) for j in jobs]
        workers = max(1, int(getattr(ctx.executor, "n_workers", 1)))
        notes.append(choice.describe(workers))
        if choice.seconds() / workers >= params.estimate_announce_seconds:
            ctx.progress.estimate("regression_vs_classification", choice.seconds() / workers,
                                  f"{choice.n_fits} GPR fits ({choice.path} path)", workers)
    # Costliest first (longest-processing-time order), so no long fit starts alone at the tail of the
    # batch; the outputs are put back in job order (each job carries its own seed: results do not move).
    order = sorted(range(len(jobs)), key=lambda k: -job_cost(jobs[k]))
    with ctx.progress.task("regression_vs_classification: regressor fits", total=len(jobs)) as advance:
        done = ctx.executor.map(run_regressor, [jobs[k] for k in order], on_done=advance)
    outputs: list = [None] * len(jobs)
    for k, out in zip(order, done, strict=True):
        outputs[k] = out

    protocols: dict[str, ProtocolResult] = {}
    gpr_rows, tune_rows = [], []
    for pname, (splits, source) in plan.items():
        models: dict[str, ModelRun] = {}
        for spec in main_specs:
            outs = [o for o, (kind, p, _), j in zip(outputs, index, jobs, strict=True)
                    if kind == "main" and p == pname and j.spec is spec]
            run = regressor_run(spec.display, outs, splits, ds, labels, edges, range(len(splits.folds)), pname)
            models[spec.display] = run
            notes.extend(n for n in run.undefined if n not in notes)  # one note per fold, not per model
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
                models[model_label(cspec)] = classifier_run(cspec, splits, ds, labels, ctx.executor, ctx.seed)
        tests, test_kind = paired_tests({k: v for k, v in models.items() if k not in baseline_labels}, splits, ds,
                                        labels, metrics=params.test_metrics, alpha=params.alpha,
                                        correction=params.correction)
        gpr = next((r.display for r in params.regressors if r.kind == "gpr"), None)
        calib = (gpr_calibration(models[gpr], ds, labels, edges, levels=params.calibration_levels,
                                 n_bins=params.reliability_bins) if gpr else None)
        protocols[pname] = ProtocolResult(
            pname, PROTOCOL_TITLES[pname], source, len(splits.folds),
            float(np.mean([len(f.train) for f in splits.folds])), float(np.mean([len(f.test) for f in splits.folds])),
            splits.test_train_ratio, models, leaderboard(models), tests, test_kind, calib, gpr)

    ab_rows = []
    torque = tuple(f for f in params.torque_features if f in features)
    for (kind, _, k), out in zip(index, outputs, strict=True):
        if kind != "ablation":
            continue
        label, subset = ablation_jobs[k]
        fold = plan["holdout"][0].folds[0]
        pred_labels = np.asarray(labels, object)[discretise_codes(out["pred"], edges)]
        sc = fold_regression_scores(y_cont[fold.test], out["pred"])
        cl = classification_scores(ds.y[fold.test], pred_labels, labels, kappa_undefined=UNDEFINED_KAPPA)
        ab_rows.append({"regressor": label, "subset": " + ".join(subset), "n_features": len(subset),
                        "is_full": subset == features, "is_torque_only": bool(torque) and subset == torque,
                        "mae": sc["mae"], "rmse": sc["rmse"], "r2": sc["r2"], "accuracy": cl["accuracy"],
                        "kappa": cl["kappa"], "fit_seconds": out["fit"]})
    ablation = pd.DataFrame(ab_rows, columns=["regressor", "subset", "n_features", "is_full", "is_torque_only", "mae",
                                              "rmse", "r2", "accuracy", "kappa", "fit_seconds"])

    gaps = flattery(protocols)
    series = gpr_series(protocols, ds)
    if not ds.simulated:
        notes.append(f"data: {ds.source}")
    return RegressionVsClassificationResult(
        protocols=protocols, regressors=tuple(r.display for r in params.regressors),
        classifiers=tuple(model_label(c) for c in params.classifiers), labels=labels, edges=edges,
        features=features, ablation=ablation, ablation_note=ablation_note, flattery=gaps,
        gpr_fits=pd.DataFrame(gpr_rows), tuning=pd.DataFrame(tune_rows), series=series,
        simulated=bool(ds.simulated), notes=tuple(notes), gpr_choice=choice.describe() if choice else "")



STAGE = regression_vs_classification
