"""Turning pydantic's validation errors into one ConfigError a user can act on.

The message names the file, the key path (``stages.tuning.n_trials``), what was expected and, for
an unknown key, the closest valid key. User values are shown through a bounded ``reprlib`` view
(:func:`_describe_input`), so a huge value -- an alias-expanded structure -- is never rendered whole.
"""

from __future__ import annotations

import difflib
import reprlib
import types
import typing
from collections.abc import Mapping
from typing import Annotated, Any

from pydantic import BaseModel, ValidationError

from workbench.errors import ConfigError


def _closest(word: str, options: list[str]) -> str | None:
    found = difflib.get_close_matches(word, options, n=1, cutoff=0.5)
    return found[0] if found else None


def did_you_mean(word: str, options) -> str:
    """``"; did you mean 'x'?"`` for the closest of ``options`` (difflib's default cutoff), or ``""``.

    The one suffix every "unknown name" message of the workbench uses.
    """
    found = difflib.get_close_matches(str(word), [str(o) for o in options], n=1)
    return f"; did you mean {found[0]!r}?" if found else ""


def known_name(value: str, known, what: str) -> str:
    """``value`` if it is one of ``known``, else a ``ValueError`` "unknown <what> 'x'; did you mean ...? Known: ...".

    The one check behind every "unknown model/metric" field validator (pydantic turns the
    ``ValueError`` into the study file's key-path message).
    """
    names = [str(k) for k in known]
    if value not in names:
        raise ValueError(f"unknown {what} {value!r}" + did_you_mean(value, names) + f" Known: {', '.join(names)}")
    return value


def _unwrap(annotation: Any) -> list[Any]:
    """The model classes an annotation can hold (through Optional, unions, Annotated, containers)."""
    origin = typing.get_origin(annotation)
    if origin is Annotated:
        return _unwrap(typing.get_args(annotation)[0])
    if origin in (typing.Union, types.UnionType):
        out: list[Any] = []
        for arg in typing.get_args(annotation):
            out.extend(_unwrap(arg))
        return out
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return [annotation]
    return []


def _model_at(root: type[BaseModel], loc: tuple[Any, ...], raw: Any) -> type[BaseModel] | None:
    """The model class that owns the last key of ``loc`` (to list its valid keys)."""
    model: type[BaseModel] | None = root
    node = raw
    for part in loc[:-1]:
        if model is None or not isinstance(part, str) or part not in model.model_fields:
            return None
        candidates = _unwrap(model.model_fields[part].annotation)
        node = node.get(part) if isinstance(node, Mapping) else None
        if len(candidates) > 1 and isinstance(node, Mapping):  # discriminated union: pick by tag
            tag = node.get("source")
            candidates = [
                c for c in candidates if typing.get_args(c.model_fields.get("source").annotation) == (tag,)
            ] or candidates[:1]
        model = candidates[0] if candidates else None
    return model


_SHORT_REPR = reprlib.Repr()
_SHORT_REPR.maxlevel, _SHORT_REPR.maxstring, _SHORT_REPR.maxother, _SHORT_REPR.maxlong = 3, 50, 50, 40


def _describe_input(value: Any) -> str:
    """A short ``repr`` of a user's value, bounded in *time* too: ``reprlib`` stops at a few items and
    levels, so a huge (alias-expanded) value is never rendered whole before it is cut."""
    text = _SHORT_REPR.repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def format_validation_error(
    exc: ValidationError, root: type[BaseModel], raw: Any, source: str, prefix: tuple[str, ...] = (),
    sources: tuple[str, ...] = ("simulated_single_wheel", "table", "raw_runs", "simulated_rover"),
    tags: tuple[str, ...] = (),
) -> ConfigError:
    """Turn a pydantic error into one ConfigError naming file, key path, expectation, closest key."""
    err = exc.errors(include_url=False)[0]
    # Drop discriminator tags pydantic inserts into the location (e.g. 'table' in data.table.path).
    loc = tuple(
        p
        for p in err["loc"]
        if not (isinstance(p, str) and (p in sources or p in tags or p == "function-after"))
    )
    path = ".".join(str(p) for p in prefix + loc) or "(top level)"
    kind = err["type"]
    if kind == "extra_forbidden":
        owner = _model_at(root, loc, raw)
        valid = sorted(owner.model_fields) if owner else []
        valid = [v for v in valid if v != "source_path"]
        hint = _closest(str(loc[-1]), valid)
        msg = f"unknown key '{path}'"
        if hint:
            msg += f"; did you mean '{'.'.join(str(p) for p in prefix + loc[:-1] + (hint,))}'?"
        if valid:
            msg += f" Valid keys here: {', '.join(valid)}."
    elif kind == "missing":
        msg = f"missing required key '{path}'"
    elif kind in ("union_tag_invalid", "union_tag_not_found"):
        got = err.get("input", {}).get("source") if isinstance(err.get("input"), Mapping) else err.get("input")
        msg = f"key '{path}.source' must be one of {', '.join(repr(x) for x in sources)} (got {_describe_input(got)})"
    elif kind == "value_error":
        msg = f"key '{path}': {str(err['msg']).removeprefix('Value error, ')}"
    else:
        msg = f"key '{path}': expected {err['msg'].lower().removeprefix('input should be ')}, got {_describe_input(err.get('input'))}"
    return ConfigError(msg, source=source)
