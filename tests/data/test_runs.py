"""Raw multi-rate runs: discovery, alignment exactness on known signals, skipped-run reports."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from workbench.data.runs import StreamSpec, align_streams, interpolate, load_runs
from workbench.errors import DataError

FAST = StreamSpec("fast", "fast_{run}.csv", ("a", "b"))
SLOW = StreamSpec("slow", "slow_{run}.csv", ("c",))


def _write(path, t, **cols):
    path.parent.mkdir(parents=True, exist_ok=True)
    pd.DataFrame({"time": t, **cols}).to_csv(path, index=False)


def _make_tree(root, *, slow_fn=lambda t: 2.0 * t + 1.0):
    """Two classes; runs 0..2 of X and 0..1 of Y; X/fast_02.csv missing; Y/slow_01.csv unreadable."""
    t_fast = np.arange(0, 10.0 + 1e-9, 0.01)  # 100 Hz, 0..10 s
    t_slow = np.arange(0, 10.2, 1 / 6.5)  # 6.5 Hz, covers past the fast stream's end
    for label, runs in (("X", (0, 1, 2)), ("Y", (0, 1))):
        for r in runs:
            if not (label == "X" and r == 2):
                _write(root / label / f"fast_{r:02d}.csv", t_fast, a=np.sin(t_fast), b=t_fast ** 2)
            _write(root / label / f"slow_{r:02d}.csv", t_slow, c=slow_fn(t_slow))
    (root / "Y" / "slow_01.csv").write_text("time,c\n0.0,1.0\n0.1,oops\n")
    (root / "X" / "notes.txt").write_text("not a stream")
    return t_fast, t_slow


def test_linear_interpolation_of_a_ramp_is_exact():
    t_src = np.array([0.0, 0.3, 0.35, 1.0, 2.2])
    t_new = np.linspace(0.0, 2.2, 57)
    got = interpolate(t_src, 3.0 * t_src - 2.0, t_new, "linear")
    np.testing.assert_allclose(got, 3.0 * t_new - 2.0, rtol=0, atol=1e-12)


def test_cubic_spline_reproduces_a_cubic():
    t_src = np.sort(np.r_[0.0, np.random.default_rng(0).uniform(0, 3, 12), 3.0])
    f = lambda t: 0.5 * t ** 3 - 2 * t ** 2 + t - 4  # noqa: E731
    t_new = np.linspace(0.0, 3.0, 101)
    np.testing.assert_allclose(interpolate(t_src, f(t_src), t_new, "cubic"), f(t_new), atol=1e-9)
    # ... which linear interpolation does not
    assert np.abs(interpolate(t_src, f(t_src), t_new, "linear") - f(t_new)).max() > 1e-3


def test_nearest_takes_the_closest_sample_and_the_earlier_on_ties():
    t_src = np.array([0.0, 1.0, 2.0, 4.0])
    v = np.array([10.0, 11.0, 12.0, 14.0])
    t_new = np.array([0.0, 0.49, 0.5, 0.51, 2.9, 3.0, 3.1, 4.0])
    np.testing.assert_array_equal(interpolate(t_src, v, t_new, "nearest"), [10, 10, 10, 11, 12, 12, 14, 14])


def test_no_extrapolation():
    with pytest.raises(DataError, match="no extrapolation"):
        interpolate(np.array([0.0, 1.0]), np.array([0.0, 1.0]), np.array([0.5, 1.5]), "linear")


def test_align_restricts_to_the_common_span_and_copies_the_reference():
    t_ref = np.arange(0, 5.0, 0.01)
    t_slow = np.arange(0.5, 4.0, 0.2)
    streams = {
        "fast": (t_ref, pd.DataFrame({"a": np.cos(t_ref)})),
        "slow": (t_slow, pd.DataFrame({"c": 4.0 * t_slow})),
    }
    grid, data = align_streams(streams, reference="fast", method="linear")
    assert grid[0] >= 0.5 - 1e-12 and grid[-1] <= t_slow[-1] + 1e-12
    np.testing.assert_array_equal(data["a"].to_numpy(), np.cos(grid))  # copied, not resampled
    np.testing.assert_allclose(data["c"].to_numpy(), 4.0 * grid, atol=1e-12)
    grid2, data2 = align_streams(streams, reference="fast", method="linear", rate=10.0)
    np.testing.assert_allclose(np.diff(grid2), 0.1)
    np.testing.assert_allclose(data2["c"].to_numpy(), 4.0 * grid2, atol=1e-12)


def test_load_runs_reports_missing_and_unreadable_streams_and_goes_on(tmp_path):
    t_fast, _ = _make_tree(tmp_path)
    rc = load_runs(tmp_path, [FAST, SLOW], reference="fast", method="linear")
    assert [r.key for r in rc.runs] == ["X/00", "X/01", "Y/00"]
    assert rc.classes == ("X", "Y") and rc.runs_per_class() == {"X": 2, "Y": 1}
    skipped = {s.key: s.reason for s in rc.skipped}
    assert set(skipped) == {"X/02", "Y/01"}
    assert "missing stream 'fast'" in skipped["X/02"] and "fast_02.csv" in skipped["X/02"]
    assert skipped["Y/01"].startswith("unreadable:") and "slow_01.csv" in skipped["Y/01"]
    run = rc.runs[0]
    np.testing.assert_array_equal(run.t, t_fast)
    np.testing.assert_allclose(run.data["c"].to_numpy(), 2.0 * t_fast + 1.0, atol=1e-9)  # linear of a ramp
    np.testing.assert_array_equal(run.data["b"].to_numpy(), t_fast ** 2)
    assert run.rates["fast"] == pytest.approx(100.0) and run.rates["slow"] == pytest.approx(6.5)
    assert run.channel_stream == {"a": "fast", "b": "fast", "c": "slow"}


def test_load_runs_nearest_per_stream_holds_the_slow_samples(tmp_path):
    _, t_slow = _make_tree(tmp_path)
    rc = load_runs(tmp_path, [FAST, SLOW], reference="fast", method="cubic", per_stream={"slow": "nearest"})
    run = rc.runs[0]
    c = run.data["c"].to_numpy()
    expected = 2.0 * t_slow + 1.0
    idx = np.abs(run.t[:, None] - t_slow[None, :]).argmin(axis=1)  # independent brute force
    np.testing.assert_allclose(c, expected[idx])
    assert len(np.unique(c)) <= len(t_slow)


def test_time_not_increasing_is_a_skip_reason(tmp_path):
    _make_tree(tmp_path)
    _write(tmp_path / "X" / "slow_01.csv", [0.0, 0.2, 0.1, 10.5], c=[1.0, 2.0, 3.0, 4.0])
    rc = load_runs(tmp_path, [FAST, SLOW], reference="fast")
    reason = {s.key: s.reason for s in rc.skipped}["X/01"]
    assert "strictly increase" in reason and "slow_01.csv" in reason


def test_no_readable_run_is_an_error(tmp_path):
    (tmp_path / "A").mkdir()
    _write(tmp_path / "A" / "slow_00.csv", [0.0, 1.0], c=[1.0, 2.0])
    with pytest.raises(DataError, match="no run could be read"):
        load_runs(tmp_path, [FAST, SLOW], reference="fast")
    with pytest.raises(DataError, match="not found"):
        load_runs(tmp_path / "nope", [FAST, SLOW], reference="fast")


def test_path_default_syntax_and_environment_override(monkeypatch, tmp_path):
    from workbench.data.sources import expand_defaults, resolve_path

    study = tmp_path / "pipelines" / "s.yaml"
    monkeypatch.delenv("WB_TEST_DIR", raising=False)
    assert expand_defaults("${WB_TEST_DIR:-../data}/x") == "../data/x"
    assert resolve_path("${WB_TEST_DIR:-../data}", str(study)) == (tmp_path / "data").resolve()
    monkeypatch.setenv("WB_TEST_DIR", "/elsewhere")
    assert resolve_path("${WB_TEST_DIR:-../data}", str(study)) == Path("/elsewhere")
    monkeypatch.setenv("WB_TEST_DIR", "")
    assert expand_defaults("${WB_TEST_DIR:-d}") == "d"


RAW = {
    "source": "raw_runs", "path": "x",
    "streams": {"fast": {"pattern": "fast_{run}.csv", "columns": ["a", "b"]},
                "slow": {"pattern": "slow_{run}.csv", "columns": ["c"]}},
    "align": {"reference": "fast"},
}


@pytest.mark.parametrize(("change", "expected"), [
    ({"align": {"reference": "imu"}}, "align.reference: unknown stream 'imu'"),
    ({"align": {"reference": "fast", "per_stream": {"slow": "spline"}}}, "expected 'nearest', 'linear' or 'cubic'"),
    ({"streams": {"fast": {"pattern": "fast.csv", "columns": ["a"]}}}, "containing '{run}' exactly once"),
    ({"streams": {"f": {"pattern": "f_{run}.csv", "columns": ["a"]}, "g": {"pattern": "g_{run}.csv", "columns": ["a"]}},
      "align": {"reference": "f"}}, "column 'a' appears in streams 'f' and 'g'"),
    ({"windows": {"length_s": 6, "block_s": 5}}, "must not exceed windows.block_s"),
    ({"windows": {"lenght_s": 1}}, "did you mean 'data.windows.length_s'?"),
])
def test_raw_runs_config_errors(change, expected):
    from workbench.errors import ConfigError
    from workbench.study import parse_study

    raw = {"name": "t", "data": {**RAW, **change}}
    with pytest.raises(ConfigError) as info:
        parse_study(raw, "s.yaml", {})
    assert expected in str(info.value)
