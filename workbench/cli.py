"""Command line: ``workbench run|report|list|validate|data|predict`` (also ``python -m workbench``).

User errors (bad study file, bad data, bad artefact) print one paragraph and exit with code 2;
no traceback reaches the user for them.

The commands import what they use inside their functions on purpose (start-up time: ``workbench
--help`` or ``list`` must not import scikit-learn, Optuna or aeon); no such import hides a cycle
(``tests/architecture/test_imports.py`` counts them as edges).
"""

from __future__ import annotations

import argparse
import errno
import os
import sys
import textwrap
from dataclasses import replace
from pathlib import Path

from workbench.errors import WorkbenchError

PIPELINES = Path("pipelines")


def _progress(args):
    from workbench.engine.progress import HeartbeatProgress, Progress, RichProgress

    if args.quiet:
        return Progress()
    if os.environ.get("CI") or not sys.stderr.isatty():
        return HeartbeatProgress(sys.stderr)  # a log, a pipe, CI: a line every 25 s (WORKBENCH_HEARTBEAT_SECONDS)
    return RichProgress()


def _say(args, text: str) -> None:
    if not getattr(args, "quiet", False):
        print(text)


def cmd_validate(args) -> int:
    from workbench.engine.connections import check_connections
    from workbench.engine.runner import stage_order
    from workbench.study import Study

    study = Study.open(args.study)
    config = study.config
    # the stage graph: dependencies, cycles and the typed edges (engine/contracts.py)
    order = stage_order(config, study.registry, str(args.study))
    check_connections(config, source=str(args.study))  # fail fast: Dask handshake, Optuna storage opened
    _say(args, f"{args.study}: valid study '{config.name}' with stages: {', '.join(order) or '(none)'}")
    if not getattr(args, "no_data", False):
        from workbench.data.preflight import check_data

        for line in check_data(config):
            _say(args, f"  {line}")
        try:
            warnings = misleading_figure_warnings(config)
        except WorkbenchError as exc:  # validation of the file passed; the data check is a bonus
            warnings = [{"message": f"the data could not be opened to check for misleading figures: {exc}"}]
        for w in warnings:
            print(f"warning: {one_paragraph(w['message'])}")
    return 0


def cmd_init(args) -> int:
    from workbench.data.survey import inspect_path
    from workbench.study_init import study_name, write_study

    classes = tuple(c.strip() for c in args.classes.split(",") if c.strip()) if args.classes else None
    summary = inspect_path(args.path, target=args.target, task=args.task, group=args.group, classes=classes)
    out = Path(args.out) if args.out else PIPELINES / f"{study_name(Path(args.path))}.yaml"
    path = write_study(summary, out, force=args.force, name=args.name)
    _say(args, path.read_text(encoding="utf-8").split("\nname:")[0])
    _say(args, f"study written: {path}\n  next: workbench validate {path}   then: workbench run {path} --report")
    return 0


def misleading_figure_warnings(config) -> list[dict]:
    """Warnings where a figure of this study would mislead (opens the data and makes the folds; fits nothing)."""
    from workbench.report.misleading import study_warnings
    from workbench.study import Study

    study = Study(config)
    ds, splits = study.dataset, study.splits
    nested = "nested_estimate" in config.stages and bool(ds.group) and ds.group in ds.frame
    return study_warnings(config, ds, splits, list(config.stages), nested_grouped=nested)


def cmd_run(args) -> int:
    from workbench.study import Study, load_study

    progress = _progress(args)  # first: off a terminal, loading the study and the summary are not silent either
    try:
        config = load_study(args.study)
        only = [s.strip() for s in args.stages.split(",") if s.strip()] if args.stages else None
        outcome = Study(config).run(only=only, force=args.force, progress=progress)
        for rec in outcome.records:
            _say(args, f"  {rec.name:<28} {'cached' if rec.cache_hit else 'ran':<7} {rec.seconds:8.2f} s")
        _say(args, f"study '{config.name}' done in {outcome.manifest['total_seconds']:.1f} s; manifest "
                   f"{outcome.manifest_path}")
        from workbench.report.summary import run_summary, summary_text

        _say(args, summary_text(run_summary(outcome, getattr(args, "out", "reports"))))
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
        _say(args, f"report written: {path}")
    return 0


def cmd_run_all(args) -> int:
    from workbench.report.build import StudiesFailed, run_all
    from workbench.study import load_study

    studies = list(args.studies) or sorted(Path(args.pipelines).glob("*.yaml"))
    if not studies:
        from workbench.errors import ConfigError

        raise ConfigError(f"no study files given and none found in {args.pipelines}/")
    progress = _progress(args)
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
            _say(args, f"model of '{config.name}' written: {path}")
    if failure is not None:
        raise failure
    _say(args, f"index written: {index}")
    return 0


def export_study_model(config, out: Path, key_file: Path | None = None, fmt: str = "wbm", run=None,
                       reuse: bool = False) -> Path | None:
    """Write the study's chosen model (its cached decision result) as a verified .wbm artefact
    (``fmt="onnx"``: an ONNX graph checked against ONNX Runtime, :mod:`workbench.deploy.onnx_export`).
    ``run``: the study's run already read back (``run-all``), else it is reopened from the store;
    ``reuse``: keep an existing .wbm written from the same decision, data, key and code
    (:mod:`workbench.deploy.up_to_date`).

    Returns None when the study has no decision stage; raises a UserError when it has one but no
    cached run.
    """
    from workbench.deploy.decision_export import export_decision
    from workbench.errors import UserError
    from workbench.study import Study

    if "decision" not in config.stages:
        return None
    if run is None:
        try:
            run = Study(config).reopen()
        except UserError:
            run = None
    decision = run.results.get("decision") if run is not None else None
    if decision is None:
        raise UserError(
            f"no cached decision for study '{config.name}': run `workbench run {config.source_path}` first",
            source=config.source_path,
        )
    if fmt == "onnx":
        from workbench.deploy.onnx_export import export_onnx

        return export_onnx(out, decision, run.dataset, config=config)
    if not reuse:
        return export_decision(out, decision, run.dataset, config=config, key_file=key_file)
    from workbench.deploy import up_to_date
    from workbench.deploy.seal import resolve_key

    stamp = up_to_date.model_stamp(config, run.manifest, resolve_key(key_file))
    if up_to_date.is_current(out, stamp):
        return out
    path = export_decision(out, decision, run.dataset, config=config, key_file=key_file)
    up_to_date.record(path, stamp)
    return path


def cmd_export(args) -> int:
    from workbench.errors import ConfigError
    from workbench.study import load_study

    config = load_study(args.study)
    fmt = getattr(args, "format", "wbm")
    out = Path(args.out) if args.out else Path("reports") / config.name / f"model.{fmt}"
    path = export_study_model(config, out, key_file=args.key_file, fmt=fmt)
    if path is None:
        raise ConfigError("the study has no 'decision' stage, so there is no chosen model to export",
                          source=str(args.study))
    if fmt == "onnx":
        _say(args, f"ONNX model written: {path}  (load it with onnxruntime; input 'features', see the README)")
    else:
        _say(args, f"model written: {path}  (use: workbench predict {path} --input FILE)")
    return 0


def cmd_list(args) -> int:
    from workbench.engine.params_doc import param_rows
    from workbench.stages import REGISTRY

    if getattr(args, "stage", None):
        from workbench.config import did_you_mean
        from workbench.errors import ConfigError

        if args.stage not in REGISTRY:
            raise ConfigError(f"unknown stage {args.stage!r}" + did_you_mean(args.stage, list(REGISTRY))
                              + f" Stages: {', '.join(REGISTRY)}")
        spec = REGISTRY[args.stage]
        deps = ", ".join(spec.required + tuple(f"{o}?" for o in spec.optional)) or "-"
        print(f"{spec.name} (v{spec.version}): {spec.description}\n  inputs: {deps}\n  parameters "
              f"(stages.{spec.name}.KEY in a study file):")
        for row in param_rows(spec.Params):
            print(f"    {row.name:<24} {row.type:<34} default {row.default}")
            if row.doc:
                print(f"        {row.doc}")
        return 0
    folder = Path(args.pipelines)
    studies = sorted(folder.glob("*.yaml")) if folder.exists() else []
    print("Studies:")
    for p in studies:
        print(f"  {p}")
    if not studies:
        print(f"  (none in {folder}/)")
    print("Stages:")
    for name, spec in REGISTRY.items():
        deps = ", ".join(spec.required + tuple(f"{o}?" for o in spec.optional)) or "-"
        print(f"  {name:<28} v{spec.version}  inputs: {deps:<40} {spec.description}")
        keys = ", ".join(f"{r.name}={r.default}" if len(r.default) <= 24 else r.name for r in param_rows(spec.Params))
        print(textwrap.fill(keys or "(no parameters)", width=110, initial_indent="      params: ",
                            subsequent_indent="              "))
    print("`workbench list STAGE` explains each parameter of one stage.")
    return 0


def cmd_data_export(args) -> int:
    from workbench.data.export import export_dataset, export_format
    from workbench.study import Study

    out = Path(args.out)
    fmt = export_format(args.format, out)  # a bad format fails before the data is built
    study = Study.open(args.study)
    config, dataset = study.config, study.dataset  # the dataset through the study's cache
    path = export_dataset(dataset, out, fmt=fmt, include_group=not args.no_group, relation=config.name)
    group = f", group {dataset.group!r}" if dataset.group and not args.no_group else ""
    _say(args, f"wrote {dataset.n_rows} rows ({len(dataset.features)} features{group}, label {dataset.target!r} "
               f"last) of study '{config.name}' to {path} ({fmt})")
    return 0


def cmd_data_simulate(args) -> int:
    from workbench.sim.single_wheel import simulate_runs, write_runs

    runs = simulate_runs(n_runs=args.runs, seed=args.seed)
    paths = write_runs(runs, Path(args.out))
    _say(args, f"wrote {len(paths)} simulated runs to {args.out} ({sum(len(r) for r in runs)} samples)")
    return 0


#: OSErrors that mean "this path cannot be used" (the user's folders, not a workbench bug): a file
#: where a folder should be, a read-only or full disk. Reported like a user error (one paragraph,
#: exit 2) instead of a traceback; any other OSError still propagates.
_PATH_ERRNOS = {
    errno.EACCES: "permission denied: the folder is not writable; fix its permissions or choose another location",
    errno.EPERM: "operation not permitted; fix the permissions or choose another location",
    errno.EROFS: "the file system is read-only; choose another location",
    errno.ENOTDIR: "a file is in the way where a folder is needed; move it or choose another location",
    errno.EEXIST: "a file is in the way where a folder is needed; move it or choose another location",
    errno.EISDIR: "a folder is in the way where a file is needed; move it or choose another location",
    errno.ENOSPC: "no space left on the device",
    errno.ENAMETOOLONG: "the path is too long",
}


def one_paragraph(text: str) -> str:
    """The message as one line: line breaks and other control characters (which can come from the
    user's own input, e.g. a YAML key with a newline) are shown escaped, never emitted raw."""
    return "".join(c if c.isprintable() or c == " " else repr(c)[1:-1] for c in str(text).strip())


def _path_error(exc: OSError) -> str | None:
    """One-paragraph text for an OSError on a user's path, or None when it is not one."""
    hint = _PATH_ERRNOS.get(exc.errno)
    if hint is None or exc.filename is None:
        return None
    return (f"{exc.filename}: {exc.strerror}: {hint} (reports: --out; cache and manifests: the "
            "WORKBENCH_HOME folder, default ./.workbench)")


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="workbench",
        description="Model-selection workbench for proprioceptive wheel-slip estimation.",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog=textwrap.dedent(
            """\
            examples:
              workbench run pipelines/single_wheel_slip.yaml --report
              workbench run pipelines/single_wheel_slip.yaml --stages tuning --force
              workbench validate pipelines/my_study.yaml
              workbench init data/my_table.csv --out pipelines/my_study.yaml
            """
        ),
    )
    p.add_argument("-q", "--quiet", action="store_true", help="no progress bars or summaries (CI)")
    sub = p.add_subparsers(dest="command", metavar="COMMAND")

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

    ex = sub.add_parser("export", help="write the study's chosen model as a verified .wbm artefact")
    ex.add_argument("study", type=Path)
    ex.add_argument("--out", help="artefact path (default: reports/<study>/model.wbm or model.onnx)")
    ex.add_argument("--key-file", type=Path, help="sign the model with the key in this file (HMAC-SHA256; default: "
                    "$WORKBENCH_MODEL_KEY or $WORKBENCH_MODEL_KEY_FILE; none: an unkeyed integrity digest)")
    ex.add_argument("--format", choices=["wbm", "onnx"], default="wbm",
                    help="wbm: verified workbench artefact (default); onnx: ONNX graph for onnxruntime")
    ex.add_argument("-q", "--quiet", action="store_true", default=argparse.SUPPRESS)
    ex.set_defaults(func=cmd_export)

    v = sub.add_parser("validate", help="check a study file and its stage graph without running it")
    v.add_argument("study", type=Path)
    v.add_argument("--no-data", action="store_true", help="check the file only; do not open the data")
    v.add_argument("-q", "--quiet", action="store_true", default=argparse.SUPPRESS)
    v.set_defaults(func=cmd_validate)

    ini = sub.add_parser("init", help="inspect a table or a folder of raw runs and write a runnable study file")
    ini.add_argument("path", type=Path, help="CSV / Parquet / ARFF table, or a folder of runs (CLASS/STREAM_RUN.csv)")
    ini.add_argument("--out", help="study file to write (default: pipelines/<data name>.yaml)")
    ini.add_argument("--name", help="study name (default: from the data's file name)")
    ini.add_argument("--target", help="target column (default: guessed by name: slip, label, class, terrain...)")
    ini.add_argument("--task", choices=("classification", "regression"), help="default: from the target's values")
    ini.add_argument("--group", help="run/group column for grouped folds (default: guessed: run, session, trial...)")
    ini.add_argument("--classes", help="comma-separated classes in order (raw runs: also which folders to use)")
    ini.add_argument("--force", action="store_true", help="overwrite an existing study file")
    ini.add_argument("-q", "--quiet", action="store_true", default=argparse.SUPPRESS)
    ini.set_defaults(func=cmd_init)

    ls = sub.add_parser("list", help="list the studies in pipelines/ and the stages with their parameters")
    ls.add_argument("stage", nargs="?", help="explain the parameters of this stage")
    ls.add_argument("--pipelines", default=str(PIPELINES))
    ls.set_defaults(func=cmd_list)

    d = sub.add_parser("data", help="built-in data: simulate the single-wheel testbed; export a study's table")
    dsub = d.add_subparsers(dest="data_command", metavar="ACTION")
    sim = dsub.add_parser("simulate", help="write simulated raw runs (one CSV per run)")
    sim.add_argument("--runs", type=int, default=10)
    sim.add_argument("--seed", type=int, default=0)
    sim.add_argument("--out", default="data/generated/single_wheel")
    sim.add_argument("-q", "--quiet", action="store_true", default=argparse.SUPPRESS)
    sim.set_defaults(func=cmd_data_simulate)
    exp = dsub.add_parser("export", help="write a study's modelling table (rows after all filters) as ARFF, CSV or Parquet")
    exp.add_argument("study", type=Path, help="study file, e.g. pipelines/single_wheel_slip.yaml")
    exp.add_argument("--format", help="arff | csv | parquet (default: from the --out suffix)")
    exp.add_argument("--out", required=True, help="file to write, e.g. single_wheel_slip.arff")
    exp.add_argument("--no-group", action="store_true",
                     help="leave out the run/group column (Weka's Experimenter would use it as an input)")
    exp.add_argument("-q", "--quiet", action="store_true", default=argparse.SUPPRESS)
    exp.set_defaults(func=cmd_data_export)

    from workbench.deploy.commands import add_predict_parsers

    add_predict_parsers(sub)
    return p


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 0 if args.command is None else 2
    try:
        return int(args.func(args) or 0)
    except WorkbenchError as exc:
        print(f"error: {one_paragraph(str(exc))}", file=sys.stderr)
        return exc.exit_code
    except BrokenPipeError:  # output piped into `head`: not an error (before OSError, its base class)
        return 0
    except OSError as exc:
        text = _path_error(exc)
        if text is None:
            raise
        print(f"error: {one_paragraph(text)}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("interrupted; completed stages are cached and will be reused", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
