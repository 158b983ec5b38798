"""Fail-fast checks of the external services a study names: a Dask scheduler, an Optuna database.

Both run at ``workbench validate`` and at the start of a run, so a wrong address or URL is one
:class:`~workbench.errors.ConfigError` within seconds instead of a hang or a traceback deep in a
stage:

* :func:`probe_dask_scheduler` opens a TCP connection with a short timeout and checks that the
  peer speaks the Dask comm protocol: a Dask scheduler sends its handshake message first,
  unprompted, framed by ``distributed``'s 8-byte little-endian frame-count header. A port that
  accepts but stays silent (an HTTP dashboard waits for a request) or answers with bytes that are
  not such a frame (an HTTP/SSH banner) is refused *before* ``distributed`` reads it -- which
  would otherwise wait for minutes or take a text banner for an exabyte frame length.
* :func:`open_optuna_storage` opens the storage with Optuna (creating its schema), so an
  unreachable server, a missing driver or an unwritable SQLite path fails at validate time.
"""

from __future__ import annotations

import socket
import struct
from pathlib import Path
from urllib.parse import urlsplit

from workbench.errors import ConfigError

#: Seconds to connect and to wait for the scheduler's first bytes.
DASK_TIMEOUT_S = 5.0
_MAX_FRAMES = 1 << 16


def _host_port(address: str) -> tuple[str, int] | None:
    parts = urlsplit(address if "://" in address else f"tcp://{address}")
    if parts.scheme not in ("tcp", "tls"):
        return None  # ws/ucx/inproc: left to distributed (with its own timeout)
    return parts.hostname or "", int(parts.port or 0)


def probe_dask_scheduler(address: str, *, timeout: float = DASK_TIMEOUT_S, source: str | None = None) -> None:
    """Raise :class:`ConfigError` unless ``address`` answers like a Dask scheduler within ``timeout``."""
    if address == "local":
        return
    hp = _host_port(address)
    if hp is None:
        return
    host, port = hp
    where = "executor.address"
    try:
        sock = socket.create_connection((host, port), timeout=timeout)
    except TimeoutError:
        raise ConfigError(f"{where}: no answer from {address!r} within {timeout:g} s (unroutable host or a "
                          "firewall?); start the scheduler or fix the address", source=source) from None
    except OSError as exc:
        raise ConfigError(f"{where}: cannot reach the Dask scheduler at {address!r} ({exc.strerror or exc})",
                          source=source) from None
    with sock:
        if address.startswith("tls://"):
            return  # the TLS handshake comes first; distributed checks the rest
        sock.settimeout(timeout)
        head = b""
        try:
            while len(head) < 8:
                chunk = sock.recv(8 - len(head))
                if not chunk:
                    break
                head += chunk
        except TimeoutError:
            raise ConfigError(f"{where}: {address!r} accepted the connection but sent no Dask handshake within "
                              f"{timeout:g} s; it is not a Dask scheduler (a dashboard or another service? the "
                              "scheduler's port is usually 8786)", source=source) from None
        except OSError as exc:
            raise ConfigError(f"{where}: the connection to {address!r} failed ({exc.strerror or exc})",
                              source=source) from None
    if len(head) < 8:
        raise ConfigError(f"{where}: {address!r} closed the connection without a Dask handshake; it is not a "
                          "Dask scheduler", source=source)
    (n_frames,) = struct.unpack("<Q", head)
    if not 0 < n_frames <= _MAX_FRAMES:
        shown = head.decode("ascii", "replace")
        raise ConfigError(f"{where}: {address!r} answered {shown!r}, which is not the Dask protocol; it is not a "
                          "Dask scheduler (the scheduler's port is usually 8786)", source=source)


def open_optuna_storage(url: str, *, source: str | None = None) -> None:
    """Open ``url`` with Optuna's RDB storage (creating the schema) or raise :class:`ConfigError`."""
    import optuna
    from sqlalchemy.engine import make_url

    try:
        parsed = make_url(url)
        if parsed.get_backend_name() == "sqlite" and parsed.database:
            folder = Path(parsed.database).expanduser().resolve().parent
            if not folder.is_dir():
                raise ConfigError(f"optuna.storage {url!r}: the folder {str(folder)!r} of the SQLite file does not "
                                  "exist; create it or fix the path", source=source)
        optuna.logging.set_verbosity(optuna.logging.WARNING)
        storage = optuna.storages.RDBStorage(url, engine_kwargs=_engine_kwargs(parsed))
        storage.remove_session()
        storage.engine.dispose()
    except ConfigError:
        raise
    except Exception as exc:  # noqa: BLE001 - SQLAlchemy/driver errors of every kind mean "cannot open"
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise ConfigError(f"optuna.storage {url!r}: cannot open the database ({first[:300]})", source=source) from None


def _engine_kwargs(parsed) -> dict:
    """A short connect timeout for server databases (SQLite needs none)."""
    backend = parsed.get_backend_name()
    if backend == "postgresql":
        return {"connect_args": {"connect_timeout": 5}}
    if backend == "mysql":
        return {"connect_args": {"connect_timeout": 5}}
    return {}


def check_connections(config, *, source: str | None = None) -> None:
    """Every external service the study names, checked now (``workbench validate``, start of a run).

    A Dask scheduler address (``executor.backend: dask``, not ``local``) is probed; an explicit
    ``optuna.storage`` URL is opened (its schema created).
    """
    if config.executor.backend == "dask" and config.executor.address:
        probe_dask_scheduler(config.executor.address, source=source)
    if config.optuna.storage:
        open_optuna_storage(config.optuna.storage, source=source)
