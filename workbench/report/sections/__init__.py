"""Report sections: ``<stage>.py`` holds ``info(result, rc) -> Section`` for the stage of that name.

``header.py`` is the exception: ``info(manifest, rc)`` renders the overview from the run manifest.
Modules are imported on demand by :func:`find_section` (never all at once), so a broken section
module breaks only its own part of a report.
"""

from __future__ import annotations

from collections.abc import Callable
from importlib import import_module
from typing import Any


def find_section(stage: str) -> Callable[..., Any] | None:
    """The ``info`` function of stage ``stage``'s section module, or None if there is none.

    Errors raised while importing an existing module propagate (the caller shows them); only a
    module that does not exist gives None.
    """
    if not stage.isidentifier():  # a stage name from a manifest is data: never a dotted path
        return None
    name = f"{__name__}.{stage}"
    try:
        module = import_module(name)
    except ModuleNotFoundError as exc:
        if exc.name == name:
            return None
        raise
    fn = getattr(module, "info", None)
    return fn if callable(fn) else None
