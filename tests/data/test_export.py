"""`workbench data export`: the study's modelling table written as ARFF/CSV/Parquet reads back identical
(workbench's own readers), rows after the source's filters only, class order kept; bad input exits 2."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from workbench.cli import main
from workbench.data.arff import read_arff_text, write_arff
from workbench.data.export import export_dataset, export_format, modelling_frame
from workbench.data.io import load_table
from workbench.data.sources import load_dataset
from workbench.errors import UserError
from workbench.study import load_study

CLASSES = ("low", "moderate", "high")  # declared order, not alphabetical


def _study(tmp_path, n=60, seed=3):
    """A table study whose source drops the rows with slip outside [0, 100] % (a filter)."""
    rng = np.random.default_rng(seed)
    slip = rng.uniform(-20, 120, n)
    table = pd.DataFrame({
        "run": np.repeat(np.arange(n // 10), 10),
        "torque": rng.normal(5, 2, n),
        "var_ax": rng.exponential(1e-3, n),  # small values: full precision must survive the file
        "slip": slip,
    })
    table.to_csv(tmp_path / "table.csv", index=False)
    (tmp_path / "study.yaml").write_text(
        "name: export_case\n"
        "data: {source: table, path: table.csv, target: slip, labels: {edges: [30, 60], names: [low, moderate, high]},\n"
        "       out_of_range: drop, features: [torque, var_ax]}\n"
        "splits: {protocol: repeated_kfold, n_splits: 2, n_repeats: 1}\n"
        "stages: {eda: {}}\n")
    kept = int(((slip >= 0) & (slip <= 100)).sum())
    return tmp_path / "study.yaml", kept


@pytest.fixture
def dataset(tmp_path):
    path, kept = _study(tmp_path)
    ds = load_dataset(load_study(path))
    assert ds.n_rows == kept < 60
    return ds


@pytest.mark.parametrize("fmt", ["arff", "csv", "parquet"])
def test_round_trip_gives_the_same_table(dataset, tmp_path, fmt):
    out = export_dataset(dataset, tmp_path / f"out.{fmt}")
    order = list(CLASSES) if fmt == "csv" else None  # CSV has no class declaration: the study file gives it
    back = load_table(out, target=dataset.target, keep=("run",), class_order=order)
    expected = modelling_frame(dataset)
    assert list(back.frame.columns) == list(dataset.features) + [dataset.target, "run"]
    assert back.classes == CLASSES
    for c in dataset.features:  # bit-identical floats
        assert np.array_equal(back.frame[c].to_numpy(), expected[c].to_numpy())
    assert list(back.frame[dataset.target].astype(str)) == list(expected[dataset.target].astype(str))
    assert np.array_equal(back.frame["run"].to_numpy(dtype=float), expected["run"].to_numpy(dtype=float))


def test_columns_group_first_label_last_and_no_group(dataset, tmp_path):
    assert list(modelling_frame(dataset).columns) == ["run", "torque", "var_ax", "slip_class"]
    text = export_dataset(dataset, tmp_path / "w.arff", include_group=False).read_text()
    table = read_arff_text(text, source="w.arff")
    assert list(table.frame.columns) == ["torque", "var_ax", "slip_class"]
    assert table.nominal == {"slip_class": CLASSES}


def test_write_arff_hand_case():
    frame = pd.DataFrame({"a": [0.1, np.nan], "n": [1, 2],
                          "c": pd.Categorical(["y", "x"], categories=["y", "x"])})
    text = write_arff(frame, relation="r")
    assert "@ATTRIBUTE a NUMERIC" in text and "@ATTRIBUTE n INTEGER" in text and "@ATTRIBUTE c {y, x}" in text
    assert text.rstrip().splitlines()[-2:] == ["0.1,1,y", "?,2,x"]


def test_format_from_suffix_and_errors(tmp_path):
    assert export_format(None, tmp_path / "t.pq") == "parquet"
    assert export_format("csv", tmp_path / "t.anything") == "csv"
    with pytest.raises(UserError, match=r"unknown export format 'xlsx'; expected one of arff, csv, parquet"):
        export_format("xlsx", tmp_path / "t.xlsx")
    with pytest.raises(UserError, match=r"cannot tell the export format .*'\.txt'"):
        export_format(None, tmp_path / "t.txt")


def test_unwritable_path_is_a_user_error_and_leaves_nothing(dataset, tmp_path):
    (tmp_path / "file").write_text("x")
    with pytest.raises(UserError, match=r"file/t\.arff: cannot write the exported table: .*choose another --out"):
        export_dataset(dataset, tmp_path / "file" / "t.arff")
    (tmp_path / "folder").mkdir()
    with pytest.raises(UserError, match="is a folder"):
        export_dataset(dataset, tmp_path / "folder", fmt="csv")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["file", "folder", "study.yaml", "table.csv"]


def test_cli_export_and_bad_input_exit_2(tmp_path, monkeypatch, capsys):
    path, kept = _study(tmp_path)
    monkeypatch.setenv("WORKBENCH_HOME", str(tmp_path / "home"))
    assert main(["data", "export", str(path), "--format", "arff", "--out", str(tmp_path / "t.arff")]) == 0
    assert f"wrote {kept} rows" in capsys.readouterr().out
    assert len(read_arff_text((tmp_path / "t.arff").read_text(), source="t").frame) == kept
    for args in (["--format", "xls", "--out", str(tmp_path / "t.xls")],
                 ["--out", str(tmp_path / "t.arff" / "sub.csv")]):
        assert main(["data", "export", str(path), *args]) == 2
        err = capsys.readouterr().err
        assert err.startswith("error: ") and err.count("\n") == 1 and "Traceback" not in err
