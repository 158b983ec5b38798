"""Report building from cached runs: sections per stage run, errors, path safety, index, run_all."""

from __future__ import annotations

import dataclasses
import json
import logging
import re

import pandas as pd
import pytest

from tests.conftest import make_toy_dataset
from tests.engine.toy_stages import REGISTRY
from workbench.errors import UserError
from workbench.report import batch, build
from workbench.report import html as page
from workbench.report.model import ReportContext, Section, Table, Text
from workbench.report.sections import header
from workbench.study import parse_study, run_study

STUDY = {
    "data": {"source": "table", "path": "toy.csv", "target": "slip_class"},
    "splits": {"protocol": "repeated_kfold", "n_splits": 3, "n_repeats": 2},
    "executor": {"backend": "joblib", "n_jobs": 1},
}


def toy_config(name="toy", stages=None, **extra):
    raw = {"name": name, "seed": 1, **STUDY, "stages": stages or {"first": {}, "second": {"factor": 3.0}}, **extra}
    return parse_study(raw, f"pipelines/{name}.yaml", REGISTRY)


def first_section(result, rc):
    return Section(
        "first",
        "First stage",
        (Table("Sum", pd.DataFrame({"quantity": ["sum"], "value": [result["sum"]]}), decimals=3),),
    )


def second_section(result, rc):
    # a section may consult other stages' results through the context
    ratio = result["value"] / rc.results["first"]["sum"]
    return Section("second", "Second stage", (Text(f"factor {ratio:.1f}", "verdict"),),
                   summary=f"value is {result['value']:.2f}")


def third_section(result, rc):
    return Section("third", "Third stage", (Text("third"),), summary="from third")


SECTIONS = {"first": first_section, "second": second_section, "third": third_section}


@pytest.fixture
def toy_run(tmp_path):
    ds = make_toy_dataset()
    cfg = toy_config(stages={"first": {}, "second": {"factor": 3.0}, "third": {}})
    # only first and second run: third is enabled in the study but not in this run
    outcome = run_study(cfg, registry=REGISTRY, workdir=tmp_path / "wb", dataset=ds, only=["second"])
    return cfg, ds, outcome, tmp_path


def render(cfg, ds, tmp_path, **kw):
    kw.setdefault("sections", SECTIONS)
    return build.build_study_report(cfg, tmp_path / "reports", tmp_path / "wb", **kw)


def test_report_has_a_section_per_stage_run_from_the_cache(toy_run):
    cfg, ds, outcome, tmp_path = toy_run
    report = render(cfg, ds, tmp_path)
    assert report.path == (tmp_path / "reports" / "toy" / "index.html").resolve()
    assert [s.id for s in report.sections] == ["summary", "overview", "first", "second"]  # third not run
    text = report.path.read_text()
    assert 'id="sec-third"' not in text and "Third stage" not in text
    # numbers come from the cached results (3 decimals as the section asked)
    assert f">{outcome.results['first']['sum']:.3f}<" in text
    assert "factor 3.0" in text
    assert (tmp_path / "reports" / "plotly.min.js").exists()
    assert not (tmp_path / "reports" / "toy" / "plotly.min.js").exists()
    assert str(tmp_path / "wb" / "runs" / "toy" / "latest.json") in text  # footer names the manifest


def test_report_never_runs_a_stage(toy_run, monkeypatch):
    cfg, ds, _, tmp_path = toy_run
    import workbench.engine.runner as runner

    def boom(*a, **k):
        raise AssertionError("rendering started a run")

    monkeypatch.setattr(runner, "run_stages", boom)
    monkeypatch.setattr(runner, "make_executor", boom)
    before = sorted(p.relative_to(tmp_path) for p in (tmp_path / "wb").rglob("*"))
    render(cfg, ds, tmp_path)
    assert sorted(p.relative_to(tmp_path) for p in (tmp_path / "wb").rglob("*")) == before  # no new run or cache entry


def test_missing_section_module_shows_an_error_block_or_raises_when_strict(toy_run):
    cfg, ds, _, tmp_path = toy_run
    # no override for "second" and no section registered for it (workbench.report.sections.SECTIONS)
    report = render(cfg, ds, tmp_path, sections={"first": first_section})
    second = report.sections[-1]
    assert second.id == "second" and second.blocks[0].kind == "warning"
    assert "no report section is registered" in second.blocks[0].text
    assert "could not be shown" in report.path.read_text()
    with pytest.raises(LookupError, match="second"):
        render(cfg, ds, tmp_path, sections={"first": first_section}, strict=True)


def test_failing_section_shows_an_error_block_and_the_rest_renders(toy_run):
    cfg, ds, _, tmp_path = toy_run

    def broken(result, rc):
        raise ValueError("bad <b>input</b>")

    report = render(cfg, ds, tmp_path, sections={**SECTIONS, "first": broken})
    ids = [s.id for s in report.sections]
    assert ids == ["summary", "overview", "first", "second"]  # the answer first, then the overview
    assert "ValueError: bad <b>input</b>" in report.sections[2].blocks[0].text
    assert "bad &lt;b&gt;input&lt;/b&gt;" in report.path.read_text()
    with pytest.raises(ValueError, match="bad"):
        render(cfg, ds, tmp_path, sections={**SECTIONS, "first": broken}, strict=True)

    def not_a_section(result, rc):
        return {"oops": 1}

    report = render(cfg, ds, tmp_path, sections={**SECTIONS, "first": not_a_section})
    assert "expected a Section" in report.sections[2].blocks[0].text


def test_no_cached_run_is_a_clear_user_error(tmp_path):
    cfg = toy_config(name="never_run")
    with pytest.raises(UserError, match=r"no cached run of study 'never_run'.*workbench run pipelines/never_run.yaml"):
        build.render_study_report(cfg, tmp_path / "reports", tmp_path / "wb")


def test_cleared_cache_is_a_clear_user_error(toy_run):
    cfg, ds, outcome, tmp_path = toy_run
    import shutil

    shutil.rmtree(tmp_path / "wb" / "cache")
    with pytest.raises(UserError, match="cached result of stage 'first'.*cache cleared"):
        render(cfg, ds, tmp_path)


def test_changed_split_settings_are_noted_not_remade(toy_run):
    cfg, ds, _, tmp_path = toy_run
    moved = cfg.model_copy(update={"seed": 99})
    text = render(moved, ds, tmp_path).path.read_text()
    # the page shows the run's folds (stored with it) and says the study file has moved on
    assert "differs from the one this run used" in text


def test_changed_study_file_is_noted(toy_run):
    cfg, ds, _, tmp_path = toy_run
    edited = cfg.model_copy(update={"description": "edited after the run"})
    text = render(edited, ds, tmp_path).path.read_text()
    assert "differs from the one this run used" in text


def test_report_renders_from_the_stored_run_without_reading_the_data(toy_run, monkeypatch):
    cfg, ds, _, tmp_path = toy_run
    import workbench.data.splits as splits
    import workbench.study as study

    def boom(*a, **k):
        raise AssertionError("the report read the data source or remade the folds")

    monkeypatch.setattr(study, "load_dataset", boom)
    monkeypatch.setattr(study, "study_splits", boom)
    monkeypatch.setattr(splits, "make_splits", boom)
    report = build.build_study_report(cfg, tmp_path / "reports", tmp_path / "wb", sections=SECTIONS)
    assert f"<td>{ds.n_rows}</td>" in report.path.read_text() or str(ds.n_rows) in report.path.read_text()


def test_run_without_stored_data_is_a_user_error(toy_run):
    cfg, _, _, tmp_path = toy_run
    latest = tmp_path / "wb" / "runs" / "toy" / "latest.json"
    manifest = json.loads(latest.read_text())
    del manifest["data"]["key"]  # a run by an older workbench
    latest.write_text(json.dumps(manifest))
    with pytest.raises(UserError, match="cached data or folds of study 'toy' are missing.*workbench run"):
        build.render_study_report(cfg, tmp_path / "reports", tmp_path / "wb", sections=SECTIONS)


@pytest.mark.parametrize("name", ["../../etc", "..", ".", "a/b", "a\\b", "", "x\x00y"])
def test_path_traversal_is_refused(toy_run, name):
    cfg, ds, _, tmp_path = toy_run
    bad = cfg.model_copy(update={"name": name})  # bypasses config validation on purpose
    with pytest.raises(UserError, match="does not name a folder inside the reports folder"):
        render(bad, ds, tmp_path)
    assert not (tmp_path / "etc").exists()


def test_symlinked_study_folder_leading_outside_is_refused(tmp_path):
    (tmp_path / "reports").mkdir()
    (tmp_path / "elsewhere").mkdir()
    (tmp_path / "reports" / "toy").symlink_to(tmp_path / "elsewhere")
    with pytest.raises(UserError):
        build.study_folder(tmp_path / "reports", "toy")
    assert build.study_folder(tmp_path / "reports", "ok.name-1") == (tmp_path / "reports" / "ok.name-1").resolve()


def test_index_lists_every_study_with_its_verdict(tmp_path):
    ds = make_toy_dataset()
    wb, out = tmp_path / "wb", tmp_path / "reports"
    entries = []
    for name, sections in (("alpha", SECTIONS), ("beta", {"first": first_section, "second": first_section})):
        cfg = toy_config(name=name)
        run_study(cfg, registry=REGISTRY, workdir=wb, dataset=ds)
        entries.append(build.build_study_report(cfg, out, wb, sections=sections).entry)
    assert entries[0].verdict == f"value is {3 * ds.frame['f1'].sum():.2f}"  # the summary a section set
    assert entries[1].verdict.startswith("2 stages run in ")  # fallback: no section sets a summary
    index = build.render_index(entries, out)
    text = index.read_text()
    assert index == out / "index.html"
    assert 'href="alpha/index.html"' in text and 'href="beta/index.html"' in text
    assert entries[0].verdict in text and entries[1].verdict in text
    # each study page refreshed the index from the summaries too
    assert [e.study for e in build.index_entries(out)] == ["alpha", "beta"]


def test_decision_stage_summary_wins():
    sections = {
        "zeta": Section("zeta", "Z", (), summary="downstream"),
        "decision": Section("decision", "D", (), summary="choose SVM"),
    }
    assert build.verdict(sections, {"stages": []}) == "choose SVM"
    del sections["decision"]
    assert build.verdict(sections, {"stages": []}) == "downstream"
    assert build.verdict({}, {"stages": [{}, {}, {}], "total_seconds": 75}) == "3 stages run in 1 min 15 s"


def test_large_report_gets_a_visible_note(toy_run, monkeypatch, caplog):
    cfg, ds, _, tmp_path = toy_run
    monkeypatch.setattr(page, "MAX_REPORT_BYTES", 1000)
    with caplog.at_level(logging.WARNING, logger="workbench.report.build"):
        text = render(cfg, ds, tmp_path).path.read_text()
    assert "MB budget, and may load slowly" in text
    assert any("load slowly" in r.getMessage() for r in caplog.records)


def test_run_all_runs_renders_and_indexes(tmp_path, monkeypatch, capsys):
    ds = make_toy_dataset()
    import workbench.study as study

    monkeypatch.setattr(study, "load_dataset", lambda config, store=None: ds)
    paths = []
    for name in ("one", "two"):
        p = tmp_path / f"{name}.yaml"
        p.write_text(json.dumps({"name": name, **STUDY, "stages": {"first": {}, "second": {}}}))
        paths.append(p)
    index = batch.run_all(paths, tmp_path / "reports", tmp_path / "wb", registry=REGISTRY, sections=SECTIONS)
    assert index == tmp_path / "reports" / "index.html"
    assert (tmp_path / "reports" / "one" / "index.html").exists() and (tmp_path / "reports" / "two" / "index.html").exists()
    out = capsys.readouterr().out
    assert "one: 2 stages (0 cached)" in out and "index written" in out
    text = index.read_text()
    assert 'href="one/index.html"' in text and 'href="two/index.html"' in text and "value is" in text
    # second time round everything is cached; quiet prints nothing
    batch.run_all(paths, tmp_path / "reports", tmp_path / "wb", registry=REGISTRY, sections=SECTIONS, quiet=True)
    assert capsys.readouterr().out == ""
    latest = json.loads((tmp_path / "wb" / "runs" / "one" / "latest.json").read_text())
    assert all(s["cache_hit"] for s in latest["stages"])
    paths[1].write_text(json.dumps({"name": "one", **STUDY, "stages": {"first": {}}}))
    with pytest.raises(UserError, match="study name 'one' is used by both"):
        batch.run_all(paths, tmp_path / "reports", tmp_path / "wb", registry=REGISTRY, quiet=True)


def test_run_all_renders_from_the_finished_run_without_reading_the_store_again(tmp_path, monkeypatch):
    ds = make_toy_dataset()
    import workbench.study as study

    monkeypatch.setattr(study, "load_dataset", lambda config, store=None: ds)
    p = tmp_path / "one.yaml"
    p.write_text(json.dumps({"name": "one", **STUDY, "stages": {"first": {}, "second": {}}}))
    batch.run_all([p], tmp_path / "reports", tmp_path / "wb", registry=REGISTRY, sections=SECTIONS, quiet=True)
    # warm: every stage a cache hit; the report and the callback get the run itself (no reopen)
    with monkeypatch.context() as m:
        m.setattr(study.Study, "reopen", lambda self: pytest.fail("run_all reopened the study"))
        seen = []
        batch.run_all([p], tmp_path / "reports", tmp_path / "wb", registry=REGISTRY, sections=SECTIONS, quiet=True,
                      after_report=lambda config, run: seen.append((config.name, run)))
    ((name, run),) = seen
    assert name == "one" and set(run.results) == {"first", "second"}
    assert run.dataset.windows is None and run.dataset.fingerprint == ds.fingerprint
    assert all(s["cache_hit"] for s in run.manifest["stages"])
    assert run.manifest_path == tmp_path / "wb" / "runs" / "one" / "latest.json"
    # the same page as a re-render of that run read back from the store (only the generation time differs)
    config = study.load_study(p, REGISTRY)
    reopened = study.Study(config, REGISTRY, tmp_path / "wb").reopen()
    assert reopened.results == run.results and reopened.splits.fingerprint == run.splits.fingerprint
    build.build_study_report(config, tmp_path / "again", tmp_path / "wb", sections=SECTIONS)
    warm = (tmp_path / "reports" / "one" / "index.html").read_text()
    again = (tmp_path / "again" / "one" / "index.html").read_text()
    strip = lambda t: re.sub(r"report generated \S+", "", t)  # noqa: E731
    assert strip(warm) == strip(again)


# --------------------------------------------------------------------------- the overview section


def _header(toy_run, dataset=None):
    cfg, ds, outcome, _ = toy_run
    ds = dataset or ds
    rc = ReportContext(cfg, ds, outcome.context.splits, outcome.manifest, outcome.results)
    return header.info(outcome.manifest, rc), outcome.manifest


def test_header_facts_equal_the_manifest(toy_run):
    section, manifest = _header(toy_run)
    assert section.id == "overview"
    facts = dict(section.blocks[0].frame.itertuples(index=False, name=None))
    assert facts["Study"] == "toy" and facts["Rows"] == "120" and facts["Seed"] == "1"
    assert facts["Data hash"] == manifest["data"]["fingerprint"][:12]
    assert facts["Splits"].startswith("repeated_kfold: 6 folds; 2 x 3")
    assert facts["Classes"] == "low (40), moderate (40), high (40)"
    assert facts["Features"] == "3: f1, f2, noise"
    assert f"numpy {manifest['libraries']['numpy']}" in facts["Libraries"]
    stages = section.blocks[1].frame
    assert list(stages["stage"]) == ["first", "second"]
    assert list(stages["result"]) == ["computed", "computed"]
    assert list(stages["seconds"]) == [s["seconds"] for s in manifest["stages"]]
    assert not any(isinstance(b, Text) and "SIMULATED" in b.text for b in section.blocks)


def test_header_warns_about_simulated_data_and_shows_notes(toy_run):
    cfg, ds, _, _ = toy_run
    sim = dataclasses.replace(ds, simulated=True, source="simulated single-wheel testbed",
                              notes=("dropped 3 rows with slip outside [0, 100] %",))
    section, _ = _header(toy_run, sim)
    texts = [b for b in section.blocks if isinstance(b, Text)]
    assert texts[0].kind == "warning" and texts[0].text.startswith("SIMULATED DATA")
    assert "simulated single-wheel testbed" in texts[0].text
    assert any(t.text == "Data: dropped 3 rows with slip outside [0, 100] %" for t in texts)


def test_simulated_banner_on_the_page(toy_run, monkeypatch):
    cfg, ds, _, tmp_path = toy_run
    run_study(cfg, registry=REGISTRY, workdir=tmp_path / "wb", dataset=dataclasses.replace(ds, simulated=True, fingerprint="simulated-" + ds.fingerprint))
    latest = tmp_path / "wb" / "runs" / "toy" / "latest.json"
    manifest = json.loads(latest.read_text())
    manifest["data"]["simulated"] = False
    latest.write_text(json.dumps(manifest))
    # the manifest says not simulated; the dataset says simulated: either one is enough to warn
    text = render(cfg, ds, tmp_path).path.read_text()
    assert 'class="wb-banner simulated"' in text


@pytest.mark.parametrize(("seconds", "text"), [(0.5, "0.50 s"), (12.34, "12.3 s"), (125, "2 min 05 s"),
                                               (3725, "1 h 02 min"), (None, "unknown")])
def test_format_seconds(seconds, text):
    assert header.format_seconds(seconds) == text


def test_warm_run_all_keeps_an_up_to_date_page_and_renders_a_changed_one(tmp_path, monkeypatch, capsys):
    ds = make_toy_dataset()
    import workbench.study as study

    monkeypatch.setattr(study, "load_dataset", lambda config, store=None: ds)
    p = tmp_path / "one.yaml"
    raw = {"name": "one", **STUDY, "stages": {"first": {}, "second": {}}}
    p.write_text(json.dumps(raw))
    reports = tmp_path / "reports"
    page_path, summary = reports / "one" / "index.html", reports / "one" / build.SUMMARY_FILE

    def run_twice_seen() -> str:
        batch.run_all([p], reports, tmp_path / "wb", registry=REGISTRY)
        return capsys.readouterr().out

    assert "up to date" not in run_twice_seen()  # cold: rendered and stamped
    before = (page_path.read_bytes(), page_path.stat().st_mtime_ns, summary.read_bytes())
    out = run_twice_seen()  # warm, nothing changed: the page is kept as it is
    assert "one: 2 stages (2 cached) in" in out and "(report up to date)" in out
    assert (page_path.read_bytes(), page_path.stat().st_mtime_ns, summary.read_bytes()) == before
    assert 'href="one/index.html"' in (reports / "index.html").read_text()  # still indexed
    summary.write_text("{}")  # a companion edited by hand: rendered again
    assert "up to date" not in run_twice_seen()
    assert json.loads(summary.read_text())["study"] == "one"
    page_path.unlink()  # the page removed: rendered again
    assert "up to date" not in run_twice_seen() and page_path.exists()
    p.write_text(json.dumps({**raw, "report": {"title": "Another title"}}))  # same results, new settings
    out = run_twice_seen()
    assert "(2 cached)" in out and "up to date" not in out and "Another title" in page_path.read_text()
    assert "(report up to date)" in run_twice_seen()
    # overridden sections (a test hook) always render
    batch.run_all([p], reports, tmp_path / "wb", registry=REGISTRY, sections=SECTIONS)
    assert "up to date" not in capsys.readouterr().out
    # ... and the page they rendered is not taken for the study's own next time
    assert "up to date" not in run_twice_seen() and "Second stage" not in page_path.read_text()


def test_page_stamp_changes_with_what_the_page_shows(tmp_path):
    from workbench.report.page_stamp import page_stamp

    cfg = toy_config()
    manifest = {"stages": [{"name": "first", "key": "k1"}, {"name": "second", "key": "k2"}],
                "data": {"key": "d"}, "splits": {"key": "s"}}
    base = page_stamp(cfg, manifest, tmp_path / "r", tmp_path / "wb")
    assert base == page_stamp(cfg, json.loads(json.dumps(manifest)), tmp_path / "r", tmp_path / "wb")
    moved = {**manifest, "stages": [{"name": "first", "key": "k1"}, {"name": "second", "key": "other"}]}
    assert page_stamp(cfg, moved, tmp_path / "r", tmp_path / "wb") != base
    assert page_stamp(cfg, {**manifest, "splits": {"key": "s2"}}, tmp_path / "r", tmp_path / "wb") != base
    assert page_stamp(toy_config(stages={"first": {}, "second": {"factor": 2.0}}), manifest, tmp_path / "r",
                      tmp_path / "wb") != base
    assert page_stamp(cfg, manifest, tmp_path / "elsewhere", tmp_path / "wb") != base
    assert page_stamp(cfg, {"stages": []}, tmp_path / "r", tmp_path / "wb") is None
