"""Reading Weka ARFF text into a raw frame, with liac-arff errors turned into :class:`DataError`.

liac-arff does the parsing; this module adds what a user needs from an error: the file line,
the data row, the attribute and the offending value. Supported attribute types are those of
liac-arff: ``numeric``/``real``/``integer``, ``string`` and nominal ``{a, b, c}``; ``?`` (or an
empty value) is a missing value.
"""

from __future__ import annotations

import csv
import difflib
import math
import re
from dataclasses import dataclass, field
from functools import cached_property

import arff as liac_arff
import pandas as pd

from workbench import limits
from workbench.data.validation import check_unique_names
from workbench.errors import DataError

_NUMERIC_TYPES = ("NUMERIC", "REAL", "INTEGER")


@dataclass(frozen=True)
class ArffTable:
    """An ARFF file as read, before any workbench validation.

    Attributes
    ----------
    frame : pandas.DataFrame
        One column per ``@attribute``; numeric attributes numeric (or object when liac-arff
        passed a bad value through), nominal and string attributes object.
    nominal : dict of str to tuple of str
        Declared value order of every nominal attribute.
    numeric : tuple of str
        Names of the attributes declared numeric/real/integer.
    lines : list of str
        The file's lines, to map data rows to line numbers.
    """

    frame: pd.DataFrame
    nominal: dict[str, tuple[str, ...]]
    numeric: tuple[str, ...]
    lines: list[str] = field(repr=False)

    @cached_property
    def _data_lines(self) -> list[int]:
        return _data_line_numbers(self.lines)

    def locate(self, position: int) -> str:
        """User-facing text for the 0-based data row ``position``: ``"row 3 (line 12)"``."""
        if position < len(self._data_lines):
            return f"row {position + 1} (line {self._data_lines[position]})"
        return f"row {position + 1}"


def _data_line_numbers(lines: list[str]) -> list[int]:
    """1-based line numbers of the data rows, skipping blanks and comments as liac-arff does."""
    out = []
    in_data = False
    for number, raw in enumerate(lines, start=1):
        row = raw.strip()
        if not in_data:
            in_data = row.upper().startswith("@DATA")
        elif row and not row.startswith("%"):
            out.append(number)
    return out


def _split_data_line(line: str) -> list[str] | None:
    """Best-effort split of a dense data line into raw values, only to name the bad attribute."""
    text = line.strip()
    if text.startswith("{"):
        return None
    quote = "'" if "'" in text else '"'
    try:
        values = next(csv.reader([text], quotechar=quote, skipinitialspace=True))
    except (csv.Error, StopIteration):
        return None
    return [v.strip() for v in values]


def _is_number(text: str, *, integer: bool = False) -> bool:
    try:
        value = float(text)
    except ValueError:
        return False
    return math.isfinite(value) if integer else True


def _explain_data_error(
    exc: Exception, line_no: int, lines: list[str], attributes: list[tuple[str, object]], source: str
) -> DataError:
    data_lines = _data_line_numbers(lines)
    row = f"row {data_lines.index(line_no) + 1} (line {line_no})" if line_no in data_lines else f"line {line_no}"
    line = lines[line_no - 1] if 0 < line_no <= len(lines) else ""
    values = _split_data_line(line)
    if isinstance(exc, liac_arff.BadDataFormat):
        if values is not None and len(values) != len(attributes):
            return DataError(
                f"has {len(values)} values but {len(attributes)} attributes are declared",
                source=source, location=row,
            )
        return DataError(f"malformed data row {line.strip()[:80]!r}", source=source, location=row)
    if values is not None and len(values) == len(attributes):
        for (name, kind), value in zip(attributes, values, strict=True):
            if value in ("?", ""):
                continue
            unquoted = value.strip("'\"")
            if isinstance(kind, list | tuple) and unquoted not in kind:
                allowed = ", ".join(str(k) for k in kind)
                return DataError(
                    f"value {unquoted!r} is not one of the declared nominal values {{{allowed}}}",
                    source=source, location=f"attribute {name!r}, {row}",
                )
            if kind in _NUMERIC_TYPES and not _is_number(value, integer=kind == "INTEGER"):
                expected = "an integer" if kind == "INTEGER" else "a number"
                return DataError(
                    f"value {value!r} is not {expected} (attribute declared {str(kind).lower()})",
                    source=source, location=f"attribute {name!r}, {row}",
                )
    if isinstance(exc, liac_arff.BadNominalValue):
        message = "a value is not one of the attribute's declared nominal values"
    elif isinstance(exc, liac_arff.BadNumericalValue):
        message = "a value of a numeric attribute is not a number"
    else:
        message = f"cannot parse data row ({exc})"
    return DataError(message, source=source, location=row)


_SYNTAX_MESSAGES: list[tuple[type[Exception], str]] = [
    (liac_arff.BadRelationFormat, "malformed @RELATION line (expected '@relation <name>')"),
    (liac_arff.BadAttributeFormat, "malformed @ATTRIBUTE line (expected '@attribute <name> <type>')"),
    (liac_arff.BadAttributeType,
     "unsupported or malformed attribute type (supported: numeric, real, integer, string, {nominal, values})"),
    (liac_arff.BadLayout,
     "invalid ARFF layout (expected '@relation', then '@attribute' lines, then '@data' and the rows)"),
]


def read_arff_text(text: str, *, source: str) -> ArffTable:
    """Parse ARFF text (already decoded, BOM stripped) into an :class:`ArffTable`.

    Parameters
    ----------
    text : str
        The whole file.
    source : str
        The file name, for messages.

    Returns
    -------
    ArffTable

    Raises
    ------
    DataError
        ``"<source>: line 7: malformed @ATTRIBUTE line ..."`` for declaration errors;
        ``"<source>: attribute 'terrain', row 3 (line 12): value 'mud' is not one of the declared
        nominal values {sand, gravel}"`` for a bad value; ``"<source>: row 3 (line 12): has 4
        values but 5 attributes are declared"`` for a ragged row; duplicate attribute names.
    """
    # A list of lines (not the string) keeps liac-arff's line counter equal to file lines: given a
    # string it first strips leading blank lines, shifting every number it reports.
    lines = text.split("\n")
    _check_declarations(lines, source)
    decoder = liac_arff.ArffDecoder()
    try:
        obj = decoder.decode(lines, encode_nominal=False, return_type=liac_arff.DENSE)
    except Exception as exc:  # liac-arff also lets ValueError/OverflowError/IndexError escape on bad input
        line_no = getattr(exc, "line", -1)
        if not isinstance(line_no, int) or line_no < 1:
            line_no = int(getattr(decoder, "_current_line", 0))
        if isinstance(exc, liac_arff.BadAttributeName):
            m = re.search(r"name (.+) at line .* in use in line (\d+)", str(exc))
            what = f"attribute name {m.group(1)!r} is declared twice (lines {m.group(2)} and {line_no})" if m \
                else "an attribute name is declared twice"
            raise DataError(f"{what}; every attribute needs a unique name", source=source,
                            location=f"line {line_no}") from None
        for kind, message in _SYNTAX_MESSAGES:
            if isinstance(exc, kind):
                raise DataError(message, source=source, location=f"line {line_no}") from None
        if line_no in _data_line_numbers(lines) or isinstance(
            exc, liac_arff.BadDataFormat | liac_arff.BadNominalValue | liac_arff.BadNumericalValue
        ):
            attributes = _declared_attributes(lines)
            raise _explain_data_error(exc, line_no, lines, attributes, source) from None
        line = lines[line_no - 1].strip().upper() if 0 < line_no <= len(lines) else ""
        for keyword, message in (("@RELATION", _SYNTAX_MESSAGES[0][1]), ("@ATTRIBUTE", _SYNTAX_MESSAGES[1][1])):
            if line.startswith(keyword):
                raise DataError(message, source=source, location=f"line {line_no}") from None
        raise DataError(f"cannot parse ARFF ({type(exc).__name__}: {exc})", source=source,
                        location=f"line {line_no}") from None

    attributes = obj["attributes"]
    names = [name for name, _ in attributes]
    check_unique_names(names, source=source, what="attribute", location="declarations")
    frame = pd.DataFrame.from_records(obj["data"], columns=names) if obj["data"] else pd.DataFrame(
        {name: pd.Series(dtype=object) for name in names}
    )
    nominal = {name: tuple(str(v) for v in kind) for name, kind in attributes if isinstance(kind, list)}
    numeric = tuple(name for name, kind in attributes if kind in _NUMERIC_TYPES)
    for name in nominal:
        frame[name] = frame[name].astype(object)
    return ArffTable(frame=frame, nominal=nominal, numeric=numeric, lines=lines)


_KEYWORDS = ("@relation", "@attribute", "@data")


def _check_declarations(lines: list[str], source: str) -> None:
    """Reject unknown lines before ``@data``; liac-arff silently skips e.g. a misspelt ``@atribute``.

    Also bounds the number of attributes (:data:`workbench.limits.TABLE_COLUMNS`) before any is parsed.
    """
    n_attributes = 0
    for number, raw in enumerate(lines, start=1):
        row = raw.strip()
        if not row or row.startswith("%"):
            continue
        word = row.split(None, 1)[0].lower()
        if word == "@data":
            return
        if word == "@attribute":
            n_attributes += 1
            if n_attributes > limits.TABLE_COLUMNS.value:
                raise DataError(limits.exceeded(limits.TABLE_COLUMNS, n_attributes, at_least=True), source=source,
                                location=f"line {number}")
        if word in _KEYWORDS:
            continue
        near = difflib.get_close_matches(word, _KEYWORDS, n=1, cutoff=0.6)
        hint = f" (did you mean {near[0]!r}?)" if near else ""
        raise DataError(
            f"unrecognised line {row[:60]!r}{hint}; before @data only @relation, @attribute "
            "and % comments are allowed",
            source=source,
            location=f"line {number}",
        )


def _declared_attributes(lines: list[str]) -> list[tuple[str, object]]:
    """Re-read just the declarations (up to ``@data``) to learn attribute names and types."""
    header: list[str] = []
    for raw in lines:
        header.append(raw)
        if raw.strip().upper().startswith("@DATA"):
            break
    try:
        return [tuple(a) for a in liac_arff.ArffDecoder().decode(header)["attributes"]]
    except Exception:  # declarations already parsed once; this is only for a better message
        return []


def write_arff(frame: pd.DataFrame, *, relation: str, nominal: dict[str, tuple[str, ...]] | None = None) -> str:
    """ARFF text of ``frame`` (liac-arff's encoder), the inverse of :func:`read_arff_text`.

    Parameters
    ----------
    frame : pandas.DataFrame
        The table; numeric columns become ``numeric`` attributes (``integer`` for integer
        columns), every other column a nominal attribute.
    relation : str
        The ``@relation`` name.
    nominal : dict of str to tuple of str, optional
        Declared value order of nominal columns (e.g. the class order); default the categories
        of a categorical column, else the sorted distinct values.

    Returns
    -------
    str
        The file's text. Floats are written by ``repr`` (shortest round-trip form), so reading
        the text back gives the same values; a missing value is ``?``.
    """
    nominal = dict(nominal or {})
    attributes: list[tuple[str, object]] = []
    columns: list[list] = []
    for name in frame.columns:
        series = frame[name]
        if name not in nominal and pd.api.types.is_bool_dtype(series.dtype):
            nominal[name] = ("False", "True")
        if name in nominal or not pd.api.types.is_numeric_dtype(series.dtype):
            if name in nominal:
                values = [str(v) for v in nominal[name]]
            elif isinstance(series.dtype, pd.CategoricalDtype):
                values = [str(v) for v in series.cat.categories]
            else:
                values = sorted({str(v) for v in series.dropna()})
            attributes.append((str(name), values))
            columns.append([None if pd.isna(v) else str(v) for v in series.astype(object)])
        else:
            kind = "INTEGER" if pd.api.types.is_integer_dtype(series.dtype) else "NUMERIC"
            attributes.append((str(name), kind))
            columns.append([None if pd.isna(v) else v for v in series.tolist()])
    rows = [list(row) for row in zip(*columns, strict=True)] if columns else []
    return liac_arff.dumps({"relation": relation, "attributes": attributes, "data": rows})
