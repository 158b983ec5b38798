"""``workbench predict`` / ``workbench stream``: their arguments; the commands are in :mod:`workbench.deploy.commands`.

The handlers import :mod:`workbench.deploy` when called, not when the parser is built, so
``workbench --help`` does not load scikit-learn (the model file's runtime imports it).
"""

from __future__ import annotations

import argparse
from pathlib import Path


def cmd_predict(args) -> int:
    """``workbench predict`` (see :func:`workbench.deploy.commands.cmd_predict`)."""
    from workbench.deploy.commands import cmd_predict as run

    return run(args)


def cmd_stream(args) -> int:
    """``workbench stream`` (see :func:`workbench.deploy.commands.cmd_stream`)."""
    from workbench.deploy.commands import cmd_stream as run

    return run(args)


def add_predict_parsers(subparsers) -> None:
    """Add the ``predict`` and ``stream`` sub-commands to the CLI's sub-parser collection."""
    p = subparsers.add_parser("predict", help="predict slip with an exported model (.wbm) on a feature table or raw run")
    p.add_argument("model", type=Path, help="model artefact written by export_model (.wbm)")
    p.add_argument("--input", required=True, help="feature table (.csv/.parquet/.arff) or raw run (.csv/.parquet)")
    p.add_argument("--output", help="output .csv or .parquet (default: CSV on stdout)")
    kind = p.add_mutually_exclusive_group()
    kind.add_argument("--raw", action="store_true", help="the input is a raw run (default: detected by columns)")
    kind.add_argument("--table", action="store_true", help="the input is a feature table")
    p.add_argument("--strict-columns", action="store_true",
                   help="refuse a feature table with columns beyond the model's features and run/t")
    p.add_argument("--key-file", help="file holding the model key: only models signed with it are loaded "
                   "(default: $WORKBENCH_MODEL_KEY or $WORKBENCH_MODEL_KEY_FILE; none: integrity check only)")
    p.add_argument("-q", "--quiet", action="store_true", default=argparse.SUPPRESS)
    p.set_defaults(func=cmd_predict)

    s = subparsers.add_parser("stream", help="replay a raw run through the online slip estimator")
    s.add_argument("model", type=Path, help="model artefact (.wbm)")
    s.add_argument("--input", required=True, help="raw run log (.csv/.parquet) with the recipe's raw columns")
    s.add_argument("--output", help="output .csv or .parquet (default: CSV on stdout)")
    s.add_argument("--key-file", help="file holding the model key (see predict --key-file)")
    s.add_argument("-q", "--quiet", action="store_true", default=argparse.SUPPRESS)
    s.set_defaults(func=cmd_stream)
