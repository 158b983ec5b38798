"""Faults a run meets from outside (issue #19): a full disk, Ctrl-C, a port that is not Dask, a
cache entry that is not whole. Each through the real CLI, capped in memory and time.

* Full disk: the work dir (``WORKBENCH_HOME``) or the reports folder (``--out``) on a tiny tmpfs
  (a private mount namespace, ``unshare -rm``; skipped where unavailable): exit 2, one paragraph
  naming the path, and no temporary file left on the full disk.
* SIGINT to the process group (what Ctrl-C does) at moments spread over a cold run, including
  inside an Optuna search (which catches ``KeyboardInterrupt``): exit 130 with the promised
  message and no traceback; every cache entry on disk is whole; the rerun completes and equals
  an uninterrupted run.
* A port that accepts connections but is not a Dask scheduler (an HTTP server): refused within
  seconds at validate and at run.
* A cache entry with metadata but no (or a partial) result: replaced by the next run, so
  ``report`` works again.
"""

from __future__ import annotations

import http.server
import os
import shutil
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from tests.reliability._cli import cap_resources, env_for, popen, reduced_study, wb
from tests.reliability._digest import latest_manifest, result_digests
from workbench.engine.store import ResultStore

INTERRUPTED = "interrupted; completed stages are cached and will be reused"


def _one_paragraph_exit_2(out, *fragments: str) -> None:
    err = out.stderr
    assert out.returncode == 2, f"exit {out.returncode}: {err[-3000:]}"
    assert "Traceback" not in err and err.startswith("error: ") and "\n" not in err[:-1], err[-3000:]
    for f in fragments:
        assert f in err, (f, err)


# --------------------------------------------------------------------------- full disk


def _can_mount_tmpfs() -> bool:
    if not shutil.which("unshare"):
        return False
    probe = subprocess.run(["unshare", "-rm", "sh", "-c", "d=$(mktemp -d) && mount -t tmpfs -o size=64k tmpfs $d"],
                           capture_output=True, timeout=30)
    return probe.returncode == 0


needs_tmpfs = pytest.mark.skipif(not _can_mount_tmpfs(), reason="needs unshare -rm and tmpfs mounts (user namespaces)")


def _wb_on_full_disk(mount: Path, size: str, *args: str, cwd: Path, home: Path) -> tuple[subprocess.CompletedProcess, list[str]]:
    """Run the CLI with a ``size`` tmpfs mounted at ``mount``; returns the outcome and the files left on it."""
    mount.mkdir(parents=True, exist_ok=True)
    script = ('mount -t tmpfs -o size="$1" tmpfs "$2" || exit 99; shift 2; "$@"; rc=$?; '
              'echo "--files--" >&2; find "$MOUNT" -type f >&2; exit $rc')
    env = {**env_for(home), "MOUNT": str(mount)}
    out = subprocess.run(["unshare", "-rm", "sh", "-c", script, "sh", size, str(mount), sys.executable, "-m",
                          "workbench", *args], cwd=cwd, capture_output=True, text=True, env=env, timeout=300,
                         preexec_fn=cap_resources)
    assert out.returncode != 99, out.stderr
    err, _, files = out.stderr.partition("--files--\n")
    out.stderr = err
    return out, [f for f in files.splitlines() if f.strip()]


@needs_tmpfs
@pytest.mark.slow
def test_full_work_dir_is_exit_2_naming_it_and_leaves_no_temp_files(tmp_path):
    (tmp_path / "s.yaml").write_text(reduced_study("disk"))
    home = tmp_path / "home"
    out, files = _wb_on_full_disk(home, "96k", "-q", "run", "s.yaml", cwd=tmp_path, home=home)
    _one_paragraph_exit_2(out, str(home), "No space left on device")
    leftovers = [f for f in files if "/tmp/" in f or ".tmp" in f]
    assert not leftovers, leftovers
    for f in files:  # whatever landed is whole: cache entries have their metadata
        if f.endswith("result.joblib"):
            assert Path(f).name and any(g == str(Path(f).with_name("meta.json")) for g in files), files


@needs_tmpfs
@pytest.mark.slow
def test_full_reports_folder_is_exit_2_naming_it_and_leaves_no_temp_files(tmp_path):
    (tmp_path / "s.yaml").write_text(reduced_study("disk"))
    home = tmp_path / "home"
    assert wb("-q", "run", "s.yaml", cwd=tmp_path, home=home).returncode == 0
    out_dir = tmp_path / "reports"
    out, files = _wb_on_full_disk(out_dir, "16k", "-q", "report", "s.yaml", "--out", str(out_dir), cwd=tmp_path,
                                  home=home)
    _one_paragraph_exit_2(out, str(out_dir), "No space left on device")
    assert not [f for f in files if ".tmp" in f], files


# --------------------------------------------------------------------------- SIGINT


def _interrupt(folder: Path, home: Path, delay: float, *args: str) -> subprocess.CompletedProcess:
    proc = popen("-q", *args, cwd=folder, home=home, new_session=True)
    try:
        out, err = proc.communicate(timeout=delay)
        return subprocess.CompletedProcess(args, proc.returncode, out, err)
    except subprocess.TimeoutExpired:
        pass
    os.killpg(proc.pid, signal.SIGINT)  # Ctrl-C: the whole foreground group, workers included
    out, err = proc.communicate(timeout=120)
    return subprocess.CompletedProcess(args, proc.returncode, out, err)


def _assert_entries_whole(home: Path) -> None:
    cache = home / "cache"
    if not cache.exists():
        return
    store = ResultStore(cache)
    for shard in cache.iterdir():
        if shard.name == "tmp" or not shard.is_dir():
            continue
        for entry in shard.iterdir():
            assert store.is_whole(entry.name), f"entry {entry} is not whole"
            store.get(entry.name)


TUNING = "  tuning: {sweep: null, evaluate_best: false, search: {j48: {model: j48, n_trials: 400}}}\n"


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    root = tmp_path_factory.mktemp("sigint_ref")
    (root / "s.yaml").write_text(reduced_study("intr", n_jobs=2))
    t0 = time.perf_counter()
    out = wb("-q", "run", "s.yaml", cwd=root, home=root / "home")
    assert out.returncode == 0, out.stderr[-3000:]
    return {"digests": result_digests(root / "home", "intr"), "wall": time.perf_counter() - t0}


@pytest.mark.slow
def test_sigint_at_moments_across_a_run_exits_130_and_resumes(tmp_path, reference):
    span = max(4.0, reference["wall"])
    delays = [span * f for f in (0.15, 0.35, 0.55, 0.75, 0.9)]
    interrupted = 0
    for i, delay in enumerate(delays):
        folder = tmp_path / f"t{i}"
        folder.mkdir()
        (folder / "s.yaml").write_text(reduced_study("intr", n_jobs=2))
        home = folder / "home"
        out = _interrupt(folder, home, delay, "run", "s.yaml")
        if out.returncode == 0:
            continue  # finished before the interrupt
        interrupted += 1
        assert out.returncode == 130, f"delay {delay:.1f}s: exit {out.returncode}: {out.stderr[-3000:]}"
        assert out.stderr.strip().endswith(INTERRUPTED) and "Traceback" not in out.stderr, out.stderr[-3000:]
        _assert_entries_whole(home)
        again = wb("-q", "run", "s.yaml", cwd=folder, home=home)
        assert again.returncode == 0, again.stderr[-3000:]
        assert result_digests(home, "intr") == reference["digests"]
    assert interrupted >= 3


@pytest.mark.slow
def test_sigint_inside_optuna_search_exits_130_without_traceback(tmp_path):
    """Optuna catches KeyboardInterrupt in its trial loop; the run must still stop, exit 130, cache nothing."""
    (tmp_path / "s.yaml").write_text(
        "name: tune_intr\nseed: 0\ndata: {source: simulated_single_wheel, runs: 3}\n"
        "splits: {protocol: repeated_kfold, n_splits: 3, n_repeats: 1}\nexecutor: {backend: joblib, n_jobs: 1}\n"
        "stages:\n" + TUNING)
    home = tmp_path / "home"
    db = home / "optuna" / "tune_intr.sqlite3"
    proc = popen("-q", "run", "s.yaml", cwd=tmp_path, home=home, new_session=True)
    deadline = time.monotonic() + 240
    while not db.exists() and time.monotonic() < deadline and proc.poll() is None:
        time.sleep(0.2)
    time.sleep(3.0)  # well inside the trial loop
    assert proc.poll() is None, "the search finished before the interrupt; raise n_trials"
    os.killpg(proc.pid, signal.SIGINT)
    out, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err[-3000:]
    assert err.strip().endswith(INTERRUPTED), err[-3000:]
    assert "Traceback" not in err, err[-3000:]
    assert not (home / "runs" / "tune_intr" / "latest.json").exists()  # the run did not finish
    _assert_entries_whole(home)
    cache = home / "cache"
    metas = [p for p in cache.rglob("meta.json")] if cache.exists() else []
    assert not any('"tuning"' in p.read_text() for p in metas), "a tuning result was cached under the interrupt"


# --------------------------------------------------------------------------- not a Dask scheduler


class _Quiet(http.server.SimpleHTTPRequestHandler):
    def log_message(self, *args) -> None:
        pass


@pytest.fixture
def http_port():
    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), _Quiet)
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    yield server.server_address[1]
    server.shutdown()


@pytest.mark.parametrize("command", ["validate", "run"])
def test_http_port_as_dask_address_is_refused_fast(tmp_path, http_port, command):
    (tmp_path / "s.yaml").write_text(
        "name: d\ndata: {source: simulated_single_wheel, runs: 2}\nsplits: {n_splits: 2, n_repeats: 1}\n"
        f"executor: {{backend: dask, address: 'tcp://127.0.0.1:{http_port}'}}\n"
        "stages: {baselines: {models: [zero_r]}}\n")
    t0 = time.perf_counter()
    out = wb("-q", command, "s.yaml", cwd=tmp_path, timeout=120)
    _one_paragraph_exit_2(out, "executor.address", f"127.0.0.1:{http_port}", "not a Dask scheduler")
    assert time.perf_counter() - t0 < 60


# --------------------------------------------------------------------------- self-healing cache


@pytest.mark.parametrize("damage", ["missing", "partial"])
def test_entry_with_metadata_but_no_whole_result_is_replaced(tmp_path, damage):
    (tmp_path / "s.yaml").write_text(reduced_study("heal"))
    home = tmp_path / "home"
    assert wb("-q", "run", "s.yaml", cwd=tmp_path, home=home).returncode == 0
    reference = result_digests(home, "heal")
    manifest = latest_manifest(home, "heal")
    key = next(s["key"] for s in manifest["stages"] if s["name"] == "decision")
    result = home / "cache" / key[:2] / key / "result.joblib"
    if damage == "missing":
        result.unlink()
    else:
        result.write_bytes(result.read_bytes()[: result.stat().st_size // 2])
    again = wb("-q", "run", "s.yaml", cwd=tmp_path, home=home)
    assert again.returncode == 0, again.stderr[-3000:]
    hits = {s["name"]: s["cache_hit"] for s in latest_manifest(home, "heal")["stages"]}
    assert hits["decision"] is False and hits["eda"] is True
    assert ResultStore(home / "cache").is_whole(key)
    assert result_digests(home, "heal") == reference
    third = wb("-q", "run", "s.yaml", "--report", "--out", "reports", cwd=tmp_path, home=home)
    assert third.returncode == 0, third.stderr[-3000:]
    assert all(s["cache_hit"] for s in latest_manifest(home, "heal")["stages"])
