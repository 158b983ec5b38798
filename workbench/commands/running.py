"""``workbench run | report | run-all``: run a study through its cached stages, render its report.

The commands import the study, engine and report layers inside their functions (start-up time:
``workbench --help`` must not import scikit-learn or Optuna).
"""

from __future__ import annotations

import argparse
from dataclasses import replace
from pathlib import Path

from workbench.commands.console import progress_for, say
from workbench.commands.model_export import export_study_model
from workbench.errors import ConfigError

#: Default folder of study files.
PIPELINES = Path("pipelines")


def cmd_run(args) -> int:
    from workbench.study import Study, load_study

    progress = progress_for(args)  # first: off a terminal, loading the study and the summary are not silent either
    try:
        config = load_study(args.study)
        only = [s.strip() for s in args.stages.split(",") if s.strip()] if args.stages else None
        outcome = Study(config).run(only=only, force=args.force, progress=progress)
        for rec in outcome.records:
            say(args, f"  {rec.name:<28} {'cached' if rec.cache_hit else 'ran':<7} {rec.seconds:8.2f} s")
        say(args, f"study '{config.name}' done in {outcome.manifest['total_seconds']:.1f} s; manifest "
                   f"{outcome.manifest_path}")
        from workbench.report.summary import run_summary, summary_text

        say(args, summary_text(run_summary(outcome, getattr(args, "out", "reports"))))
    finally:
        progress.close()
    if args.report:
        return _render_reports([args.study], args)
    return 0


def cmd_report(args) -> int:
    return _render_reports(args.studies, args)


def _render_reports(studies: list[Path], args) -> int:
    """Render each study's report from its cached results, in this one process (imports paid once)."""
    from workbench.report.build import render_study_report
    from workbench.study import load_study

    for study in studies:
        config = load_study(study)
        path = render_study_report(config, out_root=Path(args.out))
        say(args, f"report written: {path}")
    return 0


def cmd_run_all(args) -> int:
    from workbench.report.batch import StudiesFailed, run_all
    from workbench.study import load_study

    studies = list(args.studies) or sorted(Path(args.pipelines).glob("*.yaml"))
    if not studies:
        raise ConfigError(f"no study files given and none found in {args.pipelines}/")
    progress = progress_for(args)
    failure = None
    finished: dict[str, object] = {}  # study name -> its run just rendered (the model is exported from it)

    def keep_decision(config, run) -> None:  # only what the export reads: not every result of every study
        if "decision" in config.stages:
            finished[config.name] = replace(run, results={"decision": run.results.get("decision")})

    try:
        index = run_all(studies, Path(args.out), progress=progress, quiet=args.quiet, after_report=keep_decision)
    except StudiesFailed as exc:
        failure, index = exc, None
    finally:
        progress.close()
    for study in studies:
        config = load_study(study)
        if failure is not None and config.name in failure.failed:
            continue
        path = export_study_model(config, Path(args.out) / config.name / "model.wbm", run=finished.get(config.name),
                                  reuse=True)
        if path is not None:
            say(args, f"model of '{config.name}' written: {path}")
    if failure is not None:
        raise failure
    say(args, f"index written: {index}")
    return 0


def add_run_parsers(sub) -> None:
    """``run``, ``report`` and ``run-all`` on the ``workbench`` sub-parsers."""
    r = sub.add_parser("run", help="run a study (cached stages are reused)")
    r.add_argument("study", type=Path, help="study file, e.g. pipelines/single_wheel_slip.yaml")
    r.add_argument("--stages", help="comma-separated stages to run (their upstream runs or loads too)")
    r.add_argument("--force", action="store_true", help="recompute the selected stages even if cached")
    r.add_argument("--report", action="store_true", help="render the HTML report afterwards")
    r.add_argument("--out", default="reports", help="reports folder (with --report)")
    r.add_argument("-q", "--quiet", action="store_true", default=argparse.SUPPRESS)
    r.set_defaults(func=cmd_run)

    rep = sub.add_parser("report", help="render reports/<study>/index.html from cached results (fits nothing)")
    rep.add_argument("studies", nargs="+", type=Path, metavar="study", help="one or more study files")
    rep.add_argument("--out", default="reports", help="reports folder (default: reports)")
    rep.add_argument("-q", "--quiet", action="store_true", default=argparse.SUPPRESS)
    rep.set_defaults(func=cmd_report)

    ra = sub.add_parser("run-all", help="run and render every study, then reports/index.html")
    ra.add_argument("studies", nargs="*", type=Path, help="study files (default: pipelines/*.yaml)")
    ra.add_argument("--pipelines", default=str(PIPELINES))
    ra.add_argument("--out", default="reports", help="reports folder (default: reports)")
    ra.add_argument("-q", "--quiet", action="store_true", default=argparse.SUPPRESS)
    ra.set_defaults(func=cmd_run_all)
