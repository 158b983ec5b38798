"""Command line: ``workbench run|report|list|validate|data|predict`` (also ``python -m workbench``).

User errors (bad study file, bad data, bad artefact) print one paragraph and exit with code 2;
no traceback reaches the user for them.

The commands live in :mod:`workbench.commands` (one module per command group) and
:mod:`workbench.deploy.commands` (``predict`` / ``stream``; their arguments in
:mod:`workbench.commands.predicting`); this module builds the parser from them and turns errors
into one paragraph and an exit code.
"""

from __future__ import annotations

import argparse
import errno
import sys
import textwrap

from workbench.commands.console import one_paragraph
from workbench.commands.data import add_data_parsers
from workbench.commands.model_export import add_export_parser, export_study_model
from workbench.commands.predicting import add_predict_parsers
from workbench.commands.running import add_run_parsers
from workbench.commands.study_files import add_study_file_parsers, misleading_figure_warnings
from workbench.errors import WorkbenchError

__all__ = ["build_parser", "export_study_model", "main", "misleading_figure_warnings", "one_paragraph"]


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

    add_run_parsers(sub)  # run, report, run-all
    add_export_parser(sub)
    add_study_file_parsers(sub)  # validate, init, list
    add_data_parsers(sub)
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
