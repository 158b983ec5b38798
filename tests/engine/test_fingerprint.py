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


def test_imports_are_found_at_any_depth_and_reparsed_when_the_file_changes(tmp_path):
    pkg = tmp_path / "pkg"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("")
    (pkg / "b.py").write_text("X = 1\n")
    (pkg / "c.py").write_text("Y = 2\n")
    mod = pkg / "a.py"
    mod.write_text(
        "import os\n"
        "def f():\n"
        "    try:\n"
        "        from . import b\n"
        "    except ImportError:\n"
        "        pass\n"
        "    with open('x') as fh:\n"
        "        if fh:\n"
        "            import json\n"
        "    match 1:\n"
        "        case 1:\n"
        "            from pkg.c import Y\n"
        "    g = lambda: __import__('ignored')\n"
    )
    names = fingerprint._imported_names(mod, "pkg.a")
    assert {"os", "pkg", "pkg.b", "json", "pkg.c", "pkg.c.Y"} <= names and "ignored" not in names
    assert [p.name for p in fingerprint.code_closure("pkg.a", root=pkg)] == ["__init__.py", "a.py", "b.py", "c.py"]
    # the memo is keyed by the file's size and mtime: an edited file is parsed again
    mod.write_text("import os\nfrom pkg import c\n")
    assert fingerprint._imported_names(mod, "pkg.a") == {"os", "pkg", "pkg.c"}
    assert [p.name for p in fingerprint.code_closure("pkg.a", root=pkg)] == ["__init__.py", "a.py", "c.py"]
