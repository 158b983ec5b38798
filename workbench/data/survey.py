"""``workbench init``'s first step: inspect whatever path the user gave (table, run files or bags)."""

from __future__ import annotations

from pathlib import Path

from workbench.data.inspect import DataSummary, inspect_runs, inspect_table
from workbench.data.inspect_bags import has_bag_runs, inspect_bag_runs
from workbench.errors import DataError

__all__ = ["inspect_path"]


def inspect_path(path: str | Path, *, target: str | None = None, task: str | None = None,
                 group: str | None = None, classes: tuple[str, ...] | None = None) -> DataSummary:
    """Inspect a table file, a folder of raw-run files or a folder of ROS bags.

    See :func:`~workbench.data.inspect.inspect_table`, :func:`~workbench.data.inspect.inspect_runs`
    and :func:`~workbench.data.inspect_bags.inspect_bag_runs`.
    """
    p = Path(path).expanduser()
    if not p.exists():
        raise DataError("no such file or folder", source=str(p))
    if p.is_dir():
        return inspect_bag_runs(p, classes=classes) if has_bag_runs(p) else inspect_runs(p, classes=classes)
    summary = inspect_table(p, target=target, task=task, group=group)
    if classes and summary.task == "classification":
        unknown = [c for c in classes if c not in (summary.classes or ())]
        left = [c for c in (summary.classes or ()) if c not in classes]
        if unknown:
            raise DataError(f"--classes: {unknown[0]!r} is not a class of column {summary.target!r}; classes: "
                            f"{', '.join(summary.classes or ())}", source=str(p))
        notes = summary.notes
        if left:  # a subset: the study keeps the listed classes (data.other_classes: drop), counted in the report
            dropped = sum(summary.class_counts.get(c, 0) for c in left)
            notes = (*notes, f"--classes leaves out {', '.join(map(repr, left))} ({dropped} rows): the study "
                             "removes their rows (data.other_classes: drop)")
        summary = DataSummary(**{**summary.__dict__, "classes": tuple(classes), "ordered": True, "notes": notes,
                                 "other_classes": "drop" if left else "error",
                                 "class_counts": {c: summary.class_counts.get(c, 0) for c in classes}})
    return summary
