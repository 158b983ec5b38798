"""``workbench --help`` and the parser must not load the heavy libraries (start-up time).

Measured before this test existed: ``workbench --help`` took 3.6 s, 2.4 s of it importing
scikit-learn through ``workbench.deploy`` (the predict/stream parser lived beside its handlers).
"""

import subprocess
import sys

HEAVY = ("sklearn", "optuna", "aeon", "plotly", "scipy", "numba")


def test_cli_parser_and_help_do_not_import_heavy_libraries():
    code = (
        "import sys, contextlib, io\n"
        "import workbench.cli as cli\n"
        "with contextlib.redirect_stdout(io.StringIO()):\n"
        "    try:\n"
        "        cli.main(['--help'])\n"
        "    except SystemExit:\n"
        "        pass\n"
        f"print(','.join(m for m in {HEAVY!r} if m in sys.modules))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "", f"'workbench --help' imported: {out.stdout.strip()}"
