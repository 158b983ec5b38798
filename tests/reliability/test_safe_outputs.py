"""Safe outputs end to end: user strings escaped in the HTML, report paths confined to the reports folder.

Unit-level escaping is tested in tests/report/test_html.py; model artefacts are verified before
loading in tests/deploy/test_artefact.py (tampered byte, foreign pickle, untrusted types) -- not
repeated here.
"""

from __future__ import annotations

import pytest

from tests.reliability._cli import wb
from workbench.errors import UserError
from workbench.report.build import study_folder

HOSTILE = "<script>alert(1)</script>"


def test_hostile_column_name_is_escaped_in_the_report(tmp_path):
    rows = "".join(f"{i * 0.1:.2f},{(i * 7) % 5 / 3:.3f},{'ab'[i % 2]}\n" for i in range(24))
    (tmp_path / "d.csv").write_text(f'"{HOSTILE}",f2,y\n' + rows)
    (tmp_path / "s.yaml").write_text(
        "name: hostile\ndescription: '<img src=x onerror=alert(2)>'\n"
        "data: {source: table, path: d.csv, target: y}\n"
        "splits: {protocol: repeated_kfold, n_splits: 3, n_repeats: 1}\nexecutor: {n_jobs: 1}\n"
        "stages: {eda: {}, baselines: {models: [zero_r, one_r]}}\n"
        "report: {title: '</title><script>alert(3)</script>'}\n")
    out = wb("-q", "run", "s.yaml", "--report", "--out", "reports", cwd=tmp_path)
    assert out.returncode == 0, out.stderr[-3000:]
    page = (tmp_path / "reports" / "hostile" / "index.html").read_text(encoding="utf-8")
    for raw in (HOSTILE, "<script>alert(3)", "<img src=x"):
        assert raw not in page
    assert "&lt;script&gt;alert(1)&lt;/script&gt;" in page  # shown, as text
    assert "&lt;/title&gt;&lt;script&gt;alert(3)" in page
    index = (tmp_path / "reports" / "index.html").read_text(encoding="utf-8")
    assert "<script>alert(3)" not in index


@pytest.mark.parametrize("name", ["../../etc", "..", "a/b", "/etc", "x\x00y", "a\\b", ""])
def test_study_folder_refuses_names_that_leave_the_reports_folder(tmp_path, name):
    with pytest.raises(UserError, match="does not name a folder inside the reports folder"):
        study_folder(tmp_path / "reports", name)


def test_report_with_a_crafted_study_name_writes_nothing_outside(tmp_path):
    (tmp_path / "s.yaml").write_text("name: ../../escaped\ndata: {source: simulated_single_wheel, runs: 2}\n")
    out = wb("-q", "report", "s.yaml", "--out", "sub/reports", cwd=tmp_path)
    assert out.returncode == 2 and out.stderr.startswith("error: s.yaml: key 'name'"), out.stderr
    assert "Traceback" not in out.stderr
    assert not (tmp_path / "escaped").exists() and not (tmp_path.parent / "escaped").exists()
    assert not (tmp_path / "sub").exists()


def test_symlinked_study_folder_leading_outside_is_refused(tmp_path):
    (tmp_path / "reports").mkdir()
    (tmp_path / "outside").mkdir()
    (tmp_path / "reports" / "evil").symlink_to(tmp_path / "outside")
    with pytest.raises(UserError):
        study_folder(tmp_path / "reports", "evil")


def test_report_renders_several_studies_in_one_command(tmp_path):
    """``workbench report a.yaml b.yaml``: every page re-rendered from the cache, the index lists both;
    a study without a cached run stops with exit 2 naming it."""
    rows = "".join(f"{i * 0.1:.2f},{(i * 7) % 5 / 3:.3f},{'ab'[i % 2]}\n" for i in range(24))
    (tmp_path / "d.csv").write_text("f1,f2,y\n" + rows)
    for name in ("first", "second"):
        (tmp_path / f"{name}.yaml").write_text(
            f"name: {name}\ndata: {{source: table, path: d.csv, target: y}}\n"
            "splits: {protocol: repeated_kfold, n_splits: 3, n_repeats: 1}\nexecutor: {n_jobs: 1}\n"
            "stages: {baselines: {models: [zero_r, one_r]}}\n")
    assert wb("-q", "run-all", "first.yaml", "second.yaml", "--out", "reports", cwd=tmp_path).returncode == 0
    pages = [tmp_path / "reports" / n / "index.html" for n in ("first", "second")]
    for page in pages:
        page.unlink()
    out = wb("report", "first.yaml", "second.yaml", "--out", "reports", cwd=tmp_path)
    assert out.returncode == 0, out.stderr[-3000:]
    assert all(p.is_file() for p in pages)
    assert out.stdout.count("report written:") == 2
    index = (tmp_path / "reports" / "index.html").read_text(encoding="utf-8")
    assert "first" in index and "second" in index
    (tmp_path / "third.yaml").write_text((tmp_path / "first.yaml").read_text().replace("name: first", "name: third"))
    out = wb("-q", "report", "first.yaml", "third.yaml", "--out", "reports", cwd=tmp_path)
    assert out.returncode == 2 and "no cached run of study 'third'" in out.stderr, out.stderr
