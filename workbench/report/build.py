"""Build reports from cached runs: ``reports/<study>/index.html`` and the study index.

A report is rendered from the results of the study's latest run (its manifest in
``.workbench/runs/<study>/latest.json`` names each stage's cache key); nothing is fitted here.
The dataset and the shared folds are the ones the run stored (keys in the manifest, read back by
:meth:`workbench.study.Study.reopen`): the data source is not read and no fold is remade, so a
report never pairs results with data or folds they were not computed on.

Each stage's section comes from ``workbench/report/sections/<stage>.py``; stages the run did
not include have no section. A section that is missing or fails shows a visible error block in
its place (the rest of the report still renders) unless ``strict=True``.
"""

from __future__ import annotations

import json
import logging
import os
import sys
import time
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

from workbench.engine import stamps
from workbench.errors import DataError, UserError
from workbench.report import html as page
from workbench.report.adapt import adapt_sections
from workbench.report.background import BackgroundRenderer
from workbench.report.fitted_model import fitted_model_section
from workbench.report.model import ReportContext, Section, Text
from workbench.report.page_stamp import page_stamp
from workbench.report.sections import find_section
from workbench.report.sections import header as header_section
from workbench.report.summary import (
    INDEX_COLUMNS,
    build_summary,
    index_columns,
    index_verdict,
    summary_section,
)
from workbench.study import ReopenedStudy, Study, load_study, run_study

log = logging.getLogger(__name__)

SUMMARY_FILE = "summary.json"
"""Written beside each study page: what the index shows for it (so the index can be rebuilt)."""

DECISION_STAGES = ("decision", "recommendation")
"""Stages whose section summary is the study's verdict when they set one."""

SectionFn = Callable[[Any, ReportContext], Section]


@dataclass(frozen=True)
class IndexEntry:
    """One study in ``reports/index.html``."""

    study: str
    path: Path
    verdict: str
    simulated: bool = False
    finished: str = ""
    columns: tuple[str, ...] = ()
    """The answer's comparison columns (:data:`INDEX_COLUMNS`), formatted."""


@dataclass(frozen=True)
class StudyReport:
    """What rendering one study produced."""

    path: Path
    sections: tuple[Section, ...]
    entry: IndexEntry
    size_bytes: int


# --------------------------------------------------------------------------- paths


def study_folder(out_root: str | Path, study: str) -> Path:
    """``out_root/<study>``, refused unless it is a direct child of ``out_root``.

    Config validation already restricts study names; this is the second line of defence (a
    manifest or a programmatic config could carry anything), and it also refuses a study folder
    that is a symbolic link leading out of ``out_root``.
    """
    root = Path(out_root).resolve()
    name = str(study)
    bad = (
        name in ("", ".", "..")
        or "/" in name
        or "\\" in name
        or "\x00" in name
        or (os.altsep is not None and os.altsep in name)
    )
    folder = (root / name).resolve() if not bad else root
    if bad or folder.parent != root:
        raise UserError(
            f"study name {name!r} does not name a folder inside the reports folder {root}; "
            "use letters, digits, '_', '-' or '.'"
        )
    return folder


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
    from workbench.engine.runner import default_workdir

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


# --------------------------------------------------------------------------- index


def index_entries(out_root: str | Path) -> list[IndexEntry]:
    """The entries of every study folder under ``out_root`` that has a readable ``summary.json``."""
    entries = []
    for summary in sorted(Path(out_root).glob(f"*/{SUMMARY_FILE}")):
        entry = read_index_entry(summary)
        if entry is None:
            log.warning("ignoring unreadable %s", summary)
        else:
            entries.append(entry)
    return entries


def read_index_entry(summary: Path) -> IndexEntry | None:
    """The index entry a study folder's ``summary.json`` holds, or None when it cannot be read."""
    try:
        data = json.loads(summary.read_text())
        return IndexEntry(str(data["study"]), summary.parent / "index.html", str(data.get("verdict", "")),
                          bool(data.get("simulated")), str(data.get("finished", "")), index_columns(data))
    except (OSError, ValueError, KeyError, TypeError):
        return None


def render_index(entries: Iterable[IndexEntry], out_root: str | Path) -> Path:
    """Write ``out_root/index.html`` linking every study report with its one-line verdict."""
    root = Path(out_root)
    root.mkdir(parents=True, exist_ok=True)
    rows = []
    for e in sorted(entries, key=lambda e: e.study):
        href = Path(os.path.relpath(Path(e.path).resolve(), root.resolve())).as_posix()
        rows.append(page.IndexRow(e.study, href, e.verdict, e.simulated, e.finished, e.columns))
    text = page.render_index_page(rows, footer=[f"Generated {time.strftime('%Y-%m-%dT%H:%M:%S%z')}"],
                                  columns=INDEX_COLUMNS)
    path = root / "index.html"
    page.write_atomic(path, text)
    return path


# --------------------------------------------------------------------------- run everything


def run_all(
    study_paths: Sequence[str | Path],
    out_root: str | Path = Path("reports"),
    workdir: str | Path | None = None,
    progress: Any = None,
    quiet: bool = False,
    *,
    registry: Mapping[str, Any] | None = None,
    sections: Mapping[str, SectionFn] | None = None,
    after_report: Callable[[Any, ReopenedStudy], None] | None = None,
    background: bool | None = None,
) -> Path:
    """Run every study (cached stages reused), render its report, then the index; return the index path.

    Each study's report is rendered from the run just finished (its results are not read back
    from the store again); ``after_report(config, run)`` is then called with that run (the CLI
    writes the study's model file from it). Each page is rendered in a forked child while the next
    study runs (:mod:`workbench.report.background`; ``background=False``, or the environment
    variable ``WORKBENCH_RENDER_IN_CHILD=0``, renders in this process).

    A study whose *data* cannot be used (e.g. the real-data folder is absent on this machine)
    does not stop the others: its error is printed, the remaining studies run, the index lists
    the ones that succeeded, and a :class:`UserError` naming the failed studies is raised at the
    end. A malformed study file stops everything at once (it is a mistake in the repository).
    """

    out_root = Path(out_root)
    entries: list[IndexEntry] = []
    seen: dict[str, str] = {}
    failed: list[tuple[str, str]] = []
    renderer = BackgroundRenderer(background)
    for study_path in study_paths:
        config = load_study(study_path, registry)
        if config.name in seen:
            raise UserError(
                f"study name '{config.name}' is used by both {seen[config.name]} and {study_path}; "
                "each study needs its own name (it names the report folder)"
            )
        seen[config.name] = str(study_path)
        study_folder(out_root, config.name)
        try:
            outcome = run_study(config, registry=registry, workdir=workdir, progress=progress)
        except DataError as exc:
            failed.append((config.name, str(exc)))
            print(f"error: {exc} (study '{config.name}' skipped)", file=sys.stderr)
            continue
        run = ReopenedStudy.from_outcome(config, outcome, workdir)
        hits = sum(r.cache_hit for r in outcome.records)
        line = f"{config.name}: {len(outcome.records)} stages ({hits} cached) in {outcome.manifest['total_seconds']:.1f} s"

        def rendered(value: tuple[IndexEntry, Path], line=line) -> None:
            entries.append(value[0])
            if not quiet:
                print(f"{line} -> {value[1]}")

        kept = _kept_page(config, run, out_root, sections)
        if kept is not None:  # same results, settings and code: the page on disk is the one it would render
            rendered(kept, line=line + " (report up to date)")
        else:
            def render(config=config, run=run) -> tuple[IndexEntry, Path]:
                report = build_study_report(config, out_root, workdir, sections=sections, update_index=False,
                                            run=run)
                stamps.record(report.path, page_stamp(config, run.manifest, out_root, run.workdir),
                              also=[report.path.parent / SUMMARY_FILE])
                return report.entry, report.path

            # the page is rendered in a child while the next study is read back (two cores)
            renderer.submit(render, rendered)
        if after_report is not None:
            after_report(config, run)
    renderer.wait()
    index = render_index(entries, out_root)
    if not quiet:
        print(f"index written: {index}")
    if failed:
        names = ", ".join(name for name, _ in failed)
        raise StudiesFailed(
            f"{len(failed)} of {len(seen)} studies could not run ({names}); their errors are printed above. "
            f"The other reports and {index} were written",
            failed=tuple(name for name, _ in failed),
        )
    return index


def _kept_page(config: Any, run: ReopenedStudy, out_root: Path,
               sections: Mapping[str, SectionFn] | None) -> tuple[IndexEntry, Path] | None:
    """The study's index entry and page when the page on disk is up to date (:mod:`~workbench.report.page_stamp`)."""
    if sections is not None:  # overridden sections (tests): always render
        return None
    folder = out_root / config.name
    path, summary = folder / "index.html", folder / SUMMARY_FILE
    if not stamps.is_current(path, page_stamp(config, run.manifest, out_root, run.workdir), also=[summary]):
        return None
    entry = read_index_entry(summary)
    if entry is None:
        return None
    page.write_plotly_js(out_root)  # the shared library, should it have been removed
    return entry, path


class StudiesFailed(UserError):
    """Some studies of a ``run_all`` could not run; the others were rendered."""

    def __init__(self, message: str, *, failed: tuple[str, ...]):
        super().__init__(message)
        self.failed = failed
