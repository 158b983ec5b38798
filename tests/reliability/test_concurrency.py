"""Two ``workbench run`` of one study at once, on one cache: no corruption, no lost entries.

Both runs must exit 0; a third run then loads every stage from the cache, and all three agree on
every result (canonical digest, timings excluded). A unit test pins the store race that the
end-to-end test can only hit by luck: a writer must never replace a complete entry that another
writer has just renamed into place.
"""

from __future__ import annotations

import os

import pytest

from tests.reliability._cli import popen, reduced_study, wb
from tests.reliability._digest import latest_manifest, result_digests
from workbench.engine import store as store_mod
from workbench.engine.store import ResultStore


def test_two_runs_at_once_share_the_cache(tmp_path):
    (tmp_path / "s.yaml").write_text(reduced_study("conc", n_jobs=1))
    home = tmp_path / "home"
    procs = [popen("-q", "run", "s.yaml", cwd=tmp_path, home=home) for _ in range(2)]
    outs = [p.communicate(timeout=300) for p in procs]
    for p, (_, err) in zip(procs, outs, strict=True):
        assert p.returncode == 0, err[-3000:]
        assert "Traceback" not in err
    first = result_digests(home, "conc")
    third = wb("-q", "run", "s.yaml", cwd=tmp_path, home=home)
    assert third.returncode == 0, third.stderr[-3000:]
    manifest = latest_manifest(home, "conc")
    assert [s["cache_hit"] for s in manifest["stages"]] == [True] * len(manifest["stages"])
    assert result_digests(home, "conc") == first
    # Nothing left half-written: every entry has its meta and a result whose hash matches.
    store = ResultStore(home / "cache")
    for s in manifest["stages"]:
        store.get(s["key"])
    assert not [p for p in (home / "cache" / "tmp").glob("*")] if (home / "cache" / "tmp").exists() else True


def test_put_never_replaces_an_entry_that_landed_meanwhile(tmp_path, monkeypatch):
    """Writer B stages its copy while writer A completes the same key: A's entry must survive intact.

    Before the fix, B removed A's complete folder (``rmtree``) and renamed its own into place; a
    reader of A's entry could see files vanish mid-read.
    """
    store = ResultStore(tmp_path / "cache")
    real_dump = store_mod.joblib.dump
    landed = {}

    def dump_while_another_writer_lands(value, filename, **kw):
        if not landed:
            landed["yes"] = True
            ResultStore(tmp_path / "cache").put("k" * 64, {"v": 1}, {"who": "A"})  # writer A wins the race
            landed["inode"] = os.stat(store._dir("k" * 64) / "result.joblib").st_ino
        return real_dump(value, filename, **kw)

    monkeypatch.setattr(store_mod.joblib, "dump", dump_while_another_writer_lands)
    store.put("k" * 64, {"v": 1}, {"who": "B"})
    assert os.stat(store._dir("k" * 64) / "result.joblib").st_ino == landed["inode"]
    assert store.meta("k" * 64)["who"] == "A"
    assert store.get("k" * 64) == {"v": 1}


def test_corrupt_entry_is_a_miss_and_is_replaced(tmp_path):
    store = ResultStore(tmp_path / "cache")
    store.put("c" * 64, [1, 2, 3])
    path = store._dir("c" * 64) / "result.joblib"
    path.write_bytes(path.read_bytes()[:-3])  # truncated: the SHA-256 no longer matches
    with pytest.raises(KeyError):
        store.get("c" * 64)
    assert not store._dir("c" * 64).exists()
    store.put("c" * 64, [1, 2, 3])
    assert store.get("c" * 64) == [1, 2, 3]
