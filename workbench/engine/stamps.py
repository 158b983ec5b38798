"""Stamp files: whether an output is still the one its inputs would make (so it need not be made again).

A stamp is a hash of everything an output is made from (the caller decides what: cache keys,
settings, code). :func:`record` writes it beside the output, ``<name>.stamp.json``, with the
SHA-256 of the output file and of any companion files written with it; :func:`is_current` is
true only when the stamp is the same *and* every file still has the recorded bytes, so a file
edited, replaced or removed by hand is made again. Used by the warm ``run-all`` for the model
file (:mod:`workbench.deploy.up_to_date`) and the report page (:mod:`workbench.report.page_stamp`).
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Iterable
from pathlib import Path

from workbench.engine.atomic import write_atomic

STAMP_SUFFIX = ".stamp.json"


def file_sha256(path: str | Path) -> str | None:
    """SHA-256 of a file's bytes, or None when it cannot be read."""
    try:
        return hashlib.sha256(Path(path).read_bytes()).hexdigest()
    except OSError:
        return None


def stamp_path(path: str | Path) -> Path:
    """Where the stamp of ``path`` is written: ``<path>.stamp.json`` beside it."""
    path = Path(path)
    return path.with_name(path.name + STAMP_SUFFIX)


def _companions(path: Path, also: Iterable[str | Path]) -> dict[str, str | None]:
    return {Path(p).name: file_sha256(p) for p in also if Path(p) != path}


def is_current(path: str | Path, stamp: str | None, also: Iterable[str | Path] = ()) -> bool:
    """Whether ``path`` (and each companion in ``also``) exists, was written from what ``stamp``
    describes, and is unchanged since."""
    if stamp is None:
        return False
    path = Path(path)
    also = list(also)
    try:
        record_ = json.loads(stamp_path(path).read_text())
    except (OSError, ValueError):
        return False
    if not isinstance(record_, dict) or record_.get("stamp") != stamp:
        return False
    sha = record_.get("sha256")
    if sha is None or sha != file_sha256(path):
        return False
    recorded = record_.get("also") or {}
    now = _companions(path, also)
    return all(v is not None for v in now.values()) and recorded == now


def record(path: str | Path, stamp: str | None, also: Iterable[str | Path] = ()) -> None:
    """Write the stamp of the output just written at ``path`` (and its companions in ``also``)."""
    if stamp is None:
        return
    path = Path(path)
    body = {"stamp": stamp, "sha256": file_sha256(path)}
    companions = _companions(path, list(also))
    if companions:
        body["also"] = companions
    write_atomic(stamp_path(path), json.dumps(body, indent=1))
