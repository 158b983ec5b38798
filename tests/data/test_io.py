"""Tests for workbench.data.io: one DataError per bad table, and the good paths."""

from __future__ import annotations

import subprocess
import sys
import time
from pathlib import Path

import arff as liac_arff
import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from workbench.data.io import LoadedTable, check_time_column, load_table, read_raw_table
from workbench.errors import DataError

ARFF_HEAD = (
    "% a tiny testbed table\n"
    "@relation slip\n"
    "@attribute f1 numeric\n"
    "@attribute f2 real\n"
    "@attribute run integer\n"
    "@attribute y {low,high}\n"
    "\n"
    "@data\n"
)  # so data row 1 is file line 9


def _write(path: Path, content: bytes | str | pd.DataFrame | pa.Table) -> Path:
    if isinstance(content, pd.DataFrame):
        content.to_parquet(path, index=False)
    elif isinstance(content, pa.Table):
        pq.write_table(content, path)
    elif isinstance(content, str):
        path.write_bytes(content.encode("utf-8"))
    else:
        path.write_bytes(content)
    return path


GOOD_CSV = "f1,f2,y\n1.5,2,low\n2.5,3,high\n3.5,1,low\n4.5,0,high\n"

# (file name, content, load_table kwargs, substrings the message must contain)
BAD_TABLES = [
    pytest.param("t.csv", b"", {}, ["t.csv: ", "empty (0 bytes)"], id="csv-empty"),
    pytest.param("t.csv", "f1,f2,y\n", {}, ["t.csv: ", "header", "no data rows"], id="csv-header-only"),
    pytest.param("t.csv", "   \n\n", {}, ["t.csv: ", "only whitespace"], id="csv-whitespace-only"),
    pytest.param("t.csv", b"f1,f2,y\n1,2,low\n3,\xff4,high\n", {},
                 ["t.csv: line 3: ", "byte 0xff", "offset 18", "not valid UTF-8"], id="csv-not-utf8"),
    pytest.param("t.csv", "f1,f1,y\n1,2,low\n", {}, ["t.csv: line 1: ", "'f1' appears twice", "columns 1 and 2"],
                 id="csv-duplicate-columns"),
    pytest.param("t.csv", ",f1,y\n0,1,low\n1,2,high\n", {}, ["t.csv: line 1: ", "column 1", "no name", "index=False"],
                 id="csv-unnamed-index-column"),
    pytest.param("t.csv", "f1;f2;y\n1;2;low\n", {}, ["t.csv: line 1: ", "semicolon", "comma-separated"],
                 id="csv-semicolon-delimiter"),
    pytest.param("t.csv", "f1\tf2\ty\n1\t2\tlow\n", {}, ["t.csv: line 1: ", "tab"], id="csv-tab-delimiter"),
    pytest.param("t.csv", GOOD_CSV, {"target": "Y"}, ["t.csv: ", "no target column 'Y'", "did you mean 'y'"],
                 id="csv-missing-target"),
    pytest.param("t.csv", GOOD_CSV, {"features": ["f1", "F2", "speed"]},
                 ["t.csv: ", "no feature columns 'F2', 'speed'", "'f2' for 'F2'", "columns are 'f1', 'f2', 'y'"],
                 id="csv-missing-features"),
    pytest.param("t.csv", "f1,f2,y\n1,2,low\n2,3,high\n3,abc,low\n", {"features": ["f1", "f2"]},
                 ["t.csv: column 'f2', row 3 (line 4): ", "value 'abc' is not a number"], id="csv-non-numeric"),
    pytest.param("t.csv", "f1,f2,y\n" + "1,2,low\n" * 5 + "4,x,high\n", {},
                 ["t.csv: column 'f2', row 6 (line 7): ", "'x' is not a number"], id="csv-non-numeric-inferred"),
    pytest.param("t.csv", "f1,f2,y\n1,2,low\n2,,high\n", {},
                 ["t.csv: column 'f2', row 2 (line 3): ", "missing value"], id="csv-empty-cell"),
    pytest.param("t.csv", "f1,f2,y\n1,2,low\n2,NA,high\n", {},
                 ["t.csv: column 'f2', row 2 (line 3): ", "missing value"], id="csv-NA-cell"),
    pytest.param("t.csv", "f1,f2,y\n1,2,low\n2,3,high\n-inf,4,low\n", {},
                 ["t.csv: column 'f1', row 3 (line 4): ", "-inf is not finite"], id="csv-inf"),
    pytest.param("t.csv", "f1,f2,y\n1,2,low\n2,3\n", {},
                 ["t.csv: row 2 (line 3): ", "has 2 fields but the header has 3"], id="csv-ragged-short"),
    pytest.param("t.csv", "f1,f2,y\n1,2,low,9\n2,3,high\n", {},
                 ["t.csv: row 1 (line 2): ", "has 4 fields but the header has 3"], id="csv-ragged-long-first"),
    pytest.param("t.csv", "f1,f2,y\n1,2,low\n2,3,high\n4,5,low,9\n", {},
                 ["t.csv: row 3 (line 4): ", "has 4 fields"], id="csv-ragged-long-later"),
    pytest.param("t.csv", "f1,f2,y\n1,2,low\n\n2,3,high\n", {}, ["t.csv: row 2 (line 3): ", "is blank"],
                 id="csv-blank-line"),
    pytest.param("t.csv", 'f1,f2,y\n1,2,low\n2,"3,high\n4,5,low\n', {},
                 ["t.csv: row 2 (line 3): ", "unmatched"], id="csv-unclosed-quote"),
    pytest.param("t.csv", "f1,f2,y\n1,2,low\n2,3,low\n", {}, ["t.csv: column 'y': ", "single class 'low'"],
                 id="csv-single-class"),
    pytest.param("t.csv", "f1,f2,y\n" + "1,2,low\n" * 5 + "2,3,high\n" * 2, {"n_folds": 3},
                 ["t.csv: column 'y': ", "3-fold", "'high' has 2", "low=5"], id="csv-class-smaller-than-folds"),
    pytest.param("t.csv", GOOD_CSV, {"task": "regression"},
                 ["t.csv: column 'y', row 1 (line 2): ", "'low' is not a number", "regression"],
                 id="csv-regression-text-target"),
    pytest.param("t.csv", GOOD_CSV, {"class_order": ["low", "mid"]},
                 ["t.csv: column 'y', row 2 (line 3): ", "label 'high' is not in class_order"], id="csv-unknown-label"),
    pytest.param("t.arff", ARFF_HEAD + "1,2,1,low\n% comment\n2,3,1,mud\n", {},
                 ["t.arff: attribute 'y', row 2 (line 11): ", "'mud' is not one of the declared nominal values {low, high}"],
                 id="arff-bad-nominal"),
    pytest.param("t.arff", ARFF_HEAD + "1,2,1,low\n2,abc,1,high\n", {},
                 ["t.arff: attribute 'f2', row 2 (line 10): ", "'abc' is not a number"], id="arff-non-numeric"),
    pytest.param("t.arff", ARFF_HEAD + "1,2,1,low\n2,?,1,high\n", {},
                 ["t.arff: column 'f2', row 2 (line 10): ", "missing value ('?'"], id="arff-missing-value"),
    pytest.param("t.arff", ARFF_HEAD + "1,2,1,low\n2,1,high\n", {},
                 ["t.arff: row 2 (line 10): ", "has 3 values but 4 attributes"], id="arff-ragged"),
    pytest.param("t.arff", ARFF_HEAD.replace("@attribute f2", "@atribute f2") + "1,2,1,low\n", {},
                 ["t.arff: line 4: ", "unrecognised line", "did you mean '@attribute'"], id="arff-misspelt-keyword"),
    pytest.param("t.arff", ARFF_HEAD.replace("real", "date") + "1,2,1,low\n", {},
                 ["t.arff: line 4: ", "attribute type"], id="arff-unsupported-type"),
    pytest.param("t.arff", ARFF_HEAD.replace("@attribute f2", "@attribute f1") + "1,2,1,low\n", {},
                 ["t.arff: line 4: ", "'f1' is declared twice (lines 3 and 4)"], id="arff-duplicate-attribute"),
    pytest.param("t.arff", ARFF_HEAD.replace("@data\n", ""), {}, ["t.arff: ", "layout"], id="arff-no-data-section"),
    pytest.param("t.arff", ARFF_HEAD, {}, ["t.arff: ", "no data rows"], id="arff-header-only"),
    pytest.param("t.parquet", b"PAR1 this is not parquet", {}, ["t.parquet: ", "not a readable Parquet file"],
                 id="parquet-garbage"),
    pytest.param("t.parquet", pd.DataFrame({"f1": [1.0, np.nan, 3.0], "y": ["a", "b", "a"]}), {},
                 ["t.parquet: column 'f1', row 2: ", "missing value (a null)"], id="parquet-null"),
    pytest.param("t.parquet", pd.DataFrame({"f1": [1.0, 2.0, np.inf], "y": ["a", "b", "a"]}), {},
                 ["t.parquet: column 'f1', row 3: ", "inf is not finite"], id="parquet-inf"),
    pytest.param("t.parquet", pd.DataFrame({"f1": ["1", "2", "two"], "y": ["a", "b", "a"]}), {"features": ["f1"]},
                 ["t.parquet: column 'f1', row 3: ", "'two' is not a number"], id="parquet-text-feature"),
    pytest.param("t.parquet", pa.Table.from_arrays([pa.array([1.0]), pa.array([2.0]), pa.array(["a"])],
                                                   names=["f1", "f1", "y"]), {},
                 ["t.parquet: schema: ", "'f1' appears twice"], id="parquet-duplicate-columns"),
    pytest.param("t.xlsx", b"PK\x03\x04", {}, ["t.xlsx: ", "unsupported file type '.xlsx'", ".csv"],
                 id="unsupported-extension"),
]


@pytest.mark.parametrize(("name", "content", "kwargs", "expected"), BAD_TABLES)
def test_bad_table_gives_one_clear_error(tmp_path, name, content, kwargs, expected):
    path = _write(tmp_path / name, content)
    kwargs = {"target": "y", **kwargs}
    with pytest.raises(DataError) as info:
        load_table(path, **kwargs)
    message = str(info.value)
    assert message.startswith(str(path)), message
    for piece in expected:
        assert piece.replace(name + ":", f"{path}:") in message, f"{piece!r} not in {message!r}"


def test_missing_file_suggests_close_name(tmp_path):
    _write(tmp_path / "slip_runs.csv", GOOD_CSV)
    with pytest.raises(DataError, match=r"slip_run\.csv: file not found; did you mean 'slip_runs\.csv'\?"):
        load_table(tmp_path / "slip_run.csv", target="y")


def test_directory_is_not_a_file(tmp_path):
    (tmp_path / "d.csv").mkdir()
    with pytest.raises(DataError, match=r"d\.csv: is a directory; expected a data file"):
        load_table(tmp_path / "d.csv", target="y")


def test_undecodable_bytes_offset_counts_the_bom(tmp_path):
    path = _write(tmp_path / "t.csv", b"\xef\xbb\xbff1,y\n1,a\n\xfe,b\n")
    with pytest.raises(DataError, match=r"line 3: byte 0xfe at byte offset 12 "):
        load_table(path, target="y")


def test_bad_argument_values_are_programming_errors(tmp_path):
    path = _write(tmp_path / "t.csv", GOOD_CSV)
    with pytest.raises(ValueError, match="task must be"):
        load_table(path, target="y", task="clustering")
    with pytest.raises(ValueError, match="n_folds"):
        load_table(path, target="y", n_folds=1)


# --------------------------------------------------------------------------------------------
# good paths


def _reference_frame(n: int = 60, seed: int = 3) -> pd.DataFrame:
    rng = np.random.default_rng(seed)
    return pd.DataFrame({
        "t": np.arange(n) * 0.01,
        "f1": rng.normal(size=n) * 1e3,
        "y": rng.choice(["high", "low", "moderate"], n),
        "f2": rng.exponential(size=n) / 7,
        "run": np.repeat(np.arange(n // 10), 10),
    })


def _to_arff(frame: pd.DataFrame, classes: list[str]) -> str:
    kinds = {"t": "NUMERIC", "f1": "REAL", "f2": "NUMERIC", "run": "INTEGER", "y": classes}
    return liac_arff.dumps({
        "relation": "slip",
        "attributes": [(c, kinds[c]) for c in frame.columns],
        "data": frame.astype(object).to_numpy().tolist(),
    })


def test_csv_parquet_arff_round_trip_to_same_frame_and_fingerprint(tmp_path):
    ref = _reference_frame()
    order = ["low", "moderate", "high"]  # not alphabetical: the ARFF declaration sets it
    ref.to_csv(tmp_path / "t.csv", index=False)
    ref.to_parquet(tmp_path / "t.parquet", index=False)
    _write(tmp_path / "t.arff", _to_arff(ref, order))

    from_csv = load_table(tmp_path / "t.csv", target="y", class_order=order, n_folds=5)
    from_parquet = load_table(tmp_path / "t.parquet", target="y", class_order=order, n_folds=5)
    from_arff = load_table(tmp_path / "t.arff", target="y", n_folds=5)

    for table in (from_csv, from_parquet, from_arff):
        assert isinstance(table, LoadedTable)
        assert table.features == ["f1", "f2"]
        assert table.classes == tuple(order)
        assert table.n_dropped == 0
        assert list(table.frame.columns) == ["f1", "f2", "y", "run", "t"]
        assert table.frame["f1"].dtype == np.float64
        np.testing.assert_array_equal(table.frame["f1"].to_numpy(), ref["f1"].to_numpy())
        assert table.frame["y"].astype(str).tolist() == ref["y"].tolist()
    pd.testing.assert_frame_equal(from_csv.frame, from_parquet.frame)
    pd.testing.assert_frame_equal(from_csv.frame, from_arff.frame)
    assert from_csv.fingerprint == from_parquet.fingerprint == from_arff.fingerprint
    assert len(from_csv.fingerprint) == 64


def test_loaded_frame_written_back_to_parquet_reloads_identically(tmp_path):
    first = load_table(_write(tmp_path / "t.csv", GOOD_CSV), target="y", class_order=["low", "high"])
    first.frame.to_parquet(tmp_path / "back.parquet", index=False)
    again = load_table(tmp_path / "back.parquet", target="y")
    assert again.classes == ("low", "high")  # categorical order survives Parquet
    assert again.fingerprint == first.fingerprint


def test_fingerprint_depends_on_content_and_class_order(tmp_path):
    base = load_table(_write(tmp_path / "a.csv", GOOD_CSV), target="y")
    changed = load_table(_write(tmp_path / "b.csv", GOOD_CSV.replace("4.5", "4.25")), target="y")
    reordered = load_table(tmp_path / "a.csv", target="y", class_order=["low", "high"])
    assert base.classes == ("high", "low")
    assert len({base.fingerprint, changed.fingerprint, reordered.fingerprint}) == 3


def test_fingerprint_is_stable_across_processes(tmp_path):
    path = _write(tmp_path / "t.csv", GOOD_CSV)
    here = load_table(path, target="y").fingerprint
    code = ("import sys; from workbench.data.io import load_table; "
            "print(load_table(sys.argv[1], target='y').fingerprint)")
    out = subprocess.run([sys.executable, "-c", code, str(path)], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == here


def test_bom_is_stripped_so_first_column_name_is_right(tmp_path):
    path = _write(tmp_path / "t.csv", b"\xef\xbb\xbf" + GOOD_CSV.encode())
    table = load_table(path, target="y", features=["f1", "f2"])
    assert table.frame.columns[0] == "f1"
    assert table.fingerprint == load_table(_write(tmp_path / "u.csv", GOOD_CSV), target="y").fingerprint


def test_crlf_and_trailing_blank_lines_are_fine_and_rows_still_counted(tmp_path):
    path = _write(tmp_path / "t.csv", GOOD_CSV.replace("\n", "\r\n") + "\r\n\r\n")
    assert load_table(path, target="y").n_rows == 4
    bad = _write(tmp_path / "b.csv", "f1,y\r\n1,a\r\nx,b\r\n")
    with pytest.raises(DataError, match=r"column 'f1', row 2 \(line 3\): value 'x'"):
        load_table(bad, target="y", features=["f1"])


def test_line_numbers_follow_quoted_multiline_fields(tmp_path):
    path = _write(tmp_path / "t.csv", 'note,f1,y\n"two\nlines",1,a\nok,oops,b\n')
    with pytest.raises(DataError, match=r"column 'f1', row 2 \(line 4\)"):
        load_table(path, target="y", features=["f1"])


def test_inferred_features_skip_text_columns_with_a_warning(tmp_path):
    path = _write(tmp_path / "t.csv", "site,f1,const,y,run\nA,1,5,a,1\nB,2,5,b,1\nC,3,5,a,2\n")
    table = load_table(path, target="y")
    assert table.features == ["f1", "const"]
    assert list(table.frame.columns) == ["f1", "const", "y", "run"]
    assert any("'site' is not numeric" in w for w in table.warnings)
    assert any("'const' is constant" in w for w in table.warnings)


def test_numeric_labels_sort_by_value_and_regression_target_is_float(tmp_path):
    path = _write(tmp_path / "t.csv", "f1,y\n1,10\n2,2\n3,10\n4,2\n")
    assert load_table(path, target="y").classes == ("2", "10")
    reg = load_table(path, target="y", task="regression")
    assert reg.classes is None and reg.frame["y"].dtype == np.float64


def test_arff_declared_class_without_rows_is_a_warning(tmp_path):
    text = ARFF_HEAD.replace("{low,high}", "{low,mid,high}") + "1,2,1,low\n2,3,1,high\n"
    table = load_table(_write(tmp_path / "t.arff", text), target="y")
    assert table.classes == ("low", "high")
    assert any("'mid'" in w and "no rows" in w for w in table.warnings)


def test_small_csv_loads_fast(tmp_path):
    rng = np.random.default_rng(0)
    frame = pd.DataFrame(rng.normal(size=(13_000, 9)), columns=[f"f{i}" for i in range(9)])
    frame["y"] = rng.choice(["low", "high"], len(frame))
    frame.to_csv(tmp_path / "t.csv", index=False)
    load_table(tmp_path / "t.csv", target="y")  # warm imports
    best = min(_timed(lambda: load_table(tmp_path / "t.csv", target="y", n_folds=10)) for _ in range(3))
    # A guard against a pathological (per-row Python) path, not a benchmark: loading speed is
    # measured in `make bench`; this bound holds on a loaded shared machine too.
    assert best < 1.0, f"13k x 10 CSV took {best * 1e3:.0f} ms"


def _timed(fn) -> float:
    start = time.perf_counter()
    fn()
    return time.perf_counter() - start


# --------------------------------------------------------------------------------------------
# raw run tables and the time check


def test_read_raw_table_good_and_selected_columns(tmp_path):
    path = _write(tmp_path / "run.csv", "t,current,count\n0.0,1.5,1\n0.01,1.6,2\n")
    frame = read_raw_table(path)
    assert list(frame.columns) == ["t", "current", "count"]
    assert frame["count"].dtype == np.int64 and frame["current"].dtype == np.float64
    assert list(read_raw_table(path, columns=["current"]).columns) == ["current"]
    with pytest.raises(DataError, match=r"no requested column 'curent' \(did you mean 'current'"):
        read_raw_table(path, columns=["curent"])


@pytest.mark.parametrize(("content", "expected"), [
    ("t,current\n0.0,1.5\n0.01\n", r"run\.csv: row 2 \(line 3\): has 1 field but the header has 2"),
    ("t,current\n0.0,1.5\n0.01,high\n", r"run\.csv: column 'current', row 2 \(line 3\): value 'high' is not a number"),
    ("t,current\n0.0,1.5\n0.01,\n", r"run\.csv: column 'current', row 2 \(line 3\): missing value"),
    ("", r"run\.csv: file is empty"),
])
def test_read_raw_table_bad(tmp_path, content, expected):
    with pytest.raises(DataError, match=expected):
        read_raw_table(_write(tmp_path / "run.csv", content))


def test_read_raw_table_rejects_arff(tmp_path):
    with pytest.raises(DataError, match="unsupported file type '.arff'"):
        read_raw_table(_write(tmp_path / "run.arff", ARFF_HEAD + "1,2,1,low\n"))


def test_check_time_column():
    good = pd.DataFrame({"t": [0.0, 0.1, 0.2, 0.0, 0.1], "run": [1, 1, 1, 2, 2]})
    check_time_column(good.iloc[:3], source="r.csv")
    check_time_column(good, by="run", source="r.csv")
    with pytest.raises(DataError, match=r"r\.csv: column 't', row 4: timestamp 0\.0 is earlier than row 3 \(0\.2\)"):
        check_time_column(good, source="r.csv")
    dup = pd.DataFrame({"t": [0.0, 0.1, 0.1, 0.2]})
    with pytest.raises(DataError, match=r"r\.csv: column 't', row 3: timestamp 0\.1 repeats row 2"):
        check_time_column(dup, source="r.csv")
    interleaved = pd.DataFrame({"t": [0.0, 0.0, 0.1, 0.05], "run": ["a", "b", "a", "b"]})
    check_time_column(interleaved, by="run", source="r.csv")
    interleaved.loc[3, "t"] = 0.0
    with pytest.raises(DataError, match=r"row 4: timestamp 0\.0 repeats row 2 within run 'b'"):
        check_time_column(interleaved, by="run", source="r.csv")
    with pytest.raises(DataError, match=r"r\.csv: no column 'time'"):
        check_time_column(good, "time", source="r.csv")


def test_arff_line_numbers_count_leading_blank_lines_and_bom(tmp_path):
    text = "\n\n" + ARFF_HEAD + "1,2,1,low\n2,3,1,mud\n"  # liac-arff alone would report line 10
    path = _write(tmp_path / "t.arff", b"\xef\xbb\xbf" + text.encode())
    with pytest.raises(DataError, match=r"attribute 'y', row 2 \(line 12\): value 'mud'"):
        load_table(path, target="y")


def test_other_classes_drop_restricts_to_listed_classes_and_counts_the_rest(tmp_path):
    rows = ["f1,y,run"] + [f"{i}.5,{c},{i % 3}" for i, c in enumerate(["a", "b", "c", "a", "c", "b", "c"])]
    path = _write(tmp_path / "t.csv", "\n".join(rows) + "\n")
    with pytest.raises(DataError, match="label 'c' is not in class_order"):
        load_table(path, target="y", class_order=["b", "a"])
    table = load_table(path, target="y", class_order=["b", "a"], other_classes="drop")
    assert table.classes == ("b", "a")
    assert table.n_dropped == 3
    assert table.frame["y"].astype(str).tolist() == ["a", "b", "a", "b"]
    assert table.frame["f1"].tolist() == [0.5, 1.5, 3.5, 5.5]  # rows kept in file order, index reset
    assert list(table.frame.index) == [0, 1, 2, 3]
    assert any("removed 3 of 7 rows" in w and "'c' 3" in w for w in table.warnings)


def test_other_classes_drop_through_a_study_file(tmp_path):
    from workbench.data.sources import load_dataset
    from workbench.study import load_study

    rng = np.random.default_rng(0)
    labels = np.array(["x", "y", "z"] * 20)
    pd.DataFrame({"f1": rng.normal(size=60), "f2": rng.normal(size=60), "label": labels,
                  "run": np.repeat(np.arange(6), 10)}).to_csv(tmp_path / "t.csv", index=False)
    (tmp_path / "s.yaml").write_text(
        "name: restrict\ndata: {source: table, path: t.csv, target: label, classes: [z, x], other_classes: drop}\n"
        "splits: {protocol: repeated_kfold, n_splits: 2, n_repeats: 1}\nstages: {baselines: {models: [zero_r]}}\n")
    dataset = load_dataset(load_study(tmp_path / "s.yaml"))
    assert tuple(dataset.classes) == ("z", "x")
    assert len(dataset.y) == 40
