"""Baselines: is the problem learnable at all? (paper 001, section V.A and Table I).

Every model of the line-up (default: paper 001's ZeroR, OneR, MLP, J48, Random Forest, SMO) is
scored on the study's shared folds with :func:`workbench.evaluation.cross_validate`. The problem
is called *learnable* when every model is significantly better than ZeroR, the majority-class
predictor: a corrected resampled t-test (Nadeau & Bengio 2003) of each model against ZeroR on
the same folds, per metric, with Holm's correction over the models of that metric's family.

The test is two-sided and "above" also needs a positive mean difference, so the verdict is
slightly conservative compared with a one-sided test at the same ``alpha``.

In a regression study (a continuous target, ``data.task: regression``) the reference is the
regression ZeroR (the training mean) beside the median predictor; "learnable" means every other
model has a significantly lower RMSE and MAE than the mean predictor (same test, same correction).

The per-fold :class:`~workbench.evaluation.FoldScores` of every model are kept in the result so
later stages (significance) reuse them instead of refitting. The OneR rule fitted on the pool
rows is kept as text (paper 001: "the minimum-error feature used is Motor Torque").
"""

from __future__ import annotations

import difflib
from dataclasses import dataclass
from typing import Literal

import numpy as np
import pandas as pd
from pydantic import Field, field_validator, model_validator

from workbench.config_errors import did_you_mean
from workbench.engine.stage import StageParams, stage
from workbench.errors import ConfigError
from workbench.evaluation import (
    CVRequest,
    FoldScores,
    ModelSpec,
    build_model,
    cross_validate_many,
    model_label,
)
from workbench.evaluation.models import REGRESSION_BASELINES, coerce_models
from workbench.stages.context import StageContext
from workbench.stats import HIGHER_IS_BETTER, adjust_pvalues, corrected_ttest
from workbench.stats.significance_rule import is_significant

#: Paper 001's line-up (Table I): ZeroR, OneR, MLP, J48, Random Forest, SMO.
PAPER_001_MODELS: tuple[str, ...] = ("zero_r", "one_r", "mlp", "j48", "random_forest", "svm")

#: The metrics cross_validate reports for a classification study.
CLASSIFICATION_METRICS: tuple[str, ...] = (
    "accuracy",
    "kappa",
    "weighted_kappa",
    "quadratic_weighted_kappa",
    "balanced_accuracy",
    "macro_f1",
)

#: The metrics cross_validate reports for a regression study (lower is better except r2).
REGRESSION_METRICS: tuple[str, ...] = ("rmse", "mae", "r2")

#: Name of the majority-class baseline in the zoo.
BASELINE = "zero_r"

#: Line-up of a regression study when its models are left at the (classification) default: the two
#: constant baselines (mean = ZeroR, median), then linear, tree-ensemble and neighbour regressors.
REGRESSION_MODELS: tuple[str, ...] = (*REGRESSION_BASELINES, "ridge", "random_forest_regressor", "knn_regressor")


def regression_params(params: BaselinesParams) -> BaselinesParams:
    """The params of a regression study: classification defaults replaced by their regression twins.

    Models left at paper 001's (classification) line-up become :data:`REGRESSION_MODELS`; metrics
    left at the classification defaults become ``rmse, mae, r2`` (tests on ``rmse`` and ``mae``).
    A classification metric named explicitly stays and is reported as not computed.
    """
    default = BaselinesParams()
    update = {}
    if params.models == default.models:
        update["models"] = tuple(ModelSpec(name=m) for m in REGRESSION_MODELS)
    if params.metrics == default.metrics:
        update["metrics"] = REGRESSION_METRICS
    if params.test_metrics == default.test_metrics:
        update["test_metrics"] = ("rmse", "mae")
    return params.model_copy(update=update)


class BaselinesParams(StageParams):
    """Parameters of the ``baselines`` stage.

    Attributes
    ----------
    models
        Zoo models to score (names or ``{name, label, params}`` mappings). ZeroR is added in
        front when absent: the learnability verdict is defined against it.
    metrics
        Metrics shown in the report tables (all are computed and kept).
    test_metrics
        Metrics on which each model is tested against ZeroR (Holm-adjusted per metric).
    features
        Feature subset (default: every feature of the dataset).
    alpha
        Significance level applied to the Holm-adjusted p-values.
    correction
        Multiple-comparison correction over the models of one metric.
    repeats
        Score on the folds of the first ``repeats`` repetitions of the shared folds only
        (default 1: one k-fold CV, as Weka's Explorer produced paper 001's Table I); ``null`` for
        every repetition. The significance stage extends the scores to all shared folds
        (reusing these) for its 10 x 10 paired tests.
    """

    models: tuple[ModelSpec, ...] = Field(default_factory=lambda: tuple(ModelSpec(name=m) for m in PAPER_001_MODELS))
    metrics: tuple[str, ...] = ("kappa", "accuracy", "weighted_kappa", "balanced_accuracy", "macro_f1")
    test_metrics: tuple[str, ...] = ("accuracy", "kappa")
    features: tuple[str, ...] | None = None
    alpha: float = Field(0.05, gt=0, lt=1)
    correction: Literal["holm", "bonferroni", "bh", "none"] = "holm"
    repeats: int | None = Field(1, ge=1)

    @field_validator("models", mode="before")
    @classmethod
    def _coerce_models(cls, v):
        return coerce_models(v)

    @field_validator("metrics", "test_metrics")
    @classmethod
    def _known_metrics(cls, v: tuple[str, ...]) -> tuple[str, ...]:
        for m in v:
            if m not in HIGHER_IS_BETTER:
                raise ValueError(
                    f"unknown metric {m!r}" + did_you_mean(m, list(HIGHER_IS_BETTER))
                    + f" Known: {', '.join(HIGHER_IS_BETTER)}"
                )
        return v

    @model_validator(mode="after")
    def _unique_labels(self) -> BaselinesParams:
        labels = [model_label(s) for s in self.models]
        dup = sorted({x for x in labels if labels.count(x) > 1})
        if dup:
            raise ValueError(f"models: two models share the label {dup[0]!r}; give one a distinct 'label'")
        if not self.models:
            raise ValueError("models: expected at least one model")
        return self


@dataclass(frozen=True)
class OneRSummary:
    """The OneR rule fitted on the pool rows (all CV rows)."""

    feature: str
    rule: str
    """Weka-style rule text (``str(OneRRule)``)."""
    training_accuracy: float
    attribute_accuracy: dict[str, float]
    """Training accuracy of each feature's own rule (OneR's ranking)."""


@dataclass(frozen=True)
class BaselinesResult:
    """Scores of every baseline model on the shared folds, and the learnability verdict.

    Attributes
    ----------
    scores
        Model label -> per-fold scores (same folds, same order, for every model).
    specs
        Model label -> ModelSpec, in display order (ZeroR first when it was added).
    baseline
        Label of the ZeroR model the tests compare against.
    table
        One row per model: ``model``, ``kappa_mean``, ``kappa_std``, ``accuracy_pct_mean``,
        ``accuracy_pct_std`` (paper 001 Table I), then ``<metric>_mean``/``<metric>_std`` for
        every computed metric and ``fit_seconds``/``predict_seconds`` (mean per fold).
    tests
        One row per (model, metric): ``model``, ``metric``, ``mean_diff`` (model - ZeroR),
        ``t``, ``p``, ``p_adjusted``, ``significant`` (adjusted p <= alpha and mean_diff > 0).
    verdicts
        Model label -> True when the model is significantly above ZeroR on every test metric.
    learnable
        True when every model (other than ZeroR) is; None when there is no other model.
    """

    scores: dict[str, FoldScores]
    specs: dict[str, ModelSpec]
    baseline: str
    features: tuple[str, ...]
    metrics: tuple[str, ...]
    test_metrics: tuple[str, ...]
    table: pd.DataFrame
    tests: pd.DataFrame
    verdicts: dict[str, bool]
    learnable: bool | None
    alpha: float
    correction: str
    test_train_ratio: float
    one_r: OneRSummary | None
    baseline_added: bool
    n_folds: int


def _check_features(requested: tuple[str, ...] | None, available: tuple[str, ...]) -> tuple[str, ...]:
    if requested is None:
        return tuple(available)
    for f in requested:
        if f not in available:
            hint = difflib.get_close_matches(f, list(available), n=1, cutoff=0.5)
            raise ConfigError(
                f"stages.baselines.features: unknown feature {f!r}" + (f"; did you mean {hint[0]!r}?" if hint else ".")
                + f" Features of this dataset: {', '.join(available)}"
            )
    if not requested:
        raise ConfigError("stages.baselines.features: expected at least one feature, got an empty list")
    return tuple(requested)


def _fit_one_r(spec: ModelSpec, dataset, rows: np.ndarray, features: tuple[str, ...], seed: int) -> OneRSummary:
    """Fit OneR on ``rows`` with named columns so the rule prints the feature's name."""
    est = build_model(spec, n_features=len(features), n_classes=len(dataset.classes or ()), seed=seed,
                      classes=tuple(dataset.classes) if dataset.classes else None)
    X = dataset.frame.iloc[rows][list(features)]
    est.fit(X, dataset.y[rows])
    rule = est.rule_
    return OneRSummary(
        feature=str(rule.feature),
        rule=str(rule),
        training_accuracy=float(rule.accuracy),
        attribute_accuracy={f: float(s) for f, s in zip(features, est.attribute_scores_, strict=True)},
    )


def _table(scores: dict[str, FoldScores], metrics: tuple[str, ...], *, regression: bool = False) -> pd.DataFrame:
    rows = []
    for label, fs in scores.items():
        row = {"model": label} if regression else {
            "model": label,
            "kappa_mean": fs.mean("kappa"),
            "kappa_std": fs.std("kappa"),
            "accuracy_pct_mean": 100.0 * fs.mean("accuracy"),
            "accuracy_pct_std": 100.0 * fs.std("accuracy"),
        }
        for m in metrics:
            row[f"{m}_mean"] = fs.mean(m)
            row[f"{m}_std"] = fs.std(m)
        row["fit_seconds"] = float(np.mean(fs.fit_seconds))
        row["predict_seconds"] = float(np.mean(fs.predict_seconds))
        rows.append(row)
    return pd.DataFrame(rows)


def _tests(scores: dict[str, FoldScores], baseline: str, test_metrics: tuple[str, ...], ratio: float,
           alpha: float, correction: str, splits=None, groups=None) -> pd.DataFrame:
    others = [label for label in scores if label != baseline]
    frames = []
    for metric in test_metrics:
        higher = HIGHER_IS_BETTER[metric]
        rows = []
        for label in others:
            bad = _first_undefined(scores, (label, baseline), metric, splits, groups)
            if bad:
                # Rule: a test needing a score that is undefined on some fold is not made (p = NaN, not
                # significant) and says which; the stage finishes and every fit is kept (cached).
                rows.append({"model": label, "metric": metric, "mean_diff": np.nan, "t": np.nan, "p": np.nan,
                             "undefined": bad})
                continue
            res = corrected_ttest(scores[label].metrics[metric], scores[baseline].metrics[metric],
                                  test_train_ratio=ratio)
            rows.append({"model": label, "metric": metric, "mean_diff": res.mean_diff, "t": res.t, "p": res.p_value,
                         "undefined": ""})
        if not rows:
            continue
        frame = pd.DataFrame(rows)
        # One family per metric: the models tested against the same baseline on that metric.
        frame["p_adjusted"] = np.nan
        ok = frame["p"].notna().to_numpy()
        if ok.any():
            frame.loc[ok, "p_adjusted"] = adjust_pvalues(frame.loc[ok, "p"].to_numpy(), correction)
        better = frame["mean_diff"] > 0 if higher else frame["mean_diff"] < 0
        frame["significant"] = is_significant(frame["p_adjusted"].to_numpy(), alpha) & better
        frames.append(frame)
    if not frames:
        return pd.DataFrame(columns=["model", "metric", "mean_diff", "t", "p", "p_adjusted", "significant"])
    out = pd.concat(frames, ignore_index=True)
    if not out["undefined"].astype(bool).any():
        out = out.drop(columns=["undefined"])
    return out


def _first_undefined(scores: dict[str, FoldScores], labels: tuple[str, ...], metric: str, splits=None,
                     groups=None) -> str:
    """``"<model>: <metric> is not finite on ... (repeat r, fold k, runs ...)"`` for the first bad fold, else ``""``."""
    for label in labels:
        values = np.asarray(scores[label].metrics[metric], dtype=float)
        bad = np.flatnonzero(~np.isfinite(values))
        if len(bad):
            index = scores[label].fold_ids[bad[0]] if scores[label].fold_ids else int(bad[0])
            where = f"shared fold #{index}"
            if splits is not None:
                fold = splits.folds[index]
                where = f"repeat {fold.repeat + 1}, fold {fold.fold + 1}"
                if groups is not None:
                    where += f" (runs {', '.join(sorted({str(g) for g in groups[fold.test]})[:5])})"
            return f"{label}: {metric} is not finite on {len(bad)} fold(s), first {where}"
    return ""


@stage("baselines", version=2, params=BaselinesParams)
def baselines(ctx: StageContext, params: BaselinesParams) -> BaselinesResult:
    """Score the baseline line-up on the shared folds and test every model against ZeroR."""
    ds = ctx.dataset
    regression = ds.task != "classification"
    if regression:
        params = regression_params(params)
    features = _check_features(params.features, tuple(ds.features))
    specs = list(params.models)
    reference = REGRESSION_BASELINES[0] if regression else BASELINE
    required = REGRESSION_BASELINES if regression else (BASELINE,)
    added = False
    for pos, name in enumerate(required):
        if not any(s.name == name and not s.params for s in specs):
            specs.insert(pos, ModelSpec(name=name))
            added = True
    if regression:
        wrong = [model_label(s) for s in specs if s.task != "regression"]
        if wrong:
            raise ConfigError(f"stages.baselines.models: {', '.join(wrong)} {'is a classifier' if len(wrong) == 1 else 'are classifiers'}; "
                              f"this is a regression study (target {ds.target!r}): use regressors, e.g. "
                              f"{', '.join(REGRESSION_MODELS)}")
    baseline = next(model_label(s) for s in specs if s.name == reference and not s.params)

    scores: dict[str, FoldScores] = {}
    fold_ids = tuple(
        i for i, f in enumerate(ctx.splits.folds) if params.repeats is None or f.repeat < params.repeats
    )
    n_folds = len(fold_ids)
    # Every (model, fold) fit in one executor map: no idle workers at the tail of each model.
    with ctx.progress.task(f"baselines: {len(specs)} models x {n_folds} folds", total=len(specs) * n_folds) as advance:
        many = cross_validate_many(
            [CVRequest(spec, features, fold_ids) for spec in specs], ds, ctx.splits, executor=ctx.executor,
            seed=ctx.seed, on_done=advance,
        )
    for spec, fs in zip(specs, many, strict=True):
        scores[model_label(spec)] = fs
    computed = set.intersection(*(set(fs.metrics) for fs in scores.values()))
    for key, names in (("metrics", params.metrics), ("test_metrics", params.test_metrics)):
        missing = [m for m in names if m not in computed]
        if missing:
            raise ConfigError(
                f"stages.baselines.{key}: metric {missing[0]!r} is not computed for every model of this study; "
                f"available: {', '.join(m for m in (REGRESSION_METRICS if regression else CLASSIFICATION_METRICS) if m in computed)}"
            )
    known = REGRESSION_METRICS if regression else CLASSIFICATION_METRICS
    all_metrics = tuple(m for m in known if m in computed)
    ratio = ctx.splits.test_train_ratio
    tests = _tests(scores, baseline, params.test_metrics, ratio, params.alpha, params.correction,
                   splits=ctx.splits, groups=ds.groups)
    verdicts = {
        label: bool(tests.loc[tests["model"] == label, "significant"].all()) for label in scores if label != baseline
    }
    learnable = all(verdicts.values()) if verdicts else None

    one_r = None
    if not regression:
        one_r_spec = next((s for s in specs if s.name == "one_r"), ModelSpec(name="one_r"))
        one_r = _fit_one_r(one_r_spec, ds, np.asarray(ctx.splits.pool), features, ctx.seed_for("baselines", "one_r"))
    return BaselinesResult(
        scores=scores,
        specs={model_label(s): s for s in specs},
        baseline=baseline,
        features=features,
        metrics=tuple(params.metrics),
        test_metrics=tuple(params.test_metrics),
        table=_table(scores, all_metrics, regression=regression),
        tests=tests,
        verdicts=verdicts,
        learnable=learnable,
        alpha=params.alpha,
        correction=params.correction,
        test_train_ratio=ratio,
        one_r=one_r,
        baseline_added=added,
        n_folds=n_folds,
    )


STAGE = baselines
