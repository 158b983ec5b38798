"""The built-in stages, one per module. ``REGISTRY`` maps stage name -> StageSpec.

Every module in this package that defines a module-level ``STAGE`` (a
:class:`~workbench.engine.stage.StageSpec`) is registered; adding a stage is adding a file.
"""

from __future__ import annotations

import pkgutil
from importlib import import_module

from workbench.engine.stage import StageSpec


def _discover() -> dict[str, StageSpec]:
    registry: dict[str, StageSpec] = {}
    for info in sorted(pkgutil.iter_modules(__path__), key=lambda m: m.name):
        if info.name.startswith("_"):
            continue
        spec = getattr(import_module(f"{__name__}.{info.name}"), "STAGE", None)
        if isinstance(spec, StageSpec):
            if spec.name in registry:
                raise RuntimeError(f"two stage modules define the stage name {spec.name!r}")
            registry[spec.name] = spec
    return registry


REGISTRY: dict[str, StageSpec] = _discover()
