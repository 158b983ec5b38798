"""Files of a reports folder: the shared plotly.js (written once) and atomic page writes."""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

from workbench.engine.atomic import write_atomic as engine_write_atomic
from workbench.errors import UserError

PLOTLY_JS_NAME = "plotly.min.js"


def _plotly_js_source() -> Path:
    import plotly

    path = Path(plotly.__file__).parent / "package_data" / PLOTLY_JS_NAME
    if not path.exists():  # unusual packaging: fall back to the string plotly.offline ships
        raise FileNotFoundError(path)
    return path


def _file_sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def write_plotly_js(out_root: Path) -> Path:
    """Write ``out_root/plotly.min.js`` from the installed plotly package, once.

    An existing identical file is left alone (same bytes: nothing to do); a different one (plotly
    upgraded) is replaced atomically, so a page never sees half a library.
    """
    out_root.mkdir(parents=True, exist_ok=True)
    target = out_root / PLOTLY_JS_NAME
    try:
        data = _plotly_js_source().read_bytes()
    except FileNotFoundError:
        from plotly.offline import get_plotlyjs

        data = get_plotlyjs().encode("utf-8")
    if target.exists() and target.stat().st_size == len(data) and _file_sha256(target) == hashlib.sha256(data).hexdigest():
        return target
    write_atomic(target, data)
    return target


def write_atomic(path: Path, data: str | bytes) -> None:
    """Write a file under a temporary name in the same folder, then rename it into place.

    The temporary name is unique per writer (pid and a random part), so two writers of one page
    (two processes, or two threads of one) never write into the same temporary file.
    """
    engine_write_atomic(path, data)  # also: no temp file left, and the path named, on a full disk


def study_folder(out_root: str | Path, study: str) -> Path:
    """``out_root/<study>``, refused unless it is a direct child of ``out_root``.

    Config validation already restricts study names; this is the second line of defence (a
    manifest or a programmatic config could carry anything), and it also refuses a study folder
    that is a symbolic link leading out of ``out_root``.
    """
    root = Path(out_root).resolve()
    name = str(study)
    bad = (
        name in ("", ".", "..")
        or "/" in name
        or "\\" in name
        or "\x00" in name
        or (os.altsep is not None and os.altsep in name)
    )
    folder = (root / name).resolve() if not bad else root
    if bad or folder.parent != root:
        raise UserError(
            f"study name {name!r} does not name a folder inside the reports folder {root}; "
            "use letters, digits, '_', '-' or '.'"
        )
    return folder
