"""The real BorealTC logs (read in place from ../shared/data/borealtc): run counts and the missing-file report."""

from __future__ import annotations

from pathlib import Path

import pytest

from workbench.data.runs import StreamSpec, load_runs
from workbench.study import load_study

REPO = Path(__file__).resolve().parents[2]
BOREALTC = (REPO / ".." / "shared" / "data" / "borealtc").resolve()
STUDY = REPO / "pipelines" / "borealtc_terrain.yaml"

pytestmark = pytest.mark.skipif(
    not (BOREALTC / "ASPHALT").is_dir(),
    reason=f"BorealTC data not found at {BOREALTC} (the workbench reads it in place; it is not in the repo)",
)

STREAMS = [
    StreamSpec("imu", "imu_{run}.csv", ("wx", "wy", "wz", "ax", "ay", "az")),
    StreamSpec("pro", "pro_{run}.csv", ("velL", "velR", "curL", "curR")),
]
#: Runs with both streams, per terrain, in this copy (BorealTC minus the four missing IMU files).
EXPECTED_RUNS = {"ASPHALT": 7, "FLOORING": 8, "ICE": 12, "SANDY_LOAM": 14, "SNOW": 27}
MISSING = {"FLOORING/04", "FLOORING/06", "ICE/01", "MIXED/00"}


@pytest.fixture(scope="module")
def collection():
    return load_runs(BOREALTC, STREAMS, reference="imu", method="linear", per_stream={"pro": "nearest"})


def test_run_counts_per_terrain(collection):
    assert collection.runs_per_class() == EXPECTED_RUNS
    assert collection.classes == tuple(EXPECTED_RUNS)  # MIXED has no readable run: no class
    for run in collection.runs:
        assert run.rates["imu"] == pytest.approx(100.0, rel=0.01)
        assert run.rates["pro"] == pytest.approx(6.5, rel=0.01)


def test_missing_imu_files_are_reported_and_skipped(collection):
    skipped = {s.key: s.reason for s in collection.skipped}
    assert set(skipped) == MISSING
    for key in MISSING:
        label, run = key.split("/")
        assert f"missing stream 'imu' (no file imu_{run}.csv in {label})" in skipped[key]
    assert not MISSING & {r.key for r in collection.runs}


def test_study_dataset_windows_and_notes(monkeypatch):
    from workbench.data.sources import load_dataset

    monkeypatch.delenv("WORKBENCH_BOREALTC_DIR", raising=False)
    config = load_study(STUDY)
    ds = load_dataset(config)  # its load time is measured by make bench (bench_micro), not asserted here
    assert ds.classes == tuple(EXPECTED_RUNS) and not ds.simulated
    assert ds.extra["runs_per_class"] == EXPECTED_RUNS
    assert {k for k, _ in ds.extra["skipped_runs"]} == MISSING
    assert any("4 run(s) skipped" in n and "FLOORING/04" in n for n in ds.notes)
    counts = ds.extra["windows_per_class"]
    # per-class stride: the class with the fewest blocks gets 33 windows per block, the others about as many windows
    fewest = min(ds.extra["blocks_per_class"], key=ds.extra["blocks_per_class"].get)
    assert ds.extra["windows_per_block"][fewest] == 33
    assert max(counts.values()) / min(counts.values()) < 1.1
    assert ds.frame.groupby("block")["run"].nunique().max() == 1
    assert len(ds.features) == 10 * 7 + 6 * 6  # 7 statistics x 10 channels + (5 bands + centroid) x 6 IMU channels
    assert ds.extra["published"] is not None and "SVM" in set(ds.extra["published"]["model"])


def test_environment_variable_overrides_the_study_path(monkeypatch, tmp_path):
    from workbench.data.sources import resolve_path

    config = load_study(STUDY)
    assert resolve_path(config.data.path, config.source_path) == BOREALTC
    monkeypatch.setenv("WORKBENCH_BOREALTC_DIR", str(tmp_path))
    assert resolve_path(config.data.path, config.source_path) == tmp_path
    monkeypatch.setenv("WORKBENCH_BOREALTC_DIR", "")  # empty counts as unset, as in the shell's ${VAR:-default}
    assert resolve_path(config.data.path, config.source_path) == BOREALTC


@pytest.mark.slow
def test_full_study_meets_the_published_protocol_targets(tmp_path):
    """The whole pipeline on the real data (minutes): SVM replica near 78 %, best model >= 94 %."""
    from workbench.study import run_study

    config = load_study(STUDY)
    # The protocol comparison and its upstream chain; the nested estimate (not upstream of it) is
    # covered by tests/stages/test_nested_estimate.py and `make report`.
    outcome = run_study(config, workdir=tmp_path, only=["protocol_comparison"])
    table = outcome.results["protocol_comparison"].table.set_index("model")
    svm = table.loc["SVM replica (poly-4, C=100, moments)"]
    assert abs(svm["shared_pct"] - 78.04) <= 3.0
    assert table["shared_pct"].max() >= 94.0
    assert (table["gap_points"] > 0).all()  # the published protocol flatters every model
