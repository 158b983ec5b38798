"""Writing a file atomically, and cleanly when the disk is full.

:func:`write_atomic` writes under a unique temporary name in the target's folder, then renames it
into place (``os.replace`` is atomic on one file system), so a reader sees the old file or the new
one, never half of one. When the write fails -- ``ENOSPC`` on a full disk, ``EDQUOT``, ``EIO`` --
the temporary file is removed and the ``OSError`` is re-raised *naming the target path*: ``write``
itself raises it without a file name, which would leave the user guessing which disk is full.
"""

from __future__ import annotations

import os
import uuid
from pathlib import Path


def write_atomic(path: str | Path, data: str | bytes) -> None:
    """Write ``data`` to ``path`` via a unique temporary file and a rename; no temporary file survives a failure."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp{os.getpid()}-{uuid.uuid4().hex[:8]}")
    try:
        tmp.write_bytes(data.encode("utf-8") if isinstance(data, str) else data)
        os.replace(tmp, path)
    except OSError as exc:
        try:
            tmp.unlink(missing_ok=True)
        except OSError:
            pass
        if exc.filename is None:
            raise OSError(exc.errno, exc.strerror, str(path)) from exc
        raise
