"""The staged runner: order the stage graph, then run (or load from the store) each stage in order.

Domain-free: the runner is handed the stage registry, the dataset and the shared splits
(:class:`workbench.study.Study` loads the one and makes the other); it reads only their
``fingerprint``. The study settings it reads (``name``, ``seed``, ``stages``, ``executor``,
``optuna.storage``, ``source_path``) are duck-typed (:class:`StudySettings`).

Cache key of a stage = SHA-256 of (stage name, stage version, the stage's own code fingerprint
(its module and every workbench module it imports, transitively), the data files it declares it
reads, params, data fingerprint, split fingerprint, upstream keys, seed, library versions). A second run with nothing changed loads
every result from the store; changing one stage's params changes its key and, through the
upstream keys, the keys of its dependants only.
"""

from __future__ import annotations

import graphlib
import inspect
import json
import os
import platform
import time
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol

from workbench.config_errors import _closest
from workbench.engine.atomic import write_atomic
from workbench.engine.connections import open_optuna_storage
from workbench.engine.context import RunContext
from workbench.engine.contracts import check_contracts
from workbench.engine.executor import make_executor
from workbench.engine.fingerprint import code_fingerprint, files_fingerprint, hash_json, library_versions
from workbench.engine.interrupt import CheckingProgress, InterruptGuard
from workbench.engine.progress import Progress
from workbench.engine.stage import StageSpec
from workbench.engine.store import ResultStore
from workbench.errors import ConfigError


class StudySettings(Protocol):
    """What the runner reads of a study's configuration (``workbench.config.StudyConfig`` has it)."""

    name: str
    seed: int
    stages: Mapping[str, Any]
    source_path: str | None


class Fingerprinted(Protocol):
    """A dataset or a split: the runner only needs its content hash (part of every cache key)."""

    fingerprint: str


@dataclass
class StageRecord:
    name: str
    key: str
    cache_hit: bool
    seconds: float


@dataclass
class RunOutcome:
    """What a run produced: results by stage, the manifest written, the context used."""

    results: dict[str, Any]
    records: list[StageRecord]
    manifest: dict[str, Any]
    manifest_path: Path
    context: RunContext | None = field(default=None, repr=False)


def default_workdir() -> Path:
    """``$WORKBENCH_HOME`` or ``./.workbench``."""
    return Path(os.environ.get("WORKBENCH_HOME", ".workbench"))


def stage_order(config: StudySettings, registry: Mapping[str, StageSpec], source: str) -> list[str]:
    """Topological order of the study's stages; errors for missing or circular dependencies and for
    an input whose annotation the upstream's result type does not satisfy (:mod:`~workbench.engine.contracts`)."""
    enabled = list(config.stages)
    graph: dict[str, set[str]] = {}
    for name in enabled:
        spec = registry[name]
        for dep in spec.required:
            if dep not in registry:
                raise ConfigError(f"stage '{name}' declares an input '{dep}' that is no known stage", source=source)
            if dep not in config.stages:
                raise ConfigError(
                    f"stage 'stages.{name}' needs stage '{dep}', which the study does not enable; "
                    f"add 'stages.{dep}: {{}}' to the study file",
                    source=source,
                )
        graph[name] = {d for d in spec.inputs if d in config.stages}
    try:
        order = list(graphlib.TopologicalSorter(graph).static_order())
    except graphlib.CycleError as exc:
        cycle = " -> ".join(exc.args[1])
        raise ConfigError(f"stages form a cycle: {cycle}", source=source) from None
    check_contracts(order, registry, source=source)  # typed edges, checked at graph build
    return order


def _with_upstream(selected: list[str], config: StudySettings, registry: Mapping[str, StageSpec]) -> set[str]:
    needed: set[str] = set()
    todo = list(selected)
    while todo:
        name = todo.pop()
        if name in needed:
            continue
        needed.add(name)
        todo.extend(d for d in registry[name].inputs if d in config.stages)
    return needed


def stage_keys(
    config: StudySettings, order: list[str], registry: Mapping[str, StageSpec], data_fp: str, split_fp: str
) -> dict[str, str]:
    """Cache key of every stage (see module docstring)."""
    # The package-wide source fingerprint is replaced by each stage's own code closure.
    versions = {k: v for k, v in library_versions().items() if k != "workbench_source"}
    keys: dict[str, str] = {}
    for name in order:
        spec = registry[name]
        keys[name] = hash_json(
            {
                "stage": name,
                "version": spec.version,
                "code": _stage_code(spec),
                "reads": files_fingerprint(spec.reads),
                "params": config.stages[name],
                "data": data_fp,
                "splits": split_fp,
                "upstream": {d: keys[d] for d in spec.inputs if d in keys},
                "seed": config.seed,
                "libraries": versions,
            }
        )
    return keys


def _stage_code(spec: StageSpec) -> str:
    source = inspect.getsourcefile(spec.fn)
    return code_fingerprint(spec.fn.__module__, source)


def plan_stages(
    config: StudySettings, registry: Mapping[str, StageSpec], only: list[str] | None = None
) -> tuple[list[str], set[str]]:
    """The stages to visit in order (``only`` those and their upstream) and the selected ones.

    Raises
    ------
    ConfigError
        A missing or circular dependency, or an ``only`` name the study does not enable.
    """
    source = config.source_path or config.name
    order = stage_order(config, registry, source)
    if only:
        unknown = [s for s in only if s not in config.stages]
        if unknown:
            hint = _closest(unknown[0], list(config.stages))
            raise ConfigError(
                f"--stages names '{unknown[0]}', which the study does not enable"
                + (f"; did you mean '{hint}'?" if hint else "")
                + f" Enabled: {', '.join(order)}.",
                source=source,
            )
    selected = set(only) if only else set(order)
    needed = _with_upstream(sorted(selected), config, registry)
    return [s for s in order if s in needed], selected


def run_stages(
    config: StudySettings,
    registry: Mapping[str, StageSpec],
    dataset: Fingerprinted,
    splits: Fingerprinted,
    *,
    only: list[str] | None = None,
    force: bool = False,
    workdir: str | Path | None = None,
    progress: Progress | None = None,
    describe: Mapping[str, Any] | None = None,
) -> RunOutcome:
    """Run a study's stages: every enabled stage (or ``only`` those and their upstream), cached.

    Parameters
    ----------
    config
        The study settings (:class:`StudySettings`).
    registry
        Stage name -> :class:`~workbench.engine.stage.StageSpec`.
    dataset, splits
        The study's dataset and shared folds, handed to every stage through the context.
    only
        Stage names to run (their upstream stages are loaded from the cache or run too).
    force
        Recompute the selected stages even when their results are cached.
    describe
        Extra manifest entries (the study's data and split description, store keys of its
        dataset and folds) written beside the engine's own.
    """
    source = config.source_path or config.name
    workdir = Path(workdir) if workdir is not None else default_workdir()
    progress = progress or Progress()
    order, selected = plan_stages(config, registry, only)

    if config.optuna.storage:
        open_optuna_storage(config.optuna.storage, source=source)
    store = ResultStore(workdir / "cache")
    store.clean_tmp()
    t_start = time.perf_counter()
    # Ctrl-C stops the run at the next progress tick even where a library swallowed it, and no
    # result computed under an interrupt is stored (engine/interrupt.py).
    with InterruptGuard() as guard:
        return _run(config, registry, order, selected, force, workdir, CheckingProgress(progress, guard), dataset,
                    splits, store, guard, t_start, dict(describe or {}))


def _run(config, registry, order, selected, force, workdir, progress, dataset, splits, store, guard, t_start,
         describe) -> RunOutcome:
    """The body of :func:`run_stages` (under its interrupt guard)."""
    keys = stage_keys(config, order, registry, dataset.fingerprint, splits.fingerprint)

    results: dict[str, Any] = {}
    records: list[StageRecord] = []
    executor = None
    ctx: RunContext | None = None
    progress.begin_study(config.name, list(order))
    try:
        for name in order:
            spec = registry[name]
            key = keys[name]
            t0 = time.perf_counter()
            if not (force and name in selected):
                try:
                    results[name] = store.get(key)
                    records.append(StageRecord(name, key, True, time.perf_counter() - t0))
                    progress.stage_finished(name, cached=True, seconds=records[-1].seconds)
                    continue
                except KeyError:
                    pass
            if ctx is None:
                executor = make_executor(config.executor)
                ctx = RunContext(
                    config=config,
                    dataset=dataset,
                    splits=splits,
                    seed=config.seed,
                    executor=executor,
                    progress=progress,
                    workdir=workdir,
                )
            inputs = {d: results[d] for d in spec.inputs if d in results}
            with progress.task(f"stage {name}", total=None):
                result = spec.fn(ctx, config.stages[name], **inputs)
            guard.check()
            seconds = time.perf_counter() - t0
            store.put(key, result, {"stage": name, "study": config.name, "seconds": seconds})
            results[name] = result
            records.append(StageRecord(name, key, False, seconds))
            progress.stage_finished(name, cached=False, seconds=seconds)
    finally:
        if executor is not None:
            executor.close()

    manifest = {
        "study": config.name,
        "study_file": config.source_path,
        "config": config.model_dump(mode="json", exclude={"source_path"}),
        "seed": config.seed,
        "libraries": library_versions(),
        "python": platform.python_version(),
        **describe,
        "stages": [
            {"name": r.name, "key": r.key, "cache_hit": r.cache_hit, "seconds": round(r.seconds, 4),
             "section": registry[r.name].section or r.name} for r in records
        ],
        "total_seconds": round(time.perf_counter() - t_start, 4),
        "finished": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
    }
    manifest_path = write_manifest(workdir, config.name, manifest)
    context = RunContext(config=config, dataset=dataset, splits=splits, seed=config.seed, workdir=workdir)
    return RunOutcome(results, records, manifest, manifest_path, context)


def write_manifest(workdir: Path, study: str, manifest: dict[str, Any]) -> Path:
    """Write the run manifest (JSON) atomically; ``latest.json`` points at the newest run."""
    folder = workdir / "runs" / study
    folder.mkdir(parents=True, exist_ok=True)
    stamp = time.strftime("%Y%m%d-%H%M%S") + f"-{os.getpid()}"
    path = folder / f"{stamp}.json"
    text = json.dumps(manifest, indent=1, default=str)
    for target in (path, folder / "latest.json"):
        write_atomic(target, text)
    return path


def load_latest_manifest(workdir: Path, study: str) -> dict[str, Any] | None:
    """The manifest of the study's latest run, or None (no run, or an unreadable file)."""
    path = workdir / "runs" / study / "latest.json"
    try:
        return json.loads(path.read_text())
    except (OSError, ValueError):
        return None
