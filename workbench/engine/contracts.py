"""Typed stage contracts: what an upstream result must offer, checked when the graph is built.

A stage declares its inputs by keyword-only parameters named after upstream stages and *typed*
by what it reads of them: either the upstream's result class, or one of the small result
protocols below (structural: any result with those attributes satisfies it). At ``workbench
validate`` (and before any run) :func:`check_contracts` compares each input's annotation with
the upstream stage's declared return type -- as Hamilton checks edge types at graph build -- and
a mismatch is a :class:`~workbench.errors.ConfigError` naming both stages and both types.
An input left unannotated (or ``Any``) is not checked.
"""

from __future__ import annotations

import types
import typing
from collections.abc import Mapping
from typing import Any, Protocol, runtime_checkable

from workbench.errors import ConfigError


@runtime_checkable
class ScoredModels(Protocol):
    """A result holding per-fold scores of several models on the shared folds (label -> scores)."""

    scores: Mapping[str, Any]


@runtime_checkable
class ScoredSpecs(ScoredModels, Protocol):
    """Scored models with the spec each was scored with (label -> ModelSpec), e.g. baselines, tuning."""

    specs: Mapping[str, Any]


@runtime_checkable
class FeatureSubsets(Protocol):
    """A result naming the feature subset each model family was selected with."""

    subsets: Mapping[str, Any]


@runtime_checkable
class SubsetSearch(Protocol):
    """A feature-subset search: every subset it evaluated, and the best one."""

    subsets: tuple[tuple[str, ...], ...]
    best: tuple[str, ...]


@runtime_checkable
class ChosenModel(Protocol):
    """A result naming one chosen model: its label, fitted estimator, features and spec."""

    chosen: str
    estimator: Any
    features: tuple[str, ...]
    spec: Any


def _members(cls: type) -> set[str]:
    """Attributes an instance of ``cls`` is declared to have (annotations, properties, slots)."""
    names: set[str] = set()
    for klass in getattr(cls, "__mro__", (cls,)):
        names.update(getattr(klass, "__annotations__", {}))
        names.update(k for k, v in vars(klass).items() if isinstance(v, property) or not k.startswith("__"))
    return names


def _protocol_members(proto: type) -> set[str]:
    out: set[str] = set()
    for klass in proto.__mro__:
        if klass in (Protocol, object) or klass.__name__ == "Generic":
            continue
        out.update(getattr(klass, "__annotations__", {}))
        out.update(k for k, v in vars(klass).items() if callable(v) and not k.startswith("_"))
    return out


def _alternatives(annotation: Any) -> list[Any]:
    """The members of a union (``X | None`` -> ``[X]``); ``None``/``Any`` -> ``[]`` (unchecked)."""
    if annotation is None or annotation is Any or annotation is type(None):
        return []
    origin = typing.get_origin(annotation)
    if origin is typing.Union or origin is types.UnionType:
        out: list[Any] = []
        for arg in typing.get_args(annotation):
            if arg is Any:
                return []
            if arg is not type(None):
                out.append(arg)
        return out
    return [annotation]


def satisfies(result_type: Any, annotation: Any) -> bool:
    """Whether a stage returning ``result_type`` can feed an input annotated ``annotation``.

    True when the annotation is absent or ``Any``, the result type is undeclared, the result
    type is (a subclass of) the annotated class, or the annotation is a result protocol whose
    every attribute the result class declares.
    """
    wanted = _alternatives(annotation)
    got = _alternatives(result_type)
    if not wanted or not got:
        return True
    for have in got:
        if not isinstance(have, type):
            return True  # a generic alias or a string we cannot check: not a mismatch
        for want in wanted:
            if not isinstance(want, type):
                return True
            if getattr(want, "_is_protocol", False):
                if _protocol_members(want) <= _members(have):
                    return True
            elif issubclass(have, want):
                return True
    return False


def _name(t: Any) -> str:
    return getattr(t, "__name__", None) or str(t)


def check_contracts(order: list[str], registry: Mapping[str, Any], *, source: str | None = None) -> None:
    """Refuse a stage graph in which an upstream's result type does not satisfy an input's annotation.

    Raises
    ------
    ConfigError
        Naming the stage, the input, the annotated type and the upstream's result type.
    """
    for name in order:
        spec = registry[name]
        for dep, annotation in spec.input_types.items():
            if dep not in registry or dep not in order:
                continue
            result = registry[dep].result_type
            if not satisfies(result, annotation):
                raise ConfigError(
                    f"stage '{name}' reads input '{dep}' as {_name(annotation)}, but stage '{dep}' returns "
                    f"{_name(result)}, which does not provide it; change the annotation of '{dep}' in "
                    f"{name}()'s signature or the result type of '{dep}'",
                    source=source,
                )
