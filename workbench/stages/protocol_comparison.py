"""Protocol comparison: the same models under the study's (published) folds and under leave-runs-out folds.

Windows of one recording are alike: a protocol that puts windows of one run in both the
training and the test folds -- LaRocque et al. (IROS 2024)'s 5 s blocks shuffled into
stratified folds do, at block granularity -- measures partly how well a model recognises *that
run*. Grouped folds by run (``group_kfold``: StratifiedGroupKFold, or ``leave_runs_out``) test
every window on a model that never saw its run: the honest estimate for a new drive.

For each chosen model (default: the published SVM replica on per-channel mean / std / skew /
kurtosis, and gradient boosting on every window feature; plus the decision stage's model when
that stage is part of the study) this stage reports the **pooled out-of-fold accuracy** (the
published metric: accuracy over all test windows of all folds, averaged over repeats) under

- the study's shared splits (``ctx.splits``; ``block_kfold`` in ``pipelines/borealtc_terrain.yaml``,
  the published protocol), and
- grouped folds by ``group`` (default ``run``), made with :func:`workbench.data.splits.make_splits`
  from the study seed -- a second fold set on purpose: comparing protocols is this stage's job,
  and no model comparison across the two fold sets is tested for significance.

The gap (shared - grouped, in points) is the leak. Published figures travel with the dataset
(``dataset.extra["published"]``, from ``data.published``), so the stage does no I/O.

The replica follows the authors' ``model_svm.py``: ``SVC(kernel="poly", degree=4,
gamma="auto", C=100)`` on standardised moments (their ``OutputCodeClassifier`` wrapper, whose
random code matrix is unseeded, is replaced by libsvm's one-vs-one). Hyperparameters are fixed
a priori -- nothing here is chosen on the test folds.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

import numpy as np
import pandas as pd
from pydantic import Field, field_validator, model_validator

from workbench.config import SplitConfig, did_you_mean
from workbench.data.splits import Splits, make_splits
from workbench.engine.contracts import ChosenModel
from workbench.engine.stage import StageParams, stage
from workbench.errors import ConfigError
from workbench.evaluation import CVRequest, FitStore, FoldScores, ModelSpec, cross_validate_many
from workbench.stages.context import StageContext

#: The published SVM's features (LaRocque et al., IROS 2024: the first four statistical moments).
MOMENT_STATS: tuple[str, ...] = ("mean", "std", "skew", "kurtosis")


class ComparedModel(StageParams):
    """One model of the comparison: a zoo spec and its feature subset.

    ``features`` names columns exactly; ``stats`` keeps every feature whose name ends in
    ``_<stat>`` (e.g. ``[mean, std, skew, kurtosis]``); neither = every feature.
    ``published`` names the row of the published table shown beside it.
    """

    label: str
    model: ModelSpec
    features: tuple[str, ...] | None = None
    stats: tuple[str, ...] | None = None
    published: str | None = None

    @field_validator("model", mode="before")
    @classmethod
    def _coerce(cls, v):
        return ModelSpec.coerce(v)

    @model_validator(mode="after")
    def _one_selector(self) -> ComparedModel:
        if self.features is not None and self.stats is not None:
            raise ValueError(f"model {self.label!r}: give 'features' or 'stats', not both")
        return self


def _default_models() -> tuple[ComparedModel, ...]:
    return (
        ComparedModel(
            label="SVM replica (poly-4, C=100, moments)",
            model=ModelSpec(name="svm_rbf", params={"kernel": "poly", "degree": 4, "gamma": "auto", "C": 100.0}),
            stats=MOMENT_STATS,
            published="SVM",
        ),
        ComparedModel(label="gradient boosting (all window features)", model=ModelSpec(name="gradient_boosting")),
    )


class ProtocolComparisonParams(StageParams):
    """Parameters of the ``protocol_comparison`` stage.

    Attributes
    ----------
    models
        Models to evaluate under both protocols.
    include_decision
        Add the decision stage's chosen model (its spec and features) when that stage ran.
    honest
        The grouped protocol: ``group_kfold`` (stratified grouped k-fold) or ``leave_runs_out``.
    group
        Column whose values are kept whole by the grouped folds.
    n_splits, n_repeats
        Of the grouped folds (``group_kfold``).
    """

    models: tuple[ComparedModel, ...] = Field(default_factory=_default_models)
    include_decision: bool = True
    honest: Literal["group_kfold", "leave_runs_out"] = "group_kfold"
    group: str = "run"
    n_splits: int = Field(5, ge=2, le=100)
    n_repeats: int = Field(1, ge=1, le=100)

    @model_validator(mode="after")
    def _unique(self) -> ProtocolComparisonParams:
        labels = [m.label for m in self.models]
        dup = sorted({x for x in labels if labels.count(x) > 1})
        if dup:
            raise ValueError(f"models: two models share the label {dup[0]!r}")
        if not self.models and not self.include_decision:
            raise ValueError("models: expected at least one model (or include_decision: true)")
        return self


@dataclass(frozen=True)
class ProtocolComparisonResult:
    """Pooled out-of-fold accuracy of every model under both protocols.

    Attributes
    ----------
    table
        One row per model: ``model``, ``n_features``, ``published_pct`` (NaN when none),
        ``shared_pct`` / ``honest_pct`` (pooled OOF accuracy, %), ``gap_points``
        (shared - honest), ``shared_fold_mean_pct`` / ``shared_fold_std_pct`` and the same for
        honest (per-fold accuracy), ``shared_balanced_pct`` / ``honest_balanced_pct``.
    per_class
        Recall (%) per model, protocol and class.
    scores
        Model label -> {"shared": FoldScores, "honest": FoldScores}.
    """

    table: pd.DataFrame
    per_class: pd.DataFrame
    scores: dict[str, dict[str, FoldScores]]
    features: dict[str, tuple[str, ...]]
    shared_protocol: str
    honest_protocol: str
    group: str
    n_groups: int
    shared_folds: int
    honest_folds: int
    published: pd.DataFrame | None
    notes: tuple[str, ...] = field(default=())


def select_features(model: ComparedModel, available: tuple[str, ...]) -> tuple[str, ...]:
    """The feature columns a compared model uses (see :class:`ComparedModel`)."""
    if model.features is not None:
        for f in model.features:
            if f not in available:
                raise ConfigError(
                    f"stages.protocol_comparison.models[{model.label!r}].features: unknown feature {f!r}"
                    + did_you_mean(f, list(available))
                )
        chosen = tuple(model.features)
    elif model.stats is not None:
        chosen = tuple(f for f in available if any(f.endswith(f"_{s}") for s in model.stats))
    else:
        chosen = tuple(available)
    if not chosen:
        raise ConfigError(
            f"stages.protocol_comparison.models[{model.label!r}]: no feature of this dataset matches "
            f"{list(model.stats or model.features or ())}"
        )
    return chosen


def pooled_accuracy(scores: FoldScores, y_codes: np.ndarray) -> float:
    """Accuracy over the pooled out-of-fold predictions (every tested row once per repeat), mean over repeats."""
    accs = []
    for r in range(scores.oof.shape[0]):
        tested = scores.oof[r] >= 0
        if tested.any():
            accs.append(float(np.mean(scores.oof[r, tested] == y_codes[tested])))
    return float(np.mean(accs)) if accs else float("nan")


def _recalls(scores: FoldScores, y_codes: np.ndarray, classes: tuple[str, ...]) -> dict[str, float]:
    out = {}
    for k, c in enumerate(classes):
        hits, total = 0, 0
        for r in range(scores.oof.shape[0]):
            rows = (scores.oof[r] >= 0) & (y_codes == k)
            hits += int(np.sum(scores.oof[r, rows] == k))
            total += int(rows.sum())
        out[c] = 100.0 * hits / total if total else float("nan")
    return out


def honest_splits(ctx, params: ProtocolComparisonParams) -> Splits:
    """The grouped folds (by ``params.group``) made from the study seed."""
    ds = ctx.dataset
    if params.group not in ds.frame:
        raise ConfigError(
            f"stages.protocol_comparison.group: the data has no column {params.group!r} "
            f"(columns include {', '.join(c for c in ds.frame.columns if c not in ds.features)})"
        )
    cfg = SplitConfig(protocol=params.honest, n_splits=params.n_splits, n_repeats=params.n_repeats, group=params.group)
    return make_splits(cfg, ds.y, seed=ctx.seed, groups=ds.frame[params.group].to_numpy(), task=ds.task)


def _published_lookup(published: pd.DataFrame | None, name: str | None) -> float:
    if published is None or name is None:
        return float("nan")
    rows = published.loc[published["model"].astype(str) == name, "accuracy_pct"]
    return float(rows.iloc[0]) if len(rows) else float("nan")


@stage("protocol_comparison", version=1, params=ProtocolComparisonParams)
def protocol_comparison(ctx: StageContext, params: ProtocolComparisonParams, *,
                        decision: ChosenModel | None = None) -> ProtocolComparisonResult:
    """Pooled OOF accuracy of the chosen models under the shared folds and under grouped (leave-runs-out) folds."""
    ds = ctx.dataset
    if ds.task != "classification":
        raise ConfigError("stages.protocol_comparison: needs a classification study (its metric is accuracy)")
    models = list(params.models)
    if decision is not None and params.include_decision:
        spec = decision.spec
        feats = tuple(decision.features or ())
        if spec is not None:
            same = any(m.model == spec and select_features(m, tuple(ds.features)) == (feats or tuple(ds.features))
                       for m in models)
            if not same:
                models.append(ComparedModel(label=f"decision: {decision.chosen or spec.name}",
                                            model=spec, features=feats or None))
    honest = honest_splits(ctx, params)
    classes = tuple(ds.classes)
    lookup = {c: i for i, c in enumerate(classes)}
    y_codes = np.fromiter((lookup[v] for v in ds.y.tolist()), np.int16, ds.n_rows)
    published = ds.extra.get("published") if isinstance(ds.extra, dict) else None

    features: dict[str, tuple[str, ...]] = {m.label: select_features(m, tuple(ds.features)) for m in models}
    scores: dict[str, dict[str, FoldScores]] = {m.label: {} for m in models}
    for which, splits in (("shared", ctx.splits), ("honest", honest)):
        # Every model's folds of one protocol in one executor map (workers stay busy across models;
        # each model's scores are those of its own cross_validate call).
        with ctx.progress.task(f"protocol_comparison: {len(models)} models ({which})",
                               total=len(models) * len(splits.folds)) as advance:
            many = cross_validate_many([CVRequest(m.model, features[m.label]) for m in models], ds, splits,
                                       executor=ctx.executor, seed=ctx.seed, on_done=advance,
                                       fits=FitStore.of(ctx.workdir))
        for m, fs in zip(models, many, strict=True):
            scores[m.label][which] = fs
    rows, class_rows = [], []
    for m in models:
        feats = features[m.label]
        row = {"model": m.label, "n_features": len(feats), "published_pct": _published_lookup(published, m.published)}
        for which in ("shared", "honest"):
            fs = scores[m.label][which]
            row[f"{which}_pct"] = 100.0 * pooled_accuracy(fs, y_codes)
            row[f"{which}_fold_mean_pct"] = 100.0 * fs.mean("accuracy")
            row[f"{which}_fold_std_pct"] = 100.0 * fs.std("accuracy")
            row[f"{which}_balanced_pct"] = 100.0 * fs.mean("balanced_accuracy")
            for c, v in _recalls(fs, y_codes, classes).items():
                class_rows.append({"model": m.label, "protocol": which, "class": c, "recall_pct": v})
        row["gap_points"] = row["shared_pct"] - row["honest_pct"]
        rows.append(row)
    table = pd.DataFrame(rows)
    order = ["model", "n_features", "published_pct", "shared_pct", "honest_pct", "gap_points",
             "shared_fold_mean_pct", "shared_fold_std_pct", "honest_fold_mean_pct", "honest_fold_std_pct",
             "shared_balanced_pct", "honest_balanced_pct"]
    groups = ds.frame[params.group].to_numpy()
    notes = []
    if ctx.splits.protocol in ("group_kfold", "leave_runs_out") and ctx.config.splits.group == params.group:
        notes.append("the study's shared splits are already grouped by the same column: both columns measure the "
                     "same kind of protocol")
    return ProtocolComparisonResult(
        table=table[order],
        per_class=pd.DataFrame(class_rows, columns=["model", "protocol", "class", "recall_pct"]),
        scores=scores,
        features=features,
        shared_protocol=ctx.splits.protocol,
        honest_protocol=params.honest,
        group=params.group,
        n_groups=int(len(pd.unique(groups))),
        shared_folds=len(ctx.splits.folds),
        honest_folds=len(honest.folds),
        published=published.copy() if isinstance(published, pd.DataFrame) else None,
        notes=tuple(notes),
    )


STAGE = protocol_comparison
