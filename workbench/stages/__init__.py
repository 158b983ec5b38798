"""The built-in stages, one per module. ``REGISTRY`` maps stage name -> StageSpec."""

from __future__ import annotations

from importlib import import_module

from workbench.engine.stage import StageSpec

#: Modules that each define one stage as a module-level ``STAGE`` (a StageSpec).
_MODULES: tuple[str, ...] = ()


def _load() -> dict[str, StageSpec]:
    registry: dict[str, StageSpec] = {}
    for mod in _MODULES:
        spec = import_module(f"workbench.stages.{mod}").STAGE
        registry[spec.name] = spec
    return registry


REGISTRY: dict[str, StageSpec] = _load()
