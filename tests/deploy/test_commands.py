"""``workbench predict`` / ``workbench stream`` through their argparse parsers."""

from __future__ import annotations

import argparse

import numpy as np
import pandas as pd
import pytest

from tests.deploy.helpers import FEATURES, export, raw_run, training_table
from workbench.commands.predicting import add_predict_parsers
from workbench.deploy import load_model
from workbench.errors import DataError


def run_cli(argv):
    parser = argparse.ArgumentParser()
    parser.add_argument("-q", "--quiet", action="store_true")
    add_predict_parsers(parser.add_subparsers(dest="command"))
    args = parser.parse_args(argv)
    return args.func(args)


def test_predict_feature_table_csv_and_parquet(tmp_path):
    model_path = export(tmp_path, "gpr")
    table = training_table().iloc[:200]
    table.to_csv(tmp_path / "in.csv", index=False)
    assert run_cli(["predict", str(model_path), "--input", str(tmp_path / "in.csv"),
                    "--output", str(tmp_path / "out.parquet")]) == 0
    out = pd.read_parquet(tmp_path / "out.parquet")
    expected = load_model(model_path).predict_table(pd.read_csv(tmp_path / "in.csv"))
    pd.testing.assert_frame_equal(out, expected)
    assert {"class", "slip_estimate", "slip_std", "p_low", "p_moderate", "p_high"} <= set(out.columns)


def test_predict_raw_run_detected_by_columns(tmp_path):
    model_path = export(tmp_path, "j48")
    raw_run().to_csv(tmp_path / "raw.csv", index=False)
    run_cli(["predict", str(model_path), "--input", str(tmp_path / "raw.csv"), "--output", str(tmp_path / "o.csv")])
    out = pd.read_csv(tmp_path / "o.csv")
    assert len(out) == len(raw_run()) - 29 and "slip_logged" in out


def test_predict_names_missing_columns(tmp_path):
    model_path = export(tmp_path, "j48")
    training_table().drop(columns=["var_gyro_y"]).iloc[:20].to_csv(tmp_path / "in.csv", index=False)
    with pytest.raises(DataError, match=r"in.csv.*'var_gyro_y'.*'gyro_y'"):
        run_cli(["predict", str(model_path), "--input", str(tmp_path / "in.csv")])
    with pytest.raises(DataError, match=r"missing feature column\(s\) 'var_gyro_y'"):
        run_cli(["predict", str(model_path), "--input", str(tmp_path / "in.csv"), "--table"])


def test_predict_bad_cell_names_row_and_line(tmp_path):
    model_path = export(tmp_path, "j48")
    t = training_table()[list(FEATURES)].iloc[:10].astype(object)
    t.iloc[3, 1] = "oops"
    t.to_csv(tmp_path / "in.csv", index=False)
    with pytest.raises(DataError, match=r"var_accel_x.*row 4"):
        run_cli(["predict", str(model_path), "--input", str(tmp_path / "in.csv")])


def test_stream_matches_batch(tmp_path, capsys):
    model_path = export(tmp_path, "forest")
    raw_run().to_csv(tmp_path / "raw.csv", index=False)
    run_cli(["stream", str(model_path), "--input", str(tmp_path / "raw.csv"), "--output", str(tmp_path / "s.csv")])
    stream = pd.read_csv(tmp_path / "s.csv")
    batch = load_model(model_path).predict_raw(raw_run())
    assert (stream["class"].to_numpy() == batch["class"].to_numpy()).all()
    np.testing.assert_allclose(stream["t"], batch["t"])
    assert (stream["latency_us"] > 0).all()
    assert "latency median" in capsys.readouterr().err
