"""SIGKILL a ``workbench run`` at random moments; the next run completes, reuses, and equals.

For each trial (seeded random delay over the span of a cold run) a reduced study is started in a
fresh ``WORKBENCH_HOME`` with ``--report`` and killed with SIGKILL. Then:

* every cache entry folder on disk is complete (``meta.json`` and a ``result.joblib`` whose
  SHA-256 matches): nothing half-written is visible under its key;
* a report page, if one was written, is whole (``write_atomic``: temp file + rename);
* the rerun exits 0, its manifest marks as cache hits exactly the stages whose entries existed
  before it (every complete entry is reused, nothing else is trusted), and its results equal an
  uninterrupted run's (canonical digest, wall-time fields excluded).

An Optuna search killed mid-way resumes the same study (same name) and ends with exactly
``n_trials`` finished trials.
"""

from __future__ import annotations

import random
import signal
import sqlite3
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import joblib
import pytest

from tests.reliability._cli import popen, reduced_study, wb
from tests.reliability._digest import entry_dir, latest_manifest, result_digests
from workbench.engine.store import ResultStore

pytestmark = pytest.mark.slow

N_TRIALS = 20
SEED = 20240612


def _complete_entries(home: Path) -> set[str]:
    """Keys of the complete entries; asserts that no entry folder is partial or corrupt."""
    cache = home / "cache"
    keys = set()
    if not cache.exists():
        return keys
    store = ResultStore(cache)
    for shard in cache.iterdir():
        if shard.name == "tmp" or not shard.is_dir():
            continue
        for entry in shard.iterdir():
            assert (entry / "meta.json").exists() and (entry / "result.joblib").exists(), f"partial entry {entry}"
            store.get(entry.name)  # raises KeyError (and removes it) if the hash does not match
            keys.add(entry.name)
    return keys


def _assert_report_whole(folder: Path) -> None:
    page = folder / "reports" / "crash" / "index.html"
    if page.exists():
        text = page.read_text(encoding="utf-8")
        assert text.rstrip().endswith("</html>"), "half-written report page"


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    root = tmp_path_factory.mktemp("crash_ref")
    (root / "s.yaml").write_text(reduced_study("crash"))
    t0 = time.perf_counter()
    out = wb("-q", "run", "s.yaml", "--report", "--out", "reports", cwd=root, home=root / "home")
    wall = time.perf_counter() - t0
    assert out.returncode == 0, out.stderr[-3000:]
    manifest = latest_manifest(root / "home", "crash")
    return {"digests": result_digests(root / "home", "crash"), "wall": wall,
            "keys": {s["name"]: s["key"] for s in manifest["stages"]}}


def _trial(i: int, delay: float, root: Path, reference: dict) -> dict:
    folder = root / f"trial{i:02d}"
    folder.mkdir()
    (folder / "s.yaml").write_text(reduced_study("crash"))
    home = folder / "home"
    proc = popen("-q", "run", "s.yaml", "--report", "--out", "reports", cwd=folder, home=home)
    try:
        proc.wait(timeout=delay)
        killed = False
    except Exception:
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=60)
        killed = True
    before = _complete_entries(home)
    _assert_report_whole(folder)
    out = wb("-q", "run", "s.yaml", "--report", "--out", "reports", cwd=folder, home=home)
    assert out.returncode == 0, f"trial {i} (kill after {delay:.2f} s): {out.stderr[-3000:]}"
    manifest = latest_manifest(home, "crash")
    hits = {s["name"]: s["cache_hit"] for s in manifest["stages"]}
    expected = {name: key in before for name, key in reference["keys"].items()}
    assert hits == expected, f"trial {i}: cache hits {hits}, entries present before the rerun {expected}"
    assert result_digests(home, "crash") == reference["digests"], f"trial {i}: results differ"
    _assert_report_whole(folder)
    assert (folder / "reports" / "crash" / "index.html").exists()
    return {"delay": delay, "killed": killed, "reused": sum(expected.values())}


def test_kill_at_random_moments_then_resume(tmp_path, reference):
    rng = random.Random(SEED)
    # Delays cover start-up (imports), data simulation and every stage of a cold run. Two trials
    # run side by side, so a trial is a little slower than the reference: a span of about one
    # reference run kills most trials whether the machine is busy or idle.
    span = max(3.0, reference["wall"] * 1.1)
    delays = [rng.uniform(0.3, span) for _ in range(N_TRIALS)]
    with ThreadPoolExecutor(max_workers=2) as pool:
        stats = list(pool.map(lambda a: _trial(a[0], a[1], tmp_path, reference), enumerate(delays)))
    assert sum(s["killed"] for s in stats) >= N_TRIALS * 0.5, stats
    # The trials hit different moments: some before any stage finished, some with stages reused.
    assert {s["reused"] > 0 for s in stats if s["killed"]} == {True, False}, stats


TUNING_STUDY = """\
name: tune_crash
seed: 0
data: {source: simulated_single_wheel, runs: 3}
splits: {protocol: repeated_kfold, n_splits: 3, n_repeats: 1}
executor: {backend: joblib, n_jobs: 1}
stages:
  tuning: {sweep: null, evaluate_best: false, search: {j48: {model: j48, n_trials: 30}}}
"""


def _finished_trials(db: Path) -> int:
    try:
        with sqlite3.connect(f"file:{db}?mode=ro", uri=True, timeout=5) as con:
            return con.execute("select count(*) from trials where state in ('COMPLETE', 'PRUNED')").fetchone()[0]
    except sqlite3.Error:
        return 0


def test_optuna_search_resumes_after_a_kill(tmp_path):
    (tmp_path / "s.yaml").write_text(TUNING_STUDY)
    home = tmp_path / "home"
    db = home / "optuna" / "tune_crash.sqlite3"
    proc = popen("-q", "run", "s.yaml", cwd=tmp_path, home=home)
    deadline = time.monotonic() + 240
    while _finished_trials(db) < 5 and time.monotonic() < deadline and proc.poll() is None:
        time.sleep(0.1)
    assert proc.poll() is None, "the search finished before it could be killed; raise n_trials"
    proc.send_signal(signal.SIGKILL)
    proc.wait(timeout=60)
    done_at_kill = _finished_trials(db)
    assert 5 <= done_at_kill < 30

    out = wb("-q", "run", "s.yaml", cwd=tmp_path, home=home)
    assert out.returncode == 0, out.stderr[-3000:]
    manifest = latest_manifest(home, "tune_crash")
    (stage,) = manifest["stages"]
    result = joblib.load(entry_dir(home, stage["key"]) / "result.joblib")
    family = result.families["j48"]
    assert family.n_finished == 30
    assert family.n_resumed >= done_at_kill
    assert family.n_run_now == 30 - family.n_resumed
    with sqlite3.connect(db) as con:
        names = [r[0] for r in con.execute("select study_name from studies")]
        finished = con.execute("select count(*) from trials t join studies s on t.study_id = s.study_id "
                               "where s.study_name = ? and t.state in ('COMPLETE', 'PRUNED')",
                               (family.study_name,)).fetchone()[0]
    assert names == [family.study_name]  # the killed run's study was reused, not a new one made
    assert finished == 30


def test_two_concurrent_runs_of_one_search_run_n_trials_once(tmp_path):
    # Both processes share the work dir (cache + Optuna storage). Without the per-search lock each
    # would run all 30 trials (60 in the storage) and fail the other's RUNNING trial.
    (tmp_path / "s.yaml").write_text(TUNING_STUDY)
    home = tmp_path / "home"
    db = home / "optuna" / "tune_crash.sqlite3"
    procs = [popen("-q", "run", "s.yaml", cwd=tmp_path, home=home) for _ in range(2)]
    outs = [p.communicate(timeout=240) for p in procs]
    for p, (_, err) in zip(procs, outs, strict=True):
        assert p.returncode == 0, err[-3000:]
    assert _finished_trials(db) == 30
    with sqlite3.connect(db) as con:
        states = dict(con.execute("select state, count(*) from trials group by state").fetchall())
    assert states == {"COMPLETE": 30} or set(states) <= {"COMPLETE", "PRUNED"}, states
    manifest = latest_manifest(home, "tune_crash")
    (stage,) = manifest["stages"]
    family = joblib.load(entry_dir(home, stage["key"]) / "result.joblib").families["j48"]
    assert family.n_finished == 30
