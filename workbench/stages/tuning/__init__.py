"""Tuning: a one-parameter sweep (paper 001, V.B.2, Figs 2-3) and an Optuna search per model family.

1. **Sweep.** One estimator parameter over a list of values (default: the minimum leaf size of
   ``j48``, the entropy-tree J48 stand-in, 1..10, as paper 001), each value scored on the study's shared folds with
   :func:`~workbench.evaluation.cross_validate`. The best value is tested against the
   estimator's default with the corrected resampled t-test; paper 001 kept the default
   because the difference was not significant.
2. **Search.** A TPE search (Optuna) per model family over a declared space. The objective is
   the mean score over an inner stratified k-fold of the study's *pool* rows (never the
   untouched test rows; with a grouped protocol the inner folds are grouped too). Each inner
   fold's running mean is reported so a :class:`optuna.pruners.MedianPruner` can stop poor
   trials early. Studies live in the study's RDB (``ctx.optuna_storage``, handed in by the context, as is the
   per-study lock ``ctx.search_lock``) under a name that
   hashes the space, model, seed, features and data, so an interrupted search resumes and
   completes up to ``n_trials`` (complete + pruned trials count; failed ones do not).
   Each family's best configuration is then scored on the shared folds, so the significance
   stage can compare tuned and default models on the same folds.

Reproducibility: trials run one at a time (``n_jobs=1``), the sampler is seeded from
``ctx.seed_for("tuning", family, n_done)`` where ``n_done`` is the number of trials already in
the storage — an uninterrupted search with the same seed gives identical trials, and a resumed
one is deterministic given where it stopped (a fresh sampler with the *same* seed would repeat
the first random start-up points). With ``parallel_trials: true`` the trials of a family run on
the executor's workers instead (one ``study.optimize`` per worker against the shared RDB storage,
``n_trials`` split between them; each worker's TPE sampler is seeded from
``ctx.seed_for("tuning", family, n_done, "worker", w)``): faster on a Dask cluster, but *not*
bit-reproducible, since the history each worker's sampler sees depends on timing. Inner folds are not parallelised: one fold of a tree on
~10k rows takes milliseconds, less than the cost of shipping it to a worker.

Modules: :mod:`.space` (distributions, default spaces, parameter checks), :mod:`.sweep`,
:mod:`.search` (one family's Optuna search) and :mod:`.stage` (the stage itself).
"""

from workbench.stages.tuning.search import FamilyResult, SearchFamily, run_search
from workbench.stages.tuning.space import DEFAULT_SPACES, Distribution, _check_param, _final_params
from workbench.stages.tuning.stage import STAGE, TuningParams, TuningResult, tuning
from workbench.stages.tuning.sweep import SweepParams, SweepResult

__all__ = ["DEFAULT_SPACES", "STAGE", "Distribution", "FamilyResult", "SearchFamily", "SweepParams",
           "SweepResult", "TuningParams", "TuningResult", "_check_param", "_final_params", "run_search", "tuning"]
