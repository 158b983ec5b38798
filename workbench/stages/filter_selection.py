"""Filter feature selection (Sarkar 2017, V.B.1 "Filter Method", Tables II-III).

Model-independent ranking of every feature by four statistics, side by side:

``pearson``
    Weka ``CorrelationAttributeEval``: class-frequency-weighted mean of |r(x, [y == k])| over the
    classes (:func:`workbench.selection.pearson_merits`). Paper 001 marks a feature irrelevant
    below 0.2. Regression studies: |Pearson r| with the numeric target (what the evaluator
    computes for a numeric class).
``info_gain``
    Weka ``InfoGainAttributeEval``: information gain (bits) after Fayyad-Irani MDL discretisation.
``one_r``
    Weka ``OneRAttributeEval``: OneR accuracy (%) of the feature alone, 10-fold CV, seed 1.
``mutual_info``
    k-NN mutual information estimate (nats; classification or regression by the study's task).

``info_gain`` and ``one_r`` need a nominal class; in regression studies they are skipped (and the
result says so). The statistics are computed on the rows used for model development
(``rows="pool"``: the CV rows, excluding the untouched test part and the dev part) unless the
study asks otherwise.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
import pandas as pd
from pydantic import Field, field_validator

from workbench.engine.stage import StageParams, stage
from workbench.errors import ConfigError
from workbench.selection import info_gain_ranking, mutual_info_ranking, one_r_ranking, pearson_ranking
from workbench.stages.context import StageContext

METHODS: tuple[str, ...] = ("pearson", "info_gain", "one_r", "mutual_info")
_NEEDS_CLASSES = ("info_gain", "one_r")
_UNITS = {"pearson": "merit", "info_gain": "bits", "one_r": "% correct", "mutual_info": "nats"}


class FilterSelectionParams(StageParams):
    """Parameters of the ``filter_selection`` stage."""

    methods: tuple[str, ...] = METHODS
    """Statistics to rank by (any of pearson, info_gain, one_r, mutual_info)."""
    threshold: float = Field(0.2, ge=0.0)
    """A feature scoring below this by ``threshold_method`` is marked irrelevant (paper 001: 0.2)."""
    threshold_method: str = "pearson"
    """The statistic the threshold applies to."""
    rows: Literal["pool", "train", "all"] = "pool"
    """Rows the statistics use: ``pool`` (CV rows), ``train`` (all but the test part), ``all``."""
    one_r_folds: int = Field(10, ge=2)
    """OneRAttributeEval folds (Weka -F)."""
    one_r_seed: int = 1
    """OneRAttributeEval seed (Weka -S)."""
    mi_neighbors: int = Field(3, ge=1)
    """k of the mutual-information k-NN estimator."""
    max_rows: int | None = Field(None, ge=100)
    """Compute the statistics on a seeded random subsample of at most this many of the ``rows``
    (large-data mode: the OneR cross-validation and the k-NN mutual information grow faster than
    linearly). None = every row. The result's ``n_rows`` (shown in the report) is the number used."""

    @field_validator("methods")
    @classmethod
    def _known_methods(cls, v: tuple[str, ...]) -> tuple[str, ...]:
        bad = [m for m in v if m not in METHODS]
        if bad or not v:
            raise ValueError(f"methods must be a non-empty selection of {list(METHODS)}; received {list(v)}")
        return tuple(dict.fromkeys(v))

    @field_validator("threshold_method")
    @classmethod
    def _known_threshold_method(cls, v: str) -> str:
        if v not in METHODS:
            raise ValueError(f"threshold_method must be one of {list(METHODS)}; received {v!r}")
        return v


@dataclass(frozen=True)
class FilterResult:
    """Filter rankings of every feature.

    Attributes
    ----------
    table : DataFrame
        Tidy: one row per (method, feature): ``method, feature, score, rank, unit``.
    wide : DataFrame
        One row per feature (dataset order): ``<method>_score``, ``<method>_rank`` and ``irrelevant``.
    rankings : dict
        Method -> DataFrame ``rank, score, feature`` best first (paper 001 Tables II-III layout).
    methods : tuple
        Methods computed (requested minus those the task cannot run).
    skipped : dict
        Method -> reason it was not computed.
    irrelevant, kept : tuple
        Features below / at or above ``threshold`` by ``threshold_method`` (dataset order).
    """

    table: pd.DataFrame
    wide: pd.DataFrame
    rankings: dict[str, pd.DataFrame]
    methods: tuple[str, ...]
    skipped: dict[str, str]
    threshold: float
    threshold_method: str
    irrelevant: tuple[str, ...]
    kept: tuple[str, ...]
    features: tuple[str, ...]
    rows: str
    n_rows: int
    task: str
    units: dict[str, str]


def _abs_pearson_numeric(X: np.ndarray, y: np.ndarray, names: list[str]) -> pd.DataFrame:
    """|Pearson r| of each column with a numeric target (regression studies), ranked."""
    xc = X - X.mean(axis=0)
    yc = y - y.mean()
    denom = np.sqrt((xc**2).sum(axis=0) * (yc**2).sum())
    with np.errstate(invalid="ignore", divide="ignore"):
        r = np.where(denom > 0, np.abs(xc.T @ yc) / denom, 0.0)
    order = np.argsort(-r, kind="stable")  # ties keep column order, as the selection rankings do
    return pd.DataFrame({"feature": [names[i] for i in order], "score": r[order], "rank": np.arange(1, len(r) + 1)})


#: Statistics by decreasing cost on many rows (the OneR cross-validation first).
_COST_ORDER = ("one_r", "mutual_info", "info_gain", "pearson")


@dataclass(frozen=True)
class _RankJob:
    method: str
    X: np.ndarray
    y: np.ndarray
    names: tuple[str, ...]
    classification: bool
    params: FilterSelectionParams
    classes: tuple[str, ...] | None
    mi_seed: int


def _rank(job: _RankJob) -> pd.DataFrame:
    """One statistic's ranking ``rank, score, feature`` (best first); runs in a worker."""
    X, y, names, m, params = job.X, job.y, list(job.names), job.method, job.params
    if m == "pearson":
        t = pearson_ranking(X, y, names) if job.classification else _abs_pearson_numeric(X, y, names)
    elif m == "info_gain":
        t = info_gain_ranking(X, y, names)
    elif m == "one_r":
        t = one_r_ranking(X, y, names, n_folds=params.one_r_folds, seed=params.one_r_seed, class_order=job.classes)
    else:
        t = mutual_info_ranking(X, y, names, task="classification" if job.classification else "regression",
                                n_neighbors=params.mi_neighbors, random_state=job.mi_seed)
    return t.loc[:, ["rank", "score", "feature"]].reset_index(drop=True)


@stage("filter_selection", version=1, params=FilterSelectionParams)
def filter_selection(ctx: StageContext, params: FilterSelectionParams) -> FilterResult:
    """Rank features by Pearson (Weka), MDL information gain, OneR and mutual information."""
    ds = ctx.dataset
    splits = ctx.splits
    rows = {"pool": splits.pool, "train": splits.train, "all": np.arange(ds.n_rows)}[params.rows]
    rows = np.asarray(rows)
    if params.max_rows is not None and len(rows) > params.max_rows:
        # Sorted, so the subsample keeps the table's row order (OneR's Weka-style CV shuffles by position).
        rows = np.sort(ctx.rng("filter_selection", "rows").choice(rows, size=params.max_rows, replace=False))
    names = list(ds.features)
    X = ds.frame.loc[:, names].to_numpy(dtype=np.float64)[rows]
    classification = ds.task == "classification"
    y = ds.frame[ds.target].to_numpy()[rows]
    if not classification:
        y = y.astype(np.float64)
    skipped: dict[str, str] = {}
    methods = []
    for m in params.methods:
        if m in _NEEDS_CLASSES and not classification:
            skipped[m] = "needs a nominal class; this is a regression study"
        elif m == "mutual_info" and np.isnan(X).any():
            skipped[m] = "the k-NN estimator cannot use rows with missing values"
        else:
            methods.append(m)
    if params.threshold_method not in methods:
        raise ConfigError(
            f"filter_selection.threshold_method: {params.threshold_method!r} is not among the methods computed "
            f"({methods}); {skipped.get(params.threshold_method, 'add it to methods')}"
        )

    # One work item per costly statistic, slowest first, on the study's executor: each is a function
    # of (X, y) alone, so running them side by side changes no score. Pearson (a matrix product,
    # milliseconds) stays in this process: a worker's single-threaded BLAS sums in another order
    # (1 ulp apart), and it is usually the statistic whose threshold chooses.
    jobs = [_RankJob(m, X, y, tuple(names), classification, params, tuple(ds.classes) if ds.classes else None,
                     ctx.seed_for("filter_selection.mi")) for m in sorted(methods, key=_COST_ORDER.index)]
    local = [j for j in jobs if j.method == "pearson"]
    remote = [j for j in jobs if j.method != "pearson"]
    with ctx.progress.task(f"filter: {len(jobs)} statistics over {len(names)} features", total=len(jobs)) as advance:
        done = dict(zip((j.method for j in remote), ctx.executor.map(_rank, remote, on_done=advance), strict=True))
        for j in local:
            done[j.method] = _rank(j)
            advance()
    rankings: dict[str, pd.DataFrame] = {m: done[m] for m in methods}

    wide = pd.DataFrame(index=pd.Index(names, name="feature"))
    tidy = []
    for m, t in rankings.items():
        by = t.set_index("feature")
        wide[f"{m}_score"] = by["score"]
        wide[f"{m}_rank"] = by["rank"]
        tidy.append(t.assign(method=m, unit=_UNITS[m]))
    wide["irrelevant"] = wide[f"{params.threshold_method}_score"] < params.threshold
    table = pd.concat(tidy, ignore_index=True).loc[:, ["method", "feature", "score", "rank", "unit"]]
    irrelevant = tuple(f for f in names if bool(wide.loc[f, "irrelevant"]))
    kept = tuple(f for f in names if f not in irrelevant)
    return FilterResult(
        table=table, wide=wide, rankings=rankings, methods=tuple(methods), skipped=skipped,
        threshold=params.threshold, threshold_method=params.threshold_method, irrelevant=irrelevant, kept=kept,
        features=tuple(names), rows=params.rows, n_rows=int(len(rows)), task=ds.task,
        units={m: _UNITS[m] for m in methods},
    )


STAGE = filter_selection
