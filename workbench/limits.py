"""Size and depth limits of every parser that reads user input, and how to raise them.

Each limit has a default generous for real studies and small enough that a hostile or broken
file (an alias bomb, a ZIP bomb, ``/dev/zero`` as a table) is refused before it can exhaust
memory or time. A user with a legitimately larger input raises one limit with an environment
variable ``WORKBENCH_MAX_<NAME>`` (an integer; ``_`` separators allowed), e.g.
``WORKBENCH_MAX_TABLE_BYTES=8_000_000_000``. Every refusal names the limit, the value found and
that variable (:func:`exceeded`).
"""

from __future__ import annotations

import os
from dataclasses import dataclass

from workbench.errors import UserError


@dataclass(frozen=True)
class Limit:
    """One bound: its name, its default and what it counts."""

    name: str
    default: int
    unit: str
    what: str

    @property
    def variable(self) -> str:
        """The environment variable that overrides the default."""
        return f"WORKBENCH_MAX_{self.name}"

    @property
    def value(self) -> int:
        """The limit in force: the environment override when set, else the default."""
        raw = os.environ.get(self.variable, "").strip()
        if not raw:
            return self.default
        try:
            value = int(raw.replace("_", ""))
        except ValueError:
            raise UserError(f"environment variable {self.variable}={raw!r} must be a positive integer "
                            f"({self.what}; default {self.default:_})") from None
        if value <= 0:
            raise UserError(f"environment variable {self.variable}={raw!r} must be a positive integer")
        return value


_MiB = 1024**2
_GiB = 1024**3

#: Study file (YAML) size in bytes.
STUDY_BYTES = Limit("STUDY_BYTES", 1 * _MiB, "bytes", "size of a study file")
#: YAML nodes of a study file *after* alias expansion (what a consumer walking it would visit).
YAML_NODES = Limit("YAML_NODES", 100_000, "nodes", "YAML nodes of a study file after alias expansion")
#: Nesting depth of a study file's YAML.
YAML_DEPTH = Limit("YAML_DEPTH", 64, "levels", "nesting depth of a study file")
#: Size of a CSV, ARFF or Parquet table (and of each raw-log file).
TABLE_BYTES = Limit("TABLE_BYTES", 2 * _GiB, "bytes", "size of a data table")
#: Columns of a CSV/Parquet table or attributes of an ARFF file.
TABLE_COLUMNS = Limit("TABLE_COLUMNS", 10_000, "columns", "columns of a data table")
#: Size of a .wbm model file.
MODEL_FILE_BYTES = Limit("MODEL_FILE_BYTES", 2 * _GiB, "bytes", "size of a .wbm model file")
#: Inflated size of one member of a model file's archives (outer .wbm or inner skops archive).
MODEL_MEMBER_BYTES = Limit("MODEL_MEMBER_BYTES", 1 * _GiB, "bytes", "inflated size of one archive member")
#: Inflated size of all members of one archive of a model file.
MODEL_TOTAL_BYTES = Limit("MODEL_TOTAL_BYTES", 2 * _GiB, "bytes", "inflated size of all members of an archive")
#: Members of the inner skops archive (one per array of the model).
MODEL_MEMBERS = Limit("MODEL_MEMBERS", 100_000, "members", "members of a model's skops archive")

ALL: tuple[Limit, ...] = (STUDY_BYTES, YAML_NODES, YAML_DEPTH, TABLE_BYTES, TABLE_COLUMNS, MODEL_FILE_BYTES,
                          MODEL_MEMBER_BYTES, MODEL_TOTAL_BYTES, MODEL_MEMBERS)


def exceeded(limit: Limit, found: int | str, *, at_least: bool = False) -> str:
    """The message part saying ``found`` exceeds ``limit`` and how to raise it.

    Parameters
    ----------
    limit : Limit
    found : int or str
        The value found (or a description, e.g. "more than 100000").
    at_least : bool
        ``found`` is a lower bound (counting stopped at the limit).
    """
    shown = f"{found:_}" if isinstance(found, int) else str(found)
    return (f"{limit.what} is {'at least ' if at_least else ''}{shown} {limit.unit}, over the limit of "
            f"{limit.value:_} {limit.unit}; if the input is genuine, raise the limit with the environment "
            f"variable {limit.variable}")
