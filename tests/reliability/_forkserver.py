"""A warm fork server for CLI cases: import the workbench once, fork a fresh process per command.

Start-up (importing scikit-learn, pandas, plotly, every stage) costs ~1.5 s of CPU per
``python -m workbench`` process; the bad-input catalogue runs ~90 commands. This server imports
what the CLI imports, then for every job read from stdin (one JSON line: ``argv``, ``cwd``,
``env``, ``stdout``/``stderr`` file paths) forks a child that changes to ``cwd``, replaces the
environment, points file descriptors 1 and 2 at the files and runs ``workbench.cli.main(argv)``
exactly as ``python -m workbench`` does (``raise SystemExit(main())``); an exception that
escapes is printed as Python prints it (a traceback) with exit code 1. The parent writes one
JSON line per finished job: ``{"id", "returncode"}``.

Jobs run concurrently (up to ``--jobs``). The server is single-threaded (fork-safe).
"""

from __future__ import annotations

import json
import os
import select
import sys
import traceback


def _child(job: dict) -> None:
    import resource
    import signal

    # The client's bounds, in the child: a memory cap, and SIGALRM (default action: terminate) as the
    # timeout -- a child that hangs (e.g. blocked on a FIFO) is killed, not left behind.
    if job.get("mem_cap"):
        resource.setrlimit(resource.RLIMIT_AS, (job["mem_cap"], job["mem_cap"]))
    if job.get("timeout"):
        signal.alarm(int(job["timeout"]))
    os.chdir(job["cwd"])
    os.environ.clear()
    os.environ.update(job["env"])
    out = os.open(job["stdout"], os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o644)
    err = os.open(job["stderr"], os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o644)
    os.dup2(out, 1)
    os.dup2(err, 2)
    sys.stdout = os.fdopen(1, "w", closefd=False)
    sys.stderr = os.fdopen(2, "w", closefd=False)
    code = 1
    try:
        from workbench.cli import main

        code = main(job["argv"])
    except SystemExit as exc:
        code = exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 1)
        if not isinstance(exc.code, int | None):
            print(exc.code, file=sys.stderr)
    except BaseException:  # what the interpreter would print for an uncaught exception
        traceback.print_exc()
        code = 1
    finally:
        try:
            sys.stdout.flush()
            sys.stderr.flush()
        finally:
            os._exit(int(code) & 0xFF)


def serve(max_jobs: int) -> None:
    import workbench.cli  # noqa: F401 - warm the imports the children share
    import workbench.config  # noqa: F401
    import workbench.data.sources  # noqa: F401
    import workbench.deploy.commands  # noqa: F401
    import workbench.engine.runner  # noqa: F401
    import workbench.report.build  # noqa: F401
    import workbench.stages  # noqa: F401 - the registry imports scikit-learn and every stage

    print(json.dumps({"ready": True}), flush=True)
    pending: list[dict] = []
    running: dict[int, str] = {}
    stdin_open = True
    buf = b""
    while stdin_open or pending or running:
        while pending and len(running) < max_jobs:
            job = pending.pop(0)
            pid = os.fork()
            if pid == 0:
                _child(job)
            running[pid] = job["id"]
        if stdin_open:
            ready, _, _ = select.select([sys.stdin.fileno()], [], [], 0.05)
            if ready:
                chunk = os.read(sys.stdin.fileno(), 1 << 16)
                if not chunk:
                    stdin_open = False
                buf += chunk
                while b"\n" in buf:
                    line, buf = buf.split(b"\n", 1)
                    if line.strip():
                        pending.append(json.loads(line))
        elif running and not pending:
            pid, status = os.wait()
            print(json.dumps({"id": running.pop(pid), "returncode": os.waitstatus_to_exitcode(status)}), flush=True)
            continue
        while running:
            pid, status = os.waitpid(-1, os.WNOHANG)
            if pid == 0:
                break
            print(json.dumps({"id": running.pop(pid), "returncode": os.waitstatus_to_exitcode(status)}), flush=True)


if __name__ == "__main__":
    serve(int(sys.argv[1]) if len(sys.argv) > 1 else 4)
