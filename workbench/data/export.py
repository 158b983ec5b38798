"""Writing a study's modelling table (``workbench data export``) so another tool runs on the same rows.

The table is the study's :class:`~workbench.data.dataset.Dataset` -- the rows after every filter
and cleaning step of its data source -- with, in this column order, the run/group column (when
the data has one and ``include_group`` is true), the feature columns and the label last (Weka's
default class attribute). Formats:

- ``arff``: Weka's ARFF (:func:`workbench.data.arff.write_arff`); features ``numeric``, the class
  ``nominal`` in the study's declared class order, the group column ``numeric`` when it is
  numbers, else nominal;
- ``csv``: comma-separated with a header, floats written at full precision (they round-trip);
- ``parquet``: the label as a categorical with the declared categories (the class order
  survives the file).

Weka's Experimenter takes every attribute but the class as an input, so a table for Weka is
exported without the group column (``include_group=False``; ``--no-group`` on the command line).
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

import pandas as pd

from workbench.data.arff import write_arff
from workbench.data.dataset import Dataset
from workbench.errors import UserError

#: Format name -> the file suffix it is written with.
FORMATS: dict[str, str] = {"arff": ".arff", "csv": ".csv", "parquet": ".parquet"}


def export_format(fmt: str | None, out: Path) -> str:
    """The format to write: ``fmt`` when given, else from the suffix of ``out``.

    Raises
    ------
    UserError
        For a format that is not one of :data:`FORMATS`, or no format and an unknown suffix.
    """
    if fmt is None:
        by_suffix = {suffix: name for name, suffix in FORMATS.items()} | {".pq": "parquet"}
        fmt = by_suffix.get(out.suffix.lower())
        if fmt is None:
            raise UserError(f"cannot tell the export format from the file name (suffix {out.suffix or 'none'!r}); "
                            f"give --format {'|'.join(FORMATS)}", source=str(out))
    if fmt not in FORMATS:
        raise UserError(f"unknown export format {fmt!r}; expected one of {', '.join(FORMATS)} (--format)",
                        source=str(out))
    return fmt


def modelling_frame(dataset: Dataset, *, include_group: bool = True) -> pd.DataFrame:
    """The exported columns: group (optional), features, label last; the label a categorical.

    Parameters
    ----------
    dataset : Dataset
        The study's modelling table.
    include_group : bool, default True
        Keep the run/group column (when the data has one).

    Returns
    -------
    pandas.DataFrame
        A fresh frame with a 0..n-1 index.
    """
    columns = list(dataset.features) + [dataset.target]
    if include_group and dataset.group and dataset.group in dataset.frame:
        columns.insert(0, dataset.group)
    frame = dataset.frame.loc[:, columns].reset_index(drop=True).copy()
    if dataset.task == "classification":
        classes = list(dataset.classes) if dataset.classes else sorted(map(str, pd.unique(frame[dataset.target])))
        frame[dataset.target] = pd.Categorical(frame[dataset.target].astype(str), categories=classes)
    return frame


def export_dataset(dataset: Dataset, out: str | Path, *, fmt: str | None = None, include_group: bool = True,
                   relation: str = "workbench") -> Path:
    """Write ``dataset``'s modelling table to ``out`` as ARFF, CSV or Parquet.

    The file is written to a temporary name in the target folder and renamed, so a failed write
    never leaves a half-written table behind.

    Parameters
    ----------
    dataset : Dataset
        The study's modelling table.
    out : str or pathlib.Path
        The file to write (its folder is created).
    fmt : {"arff", "csv", "parquet"}, optional
        Default: from the suffix of ``out``.
    include_group : bool, default True
        Write the run/group column too.
    relation : str, default "workbench"
        The ARFF ``@relation`` name (Weka's dataset key).

    Returns
    -------
    pathlib.Path
        ``out``.

    Raises
    ------
    UserError
        An unknown format, or a path that cannot be written (the folder is a file, read-only,
        no permission...), naming the path.
    """
    out = Path(out)
    fmt = export_format(fmt, out)
    frame = modelling_frame(dataset, include_group=include_group)
    if out.is_dir():
        raise UserError("is a folder; give the file to write (e.g. --out table" + FORMATS[fmt] + ")", source=str(out))
    tmp_name = None
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp_name = tempfile.mkstemp(prefix=f".{out.name}.", suffix=".tmp", dir=out.parent)
        os.close(fd)
        if fmt == "arff":
            nominal = {dataset.target: tuple(frame[dataset.target].cat.categories)} \
                if dataset.task == "classification" else {}
            Path(tmp_name).write_text(write_arff(frame, relation=relation, nominal=nominal), encoding="utf-8")
        elif fmt == "csv":
            frame.to_csv(tmp_name, index=False, float_format=None)
        else:
            frame.to_parquet(tmp_name, index=False)
        os.replace(tmp_name, out)
        tmp_name = None
    except OSError as exc:
        raise UserError(f"cannot write the exported table: {exc.strerror or exc}; choose another --out",
                        source=str(out)) from None
    finally:
        if tmp_name is not None and os.path.exists(tmp_name):
            os.unlink(tmp_name)
    return out
