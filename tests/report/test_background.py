"""BackgroundRenderer: one forked child at a time; values and errors come back to the parent."""

from __future__ import annotations

import os

import pytest

from workbench.report import background
from workbench.report.background import BackgroundRenderer

pytestmark = pytest.mark.skipif(not hasattr(os, "fork"), reason="needs os.fork")


def test_the_work_runs_in_a_child_and_its_value_comes_back():
    parent = os.getpid()
    touched: list[int] = []
    got: list[tuple[int, int]] = []

    def work(n):
        touched.append(n)  # in the child's copy of the list only
        return os.getpid(), n * n

    r = BackgroundRenderer(True)
    r.submit(lambda: work(3), got.append)
    r.submit(lambda: work(4), got.append)  # waits for the first child before forking the second
    assert len(got) == 1
    r.wait()
    assert [sq for _, sq in got] == [9, 16] and all(pid != parent for pid, _ in got)
    assert touched == []


def test_an_error_in_the_child_is_raised_by_wait():
    r = BackgroundRenderer(True)

    def fail():
        raise ValueError("bad section")

    r.submit(fail, lambda v: None)
    with pytest.raises(ValueError, match="bad section"):
        r.wait()
    r.wait()  # nothing pending any more


def test_a_child_that_dies_without_answering_is_redone_in_the_parent(monkeypatch):
    parent = os.getpid()
    got = []
    # The warning is read off the module's logger itself: an earlier test of the suite may have
    # configured the workbench loggers not to propagate to pytest's root-level capture.
    warnings: list[str] = []
    monkeypatch.setattr(background.log, "warning", lambda msg, *args: warnings.append(msg % args if args else msg))

    def work():
        if os.getpid() != parent:
            os._exit(3)
        return "done here"

    r = BackgroundRenderer(True)
    r.submit(work, got.append)
    r.wait()
    assert got == ["done here"]
    assert any("ended without a result" in w for w in warnings)


def test_disabled_runs_at_once_in_the_parent(monkeypatch):
    got = []
    BackgroundRenderer(False).submit(lambda: os.getpid(), got.append)
    assert got == [os.getpid()]
    monkeypatch.setenv("WORKBENCH_RENDER_IN_CHILD", "0")
    assert not BackgroundRenderer().enabled
