"""The seal of a ``.wbm`` model file and the bounded reading of both of its archive layers.

Seal
    The archive comment holds a tag over every byte of the file before the comment (all members
    and ZIP headers, including the comment-length field):

    * ``wbm-hmac-sha256:<64 hex>`` -- an HMAC-SHA256 (:mod:`hmac`, RFC 2104) keyed with the model
      key, when one is configured: :data:`KEY_ENV` (the key itself), :data:`KEY_FILE_ENV` or the
      ``--key-file`` option (a file holding it). With a key configured, a file that is unsigned,
      re-sealed with a plain digest, or signed with another key is refused: only a holder of the
      key can produce a file that loads -- *authenticity*.
    * ``wbm-sha256:<64 hex>`` -- the plain SHA-256 when no key is configured: an *integrity* check
      (corruption, truncation, a wrong file) that anyone can recompute after an edit, so it is no
      proof of origin; :func:`authenticity_note` says so to the user.

Bounds (:mod:`workbench.limits`)
    The file's size is checked by ``stat`` before it is read; the outer ZIP's members' *declared*
    sizes are checked before anything is inflated, and each member is read in chunks with a
    running count, so a member that inflates beyond its declared size or the limit is stopped
    (``zipfile`` also verifies the CRC at the end). The payload's inner skops archive gets the
    same treatment (member count, each member, total), streamed and discarded, before skops is
    allowed to open it.
"""

from __future__ import annotations

import hashlib
import hmac
import io
import os
import stat
import zipfile
from pathlib import Path
from typing import BinaryIO

from workbench import limits
from workbench.errors import ArtefactError

KEY_ENV = "WORKBENCH_MODEL_KEY"
KEY_FILE_ENV = "WORKBENCH_MODEL_KEY_FILE"
SHA_PREFIX = b"wbm-sha256:"
HMAC_PREFIX = b"wbm-hmac-sha256:"
_TAG_HEX = 64
_CHUNK = 1 << 20
MIN_KEY_BYTES = 16
MAX_KEY_FILE_BYTES = 4096


# --------------------------------------------------------------------------- keys


def _read_key_file(path: str | Path, what: str) -> bytes:
    source = str(path)
    try:
        st = os.stat(path)
    except OSError as exc:
        raise ArtefactError(f"cannot read the model key file ({exc.strerror}); {what}", source=source) from None
    if not stat.S_ISREG(st.st_mode) or st.st_size > MAX_KEY_FILE_BYTES:
        raise ArtefactError(f"the model key file must be a regular file of at most {MAX_KEY_FILE_BYTES} bytes; "
                            f"{what}", source=source)
    with open(path, "rb") as fh:
        return fh.read(MAX_KEY_FILE_BYTES + 1).strip()


def resolve_key(key_file: str | Path | None = None) -> bytes | None:
    """The model key: ``key_file`` if given, else :data:`KEY_ENV`, else :data:`KEY_FILE_ENV`, else None.

    Raises
    ------
    ArtefactError
        When the configured key is unreadable or shorter than :data:`MIN_KEY_BYTES` bytes.
    """
    if key_file is not None:
        key, where = _read_key_file(key_file, "given with --key-file"), f"--key-file {key_file}"
    elif os.environ.get(KEY_ENV):
        key, where = os.environ[KEY_ENV].strip().encode("utf-8"), f"environment variable {KEY_ENV}"
    elif os.environ.get(KEY_FILE_ENV):
        key = _read_key_file(os.environ[KEY_FILE_ENV], f"named by environment variable {KEY_FILE_ENV}")
        where = f"{KEY_FILE_ENV}={os.environ[KEY_FILE_ENV]}"
    else:
        return None
    if len(key) < MIN_KEY_BYTES:
        raise ArtefactError(f"the model key ({where}) has {len(key)} bytes; use at least {MIN_KEY_BYTES} "
                            "random bytes (e.g. `python -c 'import secrets; print(secrets.token_hex(32))'`)")
    return key


def authenticity_note(key: bytes | None) -> str:
    """What the seal proves, for the user (printed by ``predict``/``stream``)."""
    if key is not None:
        return "signature verified with the model key (HMAC-SHA256): the file was written by a key holder"
    return (f"integrity verified (SHA-256), which is not authenticity: anyone can re-seal an edited file; "
            f"configure a model key ({KEY_ENV}, {KEY_FILE_ENV} or --key-file) to sign and require signatures")


# --------------------------------------------------------------------------- sealing


def comment_length(key: bytes | None) -> int:
    """Length of the archive comment the seal occupies."""
    return len(HMAC_PREFIX if key is not None else SHA_PREFIX) + _TAG_HEX


def seal(unsealed: bytes, key: bytes | None) -> bytes:
    """Replace the placeholder comment (:func:`comment_length` bytes at the end) by the seal."""
    n = comment_length(key)
    body = unsealed[:-n]
    if key is None:
        return body + SHA_PREFIX + hashlib.sha256(body).hexdigest().encode("ascii")
    return body + HMAC_PREFIX + hmac.new(key, body, hashlib.sha256).hexdigest().encode("ascii")


def _tail(fh: BinaryIO, size: int) -> tuple[bytes, bytes]:
    """(prefix, tag) of the seal at the end of the file, or (b"", b"") when there is none."""
    for prefix in (HMAC_PREFIX, SHA_PREFIX):
        n = len(prefix) + _TAG_HEX
        if size >= n:
            fh.seek(size - n)
            tail = fh.read(n)
            if tail.startswith(prefix):
                return prefix, tail[len(prefix):]
    return b"", b""


def check_seal(fh: BinaryIO, size: int, key: bytes | None, source: str, expected: str) -> str:
    """Verify the seal of the open file ``fh`` (``size`` bytes), streamed; return its SHA-256.

    Raises
    ------
    ArtefactError
        No seal; a digest or signature mismatch; an unsigned file while a key is configured; a
        signed file while none is.
    """
    prefix, tag = _tail(fh, size)
    if not prefix:
        raise ArtefactError(f"has no workbench digest or signature (seal) in its archive comment; {expected}. Nothing was loaded.",
                            source=source)
    if prefix == SHA_PREFIX and key is not None:
        raise ArtefactError(
            "is not signed (its seal is a plain SHA-256 that anyone can recompute) but a model key is configured "
            f"({KEY_ENV}, {KEY_FILE_ENV} or --key-file), so only files signed with that key are loaded; re-export "
            "the model with the key. Nothing was loaded.", source=source)
    if prefix == HMAC_PREFIX and key is None:
        raise ArtefactError(
            f"is signed with a model key (HMAC-SHA256), which cannot be verified without it; configure the key "
            f"({KEY_ENV}, {KEY_FILE_ENV} or --key-file). Nothing was loaded.", source=source)
    body_len = size - len(prefix) - _TAG_HEX
    whole = hashlib.sha256()
    body = hmac.new(key, digestmod=hashlib.sha256) if key is not None else hashlib.sha256()
    fh.seek(0)
    left = body_len
    while left > 0:
        chunk = fh.read(min(_CHUNK, left))
        if not chunk:
            raise ArtefactError(f"was truncated while being read; {expected}", source=source)
        left -= len(chunk)
        body.update(chunk)
        whole.update(chunk)
    whole.update(fh.read())
    computed = body.hexdigest().encode("ascii")
    if not hmac.compare_digest(computed, tag):
        if key is not None:
            raise ArtefactError(
                "signature check failed: the HMAC-SHA256 of the file under the configured model key does not match "
                "its stored signature; the file was modified, re-sealed or signed with another key. Nothing was "
                "loaded.", source=source)
        raise ArtefactError(
            f"integrity check failed: the file's SHA-256 is {computed.decode()} but its stored digest is "
            f"{tag.decode('ascii', 'replace')!r}; the file was modified or corrupted after export. Nothing was "
            "loaded.", source=source)
    return whole.hexdigest()


# --------------------------------------------------------------------------- bounded reading


def open_bounded(path: Path, source: str, expected: str) -> tuple[BinaryIO, int]:
    """Open a model file after checking by ``stat`` that it is a regular file within the size limit."""
    try:
        st = os.stat(path)
    except OSError as exc:
        raise ArtefactError(f"cannot open ({exc.strerror}); {expected}", source=source) from None
    if not stat.S_ISREG(st.st_mode):
        raise ArtefactError(f"is not a regular file; {expected}", source=source)
    if st.st_size > limits.MODEL_FILE_BYTES.value:
        raise ArtefactError(limits.exceeded(limits.MODEL_FILE_BYTES, st.st_size), source=source)
    try:
        fh = open(path, "rb")  # noqa: SIM115 - handed to the caller, which closes it
    except OSError as exc:
        raise ArtefactError(f"cannot open ({exc.strerror}); {expected}", source=source) from None
    return fh, os.fstat(fh.fileno()).st_size


def check_declared(zf: zipfile.ZipFile, layer: str, source: str, *, max_members: int | None = None) -> None:
    """Refuse an archive whose declared member sizes (or count) exceed the limits, before inflating."""
    infos = zf.infolist()
    if max_members is not None and len(infos) > max_members:
        raise ArtefactError(f"{layer}: " + limits.exceeded(limits.MODEL_MEMBERS, len(infos)), source=source)
    total = 0
    for info in infos:
        if info.file_size > limits.MODEL_MEMBER_BYTES.value:
            raise ArtefactError(f"{layer} member {info.filename!r}: "
                                + limits.exceeded(limits.MODEL_MEMBER_BYTES, info.file_size), source=source)
        total += info.file_size
    if total > limits.MODEL_TOTAL_BYTES.value:
        raise ArtefactError(f"{layer}: " + limits.exceeded(limits.MODEL_TOTAL_BYTES, total), source=source)


def read_member(zf: zipfile.ZipFile, info: zipfile.ZipInfo, layer: str, source: str, *, keep: bool = True,
                cap: int | None = None) -> bytes:
    """Inflate one member in chunks, stopping as soon as it exceeds its declared size or ``cap``.

    With ``keep=False`` the bytes are only counted (and CRC-checked by ``zipfile``), not kept.
    """
    cap = min(info.file_size, limits.MODEL_MEMBER_BYTES.value if cap is None else cap)
    out = io.BytesIO() if keep else None
    n = 0
    try:
        with zf.open(info) as member:
            while chunk := member.read(_CHUNK):
                n += len(chunk)
                if n > cap:
                    raise ArtefactError(f"{layer} member {info.filename!r} inflates beyond its declared size "
                                        f"({info.file_size:_} bytes) or the limit ({cap:_}); refusing it",
                                        source=source)
                if out is not None:
                    out.write(chunk)
    except (zipfile.BadZipFile, zipfile.LargeZipFile, OSError, EOFError, ValueError, NotImplementedError) as exc:
        raise ArtefactError(f"{layer} member {info.filename!r} is unreadable ({exc})", source=source) from None
    return out.getvalue() if out is not None else b""


def check_inner_archive(payload: bytes, layer: str, source: str) -> None:
    """Bound the payload's own ZIP (skops): member count, declared and actual sizes, streamed."""
    try:
        with zipfile.ZipFile(io.BytesIO(payload)) as zf:
            check_declared(zf, layer, source, max_members=limits.MODEL_MEMBERS.value)
            for info in zf.infolist():
                read_member(zf, info, layer, source, keep=False)
    except (zipfile.BadZipFile, zipfile.LargeZipFile, OSError, EOFError, ValueError) as exc:
        raise ArtefactError(f"{layer} is not a readable ZIP archive ({exc})", source=source) from None
