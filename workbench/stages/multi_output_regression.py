"""Stage ``multi_output_regression``: slip_x and slip_y jointly, BP vs GA-BP (paper 002 sec. 3-4.1).

Every model is fitted on each of the study's shared partitions (paper 002: 10 repeated random
hold-outs of 66.7/33.3, ``splits.protocol: repeated_holdout``) and scored on the held-out part:
MAE and RMSE per target per repetition (Table 3 layout), with means. Normalisation is fitted on
the training part only (inside each model's pipeline). GA-BP vs BP (and every other pair) is
compared with the corrected resampled t-test (Nadeau & Bengio 2003) over the repetitions on each
target's MAE, with ``n_test / n_train`` from the partitions, Holm-adjusted over the pairs.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
import pandas as pd
from pydantic import Field, field_validator

from workbench.engine.stage import StageParams, stage
from workbench.errors import ConfigError
from workbench.evaluation.cross_validation import fold_seed
from workbench.evaluation.models import ModelSpec, build_model, coerce_models, model_identity, model_label
from workbench.stages.context import StageContext
from workbench.stats import adjust_pvalues, corrected_ttest
from workbench.stats.significance_rule import is_significant


class MultiOutputParams(StageParams):
    """Parameters.

    Attributes
    ----------
    models
        Multi-output regressors (zoo names or ``{name, label, params}``); default BP, GA-BP and a
        random forest for comparison.
    targets
        Target columns (default: the dataset's targets, e.g. slip_x and slip_y).
    alpha
        Level of the Holm-adjusted paired tests.
    n_examples
        Test points of the first repetition kept for the prediction-vs-truth plot (paper 002
        Figs 11-12 show 100).
    """

    models: tuple[ModelSpec, ...] = Field(
        default_factory=lambda: (
            ModelSpec(name="bp", label="BP"),
            ModelSpec(name="ga_bp", label="GA-BP"),
            ModelSpec(name="random_forest_regressor", label="random forest"),
        )
    )
    targets: tuple[str, ...] | None = None
    alpha: float = Field(0.05, gt=0, lt=1)
    n_examples: int = Field(100, ge=10, le=5000)

    baselines: bool = True
    """Add the regression baselines (ZeroR: each target's training mean; the median) to the per-repetition
    and mean tables; they are not in the paired tests or the final fits."""

    @field_validator("models", mode="before")
    @classmethod
    def _coerce(cls, v):
        return coerce_models(v)


@dataclass(frozen=True)
class MultiOutputResult:
    """Per-repetition errors, their means (Table 3), paired tests, example predictions, final fits."""

    targets: tuple[str, ...]
    labels: tuple[str, ...]
    per_repetition: pd.DataFrame
    """model, repetition, <target>_mae, <target>_rmse, fit_seconds, predict_seconds."""
    means: pd.DataFrame
    pairs: pd.DataFrame
    """model_a, model_b, target, mean_diff (MAE a - b), t, p, p_adjusted, significant, better."""
    examples: pd.DataFrame
    """First repetition: row, truth and each model's prediction per target (n_examples rows)."""
    final_models: dict = field(repr=False, default_factory=dict)
    """Each model refitted on every row (for the path validation)."""
    specs: dict = field(default_factory=dict)
    test_train_ratio: float = 0.5


def _fit_one(job):
    spec, X, Y, train, test, seed = job
    est = build_model(spec, n_features=X.shape[1], seed=seed)
    t0 = time.perf_counter()
    est.fit(X[train], Y[train])
    t1 = time.perf_counter()
    pred = np.asarray(est.predict(X[test])).reshape(len(test), -1)
    return pred, t1 - t0, time.perf_counter() - t1


def _fit_full(job):
    spec, X, Y, seed = job
    return build_model(spec, n_features=X.shape[1], seed=seed).fit(X, Y)


#: Labels of the constant baselines in the tables (training mean = ZeroR, training median).
BASELINE_LABELS = {"ZeroR (mean)": np.mean, "median (baseline)": np.median}


def _baseline_rows(Y: np.ndarray, folds, targets) -> list[dict]:
    """Per repetition and target: MAE and RMSE of predicting the training rows' mean / median."""
    rows = []
    for label, stat in BASELINE_LABELS.items():
        for i, f in enumerate(folds):
            err = stat(Y[f.train], axis=0)[None, :] - Y[f.test]
            row = {"model": label, "repetition": i + 1, "fit_seconds": 0.0, "predict_seconds": 0.0}
            for k, t in enumerate(targets):
                row[f"{t}_mae"] = float(np.mean(np.abs(err[:, k])))
                row[f"{t}_rmse"] = float(np.sqrt(np.mean(err[:, k] ** 2)))
            rows.append(row)
    return rows


@stage("multi_output_regression", version=1, params=MultiOutputParams)
def multi_output_regression(ctx: StageContext, params: MultiOutputParams) -> MultiOutputResult:
    """Multi-output slip regression over the repeated hold-outs (paper 002 Table 3)."""
    ds = ctx.dataset
    targets = tuple(params.targets or ds.extra.get("targets") or (ds.target,))
    missing = [t for t in targets if t not in ds.frame]
    if missing:
        raise ConfigError(f"stages.multi_output_regression.targets: no column(s) {missing} in the data")
    for spec in params.models:
        if spec.task != "regression":
            raise ConfigError(
                f"stages.multi_output_regression.models: '{model_label(spec)}' is a classifier; expected a regressor"
            )
    X = ds.X
    Y = ds.frame.loc[:, list(targets)].to_numpy(dtype=np.float64)
    folds = ctx.splits.folds
    labels = tuple(model_label(s) for s in params.models)
    jobs = [
        (spec, X, Y, f.train, f.test, fold_seed(ctx.seed, model_identity(spec), i))
        for spec, lab in zip(params.models, labels, strict=True)
        for i, f in enumerate(folds)
    ]
    with ctx.progress.task("multi-output fits", total=len(jobs)) as advance:
        out = ctx.executor.map(_fit_one, jobs, on_done=advance)

    rows = []
    first_preds = {}
    for j, (pred, fit_s, pred_s) in enumerate(out):
        m, i = divmod(j, len(folds))
        f = folds[i]
        err = pred - Y[f.test]
        row = {"model": labels[m], "repetition": i + 1, "fit_seconds": fit_s, "predict_seconds": pred_s}
        for k, t in enumerate(targets):
            row[f"{t}_mae"] = float(np.mean(np.abs(err[:, k])))
            row[f"{t}_rmse"] = float(np.sqrt(np.mean(err[:, k] ** 2)))
        rows.append(row)
        if i == 0:
            first_preds[labels[m]] = pred
    if params.baselines:
        rows += _baseline_rows(Y, folds, targets)
    per_rep = pd.DataFrame(rows)
    metric_cols = [c for c in per_rep.columns if c.endswith(("_mae", "_rmse"))]
    means = per_rep.groupby("model", sort=False)[metric_cols + ["fit_seconds", "predict_seconds"]].mean().reset_index()

    ratio = float(np.mean([len(f.test) / len(f.train) for f in folds]))
    pair_rows = []  # between the declared models only (the baselines rows are for reference)
    for a in range(len(labels)):
        for b in range(a + 1, len(labels)):
            for t in targets:
                ea = per_rep.loc[per_rep.model == labels[a], f"{t}_mae"].to_numpy()
                eb = per_rep.loc[per_rep.model == labels[b], f"{t}_mae"].to_numpy()
                if len(ea) < 2:
                    continue
                res = corrected_ttest(ea, eb, test_train_ratio=ratio)
                pair_rows.append(
                    {"model_a": labels[a], "model_b": labels[b], "target": t, "mean_diff": res.mean_diff,
                     "t": res.t, "p": res.p_value}
                )
    pairs = pd.DataFrame(pair_rows, columns=["model_a", "model_b", "target", "mean_diff", "t", "p"])
    if len(pairs):
        pairs["p_adjusted"] = adjust_pvalues(pairs["p"].to_numpy(), "holm")
        pairs["significant"] = is_significant(pairs["p_adjusted"].to_numpy(), params.alpha)
        pairs["better"] = np.where(
            pairs["significant"], np.where(pairs["mean_diff"] < 0, pairs["model_a"], pairs["model_b"]), None
        )

    test0 = folds[0].test
    pick = ctx.rng("multi_output_examples").choice(len(test0), size=min(params.n_examples, len(test0)), replace=False)
    pick.sort()
    ex = {"row": test0[pick]}
    for k, t in enumerate(targets):
        ex[f"{t}_true"] = Y[test0[pick], k]
        for lab in labels:
            ex[f"{t}_{lab}"] = first_preds[lab][pick, k]
    full_jobs = [(spec, X, Y, fold_seed(ctx.seed, model_identity(spec) + " (final)", 0)) for spec, lab in zip(params.models, labels, strict=True)]
    with ctx.progress.task("final fits", total=len(full_jobs)) as advance:
        finals = ctx.executor.map(_fit_full, full_jobs, on_done=advance)
    return MultiOutputResult(
        targets=targets,
        labels=labels,
        per_repetition=per_rep,
        means=means,
        pairs=pairs,
        examples=pd.DataFrame(ex),
        final_models=dict(zip(labels, finals, strict=True)),
        specs=dict(zip(labels, params.models, strict=True)),
        test_train_ratio=ratio,
    )


STAGE = multi_output_regression
