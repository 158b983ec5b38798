"""The Stage protocol: one stage = one function with typed params and inputs declared by signature.

A stage is a plain function::

    @stage("baselines", version=1, params=BaselinesParams)
    def baselines(ctx: RunContext, params: BaselinesParams, *, filter_selection: FilterResult | None = None):
        ...

Keyword-only arguments after ``*`` name the upstream stages whose results it consumes. An
argument with a default (``None``) is an optional input: it is passed when that stage is part of
the study, otherwise the default. No string wiring: the graph is read from the signature.
A stage does no I/O of its own; it receives data (``ctx.dataset``) and returns a result.
"""

from __future__ import annotations

import inspect
import typing
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from pydantic import BaseModel, ConfigDict


class StageParams(BaseModel):
    """Base of every stage's parameters: strict (unknown key -> error) and immutable."""

    model_config = ConfigDict(extra="forbid", frozen=True, protected_namespaces=())


@dataclass(frozen=True)
class StageSpec:
    """A registered stage: name, code version, params model, the function and its declared inputs."""

    name: str
    version: int
    Params: type[StageParams]
    fn: Callable[..., Any]
    required: tuple[str, ...] = field(default=())
    optional: tuple[str, ...] = field(default=())
    description: str = ""
    reads: tuple[Path, ...] = field(default=())
    input_types: Mapping[str, Any] = field(default_factory=dict)
    """Input name -> its annotation (what the stage reads of that upstream; checked at validate)."""
    result_type: Any = None
    """The stage function's return annotation (None when undeclared)."""
    section: str = ""
    """Key of the report section that renders this stage's result (``workbench.report.sections.SECTIONS``)."""

    @property
    def inputs(self) -> tuple[str, ...]:
        return self.required + self.optional

    def __call__(self, ctx: Any, params: StageParams | None = None, **inputs: Any) -> Any:
        """Run the stage directly (tests, notebooks): ``STAGE(ctx, Params(...), upstream=result)``."""
        return self.fn(ctx, params if params is not None else self.Params(), **inputs)


def inputs_of(fn: Callable[..., Any]) -> tuple[tuple[str, ...], tuple[str, ...]]:
    """Required and optional upstream stage names from a stage function's keyword-only args."""
    required, optional = [], []
    for p in inspect.signature(fn).parameters.values():
        if p.kind is inspect.Parameter.KEYWORD_ONLY:
            (required if p.default is inspect.Parameter.empty else optional).append(p.name)
    return tuple(required), tuple(optional)


def annotations_of(fn: Callable[..., Any]) -> tuple[dict[str, Any], Any]:
    """The annotations of a stage function's keyword-only inputs and its return type, resolved.

    Annotations that cannot be resolved (a name imported only for type checking) are left out,
    so those inputs are not checked.
    """
    try:
        hints = typing.get_type_hints(fn)
    except Exception:  # noqa: BLE001 - an unresolvable forward reference: check what resolves
        hints = {}
        for name, raw in getattr(fn, "__annotations__", {}).items():
            try:
                hints[name] = eval(raw, fn.__globals__) if isinstance(raw, str) else raw  # noqa: S307
            except Exception:  # noqa: BLE001
                continue
    kw = [p.name for p in inspect.signature(fn).parameters.values() if p.kind is inspect.Parameter.KEYWORD_ONLY]
    return {n: hints[n] for n in kw if n in hints}, hints.get("return")


def stage(
    name: str, *, version: int, params: type[StageParams], reads: tuple[str | Path, ...] = (),
    section: str | None = None,
) -> Callable[[Callable[..., Any]], StageSpec]:
    """Decorator turning a function ``fn(ctx, params, *, upstream...) -> result`` into a StageSpec.

    ``reads`` names the data files the stage reads besides the dataset (e.g. a table of
    published figures); their content is part of the stage's cache key. ``section`` names the
    report section that renders the result (default: the stage's name); the run manifest
    records it, and the report renders each stage with the section its stage declared.
    """

    def wrap(fn: Callable[..., Any]) -> StageSpec:
        required, optional = inputs_of(fn)
        input_types, result_type = annotations_of(fn)
        doc = inspect.getdoc(fn) or ""
        return StageSpec(
            name=name,
            version=version,
            Params=params,
            fn=fn,
            required=required,
            optional=optional,
            description=doc.splitlines()[0] if doc else "",
            reads=tuple(Path(p) for p in reads),
            input_types=input_types,
            result_type=result_type,
            section=section or name,
        )

    return wrap
