"""A study run on a Dask LocalCluster (2 workers) gives the same fold scores as the local joblib run.

Every work item carries its own seed (seeds belong to fits, not to processes), so the backend and
the worker count must not change a single per-fold score: baselines (one batched map over all
models x folds), the wrapper (batched subset x fold chunks) and the parallel Optuna trials are
run through ``executor: {backend: dask, address: local, n_workers: 2}``.
"""

from __future__ import annotations

import numpy as np
import pytest

from tests.conftest import make_toy_dataset
from workbench.study import parse_study, run_study

pytestmark = pytest.mark.slow


def _config(executor: dict, stages: dict):
    raw = {
        "name": "toy_dask",
        "seed": 5,
        "data": {"source": "table", "path": "toy.csv", "target": "slip_class"},
        "splits": {"protocol": "repeated_kfold", "n_splits": 3, "n_repeats": 2},
        "executor": executor,
        "stages": stages,
    }
    return parse_study(raw, "toy_dask.yaml")


STAGES = {
    "baselines": {"models": ["zero_r", "one_r", "j48", "random_forest", "naive_bayes"], "repeats": None},
    "wrapper_selection": {"model": "j48"},
}


def _scores(outcome):
    base = {k: fs.metrics for k, fs in outcome.results["baselines"].scores.items()}
    wrap = {k: fs.metrics for k, fs in outcome.results["wrapper_selection"].scores.items()}
    oof = {k: fs.oof for k, fs in outcome.results["baselines"].scores.items()}
    return base, wrap, oof


def test_dask_run_gives_the_local_fold_scores(tmp_path):
    ds = make_toy_dataset(n_per_class=40, n_runs=6, seed=1)
    local = run_study(_config({"backend": "joblib", "n_jobs": 1}, STAGES), workdir=tmp_path / "local", dataset=ds)
    dask = run_study(_config({"backend": "dask", "address": "local", "n_workers": 2}, STAGES),
                     workdir=tmp_path / "dask", dataset=ds)
    assert not any(r.cache_hit for r in dask.records)  # really recomputed on the cluster
    (lb, lw, lo), (db, dw, do) = _scores(local), _scores(dask)
    assert lb.keys() == db.keys() and lw.keys() == dw.keys()
    for label in lb:
        for m, v in lb[label].items():
            np.testing.assert_array_equal(v, db[label][m], err_msg=f"baselines {label} {m}")
        np.testing.assert_array_equal(lo[label], do[label])
    for subset in lw:
        np.testing.assert_array_equal(lw[subset]["accuracy"], dw[subset]["accuracy"], err_msg=str(subset))
    # 6 folds per model: the accuracies are not trivially all equal (the test can fail).
    assert len({round(float(np.mean(v["accuracy"])), 6) for v in lb.values()}) > 1


def test_parallel_optuna_trials_on_dask_workers_share_one_storage(tmp_path):
    """``tuning.parallel_trials``: the trials run on the workers, all recorded in the one RDB study."""
    ds = make_toy_dataset(n_per_class=40, n_runs=6, seed=1)
    stages = {"tuning": {"sweep": None, "search": {"j48": {"model": "j48", "n_trials": 8}}, "inner_folds": 2,
                         "parallel_trials": True, "use_selected_features": False}}
    out = run_study(_config({"backend": "dask", "address": "local", "n_workers": 2}, stages), workdir=tmp_path,
                    dataset=ds)
    fam = out.results["tuning"].families["j48"]
    assert fam.n_finished == 8
    assert fam.tuned_scores is not None and len(fam.tuned_scores.metrics["accuracy"]) == 6


def _row_sum(job):  # top level: pickled by reference to the workers
    return float(job.X[job.train].sum()), job.seed


def test_dask_map_scatters_large_arrays_once_and_keeps_results(tmp_path):
    """Large numpy fields of the work items are scattered (not pickled per item); results unchanged."""
    from dataclasses import dataclass

    from workbench.engine.executor import DaskExecutor, _strip_arrays

    @dataclass(frozen=True)
    class Job:
        X: np.ndarray
        train: np.ndarray
        seed: int

    X = np.arange(400_000, dtype=np.float64).reshape(-1, 4)  # 3.2 MB, shared by every item
    jobs = [Job(X, np.arange(i, 1000, 7), i) for i in range(6)]
    stripped, shared = _strip_arrays(jobs, 1 << 20)
    assert list(shared) == [id(X)] and all(item.X is None for item, _ in stripped)
    with DaskExecutor("local", n_workers=2) as ex:
        got = ex.map(_row_sum, jobs)
    assert got == [_row_sum(j) for j in jobs]
