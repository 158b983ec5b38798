"""Base of the data layer's specifications (label spec, feature recipe): strict, frozen pydantic models.

A specification is parsed from a study file by :mod:`workbench.config`, where pydantic validates
it as a nested model, so its errors carry the file and the key path (``data.labels.edges``) and
the closest valid key. Built directly by code, a bad value raises pydantic's ``ValidationError``
(a ``ValueError``): code that builds one from a user's input turns it into a ``UserError``.
"""

from __future__ import annotations

from pydantic import BaseModel, ConfigDict


class SpecModel(BaseModel):
    """Strict (unknown keys are errors) and immutable."""

    model_config = ConfigDict(extra="forbid", frozen=True, protected_namespaces=())
