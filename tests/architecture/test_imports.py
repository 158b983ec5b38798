"""The package's import graph: no cycle, and no import of a higher layer from a lower one.

Walks every module of ``workbench`` with :mod:`ast` (module-level *and* function-level
imports; imports under ``if TYPE_CHECKING:`` are annotations only and are skipped) and checks
the layer map of ``DESIGN.md`` ("imports point down only"). A function-level import counts like
a module-level one, so a late import cannot hide a cycle.
"""

from __future__ import annotations

import ast
import graphlib
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[2] / "workbench"

#: Layer of each top-level module or sub-package of ``workbench`` (higher imports lower only;
#: equal layers may import each other as long as no module-level cycle forms).
LAYERS: dict[str, int] = {
    # foundation: errors and the bounds every reader shares
    "workbench": 0, "errors": 0, "limits": 0, "file_kind": 0, "config_errors": 0,
    # pure numerics
    "stats": 1, "geometry": 1,
    # the domain-free engine (stage protocol, runner, store, executor, seeds, progress)
    "engine": 2,
    # models and the simulators
    "estimators": 3, "selection": 3, "sim": 4,
    # schema, readers, features, labels, splits; the study file's schema
    "data": 5, "config": 5, "config_bags": 5, "config_values": 5, "config_sources": 5, "study_yaml": 5,
    # the cross-validation loop and the model zoo shared by stages
    "evaluation": 6,
    # one file per stage
    "stages": 7,
    # open / run / reopen a study; render; export, predict, stream
    "study": 8, "study_init": 8, "report": 8, "deploy": 8,
    # the command line
    "cli": 9, "__main__": 9, "commands": 9,
}


def _modules() -> dict[str, Path]:
    out = {}
    for path in PACKAGE.rglob("*.py"):
        parts = list(path.relative_to(PACKAGE.parent).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = path
    return out


MODULES = _modules()


def _resolve(name: str) -> str | None:
    while name and name not in MODULES:
        name = name.rpartition(".")[0]
    return name or None


def _type_checking_nodes(tree: ast.AST) -> set[int]:
    skip: set[int] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
            skip.update(id(n) for stmt in node.body for n in ast.walk(stmt))
    return skip


def imports_of(module: str) -> set[tuple[str, int]]:
    """(imported workbench module, line) for every import in ``module`` outside TYPE_CHECKING."""
    path = MODULES[module]
    tree = ast.parse(path.read_text(encoding="utf-8"))
    package = module if path.name == "__init__.py" else module.rpartition(".")[0]
    skip = _type_checking_nodes(tree)
    found: set[tuple[str, int]] = set()
    for node in ast.walk(tree):
        if id(node) in skip:
            continue
        names: list[str] = []
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join(anchor + ([node.module] if node.module else []))
            # ``from pkg import mod`` imports the submodule when there is one
            names = [f"{base}.{a.name}" if f"{base}.{a.name}" in MODULES else base for a in node.names]
        for name in names:
            target = _resolve(name) if name.startswith("workbench") else None
            if target and target != module:
                found.add((target, node.lineno))
    return found


def layer_of(module: str) -> int:
    parts = module.split(".")
    key = parts[1] if len(parts) > 1 else parts[0]
    if key not in LAYERS:
        raise KeyError(f"{module}: no layer for '{key}' in LAYERS (tests/architecture/test_imports.py)")
    return LAYERS[key]


GRAPH = {m: imports_of(m) for m in MODULES}


def test_every_module_has_a_layer():
    for module in MODULES:
        layer_of(module)


def test_no_import_of_a_higher_layer():
    bad = [
        f"{m} (layer {layer_of(m)}) imports {t} (layer {layer_of(t)}) at line {line}"
        for m, edges in GRAPH.items() for t, line in sorted(edges) if layer_of(t) > layer_of(m)
    ]
    assert not bad, "imports pointing up the layers:\n" + "\n".join(bad)


def _package_parents(module: str) -> set[str]:
    # importing a.b.c runs a/__init__ and a/b/__init__: an edge to each parent package
    parts = module.split(".")
    return {".".join(parts[:i]) for i in range(1, len(parts))} & set(MODULES)


def test_no_import_cycle():
    graph = {m: {t for t, _ in edges} for m, edges in GRAPH.items()}
    try:
        graphlib.TopologicalSorter(graph).prepare()
    except graphlib.CycleError as exc:
        pytest.fail("import cycle: " + " -> ".join(exc.args[1]))


def test_the_walk_sees_function_level_imports(tmp_path):
    # the checker itself: a late import is an edge like any other
    src = "def f():\n    from workbench.stages import REGISTRY\n"
    tree = ast.parse(src)
    assert any(isinstance(n, ast.ImportFrom) and n.module == "workbench.stages" for n in ast.walk(tree))
    assert ("workbench.stages", 2) in {(t, ln) for t, ln in _edges_of_source(src, "workbench.engine.runner")}


def _edges_of_source(src: str, module: str) -> set[tuple[str, int]]:
    path = MODULES[module]
    saved = path.read_text(encoding="utf-8")
    try:
        MODULES[module] = _Fake(src)  # type: ignore[assignment]
        return imports_of(module)
    finally:
        MODULES[module] = path
        assert path.read_text(encoding="utf-8") == saved


class _Fake:
    name = "fake.py"

    def __init__(self, text: str) -> None:
        self._text = text

    def read_text(self, encoding: str = "utf-8") -> str:
        return self._text
