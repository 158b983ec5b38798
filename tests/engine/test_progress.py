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
