"""Building hostile ``.wbm`` files for the reliability tests: edited, re-sealed, bombed.

An attacker (or a careless tool) can take a real artefact, change any part and re-seal it with a
recomputed plain SHA-256 -- the seal has no secret. These helpers do exactly that, so the tests
can show what the loader still refuses (a manifest that disagrees with its model, archive
members over the limits) and what only a model key refuses (any re-sealed file).
"""

from __future__ import annotations

import hashlib
import io
import json
import struct
import zipfile
from collections.abc import Callable
from pathlib import Path

from workbench.deploy.artefact import MANIFEST, PAYLOAD, _seal

KEY = "a-test-model-key-of-32-bytes-ok!"
OTHER_KEY = "another-key-that-is-long-enough!"


def members(path: Path) -> tuple[dict, bytes]:
    with zipfile.ZipFile(path) as zf:
        return json.loads(zf.read(MANIFEST)), zf.read(PAYLOAD)


def reseal(path: Path, manifest: dict, payload: bytes, key: str | None = None, *, fix_payload_hash: bool = True) -> None:
    """Write ``manifest`` + ``payload`` as a validly sealed file (the attacker's re-seal)."""
    if fix_payload_hash:
        manifest = {**manifest, "payload_sha256": hashlib.sha256(payload).hexdigest(), "payload_bytes": len(payload)}
    data = json.dumps(manifest, indent=2, sort_keys=True).encode()
    path.write_bytes(_seal(data, payload, key.encode() if key else None))


def set_declared_size(zip_bytes: bytes, member: str, size: int) -> bytes:
    """``zip_bytes`` with ``member``'s declared (uncompressed) size changed in both headers."""
    data = bytearray(zip_bytes)
    name = member.encode()
    # Central directory entries: signature, ..., uncompressed size at +24, name length at +28, name at +46.
    pos = 0
    while (pos := data.find(b"PK\x01\x02", pos)) != -1:
        n = struct.unpack_from("<H", data, pos + 28)[0]
        if bytes(data[pos + 46:pos + 46 + n]) == name:
            struct.pack_into("<I", data, pos + 24, size)
        pos += 4
    pos = 0
    while (pos := data.find(b"PK\x03\x04", pos)) != -1:
        n = struct.unpack_from("<H", data, pos + 26)[0]
        if bytes(data[pos + 30:pos + 30 + n]) == name:
            struct.pack_into("<I", data, pos + 22, size)
        pos += 4
    return bytes(data)


def resealed_outer(data: bytes) -> bytes:
    """Re-seal a whole file's bytes after a header edit (plain SHA-256 over everything before the tag)."""
    prefix = b"wbm-sha256:"
    body = data[:-(len(prefix) + 64)]
    return body + prefix + hashlib.sha256(body).hexdigest().encode()


def edited(edit: Callable[[dict, bytes], tuple[dict, bytes]], key: str | None = None,
           *, build: Callable[[Path], None]) -> Callable[[Path], None]:
    """A file builder: a real model (``build``), then ``edit(manifest, payload)``, then re-sealed."""
    def write(path: Path) -> None:
        build(path)
        manifest, payload = members(path)
        reseal(path, *edit(manifest, payload), key=key)
    return write


def inner_bomb(payload: bytes, size: int = 3 * 1024**3) -> bytes:
    """The skops payload with its first member declaring ``size`` inflated bytes (3 GB by default)."""
    with zipfile.ZipFile(io.BytesIO(payload)) as zf:
        first = zf.infolist()[0].filename
    return set_declared_size(payload, first, size)


def inner_liar(payload: bytes) -> bytes:
    """The skops payload with its largest member declaring 1 byte: it inflates beyond its header."""
    with zipfile.ZipFile(io.BytesIO(payload)) as zf:
        big = max(zf.infolist(), key=lambda i: i.file_size).filename
    return set_declared_size(payload, big, 1)


def outer_bomb(build: Callable[[Path], None]) -> Callable[[Path], None]:
    """A real model whose outer ``model.skops`` member declares 3 GB, re-sealed."""
    def write(path: Path) -> None:
        build(path)
        data = set_declared_size(path.read_bytes(), PAYLOAD, 3 * 1024**3)
        path.write_bytes(resealed_outer(data))
    return write
