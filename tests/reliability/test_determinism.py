"""Same study, same seed, cold cache twice -> identical results, fingerprints and folds.

Each run gets its own ``WORKBENCH_HOME`` (a cold cache: nothing is reused). Results are compared
through :func:`tests.reliability._digest.digest`, a canonical hash of each stage's result that
leaves out wall-time fields (``fit_seconds``, ``seconds``, ``duration_s`` ...): those make the
``result.joblib`` bytes differ between identical runs, so byte equality is checked only for the
stages without timings, and reported for the others. Parallel fits (joblib ``n_jobs: 2``) must
give the same results as serial ones: every fit carries its own seed.
"""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor

import joblib
import pytest

from tests.reliability._cli import reduced_study, wb
from tests.reliability._digest import (
    digest,
    entry_dir,
    file_hashes,
    is_timing,
    latest_manifest,
    result_digests,
)


@pytest.fixture(scope="module")
def three_runs(tmp_path_factory):
    root = tmp_path_factory.mktemp("determinism")
    for n_jobs in (1, 2):
        (root / f"s{n_jobs}.yaml").write_text(reduced_study("det", n_jobs=n_jobs))
    plan = [("a", 2), ("b", 2), ("c", 1)]
    with ThreadPoolExecutor(max_workers=3) as pool:
        outs = list(pool.map(lambda p: wb("-q", "run", f"s{p[1]}.yaml", cwd=root, home=root / p[0]), plan))
    for out in outs:
        assert out.returncode == 0, out.stderr[-3000:]
    return {name: root / name for name, _ in plan}


def test_fingerprints_and_keys_identical(three_runs):
    manifests = {k: latest_manifest(h, "det") for k, h in three_runs.items()}
    a = manifests["a"]
    assert all(not s["cache_hit"] for m in manifests.values() for s in m["stages"])  # cold caches
    for other in ("b", "c"):
        m = manifests[other]
        assert m["data"]["fingerprint"] == a["data"]["fingerprint"]
        assert m["splits"]["fingerprint"] == a["splits"]["fingerprint"]
        assert [(s["name"], s["key"]) for s in m["stages"]] == [(s["name"], s["key"]) for s in a["stages"]]


def test_results_identical_twice_with_parallel_fits(three_runs):
    assert result_digests(three_runs["a"], "det") == result_digests(three_runs["b"], "det")


def test_parallel_equals_serial(three_runs):
    assert result_digests(three_runs["a"], "det") == result_digests(three_runs["c"], "det")


def test_result_files_byte_identical_unless_they_hold_timings(three_runs):
    """Byte equality of result.joblib for every stage whose result has no wall-time field."""
    fa, fb = file_hashes(three_runs["a"], "det"), file_hashes(three_runs["b"], "det")
    manifest = latest_manifest(three_runs["a"], "det")
    for s in manifest["stages"]:
        result = joblib.load(entry_dir(three_runs["a"], s["key"]) / "result.joblib")
        if fa[s["name"]] != fb[s["name"]]:
            assert _has_timing(result), f"stage {s['name']}: bytes differ but the result holds no timing field"


def _has_timing(value, depth=0) -> bool:
    import dataclasses

    import pandas as pd

    if depth > 30:
        return False
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return any(is_timing(f.name) or _has_timing(getattr(value, f.name), depth + 1) for f in dataclasses.fields(value))
    if isinstance(value, dict):
        return any(is_timing(k) or _has_timing(v, depth + 1) for k, v in value.items())
    if isinstance(value, list | tuple):
        return any(_has_timing(v, depth + 1) for v in value[:50])
    if isinstance(value, pd.DataFrame):
        return any(is_timing(str(c)) for c in value.columns)
    return False


def test_digest_ignores_timings_but_not_numbers():
    import dataclasses

    @dataclasses.dataclass(frozen=True)
    class R:
        acc: float
        fit_seconds: tuple

    assert digest(R(0.5, (1.0,))) == digest(R(0.5, (2.0,)))
    assert digest(R(0.5, (1.0,))) != digest(R(0.5 + 1e-16 * 4, (1.0,)))
