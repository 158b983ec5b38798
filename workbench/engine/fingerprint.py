"""Stable content hashes: cache keys, data fingerprints, library versions."""

from __future__ import annotations

import ast
import hashlib
import importlib.util
import json
from collections.abc import Iterable
from functools import lru_cache
from importlib import metadata
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from pydantic import BaseModel

#: Libraries whose version changes what a stage computes; part of every cache key.
TRACKED_LIBRARIES = ("workbench", "numpy", "scipy", "pandas", "scikit-learn", "scikit-learn-intelex", "optuna",
                     "statsmodels")


#: Parts of the package that cannot change a computed result (rendering, CLI, deployment).
_PRESENTATION = ("report", "deploy", "cli.py", "commands", "__main__.py")


@lru_cache(maxsize=1)
def source_fingerprint() -> str:
    """SHA-256 of the workbench's own computing code (every ``.py`` except presentation parts).

    Part of every cache key: a release that changes how data is simulated or a model is scored
    must not reuse results computed by the old code, even if the stage author forgot to bump a
    stage ``version``. Report, CLI and deployment code are excluded, so re-styling a report does
    not invalidate results.
    """
    root = Path(__file__).resolve().parents[1]
    h = hashlib.sha256()
    for path in sorted(root.rglob("*.py")):
        rel = path.relative_to(root)
        if rel.parts[0] in _PRESENTATION:
            continue
        h.update(str(rel).encode() + b"\0" + path.read_bytes() + b"\0")
    return h.hexdigest()


_PACKAGE_ROOT = Path(__file__).resolve().parents[1]


def _module_path(name: str, root: Path) -> Path | None:
    """File of module ``name`` inside the package at ``root`` (``root.name`` is the package)."""
    parts = name.split(".")
    if parts[0] != root.name:
        return None
    base = root.joinpath(*parts[1:])
    for candidate in (base.with_suffix(".py"), base / "__init__.py"):
        if candidate.is_file():
            return candidate
    return None


def _imported_names(path: Path, module: str) -> set[str]:
    """Every module name ``path`` imports (at any depth, functions included), made absolute.

    Parsed once per file version in a process (:func:`_parsed_imports`, keyed by path, size and
    modification time): the stages of a study share most of their closure, and a ``run-all`` of
    several studies walks the same files again for every stage.
    """
    try:
        st = path.stat()
        stamp = (st.st_size, st.st_mtime_ns)
    except OSError:
        stamp = None
    return set(_parsed_imports(path, module, stamp))


@lru_cache(maxsize=4096)
def _parsed_imports(path: Path, module: str, stamp: tuple[int, int] | None) -> frozenset[str]:
    """The body of :func:`_imported_names` (``stamp`` is part of the cache key only)."""
    tree = ast.parse(path.read_bytes(), filename=str(path))
    is_package = path.name == "__init__.py"
    package = module if is_package else module.rpartition(".")[0]
    names: set[str] = set()
    for node in _statements(tree):
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                anchor = package.split(".")
                anchor = anchor[: len(anchor) - (node.level - 1)] if node.level > 1 else anchor
                base = ".".join(anchor + ([node.module] if node.module else []))
            else:
                base = node.module or ""
            names.add(base)
            # ``from pkg import sub`` may import a submodule rather than a name.
            names.update(f"{base}.{alias.name}" for alias in node.names)
    return frozenset(names)


def _statements(tree: ast.AST):
    """Every statement of ``tree`` at any depth (the nodes ``ast.walk`` yields, less expressions).

    An import is a statement, and a statement is nested only in statements, exception handlers
    and match cases, never in an expression (a lambda holds none): expressions, most of a tree's
    nodes, are not descended into.
    """
    todo = [tree]
    while todo:
        node = todo.pop()
        yield node
        todo.extend(child for child in ast.iter_child_nodes(node) if not isinstance(child, ast.expr))


def code_closure(module: str, source: Path | None = None, root: Path = _PACKAGE_ROOT) -> list[Path]:
    """Source files a module's code depends on: its own file plus, transitively, every module of
    the package at ``root`` it imports (presentation parts excluded, see :data:`_PRESENTATION`).

    Followed statically from the ``import`` statements (``ast``), so importing a module is not
    needed; a package's ``__init__`` is included only where it is imported by name (``from
    workbench.stats import x``), not for every submodule below it, so one stage's closure does not
    swallow the whole stage registry.
    """
    start = source if source is not None else _module_path(module, root)
    if start is None:
        spec = importlib.util.find_spec(module)
        start = Path(spec.origin) if spec is not None and spec.origin else None
    if start is None:
        raise ValueError(f"cannot find the source of module {module!r}")
    seen: dict[Path, str] = {start.resolve(): module}
    todo = [(start.resolve(), module)]
    while todo:
        path, name = todo.pop()
        for target, imported in _import_targets(path, name, root):
            if target not in seen:
                seen[target] = imported
                todo.append((target, imported))
    return sorted(seen)


def _import_targets(path: Path, module: str, root: Path) -> tuple[tuple[Path, str], ...]:
    """The package files (not presentation parts) that ``path`` imports, with their module names.

    Memoised per file version, like :func:`_parsed_imports`: every stage's closure walks mostly
    the same files, and resolving each imported name to a file is a few ``stat`` calls.
    """
    try:
        st = path.stat()
        stamp = (st.st_size, st.st_mtime_ns)
    except OSError:
        stamp = None
    return _resolved_imports(path, module, root, stamp)


@lru_cache(maxsize=4096)
def _resolved_imports(path: Path, module: str, root: Path, stamp: tuple[int, int] | None
                      ) -> tuple[tuple[Path, str], ...]:
    """The body of :func:`_import_targets` (``stamp`` is part of the cache key only)."""
    out: dict[Path, str] = {}
    for imported in sorted(_parsed_imports(path, module, stamp)):
        target = _module_path(imported, root)
        if target is None:
            continue
        target = target.resolve()
        if target.relative_to(root).parts[0] in _PRESENTATION:
            continue
        out.setdefault(target, imported)
    return tuple(out.items())


@lru_cache(maxsize=256)
def code_fingerprint(module: str, source: str | None = None) -> str:
    """SHA-256 of the files in :func:`code_closure` of ``module`` (their paths and bytes).

    Part of a stage's cache key instead of the whole package's fingerprint: editing the tuning
    stage reruns tuning and its dependants, not EDA.
    """
    h = hashlib.sha256()
    for path in code_closure(module, Path(source) if source else None):
        try:
            label = str(path.relative_to(_PACKAGE_ROOT.parent))
        except ValueError:
            label = path.name
        h.update(label.encode() + b"\0" + path.read_bytes() + b"\0")
    return h.hexdigest()


def files_fingerprint(paths: Iterable[str | Path]) -> str:
    """SHA-256 of data files a stage reads besides the dataset (name and bytes; a missing file
    hashes as missing, so creating it later changes the key too)."""
    h = hashlib.sha256()
    for p in sorted(Path(p) for p in paths):
        h.update(p.name.encode() + b"\0")
        h.update(p.read_bytes() if p.is_file() else b"<missing>")
        h.update(b"\0")
    return h.hexdigest()


def library_versions() -> dict[str, str]:
    """Installed versions of the libraries in :data:`TRACKED_LIBRARIES` and the source fingerprint.

    Read once per process (a fresh dict each call): ``importlib.metadata`` scans the environment's
    distributions on every lookup, and every stage key, manifest and model file asks.
    """
    return dict(_library_versions())


@lru_cache(maxsize=1)
def _library_versions() -> dict[str, str]:
    out = {"workbench_source": source_fingerprint()[:16]}
    for name in TRACKED_LIBRARIES:
        dist = "slip-workbench" if name == "workbench" else name
        try:
            out[name] = metadata.version(dist)
        except metadata.PackageNotFoundError:
            out[name] = "absent"
    return out


def _canonical(value: Any) -> Any:
    if isinstance(value, BaseModel):
        return _canonical(value.model_dump(mode="json"))
    if isinstance(value, dict):
        return {str(k): _canonical(v) for k, v in sorted(value.items(), key=lambda kv: str(kv[0]))}
    if isinstance(value, list | tuple):
        return [_canonical(v) for v in value]
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, float) and value != value:
        return "NaN"
    return value


def hash_json(value: Any) -> str:
    """SHA-256 of the canonical JSON form of ``value`` (sorted keys, models dumped)."""
    text = json.dumps(_canonical(value), sort_keys=True, separators=(",", ":"), default=str)
    return hashlib.sha256(text.encode()).hexdigest()


def hash_frame(frame: pd.DataFrame) -> str:
    """SHA-256 of a DataFrame's content, column names and dtypes (order-sensitive)."""
    h = hashlib.sha256()
    h.update(json.dumps([[str(c), str(t)] for c, t in frame.dtypes.items()]).encode())
    h.update(pd.util.hash_pandas_object(frame, index=True).to_numpy().tobytes())
    return h.hexdigest()


def hash_arrays(*arrays: np.ndarray) -> str:
    h = hashlib.sha256()
    for a in arrays:
        a = np.ascontiguousarray(a)
        h.update(str(a.dtype).encode() + str(a.shape).encode())
        h.update(a.tobytes() if a.dtype != object else json.dumps(a.tolist(), default=str).encode())
    return h.hexdigest()
