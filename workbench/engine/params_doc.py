"""Human-readable rows for a stage's parameters (``workbench list``): name, type, default, meaning.

The meaning comes from the field's ``description`` when set, else the attribute docstring under
the field, else the entry of the class's numpydoc ``Attributes`` / ``Parameters`` section.
"""

from __future__ import annotations

import ast
import inspect
import re
import textwrap
import typing
from dataclasses import dataclass

from pydantic import BaseModel


@dataclass(frozen=True)
class ParamRow:
    name: str
    type: str
    default: str
    doc: str


def _numpydoc_entries(doc: str) -> dict[str, str]:
    """``name -> first sentence`` from the Attributes/Parameters section of a numpydoc docstring."""
    out: dict[str, str] = {}
    lines = inspect.cleandoc(doc or "").splitlines()
    in_section, name, buf = False, None, []
    for i, line in enumerate(lines):
        nxt = lines[i + 1] if i + 1 < len(lines) else ""
        if re.fullmatch(r"-{3,}", nxt.strip()) and line.strip():
            if name:
                out[name] = " ".join(buf)
            in_section, name, buf = line.strip() in ("Attributes", "Parameters"), None, []
            continue
        if not in_section or re.fullmatch(r"-{3,}", line.strip()):
            continue
        if line and not line.startswith(" "):
            if name:
                out[name] = " ".join(buf)
            name, buf = line.split(":")[0].strip(), []
        elif name and line.strip():
            buf.append(line.strip())
    if name:
        out[name] = " ".join(buf)
    return out


def _attribute_docstrings(cls: type) -> dict[str, str]:
    """``field -> docstring`` of the string literal right after each annotated field in the class body."""
    out: dict[str, str] = {}
    for klass in reversed(cls.__mro__):
        if klass in (BaseModel, object) or not issubclass(klass, BaseModel):
            continue
        try:
            tree = ast.parse(textwrap.dedent(inspect.getsource(klass)))
        except (OSError, TypeError, SyntaxError):
            continue
        body = tree.body[0].body if tree.body and isinstance(tree.body[0], ast.ClassDef) else []
        for a, b in zip(body, body[1:], strict=False):
            if (isinstance(a, ast.AnnAssign) and isinstance(a.target, ast.Name) and isinstance(b, ast.Expr)
                    and isinstance(b.value, ast.Constant) and isinstance(b.value.value, str)):
                out[a.target.id] = " ".join(b.value.value.split())
    return out


def _type_name(annotation) -> str:
    text = str(annotation) if typing.get_origin(annotation) else getattr(annotation, "__name__", str(annotation))
    return re.sub(r"\b(typing|workbench\.[a-z_.]+)\.", "", text).replace("NoneType", "None")


def _first_sentence(text: str, limit: int = 110) -> str:
    sentence = re.split(r"(?<=[.;])\s", text.strip(), maxsplit=1)[0]
    return sentence if len(sentence) <= limit else sentence[: limit - 3] + "..."


def param_rows(params: type[BaseModel]) -> list[ParamRow]:
    """One row per field of ``params`` (a pydantic model class), in declaration order."""
    numpydoc = _numpydoc_entries(params.__doc__ or "")
    attrs = _attribute_docstrings(params)
    rows = []
    for name, f in params.model_fields.items():
        if f.default_factory is not None:
            try:
                default = f.default_factory()
            except TypeError:
                default = "(computed)"
        else:
            default = f.default
        if isinstance(default, tuple) and default and isinstance(default[0], BaseModel):
            default = [getattr(d, "name", str(d)) for d in default]
        doc = f.description or attrs.get(name) or numpydoc.get(name, "")
        rows.append(ParamRow(name, _type_name(f.annotation), repr(default) if default != "" else "''",
                             _first_sentence(doc)))
    return rows
