"""Study-file values that a library would otherwise reject late, deep inside a run.

Each check runs in the schema (:mod:`workbench.config`), so ``workbench validate`` refuses the
value with exit 2 and one paragraph instead of a traceback minutes into a run:

* seeds: NumPy's ``SeedSequence``/``RandomState`` take 0 .. 2**32-1; ``true`` is not a seed;
* ``executor.n_jobs``: joblib refuses 0;
* ``executor.address``: ``local`` or ``[scheme://]host:port`` with a scheme Dask knows;
* ``optuna.storage``: a SQLAlchemy URL whose dialect SQLAlchemy knows and whose driver is
  installed (whether the database can be *opened* is checked at validate time by
  :func:`workbench.engine.connections.open_optuna_storage`).

Every check raises ``ValueError`` with the message pydantic turns into the key's error.
"""

from __future__ import annotations

from typing import Annotated
from urllib.parse import urlsplit

from pydantic import AfterValidator, BeforeValidator

SEED_MAX = 2**32 - 1
DASK_SCHEMES = ("tcp", "tls", "ws", "wss", "ucx", "inproc")


def _not_bool(v: object) -> object:
    if isinstance(v, bool):
        raise ValueError(f"a seed must be an integer in 0..{SEED_MAX}, got the boolean {v!r}")
    return v


def _seed_range(v: int) -> int:
    if not 0 <= v <= SEED_MAX:
        raise ValueError(f"a seed must be an integer in 0..{SEED_MAX} (the range NumPy accepts), got {v}")
    return v


#: A random seed: an integer NumPy accepts (0 .. 2**32-1), not a boolean.
Seed = Annotated[int, BeforeValidator(_not_bool), AfterValidator(_seed_range)]


def check_n_jobs(n_jobs: int) -> int:
    """``n_jobs`` as joblib takes it: a positive count, or negative for "all cores but |n|-1"; never 0."""
    if isinstance(n_jobs, bool) or n_jobs == 0:
        raise ValueError(f"executor.n_jobs must be a positive number of processes or -1 for all cores, got {n_jobs!r}")
    return n_jobs


def check_dask_address(address: str) -> str:
    """``local`` or ``[scheme://]host:port`` (scheme one of :data:`DASK_SCHEMES`, port 1..65535)."""
    expected = ("expected 'local' or a Dask scheduler address 'tcp://host:port' "
                f"(schemes: {', '.join(DASK_SCHEMES)})")
    if address == "local":
        return address
    if not address or address != address.strip() or any(not c.isprintable() for c in address):
        raise ValueError(f"executor.address {address!r}: {expected}")
    text = address if "://" in address else f"tcp://{address}"
    try:
        parts = urlsplit(text)
        port = parts.port
    except ValueError as exc:
        raise ValueError(f"executor.address {address!r}: {exc}; {expected}") from None
    if parts.scheme not in DASK_SCHEMES:
        raise ValueError(f"executor.address {address!r}: unknown scheme {parts.scheme!r}; {expected}")
    if parts.scheme == "inproc":
        return address
    if not parts.hostname or port is None or not 1 <= port <= 65535 or parts.path not in ("", "/") \
            or parts.query or parts.fragment or parts.username:
        raise ValueError(f"executor.address {address!r}: needs a host and a port 1-65535; {expected}")
    return address


def check_optuna_url(url: str) -> str:
    """A SQLAlchemy URL with a known dialect and an installed driver (no connection is made)."""
    from sqlalchemy.engine import make_url
    from sqlalchemy.exc import ArgumentError, NoSuchModuleError

    hint = "expected a SQLAlchemy URL such as 'sqlite:///optuna.db' or 'postgresql://user@host/db'"
    try:
        parsed = make_url(url)
    except ArgumentError:
        raise ValueError(f"optuna.storage {url!r} is not a database URL; {hint}") from None
    try:
        dialect = parsed.get_dialect()
    except NoSuchModuleError:
        raise ValueError(f"optuna.storage {url!r}: unknown database scheme {parsed.drivername!r}; {hint}") from None
    try:
        dialect.import_dbapi()
    except ImportError as exc:
        raise ValueError(f"optuna.storage {url!r}: the database driver for {parsed.drivername!r} is not "
                         f"installed ({exc}); install it or use sqlite") from None
    if parsed.get_backend_name() == "sqlite" and parsed.database in (None, "", ":memory:"):
        raise ValueError(f"optuna.storage {url!r}: an in-memory SQLite database does not persist trials "
                         "(resuming and parallel workers need a file); give a path, 'sqlite:///file.db'")
    return url
