"""The tuning stage: the sweep and one search per model family, on the resolved feature subset.
"""

from __future__ import annotations

import difflib
from dataclasses import dataclass

from pydantic import Field, field_validator

from workbench.config_errors import known_name
from workbench.engine.stage import StageParams, stage
from workbench.errors import ConfigError
from workbench.evaluation import (
    FoldScores,
    ModelSpec,
)
from workbench.stages.context import StageContext
from workbench.stages.tuning.search import FamilyResult, SearchFamily, run_search
from workbench.stages.tuning.sweep import SweepParams, SweepResult, _run_sweep
from workbench.stages.wrapper_selection import WrapperResult
from workbench.stats import HIGHER_IS_BETTER


class TuningParams(StageParams):
    """Parameters of the ``tuning`` stage.

    Attributes
    ----------
    sweep
        The one-parameter sweep (``null`` to skip).
    search
        Family name -> Optuna search (``{}`` to skip). Default: ``j48`` (entropy tree, J48 stand-in) with 100 trials.
    inner_folds
        k of the inner stratified k-fold the Optuna objective averages over.
    objective
        Metric the search maximises (minimised for errors such as ``rmse``).
    pruning
        Median pruning on the inner folds' running mean.
    use_selected_features
        Use the ``best`` subset of the upstream ``wrapper_selection`` stage when present.
    features
        Explicit feature subset (overrides the wrapper's).
    alpha
        Level of the best-vs-default test of the sweep.
    evaluate_best
        Score each family's best configuration on the shared folds.
    parallel_trials
        Run each family's trials on the executor's workers (a Dask cluster, or joblib's local
        processes), all against the study's shared Optuna RDB storage: one ``study.optimize`` per
        worker with ``n_trials`` split between them. Faster on a cluster, but **not
        bit-reproducible**: which trial sees which history depends on timing, so two runs with the
        same seed can propose different configurations (the shared-fold scoring of the best one
        stays deterministic given the best parameters). Off by default; use a server database
        (PostgreSQL/MySQL, ``optuna.storage``) rather than SQLite when the workers are on other
        machines.
    """

    sweep: SweepParams | None = SweepParams()
    search: dict[str, SearchFamily] = Field(default_factory=lambda: {"j48": SearchFamily(model="j48")})
    inner_folds: int = Field(3, ge=2, le=20)
    objective: str = "accuracy"
    pruning: bool = True
    use_selected_features: bool = True
    features: tuple[str, ...] | None = None
    alpha: float = Field(0.05, gt=0, lt=1)
    evaluate_best: bool = True
    parallel_trials: bool = False

    @field_validator("objective")
    @classmethod
    def _metric(cls, v: str) -> str:
        return known_name(v, HIGHER_IS_BETTER, "metric")


@dataclass(frozen=True)
class TuningResult:
    """The sweep, every family's search, and the tuned models' scores on the shared folds."""

    sweep: SweepResult | None
    families: dict[str, FamilyResult]
    features: tuple[str, ...]
    features_from: str
    """``"dataset"``, ``"params"`` or ``"wrapper_selection"``."""
    objective: str
    inner_folds: int
    inner_rows: int
    test_train_ratio: float

    @property
    def tuned_specs(self) -> dict[str, ModelSpec]:
        return {k: f.tuned_spec for k, f in self.families.items() if f.tuned_spec is not None}

    @property
    def scores(self) -> dict[str, FoldScores]:
        """Label -> shared-fold scores of each tuned model (what the significance stage compares)."""
        return self.tuned_scores

    @property
    def specs(self) -> dict[str, ModelSpec]:
        """Label (e.g. ``"j48 (tuned)"``) -> ModelSpec of each tuned model."""
        return {f.tuned_scores.label: f.tuned_spec for f in self.families.values() if f.tuned_scores is not None}

    @property
    def tuned_scores(self) -> dict[str, FoldScores]:
        return {f.tuned_scores.label: f.tuned_scores for f in self.families.values() if f.tuned_scores is not None}


def _resolve_features(params: TuningParams, dataset, wrapper: WrapperResult | None) -> tuple[tuple[str, ...], str]:
    available = tuple(dataset.features)
    if params.features is not None:
        chosen, source, key = tuple(params.features), "params", "stages.tuning.features"
    elif params.use_selected_features and wrapper is not None and wrapper.best is not None:
        chosen = tuple(wrapper.best)
        source, key = "wrapper_selection", "wrapper_selection.best"
    else:
        return available, "dataset"
    for f in chosen:
        if f not in available:
            hint = difflib.get_close_matches(str(f), list(available), n=1, cutoff=0.5)
            raise ConfigError(f"{key}: unknown feature {f!r}" + (f"; did you mean {hint[0]!r}?" if hint else "")
                              + f" Features: {', '.join(available)}")
    if not chosen:
        raise ConfigError(f"{key}: expected at least one feature")
    return chosen, source


@stage("tuning", version=1, params=TuningParams)
def tuning(ctx: StageContext, params: TuningParams, *, wrapper_selection: WrapperResult | None = None) -> TuningResult:
    """Sweep one parameter on the shared folds and run a seeded Optuna search per model family."""
    features, source = _resolve_features(params, ctx.dataset, wrapper_selection)
    sweep = None
    if params.sweep is not None:
        sweep = _run_sweep(ctx, params.sweep, features, params.objective, params.alpha)
    families = {
        name: run_search(ctx, name, fam, features, objective=params.objective, inner_folds=params.inner_folds,
                         pruning=params.pruning, evaluate_best=params.evaluate_best, parallel=params.parallel_trials)
        for name, fam in params.search.items()
    }
    return TuningResult(
        sweep=sweep, families=families, features=features, features_from=source, objective=params.objective,
        inner_folds=params.inner_folds, inner_rows=len(ctx.splits.pool), test_train_ratio=ctx.splits.test_train_ratio,
    )


STAGE = tuning
