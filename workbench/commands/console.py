"""What the commands print: the progress display and the lines ``-q`` silences (shared by every command module)."""

from __future__ import annotations

import os
import sys


def progress_for(args):
    """The progress display: nothing with ``-q``; a heartbeat line off a terminal; rich bars on one."""
    # lazy: workbench --help must not import the engine's progress (rich)
    from workbench.engine.progress import HeartbeatProgress, Progress, RichProgress

    if args.quiet:
        return Progress()
    if os.environ.get("CI") or not sys.stderr.isatty():
        return HeartbeatProgress(sys.stderr)  # a log, a pipe, CI: a line every 25 s (WORKBENCH_HEARTBEAT_SECONDS)
    return RichProgress()


def say(args, text: str) -> None:
    """Print ``text`` unless the command runs with ``-q``."""
    if not getattr(args, "quiet", False):
        print(text)


def one_paragraph(text: str) -> str:
    """The message as one line: line breaks and other control characters (which can come from the
    user's own input, e.g. a YAML key with a newline) are shown escaped, never emitted raw."""
    return "".join(c if c.isprintable() or c == " " else repr(c)[1:-1] for c in str(text).strip())
