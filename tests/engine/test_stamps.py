"""Stamp files: an output counts as current only with the same stamp and unchanged bytes."""

from __future__ import annotations

import json

from workbench.engine import stamps


def test_current_only_after_record_with_the_same_stamp(tmp_path):
    out = tmp_path / "page.html"
    assert not stamps.is_current(out, "s1")  # no file
    out.write_text("page")
    assert not stamps.is_current(out, "s1")  # no stamp written
    stamps.record(out, "s1")
    assert stamps.stamp_path(out).name == "page.html.stamp.json"
    assert stamps.is_current(out, "s1")
    assert not stamps.is_current(out, "s2")  # made from something else
    assert not stamps.is_current(out, None)  # an output without a stamp is always made again
    out.write_text("edited by hand")
    assert not stamps.is_current(out, "s1")


def test_companion_files_are_checked_too(tmp_path):
    out, summary = tmp_path / "index.html", tmp_path / "summary.json"
    out.write_text("page")
    summary.write_text("{}")
    stamps.record(out, "s", also=[summary])
    assert json.loads(stamps.stamp_path(out).read_text())["also"] == {"summary.json": stamps.file_sha256(summary)}
    assert stamps.is_current(out, "s", also=[summary])
    summary.write_text('{"edited": true}')
    assert not stamps.is_current(out, "s", also=[summary])
    summary.unlink()
    assert not stamps.is_current(out, "s", also=[summary])
    # a stamp recorded without companions does not vouch for one asked about later
    summary.write_text("{}")
    stamps.record(out, "s")
    assert not stamps.is_current(out, "s", also=[summary])


def test_unreadable_stamp_is_not_current(tmp_path):
    out = tmp_path / "model.wbm"
    out.write_bytes(b"x")
    stamps.stamp_path(out).write_text("not json")
    assert not stamps.is_current(out, "s")
    stamps.stamp_path(out).write_text("[1, 2]")
    assert not stamps.is_current(out, "s")
