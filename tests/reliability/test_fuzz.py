"""Fuzzing the entry points a user's input reaches: table loaders and the study-file parser.

Every generated input must give either a valid result (a validated table / a StudyConfig) or the
workbench's own error type (:class:`~workbench.errors.WorkbenchError`, a user error with a
message) -- never another exception. ~560 generated cases in total.

Complements tests/data/test_io_fuzz.py (byte-level mutations of one valid file): here the
inputs are generated from a grammar (plausible headers, typed cells, ragged/quoted rows, ARFF
declarations) and the study mappings are valid ones with keys misspelt and values of the wrong
type at random places.
"""

from __future__ import annotations

import copy
import itertools
import tempfile
from pathlib import Path

import numpy as np
import pandas as pd
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from workbench.cli import one_paragraph
from workbench.config import StudyConfig
from workbench.data.io import LoadedTable, check_time_column, load_table, read_raw_table
from workbench.errors import UserError, WorkbenchError
from workbench.study import parse_study


def fuzz(n: int) -> settings:
    """``n`` generated cases; no deadline (shared machine), no example database in the work tree."""
    return settings(max_examples=n, deadline=None, database=None,
                    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
_DIR = tempfile.TemporaryDirectory(prefix="wb-fuzz-")
_COUNTER = itertools.count()


def _file(suffix: str, content: str | bytes) -> Path:
    path = Path(_DIR.name) / f"f{next(_COUNTER)}{suffix}"
    if isinstance(content, str):
        path.write_text(content, encoding="utf-8", newline="")
    else:
        path.write_bytes(content)
    return path


# --------------------------------------------------------------------------- tables

NAMES = st.sampled_from(["f1", "f2", "y", "run", "t", "F1", "f1 ", "", "a,b", '"q"', "é", "y", "f1"])
CELLS = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.integers(-10**20, 10**20).map(str),
    st.sampled_from(["", "nan", "NA", "inf", "-inf", "1e309", "1e308", "-1e200", "abc", "low", "high", "a", "b",
                     '"1,5"', '"', "?", " 1", "1 ", "0x10", "1_000", "True"]),
)


def _assert_table_or_user_error(path: Path, **kwargs) -> None:
    try:
        table = load_table(path, **kwargs)
    except WorkbenchError as exc:
        assert isinstance(exc, UserError) and str(path) in str(exc)
        assert "\n" not in one_paragraph(str(exc))
        return
    assert isinstance(table, LoadedTable) and len(table.frame) > 0
    for c in table.features:
        v = table.frame[c].to_numpy()
        assert v.dtype == np.float64 and np.isfinite(v).all() and (np.abs(v) <= 1e150).all()
    if table.classes is not None:
        assert len(table.classes) >= 2


@fuzz(150)
@given(header=st.lists(NAMES, min_size=1, max_size=5),
       rows=st.lists(st.lists(CELLS, min_size=0, max_size=6), min_size=0, max_size=12),
       sep=st.sampled_from([",", ",", ",", ";", "\t"]), eol=st.sampled_from(["\n", "\r\n", "\r"]),
       bom=st.booleans(), task=st.sampled_from(["classification", "regression"]),
       n_folds=st.sampled_from([None, 2, 3]))
def test_csv_grammar(header, rows, sep, eol, bom, task, n_folds):
    text = eol.join([sep.join(header)] + [sep.join(r) for r in rows]) + eol
    path = _file(".csv", ("\ufeff" if bom else "") + text)
    _assert_table_or_user_error(path, target="y", task=task, n_folds=n_folds)


ARFF_TYPES = st.sampled_from(["numeric", "real", "integer", "string", "{a,b}", "{a, b, 'c d'}", "date", "{}", "nominal"])


@fuzz(120)
@given(attrs=st.lists(st.tuples(NAMES, ARFF_TYPES), min_size=1, max_size=4),
       rows=st.lists(st.lists(CELLS, min_size=0, max_size=5), min_size=0, max_size=8),
       relation=st.sampled_from(["@relation r", "@relation", "@RELATION 'x y'", ""]),
       data_kw=st.sampled_from(["@data", "@DATA", "@dat", ""]),
       comments=st.booleans())
def test_arff_grammar(attrs, rows, relation, data_kw, comments):
    lines = [relation] + [f"@attribute {n or 'x'} {t}" for n, t in attrs] + [data_kw]
    if comments:
        lines.insert(1, "% a comment")
    lines += [",".join(r) for r in rows]
    _assert_table_or_user_error(_file(".arff", "\n".join(lines) + "\n"), target="y")


@fuzz(90)
@given(header=st.lists(st.sampled_from(["time", "ax", "cur", "t", "time"]), min_size=1, max_size=4),
       rows=st.lists(st.lists(CELLS, min_size=0, max_size=5), min_size=0, max_size=10),
       parquet=st.booleans())
def test_read_raw_table_grammar(header, rows, parquet):
    text = "\n".join([",".join(header)] + [",".join(r) for r in rows]) + "\n"
    path = _file(".csv", text)
    if parquet:  # the same content through Parquet, when pandas can read it at all
        try:
            frame = pd.read_csv(path)
        except Exception:
            frame = None
        if frame is not None:
            path = path.with_suffix(".parquet")
            try:
                frame.to_parquet(path)
            except Exception:
                return
    try:
        frame = read_raw_table(path, columns=["time"] if "time" in header else None)
    except WorkbenchError as exc:
        assert isinstance(exc, UserError)
        return
    assert len(frame) > 0
    for c in frame.columns:
        assert np.isfinite(frame[c].to_numpy(dtype=float)).all()


@fuzz(60)
@given(t=st.lists(st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.integers(-5, 5)), max_size=20),
       groups=st.one_of(st.none(), st.lists(st.sampled_from(["r1", "r2"]), min_size=20, max_size=20)))
def test_check_time_column(t, groups):
    frame = pd.DataFrame({"t": pd.Series(t, dtype=object)})
    if groups is not None:
        frame["run"] = groups[: len(t)]
    try:
        check_time_column(frame, "t", source="x.csv", by="run" if groups is not None else None)
    except WorkbenchError as exc:
        assert isinstance(exc, UserError)
        return
    values = np.asarray(t, dtype=float)
    if groups is None:
        assert np.isfinite(values).all() and (np.diff(values) > 0).all()


# --------------------------------------------------------------------------- study files

BASE = {
    "name": "fuzz",
    "seed": 0,
    "data": {"source": "simulated_single_wheel", "runs": 2, "labels": {"edges": [30, 60], "names": ["l", "m", "h"]}},
    "splits": {"protocol": "repeated_kfold", "n_splits": 3, "n_repeats": 1},
    "executor": {"backend": "joblib", "n_jobs": 1},
    "stages": {
        "eda": {},
        "baselines": {"models": ["zero_r", "j48"]},
        "tuning": {"sweep": None, "search": {"j48": {"model": "j48", "n_trials": 3,
                                                     "space": {"max_depth": {"type": "int", "low": 2, "high": 5}}}}},
        "significance": {"mcnemar": False},
    },
    "report": {"max_points": 1000},
}
TABLE_DATA = {"source": "table", "path": "d.csv", "target": "y"}
RAW_DATA = {"source": "raw_runs", "path": "raw", "streams": {"imu": {"pattern": "imu_{run}.csv", "columns": ["ax"]}},
            "align": {"reference": "imu"}}
ODD_VALUES = st.one_of(
    st.none(), st.booleans(), st.integers(-10**12, 10**12), st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=12), st.sampled_from(["../../etc", "j49", "-1", "1e999", "low", "imu", "{run}"]),
    st.lists(st.integers(0, 100), max_size=3), st.dictionaries(st.text(max_size=5), st.integers(), max_size=2),
)


def _paths(node, prefix=()):
    """Every key path in a nested mapping."""
    if isinstance(node, dict):
        for k, v in node.items():
            yield prefix + (k,)
            yield from _paths(v, prefix + (k,))


def _typo(word: str, draw) -> str:
    ops = draw(st.sampled_from(["drop", "swap", "double", "case", "suffix"]))
    if not word:
        return "x"
    i = draw(st.integers(0, len(word) - 1))
    if ops == "drop":
        return word[:i] + word[i + 1:] or "x"
    if ops == "swap" and len(word) > 1:
        j = min(i + 1, len(word) - 1)
        chars = list(word)
        chars[i], chars[j] = chars[j], chars[i]
        return "".join(chars) if "".join(chars) != word else word + "_"
    if ops == "double":
        return word[:i] + word[i] + word[i:]
    if ops == "case":
        return word.upper() if word != word.upper() else word + "s"
    return word + "_x"


@st.composite
def mutated_study(draw):
    raw = copy.deepcopy(BASE)
    raw["data"] = draw(st.sampled_from([raw["data"], copy.deepcopy(TABLE_DATA), copy.deepcopy(RAW_DATA)]))
    for _ in range(draw(st.integers(1, 3))):
        paths = list(_paths(raw))
        path = draw(st.sampled_from(paths))
        parent = raw
        for k in path[:-1]:
            parent = parent[k]
        action = draw(st.sampled_from(["rename", "retype", "delete", "add"]))
        key = path[-1]
        if action == "rename":
            parent[_typo(str(key), draw)] = parent.pop(key)
        elif action == "retype":
            parent[key] = draw(ODD_VALUES)
        elif action == "delete":
            parent.pop(key)
        else:
            parent[draw(st.text(min_size=1, max_size=8))] = draw(ODD_VALUES)
        if not isinstance(raw, dict):
            break
    return raw


def _assert_config_or_user_error(raw, source="s.yaml"):
    try:
        config = parse_study(raw, source)
    except WorkbenchError as exc:
        assert isinstance(exc, UserError)
        assert str(exc).startswith(f"{source}: ") and "\n" not in one_paragraph(str(exc))
        return None
    assert isinstance(config, StudyConfig)
    return config


@fuzz(200)
@given(raw=mutated_study())
def test_parse_study_on_mutated_mappings(raw):
    config = _assert_config_or_user_error(raw)
    if config is not None:
        assert "/" not in config.name and config.name not in (".", "..")


@fuzz(60)
@given(raw=mutated_study(), noise=st.text(max_size=20), where=st.integers(0, 400))
def test_load_study_on_yaml_text(raw, noise, where):
    from workbench.study import load_study

    text = yaml.safe_dump(raw, sort_keys=False)
    text = text[:where] + noise + text[where:]
    path = _file(".yaml", text)
    try:
        load_study(path)
    except WorkbenchError as exc:
        assert isinstance(exc, UserError) and str(exc).startswith(str(path)) and "\n" not in one_paragraph(str(exc))


def test_base_study_is_valid():
    assert parse_study(copy.deepcopy(BASE), "s.yaml").name == "fuzz"
