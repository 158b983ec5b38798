"""Content-addressed result store under ``.workbench/cache/``.

An entry is a folder named by its cache key holding ``result.joblib`` and ``meta.json``
(stage, key, timings, SHA-256 of the result file). It is written completely under a temporary
name in the same file system and then renamed into place: ``rename`` is atomic, so a reader sees
either no entry or a whole one, never a half-written file — also when the writer is killed.
Two writers of the same key race harmlessly: a complete entry is never replaced (the second
writer drops its copy), and a stale or corrupt entry is first renamed aside (atomic) before it is
deleted, so a reader never sees a folder being emptied under it.
On read the result file is opened once, hashed and unpickled from that same open file (no window
in which another writer could swap the file between the check and the load); an entry that fails
the check is treated as a miss and removed -- only if it is still the file that failed.

Self-healing: an entry counts as present only when it is *whole* -- its metadata parses and its
result file exists with the size the metadata records (:meth:`ResultStore.is_whole`). An entry
with metadata but a missing or partial result (a disk that filled up, a file removed by hand, an
older writer without the size record whose hash no longer matches) is a miss for :meth:`get`, is
removed, and :meth:`put` replaces it; it is never kept for ever.
A write that fails (``ENOSPC``...) leaves no staging folder behind and raises an ``OSError`` that
names the path.

The cache holds only what this workbench wrote on this machine; it is read with joblib (pickle).
Model artefacts meant to travel are exported separately with a verified format.
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import tempfile
import time
import uuid
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import joblib

_RESULT = "result.joblib"
_META = "meta.json"


def _sha256(path: Path) -> str:
    h = hashlib.sha256()
    with path.open("rb") as fh:
        for chunk in iter(lambda: fh.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


@dataclass(frozen=True)
class StoreEntry:
    key: str
    meta: dict[str, Any]


class ResultStore:
    """A folder of immutable, content-addressed results."""

    def __init__(self, root: str | Path):
        self.root = Path(root)
        self.tmp = self.root / "tmp"

    def _dir(self, key: str) -> Path:
        return self.root / key[:2] / key

    def has(self, key: str) -> bool:
        return self.is_whole(key)

    def is_whole(self, key: str) -> bool:
        """Whether ``key``'s entry is complete: metadata, and a result file of the recorded size.

        Entries written before the size was recorded are checked by their SHA-256 instead.
        """
        meta = self.meta(key)
        if meta is None:
            return False
        result = self._dir(key) / _RESULT
        try:
            size = result.stat().st_size
        except OSError:
            return False
        if "bytes" in meta:
            return size == meta["bytes"]
        try:
            return _sha256(result) == meta.get("sha256")
        except OSError:
            return False

    def meta(self, key: str) -> dict[str, Any] | None:
        meta_path = self._dir(key) / _META
        try:
            return json.loads(meta_path.read_text())
        except (OSError, ValueError):
            return None

    def get(self, key: str) -> Any:
        """The stored result, or raise KeyError if absent or corrupt (a corrupt entry is removed)."""
        entry = self._dir(key)
        meta = self.meta(key)
        result = entry / _RESULT
        if meta is None:
            raise KeyError(key)
        try:
            fh = result.open("rb")
        except OSError:  # metadata without a result: not whole, replace it
            if self.meta(key) is not None and not result.exists():
                self._discard(entry)
            raise KeyError(key) from None
        with fh:
            h = hashlib.sha256()
            for chunk in iter(lambda: fh.read(1 << 20), b""):
                h.update(chunk)
            ok = h.hexdigest() == meta.get("sha256")
            if ok:
                fh.seek(0)
                try:
                    return joblib.load(fh)
                except Exception:  # unreadable despite the hash: drop it and recompute
                    pass
            self._drop_if_same(entry, result, os.fstat(fh.fileno()))
        raise KeyError(key)

    def _drop_if_same(self, entry: Path, result: Path, seen: os.stat_result) -> None:
        """Remove a corrupt entry, unless another writer has meanwhile put a new one in its place."""
        try:
            now = result.stat()
        except OSError:
            return
        if (now.st_dev, now.st_ino) == (seen.st_dev, seen.st_ino):
            self._discard(entry)

    def _discard(self, entry: Path) -> None:
        """Rename ``entry`` into the staging area (atomic), then delete it there."""
        self.tmp.mkdir(parents=True, exist_ok=True)
        trash = self.tmp / f"stale-{entry.name[:12]}-{uuid.uuid4().hex[:8]}"
        try:
            os.rename(entry, trash)
        except OSError:  # already gone (or replaced and renamed by someone else)
            return
        shutil.rmtree(trash, ignore_errors=True)

    def put(self, key: str, value: Any, meta: dict[str, Any] | None = None) -> None:
        """Write ``value`` under ``key`` atomically (temp folder + rename)."""
        final = self._dir(key)
        if self.is_whole(key):
            return
        self.tmp.mkdir(parents=True, exist_ok=True)
        staging = Path(tempfile.mkdtemp(prefix=f"{key[:12]}-{uuid.uuid4().hex[:8]}-", dir=self.tmp))
        try:
            joblib.dump(value, staging / _RESULT, compress=0)
            record = {**(meta or {}), "key": key, "sha256": _sha256(staging / _RESULT),
                      "bytes": (staging / _RESULT).stat().st_size, "written": time.time()}
            meta_tmp = staging / (_META + ".tmp")
            meta_tmp.write_text(json.dumps(record, indent=1, default=str))
            with meta_tmp.open("rb") as fh:
                os.fsync(fh.fileno())
            os.replace(meta_tmp, staging / _META)
            final.parent.mkdir(parents=True, exist_ok=True)
            # Race fix: the old code rmtree'd any existing folder here -- including a *complete*
            # entry another process had just renamed into place, under the feet of its readers.
            # A complete entry now wins (same key = same content); only a stale one is replaced,
            # and it is renamed aside first so it vanishes atomically.
            if self.is_whole(key):
                return
            if final.exists():
                self._discard(final)
            try:
                os.rename(staging, final)
            except OSError:
                if not self.is_whole(key):  # neither ours nor another writer's entry landed
                    raise
        except OSError as exc:
            # A full disk raises ENOSPC from write(), which carries no file name: name the store.
            if exc.filename is None:
                raise OSError(exc.errno, exc.strerror, str(self.root)) from exc
            raise
        finally:
            shutil.rmtree(staging, ignore_errors=True)

    def clean_tmp(self, older_than_s: float = 3600.0) -> int:
        """Remove staging folders of writers that died (older than ``older_than_s``)."""
        n = 0
        if not self.tmp.exists():
            return 0
        now = time.time()
        for d in self.tmp.iterdir():
            try:
                if now - d.stat().st_mtime > older_than_s:
                    shutil.rmtree(d, ignore_errors=True)
                    n += 1
            except OSError:
                pass
        return n
