"""Cache keys change with the computing code, not with report or CLI code."""

from __future__ import annotations

from workbench.engine import fingerprint


def test_source_fingerprint_tracks_computing_code_only(tmp_path, monkeypatch):
    pkg = tmp_path / "workbench"
    (pkg / "engine").mkdir(parents=True)
    (pkg / "report").mkdir()
    (pkg / "engine" / "fingerprint.py").write_text("x = 1\n")
    (pkg / "stage.py").write_text("a = 1\n")
    (pkg / "report" / "html.py").write_text("b = 1\n")
    monkeypatch.setattr(fingerprint, "__file__", str(pkg / "engine" / "fingerprint.py"))
    fingerprint.source_fingerprint.cache_clear()
    base = fingerprint.source_fingerprint()
    (pkg / "report" / "html.py").write_text("b = 2\n")
    fingerprint.source_fingerprint.cache_clear()
    assert fingerprint.source_fingerprint() == base
    (pkg / "stage.py").write_text("a = 2\n")
    fingerprint.source_fingerprint.cache_clear()
    assert fingerprint.source_fingerprint() != base
    fingerprint.source_fingerprint.cache_clear()


def test_library_versions_include_the_source():
    assert len(fingerprint.library_versions()["workbench_source"]) == 16
