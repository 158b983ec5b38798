"""Where independent fits run: joblib on this machine (default) or a Dask cluster.

Stages call :meth:`Executor.map` with a top-level function and a list of work items; the
results come back in item order, so a run is identical whatever the backend or worker count
(every work item carries its own seed: seeds belong to fits, not to processes).
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Sequence
from typing import Any

from joblib import Parallel, delayed

from workbench.engine.connections import DASK_TIMEOUT_S, probe_dask_scheduler
from workbench.errors import ConfigError


class Executor:
    """Base: run ``fn`` over ``items`` and return the results in order."""

    backend = "serial"
    n_workers = 1

    def map(self, fn: Callable[[Any], Any], items: Iterable[Any], on_done: Callable[[], None] | None = None) -> list[Any]:
        out = []
        for item in items:
            out.append(fn(item))
            if on_done:
                on_done()
        return out

    def close(self) -> None:
        pass

    def __enter__(self) -> Executor:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


class SerialExecutor(Executor):
    pass


class JoblibExecutor(Executor):
    """joblib's loky process pool; large numpy inputs are memory-mapped, not copied."""

    backend = "joblib"

    def __init__(self, n_jobs: int = -1):
        import os

        self.n_jobs = n_jobs
        self.n_workers = (os.cpu_count() or 1) if n_jobs == -1 else max(1, n_jobs)

    def map(self, fn, items, on_done=None):
        items = list(items)
        # A single item still goes to a worker when the study asked for a pool: loky caps each
        # worker's BLAS/OpenMP threads (cpu_count // n_jobs), while in this process an OpenMP
        # learner (e.g. HistGradientBoosting) spins on every core and, on a loaded machine, ran
        # ~8x slower than in a worker (measured: 253 s vs 32 s for one fit on BorealTC windows).
        if self.n_jobs == 1 or not items:
            return super().map(fn, items, on_done)
        out = []
        # return_as="generator" keeps order and lets the progress bar advance as results arrive.
        for result in Parallel(n_jobs=self.n_jobs, return_as="generator")(delayed(fn)(i) for i in items):
            out.append(result)
            if on_done:
                on_done()
        return out


class DaskExecutor(Executor):
    """A ``distributed`` client: an existing scheduler (``tcp://…``) or a LocalCluster (``local``)."""

    backend = "dask"

    def __init__(self, address: str, n_workers: int = 2):
        try:
            from distributed import Client, LocalCluster
        except ImportError as exc:  # pragma: no cover - distributed is a base dependency
            raise ConfigError(f"executor.backend 'dask' needs the 'distributed' package ({exc})") from None
        self._cluster = None
        try:
            if address == "local":
                self._cluster = LocalCluster(
                    n_workers=n_workers, threads_per_worker=1, processes=True, dashboard_address=None
                )
                self.client = Client(self._cluster)
            else:
                # Fail fast: a silent port or a non-Dask service is refused before distributed reads
                # from it (it would wait for minutes, or take a text banner for a frame length).
                probe_dask_scheduler(address)
                self.client = Client(address, timeout=f"{DASK_TIMEOUT_S:g}s")
        except (OSError, TimeoutError) as exc:
            raise ConfigError(f"executor.address: cannot reach the Dask scheduler at {address!r} ({exc})") from None
        self.n_workers = len(self.client.scheduler_info().get("workers", {})) or n_workers

    #: numpy fields of a dataclass work item at least this large are scattered once, not pickled per item.
    scatter_bytes = 1 << 18

    def map(self, fn, items, on_done=None):
        from distributed import as_completed

        items: Sequence[Any] = list(items)
        stripped, shared = _strip_arrays(items, self.scatter_bytes)
        if shared:
            # Each large array (e.g. the feature matrix every fold job refers to) travels to the
            # workers once, instead of once per work item through the scheduler.
            keys = list(shared)
            scattered = dict(zip(keys, self.client.scatter([shared[k] for k in keys], broadcast=False), strict=True))
            futures = [
                self.client.submit(_call_with_arrays, fn, item, {name: scattered[k] for name, k in refs.items()},
                                   pure=False)
                for item, refs in stripped
            ]
        else:
            futures = self.client.map(fn, items, pure=False)
        index = {f.key: i for i, f in enumerate(futures)}
        out: list[Any] = [None] * len(items)
        for fut in as_completed(futures):
            out[index[fut.key]] = fut.result()
            if on_done:
                on_done()
        return out

    def close(self) -> None:
        self.client.close()
        if self._cluster is not None:
            self._cluster.close()


def _strip_arrays(items: Sequence[Any], min_bytes: int) -> tuple[list[tuple[Any, dict[str, int]]], dict[int, Any]]:
    """Dataclass items with their large numpy fields set to None, plus those arrays by identity.

    Returns ``([(item_without_arrays, {field: array_id})], {array_id: array})``; empty ``shared``
    when no item has such a field (then the items are sent as they are).
    """
    import dataclasses

    import numpy as np

    shared: dict[int, Any] = {}
    out: list[tuple[Any, dict[str, int]]] = []
    for item in items:
        refs: dict[str, int] = {}
        if dataclasses.is_dataclass(item) and not isinstance(item, type):
            for f in dataclasses.fields(item):
                v = getattr(item, f.name)
                if isinstance(v, np.ndarray) and v.nbytes >= min_bytes:
                    shared.setdefault(id(v), v)
                    refs[f.name] = id(v)
        out.append((dataclasses.replace(item, **dict.fromkeys(refs)) if refs else item, refs))
    return out, shared


def _call_with_arrays(fn: Callable[[Any], Any], item: Any, arrays: dict[str, Any]) -> Any:
    """Worker side of :meth:`DaskExecutor.map`: put the scattered arrays back into the item and call ``fn``."""
    import dataclasses

    return fn(dataclasses.replace(item, **arrays) if arrays else item)


def make_executor(config: Any) -> Executor:
    """Build the executor a study asks for (``executor:`` section of the study file)."""
    if config.backend == "dask":
        return DaskExecutor(config.address, n_workers=config.n_workers)
    return JoblibExecutor(config.n_jobs)
