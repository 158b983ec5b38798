"""``workbench validate | init | list``: check a study file, write one from a table or runs, list studies and stages.

The commands import what they use inside their functions (start-up time of ``workbench --help``).
"""

from __future__ import annotations

import argparse
import textwrap
from pathlib import Path

from workbench.commands.console import one_paragraph, say
from workbench.commands.running import PIPELINES
from workbench.errors import ConfigError, WorkbenchError


def cmd_validate(args) -> int:
    from workbench.engine.connections import check_connections
    from workbench.engine.runner import stage_order
    from workbench.study import Study

    study = Study.open(args.study)
    config = study.config
    # the stage graph: dependencies, cycles and the typed edges (engine/contracts.py)
    order = stage_order(config, study.registry, str(args.study))
    check_connections(config, source=str(args.study))  # fail fast: Dask handshake, Optuna storage opened
    say(args, f"{args.study}: valid study '{config.name}' with stages: {', '.join(order) or '(none)'}")
    if not getattr(args, "no_data", False):
        from workbench.data.preflight import check_data

        for line in check_data(config):
            say(args, f"  {line}")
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
    say(args, path.read_text(encoding="utf-8").split("\nname:")[0])
    say(args, f"study written: {path}\n  next: workbench validate {path}   then: workbench run {path} --report")
    return 0


def misleading_figure_warnings(config) -> list[dict]:
    """Warnings where a figure of this study would mislead (opens the data and makes the folds; fits nothing)."""
    from workbench.report.misleading import study_warnings
    from workbench.study import Study

    study = Study(config)
    ds, splits = study.dataset, study.splits
    nested = "nested_estimate" in config.stages and bool(ds.group) and ds.group in ds.frame
    return study_warnings(config, ds, splits, list(config.stages), nested_grouped=nested)


def cmd_list(args) -> int:
    from workbench.engine.params_doc import param_rows
    from workbench.stages import REGISTRY

    if getattr(args, "stage", None):
        from workbench.config import did_you_mean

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


def add_study_file_parsers(sub) -> None:
    """``validate``, ``init`` and ``list`` on the ``workbench`` sub-parsers."""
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
