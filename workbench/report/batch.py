"""Run and render several studies: ``workbench run-all`` (each page rendered while the next study runs)."""

from __future__ import annotations

import sys
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

from workbench.engine import stamps
from workbench.errors import DataError, UserError
from workbench.report import html as page
from workbench.report.background import BackgroundRenderer
from workbench.report.build import SectionFn, build_study_report
from workbench.report.files import study_folder
from workbench.report.index_page import SUMMARY_FILE, IndexEntry, read_index_entry, render_index
from workbench.report.page_stamp import page_stamp
from workbench.study import ReopenedStudy, load_study, run_study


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

        # overridden sections (tests) are not in the stamp: such a page is always rendered and never stamped
        stamp = None if sections is not None else page_stamp(config, run.manifest, out_root, run.workdir)
        kept = _kept_page(config, out_root, stamp)
        if kept is not None:  # same results, settings and code: the page on disk is the one it would render
            rendered(kept, line=line + " (report up to date)")
        else:
            def render(config=config, run=run, stamp=stamp) -> tuple[IndexEntry, Path]:
                report = build_study_report(config, out_root, workdir, sections=sections, update_index=False,
                                            run=run)
                stamps.record(report.path, stamp, also=[report.path.parent / SUMMARY_FILE])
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


def _kept_page(config: Any, out_root: Path, stamp: str | None) -> tuple[IndexEntry, Path] | None:
    """The study's index entry and page when the page on disk was rendered from ``stamp``
    (:mod:`~workbench.report.page_stamp`); None: render it."""
    folder = out_root / config.name
    path, summary = folder / "index.html", folder / SUMMARY_FILE
    if not stamps.is_current(path, stamp, also=[summary]):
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
