"""Simulator behaviour: embedding under a hard schedule only, determinism, raw format."""

from __future__ import annotations

import hashlib

import numpy as np
import pytest

from workbench.errors import ConfigError
from workbench.sim.schedules import SlipSchedule, gentle_schedule, hard_schedule, steps
from workbench.sim.single_wheel import RAW_COLUMNS, logged_slip, simulate_run, simulate_runs, write_runs


def _stalled(run, n_last=50):
    tail = run.iloc[-n_last:]
    return bool((tail["omega_wheel"].abs() < 0.05).all() and (tail["v_carriage"].abs() < 0.005).all())


def test_hard_schedule_embeds():
    run = simulate_run(3, schedule=hard_schedule(13.0))
    assert _stalled(run)
    # Before stalling, slip climbed to ~100 % (carriage stopped, wheel spinning) ...
    assert run["slip"].max() >= 99.0
    # ... the wheel dug in, torque sits at the plateau, and the stalled wheel logs slip 0.
    assert run["sinkage"].iloc[-1] > 3 * run["sinkage"].iloc[:100].mean()
    assert (run["slip"].iloc[-50:] == 0.0).all()
    assert run["torque"].iloc[-50:].mean() > 1.5 * run["torque"].iloc[200:400].mean()


def test_gentle_schedule_does_not_embed():
    run = simulate_run(3, schedule=gentle_schedule(13.0))
    assert not _stalled(run)
    assert (run["omega_wheel"] > 0.3).all()
    assert run["slip"].max() < 60.0
    assert len(run) == 1300  # ran the full schedule, the operator never stopped it


def test_logged_slip_follows_command_on_steps():
    run = simulate_run(5, schedule=steps([0.1, 0.5, 0.8], dwell=3.0), pulley_jitter=0.0)
    t = run["t"].to_numpy()
    for level, (a, b) in zip([10, 50, 80], [(1.5, 3.0), (5.0, 6.5), (8.5, 9.5)], strict=True):
        sel = (t >= a) & (t < b)
        assert run["slip"][sel].median() == pytest.approx(level, abs=4.0)


def test_logged_slip_rule():
    s = logged_slip(np.array([0.15, 0.0, 0.001, 0.0]), np.array([0.8, 0.0, 0.004, 1.0]), 0.25, 0.005)
    assert s[0] == pytest.approx(100 * (1 - 0.15 / 0.2))
    assert s[1] == 0.0 and s[2] == 0.0  # both still -> 0, the embedding artefact of paper 001
    assert s[3] == pytest.approx(100.0)


def test_default_dataset_shape_and_columns():
    runs = simulate_runs(10, seed=0)
    assert len(runs) == 10
    n = sum(len(r) for r in runs)
    assert 11_000 < n < 14_000  # paper 000: 13,193 samples from ten runs
    for i, r in enumerate(runs):
        assert list(r.columns) == list(RAW_COLUMNS)
        assert (r["run"] == i).all()
        assert np.allclose(np.diff(r["t"]), 0.01)
        assert r.notna().all().all()


def test_same_seed_byte_identical_csv(tmp_path):
    def digest(out):
        paths = write_runs(simulate_runs(3, seed=7), out)
        assert [p.name for p in paths] == ["run_00.csv", "run_01.csv", "run_02.csv"]
        return [hashlib.sha256(p.read_bytes()).hexdigest() for p in paths]

    a, b = digest(tmp_path / "a"), digest(tmp_path / "b")
    assert a == b
    c = [hashlib.sha256(p.read_bytes()).hexdigest() for p in write_runs(simulate_runs(3, seed=8), tmp_path / "c")]
    assert c != a


def test_run_independent_of_run_count():
    a = simulate_runs(2, seed=1)[1]
    b = simulate_runs(4, seed=1)[1]
    assert a.equals(b)


def test_unknown_option_names_closest():
    with pytest.raises(ConfigError, match="did you mean 'torque_limit'"):
        simulate_runs(1, seed=0, torque_limt=40.0)
    with pytest.raises(ConfigError):
        SlipSchedule((0.0, 1.0), (0.0, 1.5))
