"""The workbench's own error types.

Every problem caused by the user's input (a study file, a data table, a raw log, a model
artefact) is raised as a :class:`UserError` subclass. The CLI prints its message as one
paragraph and exits with code 2; it never shows a traceback for these.
"""

from __future__ import annotations


class WorkbenchError(Exception):
    """Base class of every error the workbench raises on purpose."""

    exit_code = 1


class UserError(WorkbenchError):
    """Bad input from the user. Message names the file, the key/column/row and what was expected."""

    exit_code = 2

    def __init__(self, message: str, *, source: str | None = None, location: str | None = None):
        self.source = source
        self.location = location
        parts = []
        if source:
            parts.append(str(source))
        if location:
            parts.append(str(location))
        prefix = ": ".join(parts)
        super().__init__(f"{prefix}: {message}" if prefix else message)


class ConfigError(UserError):
    """A study file (pipelines/*.yaml) is malformed: unknown key, wrong type, missing key..."""


class DataError(UserError):
    """A data table or raw log is unreadable or fails validation."""


class ArtefactError(UserError):
    """A model artefact is missing, tampered with, or not a workbench artefact."""
