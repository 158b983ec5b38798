"""Build reports from cached runs: ``reports/<study>/index.html`` and the study index.

A report is rendered from the results of the study's latest run (its manifest in
``.workbench/runs/<study>/latest.json`` names each stage's cache key); nothing is fitted here.
The dataset and the shared folds are the ones the run stored (keys in the manifest, read back by
:meth:`workbench.study.Study.reopen`): the data source is not read and no fold is remade, so a
report never pairs results with data or folds they were not computed on.

Each stage's section comes from ``workbench/report/sections/<stage>.py``; stages the run did
not include have no section. A section that is missing or fails shows a visible error block in
its place (the rest of the report still renders) unless ``strict=True``.

This module renders one study page; the index page is :mod:`workbench.report.index_page`, and
running and rendering several studies (``run-all``) :mod:`workbench.report.batch`.
"""

from __future__ import annotations

import json
import logging
import time
from collections.abc import Callable, Mapping
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

from workbench.engine.runner import default_workdir
from workbench.report import html as page
from workbench.report.adapt import adapt_sections
from workbench.report.files import study_folder  # noqa: F401 - re-exported
from workbench.report.fitted_model import fitted_model_section
from workbench.report.index_page import (  # noqa: F401 - re-exported
    SUMMARY_FILE,
    IndexEntry,
    index_entries,
    read_index_entry,
    render_index,
)
from workbench.report.model import ReportContext, Section, Text
from workbench.report.sections import find_section
from workbench.report.sections import header as header_section
from workbench.report.summary import (
    build_summary,
    index_columns,
    index_verdict,
    summary_section,
)
from workbench.study import ReopenedStudy, Study

log = logging.getLogger(__name__)

DECISION_STAGES = ("decision", "recommendation")
"""Stages whose section summary is the study's verdict when they set one."""

SectionFn = Callable[[Any, ReportContext], Section]


@dataclass(frozen=True)
class StudyReport:
    """What rendering one study produced."""

    path: Path
    sections: tuple[Section, ...]
    entry: IndexEntry
    size_bytes: int


def _study_file(config: Any) -> str:
    return config.source_path or f"pipelines/{config.name}.yaml"


# --------------------------------------------------------------------------- loading the cached run


def _load_run(config: Any, workdir: Path) -> Any:
    """The study's latest run read back from the store (no data loaded, no fold remade)."""
    return Study(config, workdir=workdir).reopen()


# --------------------------------------------------------------------------- sections


def _error_section(stage: str, message: str) -> Section:
    return Section(
        id=stage,
        title=stage.replace("_", " ").capitalize(),
        blocks=(Text(f"Report section for stage '{stage}' could not be shown: {message}", kind="warning"),),
    )


def _stage_section(stage: str, result: Any, rc: ReportContext, fn: SectionFn | None, strict: bool) -> Section:
    if fn is None:
        message = f"no report section is registered for stage {stage!r} (workbench.report.sections.SECTIONS)"
        if strict:
            raise LookupError(message)
        log.warning("report section of stage %r: %s", stage, message)
        return _error_section(stage, message)
    try:
        section = fn(result, rc)
        if not isinstance(section, Section):
            raise TypeError(f"info() returned {type(section).__name__}, expected a Section")
        return section
    except Exception as exc:
        if strict:
            raise
        log.exception("report section of stage %r failed", stage)
        return _error_section(stage, f"{type(exc).__name__}: {exc}")


def build_sections(
    manifest: dict[str, Any],
    rc: ReportContext,
    *,
    sections: Mapping[str, SectionFn] | None = None,
    strict: bool = False,
) -> tuple[list[Section], dict[str, Section]]:
    """The overview section then one section per stage of the run, in manifest order.

    Returns the page's sections and, by stage name, the stage sections (for the verdict).
    ``sections`` overrides the section function of a stage (or of ``"header"``) — tests use it.
    """
    sections = dict(sections or {})
    out: list[Section] = []
    by_stage: dict[str, Section] = {}
    header_fn = sections.get("header", header_section.info)
    out.append(_stage_section("overview", manifest, rc, header_fn, strict))
    for rec in manifest["stages"]:
        stage = rec["name"]
        fn = sections.get(stage)
        if fn is None:
            try:
                # the section the stage declared (``@stage(..., section=)``, recorded in the manifest)
                fn = find_section(str(rec.get("section") or stage))
            except Exception as exc:  # the module exists but does not import
                if strict:
                    raise
                log.exception("report section module of stage %r failed to import", stage)
                section = _error_section(stage, f"its module failed to import ({type(exc).__name__}: {exc})")
                out.append(section)
                by_stage[stage] = section
                continue
        section = _stage_section(stage, rc.results.get(stage), rc, fn, strict)
        out.append(section)
        by_stage[stage] = section
        if stage == "decision" and (panel := fitted_model_section(rc.results.get(stage), rc)) is not None:
            out.append(panel)
    return adapt_sections(out, rc), by_stage


def verdict(by_stage: Mapping[str, Section], manifest: dict[str, Any]) -> str:
    """The study's one-line verdict for the index.

    The summary of a decision stage's section if it sets one; else the summary of the last
    (most downstream) section that sets one; else the number of stages and the run time.
    """
    for stage in DECISION_STAGES:
        if stage in by_stage and by_stage[stage].summary:
            return by_stage[stage].summary
    for section in reversed(list(by_stage.values())):
        if section.summary:
            return section.summary
    n = len(manifest.get("stages") or [])
    return f"{n} stage{'s' if n != 1 else ''} run in {header_section.format_seconds(manifest.get('total_seconds'))}"


# --------------------------------------------------------------------------- study page


def build_study_report(
    config: Any,
    out_root: str | Path = Path("reports"),
    workdir: str | Path | None = None,
    *,
    sections: Mapping[str, SectionFn] | None = None,
    strict: bool = False,
    update_index: bool = True,
    run: ReopenedStudy | None = None,
) -> StudyReport:
    """Render ``out_root/<study>/index.html`` from the cached run; see :func:`render_study_report`.

    The page is rendered from the reopened study (:meth:`workbench.study.Study.reopen`): the
    manifest, the stage results, and the dataset and folds the run stored — the data source is
    not read and no fold is remade. ``run`` hands in a run already read back (``run-all`` passes
    the one it just finished, :meth:`workbench.study.ReopenedStudy.from_outcome`).
    """
    out_root = Path(out_root)
    folder = study_folder(out_root, config.name)  # before any work: refuse a bad name early
    workdir = Path(workdir) if workdir is not None else default_workdir()
    run = run if run is not None else _load_run(config, workdir)
    manifest = run.manifest
    rc = ReportContext(config=config, dataset=run.dataset, splits=run.splits, manifest=manifest, results=run.results)
    page_sections, by_stage = build_sections(manifest, rc, sections=sections, strict=strict)
    answer = build_summary(rc, links=answer_links(config, folder, workdir))
    page_sections.insert(0, summary_section(answer))  # the answer first (the "summary" section opens by default)

    simulated = header_section.is_simulated(manifest, rc)
    title = config.report.title or config.name
    manifest_path = run.manifest_path
    footer = [
        f"Manifest: {manifest_path}",
        f"Run finished {manifest.get('finished', '?')}; report generated {time.strftime('%Y-%m-%dT%H:%M:%S%z')} "
        "from cached results (no model was fitted to render this page).",
    ]
    notes: list[str] = []
    if config.model_dump(mode="json", exclude={"source_path"}) != manifest.get("config"):
        notes.append(
            "The study file differs from the one this run used: the report shows the last run. "
            f"Run `workbench run {_study_file(config)}` to bring it up to date."
        )
    text = page.render_page(page_sections, title=title, study=config.name, simulated=simulated,
                            footer=footer, notes=notes)
    size = len(text.encode("utf-8"))
    if size > page.MAX_REPORT_BYTES:
        log.warning("report of study %r is %.1f MB (> %.0f MB): it will load slowly", config.name,
                    size / 1e6, page.MAX_REPORT_BYTES / 1e6)
        notes.append(
            f"This page is {size / 1e6:.1f} MB, above the {page.MAX_REPORT_BYTES / 1e6:.0f} MB budget, and may "
            "load slowly; lower `report.max_points` in the study file."
        )
        text = page.render_page(page_sections, title=title, study=config.name, simulated=simulated,
                                footer=footer, notes=notes)
        size = len(text.encode("utf-8"))

    page.write_plotly_js(out_root)
    path = folder / "index.html"
    page.write_atomic(path, text)
    line = index_verdict(answer) if answer.get("headline") else verdict(by_stage, manifest)
    entry = IndexEntry(config.name, path, line, simulated, str(manifest.get("finished", "")), index_columns(answer))
    summary = {**answer, **asdict(entry), "path": "index.html", "title": title, "bytes": size}
    summary.pop("columns", None)
    page.write_atomic(folder / SUMMARY_FILE, json.dumps(summary, indent=1))
    if update_index:
        render_index(index_entries(out_root), out_root)
    return StudyReport(path, tuple(page_sections), entry, size)


def answer_links(config: Any, folder: Path, workdir: Path) -> dict[str, str]:
    """Model file, study file and manifest of a study, for its answer summary."""
    links = {"study_file": _study_file(config), "manifest": str(workdir / "runs" / config.name / "latest.json")}
    if "decision" in config.stages:
        links = {"model_file": str(folder / "model.wbm"), **links}
    return links


def render_study_report(
    config: Any,
    out_root: str | Path = Path("reports"),
    workdir: str | Path | None = None,
    *,
    sections: Mapping[str, SectionFn] | None = None,
    strict: bool = False,
    update_index: bool = True,
) -> Path:
    """Render ``out_root/<study>/index.html`` from the study's cached results (never fits a model).

    Parameters
    ----------
    config
        The study (:class:`~workbench.config.StudyConfig`).
    out_root
        The reports folder; ``plotly.min.js`` is written there once and shared by all studies.
    workdir
        The workbench folder holding ``runs/`` and ``cache/`` (default ``$WORKBENCH_HOME`` or
        ``.workbench``).
    sections
        Stage name (or ``"header"``) -> section function, overriding
        ``workbench.report.sections.<stage>.info`` (tests).
    strict
        Raise when a section is missing or fails, instead of showing an error block.
    update_index
        Also rewrite ``out_root/index.html`` from every study folder's ``summary.json``.

    Returns
    -------
    Path
        The written page.

    Raises
    ------
    UserError
        No cached run, a cached result or the run's stored data or folds missing, or a study name that does not make a folder inside ``out_root``.
    """
    return build_study_report(config, out_root, workdir, sections=sections, strict=strict,
                              update_index=update_index).path


