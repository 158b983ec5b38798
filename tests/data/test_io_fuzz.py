"""Fuzz: whatever bytes a user hands us, loading gives a valid table or one DataError, nothing else."""

from __future__ import annotations

import tempfile
from pathlib import Path

import numpy as np
import pandas as pd
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from workbench.data.io import LoadedTable, load_table, read_raw_table
from workbench.errors import DataError

# database=None: the fuzz corpus is not kept in the work tree.
FUZZ = settings(max_examples=200, deadline=None, database=None, suppress_health_check=[HealthCheck.too_slow])

VALID_CSV = "f1,f2,y,run\n1.5,2,low,1\n2.5,3,high,1\n3.5,1,low,2\n4.5,0,high,2\n5,7,low,3\n6,8,high,3\n"
VALID_ARFF = (
    "% comment\n@relation r\n@attribute f1 numeric\n@attribute f2 real\n@attribute run integer\n"
    "@attribute y {low,high}\n@data\n1.5,2,1,low\n2.5,3,1,high\n% mid\n3.5,1,2,low\n4.5,0,2,high\n"
)
# Pieces that tend to break parsers: separators, quotes, line ends, missing/inf markers, bad bytes.
NASTY = ["", ",", ";", "\t", '"', "'", "\n", "\r\n", "\r", " ", "nan", "inf", "-inf", "?", "NA", "1e999",
         "{", "}", "%", "@", "@data", "@attribute x numeric", "\x00", "\ufeff", "é", "low", "high", "1", "-",
         "9" * 30]


def _assert_valid_outcome(path: Path, **kwargs) -> None:
    try:
        table = load_table(path, target="y", **kwargs)
    except DataError as exc:
        assert str(path) in str(exc)
        return
    assert isinstance(table, LoadedTable)
    assert len(table.frame) > 0 and table.n_dropped == 0
    for c in table.features:
        values = table.frame[c].to_numpy()
        assert values.dtype == np.float64 and np.isfinite(values).all()
    if table.classes is not None:
        assert len(table.classes) >= 2
        assert table.frame["y"].notna().all()
    assert len(table.fingerprint) == 64


def _assert_raw_outcome(path: Path) -> None:
    try:
        frame = read_raw_table(path)
    except DataError as exc:
        assert str(path) in str(exc)
        return
    assert len(frame) > 0
    assert all(pd.api.types.is_numeric_dtype(frame[c].dtype) for c in frame.columns)


@st.composite
def mutated(draw, base: str) -> bytes:
    text = base
    for _ in range(draw(st.integers(0, 6))):
        i = draw(st.integers(0, len(text)))
        j = draw(st.integers(i, min(len(text), i + 6)))
        text = text[:i] + draw(st.sampled_from(NASTY) | st.text(max_size=3)) + text[j:]
    data = text.encode("utf-8")
    if draw(st.booleans()) and data:
        k = draw(st.integers(0, len(data) - 1))
        data = data[:k] + draw(st.binary(max_size=3)) + data[k + 1:]
    return data


FILE_KWARGS = st.fixed_dictionaries({}, optional={
    "n_folds": st.integers(2, 4),
    "task": st.sampled_from(["classification", "regression"]),
    "features": st.sampled_from([["f1"], ["f1", "f2"], ["f2", "run"]]),
})


def _with_file(suffix: str, data: bytes, check, **kwargs) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / f"t{suffix}"
        path.write_bytes(data)
        check(path, **kwargs)


@FUZZ
@given(data=st.binary(max_size=200), suffix=st.sampled_from([".csv", ".arff", ".parquet"]))
def test_random_bytes(data, suffix):
    _with_file(suffix, data, _assert_valid_outcome)


@FUZZ
@given(data=mutated(VALID_CSV), kwargs=FILE_KWARGS)
def test_near_valid_csv(data, kwargs):
    _with_file(".csv", data, _assert_valid_outcome, **kwargs)
    _with_file(".csv", data, _assert_raw_outcome)


@FUZZ
@given(data=mutated(VALID_ARFF), kwargs=FILE_KWARGS)
def test_near_valid_arff(data, kwargs):
    _with_file(".arff", data, _assert_valid_outcome, **kwargs)


CELLS = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.none())


@FUZZ
@given(
    f1=st.lists(CELLS, min_size=0, max_size=8),
    labels=st.lists(st.sampled_from(["a", "b", None, "1"]), min_size=8, max_size=8),
    text_feature=st.booleans(),
)
def test_parquet_frames(f1, labels, text_feature):
    n = len(f1)
    frame = pd.DataFrame({"f1": pd.array(f1, dtype="Float64"), "y": labels[:n]})
    if text_feature:
        frame["f2"] = [str(v) for v in f1]
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "t.parquet"
        frame.to_parquet(path, index=False)
        _assert_valid_outcome(path)
        _assert_raw_outcome(path)
