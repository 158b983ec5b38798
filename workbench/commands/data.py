"""``workbench data simulate | export``: the built-in simulated runs; a study's modelling table as a file.

The commands import what they use inside their functions (start-up time of ``workbench --help``).
"""

from __future__ import annotations

import argparse
from pathlib import Path

from workbench.commands.console import say


def cmd_data_export(args) -> int:
    from workbench.data.export import export_dataset, export_format
    from workbench.study import Study

    out = Path(args.out)
    fmt = export_format(args.format, out)  # a bad format fails before the data is built
    study = Study.open(args.study)
    config, dataset = study.config, study.dataset  # the dataset through the study's cache
    path = export_dataset(dataset, out, fmt=fmt, include_group=not args.no_group, relation=config.name)
    group = f", group {dataset.group!r}" if dataset.group and not args.no_group else ""
    say(args, f"wrote {dataset.n_rows} rows ({len(dataset.features)} features{group}, label {dataset.target!r} "
               f"last) of study '{config.name}' to {path} ({fmt})")
    return 0


def cmd_data_simulate(args) -> int:
    from workbench.sim.single_wheel import simulate_runs, write_runs

    runs = simulate_runs(n_runs=args.runs, seed=args.seed)
    paths = write_runs(runs, Path(args.out))
    say(args, f"wrote {len(paths)} simulated runs to {args.out} ({sum(len(r) for r in runs)} samples)")
    return 0


def add_data_parsers(sub) -> None:
    """``data simulate`` and ``data export`` on the ``workbench`` sub-parsers."""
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
