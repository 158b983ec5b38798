"""Progress: heartbeat lines off a terminal (never minutes of silence), overall count and ETA, bars end full."""

from __future__ import annotations

import io
import time

from workbench.engine.progress import HeartbeatProgress, RichProgress


def test_heartbeat_names_what_runs_at_least_every_interval():
    out = io.StringIO()
    p = HeartbeatProgress(out, interval=0.2)
    p.begin_study("s", ["a", "b"])
    p.stage_finished("a", cached=True, seconds=0.0)
    with p.task("stage b"), p.task("b: 3 models x 2 folds", total=6) as advance:
        advance(2)
        time.sleep(0.7)
    p.stage_finished("b", cached=False, seconds=0.7)
    p.close()
    lines = out.getvalue().splitlines()
    assert "study s: 2 stages: a, b" in lines[0]
    assert any("stage a: cached [overall 1/2 stages" in ln and "ETA" in ln for ln in lines)
    beats = [ln for ln in lines if "running:" in ln]
    assert len(beats) >= 2 and "b: 3 models x 2 folds 2/6" in beats[0]
    assert "stage b: done in 0.7 s [overall 2/2 stages" in lines[-1]


def test_rich_bars_end_full_even_without_a_total():
    p = RichProgress()
    p.begin_study("s", ["a"])
    with p.task("load data") as advance:
        advance(3)
    with p.task("fits", total=10) as advance:
        advance(4)
    p.stage_finished("a", cached=False, seconds=0.1)
    tasks = {t.description: t for t in p._bars.tasks}
    p.close()
    assert tasks["load data"].completed == tasks["load data"].total == 3
    assert tasks["fits"].completed == 10 and tasks["[bold]s: all stages"].completed == 1


def test_interval_from_the_environment_and_a_beat_between_stages(monkeypatch):
    from workbench.engine.progress import HEARTBEAT_ENV, heartbeat_interval

    monkeypatch.setenv(HEARTBEAT_ENV, "0.2")
    assert heartbeat_interval() == 0.2
    out = io.StringIO()
    p = HeartbeatProgress(out)  # no interval given: the environment's
    assert p.interval == 0.2
    time.sleep(0.7)  # nothing running (loading data, rendering): still a line
    p.close()
    assert any("working (" in ln for ln in out.getvalue().splitlines())
    for bad in ("", "abc", "-1"):
        monkeypatch.setenv(HEARTBEAT_ENV, bad)
        assert heartbeat_interval() == 25.0


def test_estimate_line_and_heartbeat_inside_one_long_call():
    out = io.StringIO()
    p = HeartbeatProgress(out, interval=0.2)
    p.begin_study("s", ["fit"])
    with p.task("stage fit"):
        p.estimate("fit", 750.0, "19 GPR fits", workers=2)
        time.sleep(0.8)  # one long call (a factorisation) with no progress tick
    p.close()
    lines = out.getvalue().splitlines()
    assert any(ln.endswith("stage fit: estimated ~12 min on 2 cores: 19 GPR fits") for ln in lines)
    assert sum("running: stage fit" in ln for ln in lines) >= 2


def test_estimate_text_rounding():
    from workbench.engine.progress import estimate_text

    assert estimate_text("a", 40.2, "x") == "stage a: estimated ~40 s on 1 core: x"
    assert estimate_text("a", 725, "x", 2) == "stage a: estimated ~12 min on 2 cores: x"
    assert estimate_text("a", 9000, "x", 2) == "stage a: estimated ~2.5 h on 2 cores: x"


def test_the_runner_s_interrupt_wrapper_forwards_study_and_stage_lines():
    from workbench.engine.interrupt import CheckingProgress, InterruptGuard

    out = io.StringIO()
    inner = HeartbeatProgress(out, interval=60)
    with InterruptGuard() as guard:
        p = CheckingProgress(inner, guard)
        p.begin_study("s", ["a"])
        p.estimate("a", 5.0, "2 fits")
        p.stage_finished("a", cached=False, seconds=0.5)
    inner.close()
    text = out.getvalue()
    assert "study s: 1 stages: a" in text and "stage a: estimated ~5 s on 1 core: 2 fits" in text
    assert "stage a: done in 0.5 s [overall 1/1 stages" in text
