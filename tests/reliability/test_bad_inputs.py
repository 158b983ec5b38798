"""Bad-input catalogue: every malformed input is one paragraph on stderr and exit code 2.

Each case writes a few files into its own folder, runs the real CLI (``python -m workbench
validate|run|report|predict``) in a subprocess and checks:

* exit code 2;
* stderr is one paragraph: it starts with ``error: ``, has no newline except the final one and
  no ``Traceback``;
* the message names the file and the key / column / row (``expected`` fragments, checked as
  substrings).

Cases are validate-only where the error is detectable at validation, ``run`` where it is a data
error. All cases run once, in parallel, in a module-scoped fixture; each test then only reads
its case's outcome.
"""

from __future__ import annotations

import codecs
import os
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from tests.reliability._cli import ForkServer, wb

# --------------------------------------------------------------------------- file builders

Files = dict[str, "bytes | str | Callable[[Path], None]"]


def table_study(path: str = "d.csv", target: str = "y", extra: str = "", splits: str = "n_splits: 3, n_repeats: 1",
                stages: str = "{baselines: {models: [zero_r]}}", name: str = "t") -> str:
    return (
        f"name: {name}\n"
        f"data: {{source: table, path: {path}, target: {target}{extra}}}\n"
        f"splits: {{protocol: repeated_kfold, {splits}}}\n"
        "executor: {backend: joblib, n_jobs: 1}\n"
        f"stages: {stages}\n"
    )


def good_rows(n_per_class: int = 6) -> list[tuple[float, float, str]]:
    rng = np.random.default_rng(0)
    return [(round(float(rng.normal()), 4), round(float(rng.normal()), 4), c)
            for c in ("a", "b") for _ in range(n_per_class)]


def csv_text(rows=None, header: str = "f1,f2,y") -> str:
    rows = good_rows() if rows is None else rows
    return header + "\n" + "".join(",".join(str(v) for v in r) + "\n" for r in rows)


def with_row(i: int, row: str) -> str:
    """The good CSV with data row ``i`` (1-based) replaced by ``row`` (raw text)."""
    lines = csv_text().splitlines()
    lines[i] = row
    return "\n".join(lines) + "\n"


def parquet(frame_or_table) -> Callable[[Path], None]:
    def write(path: Path) -> None:
        table = frame_or_table if isinstance(frame_or_table, pa.Table) else pa.Table.from_pandas(
            frame_or_table, preserve_index=False)
        pq.write_table(table, path)
    return write


def good_frame() -> pd.DataFrame:
    return pd.DataFrame(good_rows(), columns=["f1", "f2", "y"])


ARFF_HEAD = "@relation slip\n@attribute f1 numeric\n@attribute f2 numeric\n@attribute y {a,b}\n@data\n"


def arff_text(rows=None, head: str = ARFF_HEAD) -> str:
    rows = good_rows() if rows is None else rows
    return head + "".join(",".join(str(v) for v in r) + "\n" for r in rows)


def arff_with_row(i: int, row: str) -> str:
    lines = arff_text().splitlines()
    lines[4 + i] = row  # 5 declaration lines: data row i is line 5 + i
    return "\n".join(lines) + "\n"


RAW_STUDY = """\
name: raw
data:
  source: raw_runs
  path: raw
  streams:
    imu: {pattern: "imu_{run}.csv", columns: [ax], time: time}
    pro: {pattern: "pro_{run}.csv", columns: [cur], time: time}
  align: {reference: imu}
  windows: {length_s: 0.5, stride_s: 0.25}
splits: {protocol: repeated_kfold, n_splits: 2, n_repeats: 1}
executor: {backend: joblib, n_jobs: 1}
stages: {baselines: {models: [zero_r]}}
"""


def stream(n: int = 200, rate: float = 100.0, col: str = "ax", t=None, values=None) -> str:
    t = np.arange(n) / rate if t is None else np.asarray(t, dtype=float)
    v = np.sin(np.arange(len(t)) / 7.0) if values is None else values
    return "time," + col + "\n" + "".join(f"{float(a)!r},{float(b)!r}\n" for a, b in zip(t, v, strict=True))


def raw_files(imu: str | None = None, pro: str | None = "default", classes=("A", "B")) -> Files:
    """Two classes x one run each; ``imu``/``pro`` replace that stream's text in *every* run."""
    files: Files = {"s.yaml": RAW_STUDY}
    for c in classes:
        files[f"raw/{c}/imu_00.csv"] = imu if imu is not None else stream()
        if pro is not None:
            files[f"raw/{c}/pro_00.csv"] = stream(40, 20.0, "cur") if pro == "default" else pro
    return files


def model_file(path: Path) -> None:
    from tests.deploy.helpers import export

    out = export(path.parent, "j48")
    out.rename(path)


def tampered_model(path: Path) -> None:
    model_file(path)
    data = bytearray(path.read_bytes())
    data[len(data) // 2] ^= 0xFF
    path.write_bytes(bytes(data))


def pickle_model(path: Path) -> None:
    import pickle

    path.write_bytes(pickle.dumps({"not": "a model"}))


# --------------------------------------------------------------------------- the catalogue


@dataclass(frozen=True)
class Case:
    id: str
    files: Files
    command: tuple[str, ...]
    expected: tuple[str, ...]
    """Fragments the error message must contain (the file, the key/column/row, what is wrong)."""
    before: tuple[tuple[str, ...], ...] = ()
    """Commands that must succeed first (e.g. a run before a report)."""
    env: dict[str, str] = field(default_factory=dict)
    skip: str | None = None
    xfail: str | None = None
    """A known gap in a file this suite may not edit (reported to its owner); strict xfail."""


V = ("validate", "s.yaml")
R = ("run", "s.yaml")
T = {"s.yaml": table_study()}  # the table study, for CSV cases
BAD_UTF8 = b"f1,f2,y\n1,2,a\n3,4,\xffb\n"
HUGE = [(1e308 if i == 0 else r[0], r[1], r[2]) for i, r in enumerate(good_rows())]
SIM_STUDY = "name: sim\ndata: {source: simulated_single_wheel, runs: 2}\n"
GOOD_RUN = {"s.yaml": table_study(), "d.csv": csv_text()}

CASES: list[Case] = [
    # ----------------------------------------------------------------- CSV tables
    Case("csv_not_utf8", {**T, "d.csv": BAD_UTF8}, R, ("d.csv", "line 3", "byte 0xff", "not valid UTF-8")),
    Case("csv_latin1", {**T, "d.csv": "f1,f2,y\n1,2,caf\xe9\n".encode("latin-1")}, R, ("d.csv", "line 2", "UTF-8")),
    Case("csv_bom_then_bad_cell", {**T, "d.csv": codecs.BOM_UTF8 + with_row(4, "1.0,abc,a").encode()}, R,
         ("d.csv", "column 'f2'", "row 4 (line 5)", "'abc'")),
    Case("csv_utf16", {**T, "d.csv": csv_text().encode("utf-16")}, R, ("d.csv", "not valid UTF-8")),
    Case("csv_semicolon", {**T, "d.csv": csv_text().replace(",", ";")}, R, ("d.csv", "line 1", "semicolon")),
    Case("csv_tab", {**T, "d.csv": csv_text().replace(",", "\t")}, R, ("d.csv", "line 1", "tab")),
    Case("csv_ragged_short", {**T, "d.csv": with_row(3, "1.0,a")}, R,
         ("d.csv", "row 3 (line 4)", "has 2 fields but the header has 3")),
    Case("csv_ragged_long", {**T, "d.csv": with_row(5, "1.0,2.0,a,9")}, R,
         ("d.csv", "row 5 (line 6)", "has 4 fields but the header has 3")),
    Case("csv_blank_line_inside", {**T, "d.csv": with_row(2, "")}, R, ("d.csv", "row 2 (line 3)", "is blank")),
    Case("csv_unmatched_quote", {**T, "d.csv": with_row(2, '"1.0,2.0,a')}, R, ("d.csv", "row 2", "quoted field")),
    Case("csv_header_only", {**T, "d.csv": "f1,f2,y\n"}, R, ("d.csv", "no data rows")),
    Case("csv_empty_file", {**T, "d.csv": ""}, R, ("d.csv", "file is empty")),
    Case("csv_whitespace_only", {**T, "d.csv": "  \n\n"}, R, ("d.csv", "only whitespace")),
    Case("csv_duplicate_columns", {**T, "d.csv": csv_text(header="f1,f1,y")}, R,
         ("d.csv", "line 1", "'f1' appears twice", "columns 1 and 2")),
    Case("csv_unnamed_column", {**T, "d.csv": csv_text(header=",f2,y")}, R, ("d.csv", "line 1", "column 1", "no name")),
    Case("csv_nan_cell", {**T, "d.csv": with_row(7, "nan,1.0,b")}, R,
         ("d.csv", "column 'f1'", "row 7 (line 8)", "missing value")),
    Case("csv_empty_cell", {**T, "d.csv": with_row(6, "1.0,,b")}, R,
         ("d.csv", "column 'f2'", "row 6 (line 7)", "missing value")),
    Case("csv_inf_cell", {**T, "d.csv": with_row(8, "inf,1.0,b")}, R,
         ("d.csv", "column 'f1'", "row 8 (line 9)", "not finite")),
    Case("csv_overflow_1e309", {**T, "d.csv": with_row(2, "1e309,1.0,a")}, R,
         ("d.csv", "column 'f1'", "row 2 (line 3)", "not finite")),
    Case("csv_huge_values_1e308_overflow_in_stage", {"s.yaml": table_study(stages="{eda: {}, filter_selection: {}}"),
                                                     "d.csv": csv_text(HUGE)}, R,
         ("d.csv", "column 'f1'", "row 1 (line 2)", "1e+308 is too large", "overflows")),
    Case("raw_huge_values", raw_files(imu=stream(values=[1.0, -1e200] + [0.5] * 198)), R,
         ("imu_00.csv", "column 'ax'", "row 2 (line 3)", "too large")),
    Case("csv_text_in_numeric", {**T, "d.csv": with_row(9, "1.0,2..0,b")}, R,
         ("d.csv", "column 'f2'", "row 9 (line 10)", "'2..0' is not a number")),
    Case("csv_one_class", {**T, "d.csv": csv_text([(r[0], r[1], "a") for r in good_rows()])}, R,
         ("d.csv", "column 'y'", "single class 'a'")),
    Case("csv_class_smaller_than_folds", {**T, "d.csv": csv_text(good_rows()[:8])}, R,
         ("d.csv", "column 'y'", "at least 3 rows per class", "'b' has 2")),
    Case("csv_missing_target", {"s.yaml": table_study(target="Y"), "d.csv": csv_text()}, R,
         ("d.csv", "no target column 'Y'", "did you mean 'y'")),
    Case("csv_missing_feature", {"s.yaml": table_study(extra=", features: [f1, f3]"), "d.csv": csv_text()}, R,
         ("d.csv", "no feature column 'f3'", "'f1', 'f2', 'y'")),
    Case("csv_target_listed_as_feature", {"s.yaml": table_study(extra=", features: [f1, y]"), "d.csv": csv_text()},
         R, ("d.csv", "target 'y' is also listed as a feature")),
    Case("csv_regression_text_target", {"s.yaml": table_study(extra=", task: regression"), "d.csv": csv_text()}, R,
         ("d.csv", "column 'y'", "row 1 (line 2)", "the task is regression")),
    Case("csv_negative_slip_labels", {"s.yaml": table_study(target="slip", extra=", out_of_range: error, labels: {edges: [30, 60], "
                                                            "names: [low, moderate, high]}"),
                                      "d.csv": csv_text([(r[0], r[1], v) for r, v in zip(
                                          good_rows(), [10, 20, -5, 40, 50, 45, 70, 80, 90, 15, 35, 65],
                                          strict=True)], header="f1,f2,slip")}, R,
         ("d.csv", "column 'slip'", "row 3", "-5", "outside [0, 100] %")),
    Case("table_file_not_found", {**T}, R, ("d.csv", "file not found")),
    Case("table_suggests_near_name", {**T, "D.csv": csv_text()}, R, ("d.csv", "file not found", "did you mean 'D.csv'")),
    Case("table_is_directory", {**T, "d.csv/x": "1"}, R, ("d.csv", "is a directory")),
    Case("table_unsupported_suffix", {"s.yaml": table_study(path="d.xlsx"), "d.xlsx": "PK\x03\x04"}, R,
         ("d.xlsx", "unsupported file type '.xlsx'")),
    # ----------------------------------------------------------------- Parquet tables
    Case("parquet_corrupt", {"s.yaml": table_study(path="d.parquet"), "d.parquet": b"PAR1 not really"}, R,
         ("d.parquet", "not a readable Parquet file")),
    Case("parquet_truncated", {"s.yaml": table_study(path="d.parquet"),
                               "d.parquet": lambda p: (parquet(good_frame())(p),
                                                       p.write_bytes(p.read_bytes()[:-40]))}, R,
         ("d.parquet", "not a readable Parquet file")),
    Case("parquet_duplicate_columns", {"s.yaml": table_study(path="d.parquet"), "d.parquet": parquet(pa.table(
        [pa.array([1.0] * 12), pa.array([2.0] * 12), pa.array(["a", "b"] * 6)], names=["f1", "f1", "y"]))}, R,
        ("d.parquet", "schema", "'f1' appears twice")),
    Case("parquet_null", {"s.yaml": table_study(path="d.parquet"),
                          "d.parquet": parquet(good_frame().assign(f2=[1.0, None] + [2.0] * 10))}, R,
         ("d.parquet", "column 'f2'", "row 2", "missing value (a null)")),
    Case("parquet_inf", {"s.yaml": table_study(path="d.parquet"),
                         "d.parquet": parquet(good_frame().assign(f1=[1.0] * 4 + [np.inf] + [2.0] * 7))}, R,
         ("d.parquet", "column 'f1'", "row 5", "not finite")),
    Case("parquet_no_rows", {"s.yaml": table_study(path="d.parquet"), "d.parquet": parquet(good_frame().iloc[:0])}, R,
         ("d.parquet", "no data rows")),
    Case("parquet_text_feature", {"s.yaml": table_study(path="d.parquet"),
                                  "d.parquet": parquet(good_frame().astype({"f1": str}).assign(
                                      f1=["1", "2", "x"] + ["3"] * 9))}, R,
         ("d.parquet", "column 'f1'", "row 3", "'x' is not a number")),
    # ----------------------------------------------------------------- ARFF tables
    Case("arff_bad_nominal", {"s.yaml": table_study(path="d.arff"), "d.arff": arff_with_row(3, "1.0,2.0,c")}, R,
         ("d.arff", "attribute 'y'", "row 3 (line 8)", "'c' is not one of the declared nominal values")),
    Case("arff_ragged_row", {"s.yaml": table_study(path="d.arff"), "d.arff": arff_with_row(2, "1.0,a")}, R,
         ("d.arff", "row 2 (line 7)", "2 values but 3 attributes")),
    Case("arff_bad_number", {"s.yaml": table_study(path="d.arff"), "d.arff": arff_with_row(4, "1.0,abc,a")}, R,
         ("d.arff", "attribute 'f2'", "row 4 (line 9)", "'abc' is not a number")),
    Case("arff_misspelt_keyword", {"s.yaml": table_study(path="d.arff"),
                                   "d.arff": arff_text().replace("@attribute f2", "@atribute f2")}, R,
         ("d.arff", "line 3", "did you mean '@attribute'")),
    Case("arff_duplicate_attribute", {"s.yaml": table_study(path="d.arff"),
                                      "d.arff": arff_text().replace("@attribute f2", "@attribute f1")}, R,
         ("d.arff", "'f1' is declared twice")),
    Case("arff_bad_type", {"s.yaml": table_study(path="d.arff"),
                           "d.arff": arff_text().replace("f2 numeric", "f2 date-ish")}, R,
         ("d.arff", "line 3", "attribute type")),
    Case("arff_no_rows", {"s.yaml": table_study(path="d.arff"), "d.arff": ARFF_HEAD}, R, ("d.arff", "no data rows")),
    Case("arff_missing_value", {"s.yaml": table_study(path="d.arff"), "d.arff": arff_with_row(5, "?,1.0,a")}, R,
         ("d.arff", "column 'f1'", "row 5 (line 10)", "missing value")),
    # ----------------------------------------------------------------- raw multi-rate logs
    Case("raw_folder_missing", {"s.yaml": RAW_STUDY}, R, ("raw", "raw-runs folder not found")),
    Case("raw_missing_stream_file", raw_files(pro=None), R,
         ("raw", "no run could be read", "A/00", "missing stream 'pro'", "pro_00.csv")),
    Case("raw_non_monotonic_time", raw_files(imu=stream(t=[0.0, 0.01, 0.02, 0.015] + [0.03 + i / 100 for i in range(196)])),
         R, ("imu_00.csv", "column 'time'", "row 4", "earlier than row 3")),
    Case("raw_duplicated_timestamps", raw_files(imu=stream(t=[0.0, 0.01, 0.01] + [0.02 + i / 100 for i in range(197)])),
         R, ("imu_00.csv", "column 'time'", "row 3", "repeats row 2")),
    Case("raw_nan_in_stream", raw_files(pro=stream(40, 20.0, "cur", values=[1.0, 2.0, float("nan")] + [3.0] * 37)), R,
         ("pro_00.csv", "no run could be read", "column 'cur'", "row 3 (line 4)", "missing value")),
    Case("raw_missing_column", raw_files(pro=stream(40, 20.0, "current")), R,
         ("pro_00.csv", "no requested column 'cur'", "'current'")),
    Case("raw_ragged_stream", raw_files(imu=stream().replace("\n0.05,", "\n0.05,1,2,", 1)), R,
         ("imu_00.csv", "row 6 (line 7)", "has 4 fields")),
    Case("raw_no_overlap", raw_files(pro=stream(40, 20.0, "cur", t=100 + np.arange(40) / 20)), R,
         ("raw", "no run could be read", "share no time span")),
    # ----------------------------------------------------------------- study files
    Case("study_not_found", {}, V, ("s.yaml", "study file not found")),
    Case("study_is_directory", {"s.yaml/x": "1"}, V, ("s.yaml", "directory")),
    Case("study_not_utf8", {"s.yaml": b"name: caf\xe9\ndata: {source: simulated_single_wheel}\n"}, V,
         ("s.yaml", "not UTF-8", "byte 9")),
    Case("study_bom_unknown_key", {"s.yaml": codecs.BOM_UTF8 + b"name: x\ndata: {source: simulated_single_wheel}\n"
                                                               b"splts: {}\n"}, V,
         ("s.yaml", "unknown key 'splts'", "did you mean 'splits'")),
    Case("study_invalid_yaml", {"s.yaml": "name: x\ndata: {source: simulated_single_wheel\nstages: {}\n"}, V,
         ("s.yaml", "invalid YAML", "line")),
    Case("study_tab_indent", {"s.yaml": "name: x\ndata:\n\tsource: table\n"}, V, ("s.yaml", "invalid YAML", "line 3")),
    Case("study_key_with_newline", {"s.yaml": SIM_STUDY + '"bad\\nkey": 1\n'}, V,
         ("s.yaml", "unknown key 'bad\\nkey'")),
    Case("study_empty", {"s.yaml": ""}, V, ("s.yaml", "study file is empty")),
    Case("study_top_level_list", {"s.yaml": "- name: x\n"}, V, ("s.yaml", "mapping", "got list")),
    Case("study_missing_name", {"s.yaml": "data: {source: simulated_single_wheel}\n"}, V,
         ("s.yaml", "missing required key 'name'")),
    Case("study_unknown_source", {"s.yaml": "name: x\ndata: {source: excel}\n"}, V, ("s.yaml", "data.source", "'excel'")),
    Case("study_unknown_stage", {"s.yaml": SIM_STUDY + "stages: {baseline: {}}\n"}, V,
         ("s.yaml", "unknown stage 'stages.baseline'", "did you mean 'stages.baselines'")),
    Case("study_unknown_stage_param", {"s.yaml": SIM_STUDY + "stages: {baselines: {modles: [j48]}}\n"}, V,
         ("s.yaml", "stages.baselines.modles", "did you mean 'stages.baselines.models'")),
    Case("study_wrong_type_seed", {"s.yaml": SIM_STUDY + "seed: abc\n"}, V, ("s.yaml", "key 'seed'", "'abc'")),
    Case("study_wrong_type_nested", {"s.yaml": SIM_STUDY + "splits: {n_splits: ten}\n"}, V,
         ("s.yaml", "key 'splits.n_splits'", "'ten'")),
    Case("study_out_of_range", {"s.yaml": SIM_STUDY + "splits: {n_splits: 1}\n"}, V,
         ("s.yaml", "key 'splits.n_splits'", "2")),
    Case("study_stages_not_mapping", {"s.yaml": SIM_STUDY + "stages: [eda]\n"}, V, ("s.yaml", "stages")),
    Case("study_stage_params_not_mapping", {"s.yaml": SIM_STUDY + "stages: {eda: 3}\n"}, V,
         ("s.yaml", "stages.eda", "mapping")),
    Case("study_missing_dependency", {"s.yaml": SIM_STUDY + "stages: {decision: {}}\n"}, V,
         ("s.yaml", "stage 'stages.decision' needs stage 'significance'", "stages.significance: {}")),
    Case("study_unknown_model", {"s.yaml": SIM_STUDY + "stages: {baselines: {models: [j49]}}\n"}, V,
         ("s.yaml", "stages.baselines.models", "j49", "j48")),
    Case("study_model_list_null", {"s.yaml": SIM_STUDY + "stages: {baselines: {models: null}}\n"}, V,
         ("s.yaml", "stages.baselines.models", "expected a list of models")),
    Case("study_model_is_a_number", {"s.yaml": SIM_STUDY + "stages: {wrapper_selection: {model: 5}}\n"}, V,
         ("s.yaml", "stages.wrapper_selection.model", "a model is a zoo name")),
    Case("study_bad_optuna_space_bounds", {"s.yaml": SIM_STUDY + "stages: {tuning: {search: {j48: {model: j48, space: "
                                                                 "{max_depth: {type: int, low: 9, high: 3}}}}}}\n"}, V,
         ("s.yaml", "stages.tuning.search.j48.space.max_depth", "'low' must be below 'high'")),
    Case("study_bad_optuna_space_type", {"s.yaml": SIM_STUDY + "stages: {tuning: {search: {j48: {model: j48, space: "
                                                               "{max_depth: {type: normal, low: 1, high: 3}}}}}}\n"},
         V, ("s.yaml", "stages.tuning.search.j48.space.max_depth.type", "'normal'")),
    Case("study_optuna_unknown_param", {"s.yaml": "name: x\ndata: {source: simulated_single_wheel, runs: 2}\n"
                                                  "splits: {n_splits: 2, n_repeats: 1}\n"
                                                  "stages: {tuning: {sweep: null, search: {j48: {model: j48, "
                                                  "n_trials: 2, space: {max_dept: {type: int, low: 1, high: 3}}}}}}\n"},
         R, ("stages.tuning.search.j48.space.max_dept", "max_depth")),
    Case("study_name_path_traversal", {"s.yaml": "name: ../../etc\ndata: {source: simulated_single_wheel}\n"}, V,
         ("s.yaml", "key 'name'", "'../../etc'")),
    Case("study_name_absolute", {"s.yaml": "name: /etc/passwd\ndata: {source: simulated_single_wheel}\n"}, V,
         ("s.yaml", "key 'name'")),
    Case("study_labels_not_increasing", {"s.yaml": "name: x\ndata: {source: simulated_single_wheel, labels: "
                                                   "{edges: [60, 30], names: [a, b, c]}}\n"}, V,
         ("s.yaml", "data.labels", "strictly increasing")),
    Case("study_labels_names_mismatch", {"s.yaml": "name: x\ndata: {source: simulated_single_wheel, labels: "
                                                   "{edges: [30], names: [a, b, c]}}\n"}, V,
         ("s.yaml", "data.labels", "one more entry")),
    Case("study_raw_unknown_reference", {"s.yaml": RAW_STUDY.replace("reference: imu", "reference: gps")}, V,
         ("s.yaml", "align.reference", "'gps'")),
    Case("study_raw_pattern_without_run", {"s.yaml": RAW_STUDY.replace('"imu_{run}.csv"', '"imu.csv"')}, V,
         ("s.yaml", "data.streams.imu.pattern", "{run}")),
    Case("run_unknown_stages_option", {"s.yaml": SIM_STUDY + "stages: {eda: {}}\n"}, ("run", "s.yaml", "--stages", "eda,edb"),
         ("s.yaml", "--stages names 'edb'", "did you mean 'eda'")),
    Case("dask_unreachable", {"s.yaml": SIM_STUDY + "executor: {backend: dask, address: 'tcp://127.0.0.1:9'}\n"
                                                    "stages: {baselines: {models: [zero_r]}}\n"}, R,
         ("executor.address", "tcp://127.0.0.1:9")),
    # ----------------------------------------------------------------- outputs and reports
    Case("report_before_run", GOOD_RUN, ("report", "s.yaml", "--out", "reports"), ("no cached run of study 't'",
                                                                                   "workbench run s.yaml")),
    Case("report_out_is_a_file", {**GOOD_RUN, "reports": "not a folder"}, ("report", "s.yaml", "--out", "reports"),
         ("error: reports: File exists", "a file is in the way where a folder is needed"), before=(R,)),
    Case("report_study_folder_is_a_file", {**GOOD_RUN, "reports/t": "not a folder"},
         ("report", "s.yaml", "--out", "reports"), ("reports/t", "a file is in the way"), before=(R,)),
    Case("report_out_read_only", {**GOOD_RUN}, ("report", "s.yaml", "--out", "ro"), ("ro", "Permission denied", "not writable"),
         before=(R, ("__chmod_ro__",)),
         skip="root ignores file permissions" if hasattr(os, "geteuid") and os.geteuid() == 0 else None),
    Case("workbench_home_is_a_file", {**GOOD_RUN, "home": "a file"}, R, ("CASE/home", "Not a directory", "a file is in the way", "WORKBENCH_HOME"),
         env={"WORKBENCH_HOME": "home"}),
    # ----------------------------------------------------------------- model artefacts (predict)
    Case("predict_model_missing", {"in.csv": csv_text()}, ("predict", "m.wbm", "--input", "in.csv"), ("m.wbm",)),
    Case("predict_model_is_pickle", {"m.wbm": pickle_model, "in.csv": csv_text()},
         ("predict", "m.wbm", "--input", "in.csv"), ("m.wbm", "is a Python pickle", "Nothing was loaded")),
    Case("predict_model_tampered", {"m.wbm": tampered_model, "in.csv": csv_text()},
         ("predict", "m.wbm", "--input", "in.csv"), ("m.wbm",)),
    Case("predict_input_missing_columns", {"m.wbm": model_file, "in.csv": csv_text()},
         ("predict", "m.wbm", "--input", "in.csv", "--table"), ("in.csv", "torque_abs")),
]


# --------------------------------------------------------------------------- running


def _write(folder: Path, files: Files) -> None:
    for rel, content in files.items():
        path = folder / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        if callable(content):
            content(path)
        elif isinstance(content, bytes):
            path.write_bytes(content)
        else:
            path.write_text(content, encoding="utf-8")


def _run_case(case: Case, folder: Path, run=wb):
    folder.mkdir(parents=True)
    _write(folder, case.files)
    home = folder / case.env.get("WORKBENCH_HOME", ".wb")
    for cmd in case.before:
        if cmd == ("__chmod_ro__",):
            (folder / "ro").mkdir()
            (folder / "ro").chmod(0o555)
            continue
        if cmd == ("__rewrite_csv__",):
            (folder / "d.csv").write_text(csv_text(good_rows(7)))
            continue
        out = run("-q", *cmd, cwd=folder, home=home)
        if out.returncode != 0:
            return ("setup failed", cmd, out)
    extra = {k: v for k, v in case.env.items() if k != "WORKBENCH_HOME"}
    out = run("-q", *case.command, cwd=folder, home=home, **extra)
    # Paths in messages are absolute where the workbench resolved them: name the case folder CASE.
    out.stderr = out.stderr.replace(str(folder.resolve()), "CASE").replace(str(folder), "CASE")
    return out


#: ``RELIABILITY_FRESH_PYTHON=1`` runs every case as its own ``python -m workbench`` (slower:
#: ~1.5 s of imports each); by default a warm fork server runs ``workbench.cli.main`` in a forked
#: child per command (see tests/reliability/_forkserver.py), and
#: :func:`test_fork_server_matches_python_m` checks both give the same outcome on a sample.
FRESH = os.environ.get("RELIABILITY_FRESH_PYTHON") == "1"
WORKERS = max(2, min(6, (os.cpu_count() or 2) * 2))


@pytest.fixture(scope="module")
def outcomes(tmp_path_factory):
    """Every case's CLI outcome, run in parallel."""
    root = tmp_path_factory.mktemp("bad_inputs")
    todo = [c for c in CASES if c.skip is None]
    server = None if FRESH else ForkServer(root / "_server", max_jobs=WORKERS)
    try:
        run = wb if server is None else server.run
        with ThreadPoolExecutor(max_workers=WORKERS) as pool:
            futures = {c.id: pool.submit(_run_case, c, root / c.id, run) for c in todo}
            return {k: f.result() for k, f in futures.items()}
    finally:
        if server is not None:
            server.close()


def test_catalogue_is_large_and_ids_are_unique():
    ids = [c.id for c in CASES]
    assert len(ids) == len(set(ids))
    assert len(ids) >= 40
    kinds = {i.split("_")[0] for i in ids}
    assert {"csv", "parquet", "arff", "raw", "study", "report", "predict"} <= kinds


@pytest.mark.parametrize("case", CASES, ids=[c.id for c in CASES])
def test_bad_input_is_one_paragraph_exit_2(case: Case, outcomes):
    if case.skip:
        pytest.skip(case.skip)
    if case.xfail and outcomes[case.id].returncode != 2:
        pytest.xfail(case.xfail)
    out = outcomes[case.id]
    assert not isinstance(out, tuple), f"setup command {out[1]} failed: {out[2].stderr[-2000:]}"
    err = out.stderr
    assert out.returncode == 2, f"exit {out.returncode}; stderr:\n{err[-3000:]}"
    assert "Traceback" not in err, err[-3000:]
    assert err.startswith("error: "), err[-3000:]
    assert err.endswith("\n") and "\n" not in err[:-1], f"not one paragraph:\n{err}"
    missing = [frag for frag in case.expected if frag not in err]
    assert not missing, f"message lacks {missing}:\n{err}"


SAMPLE = ("csv_ragged_short", "parquet_null", "arff_bad_nominal", "raw_duplicated_timestamps", "study_unknown_stage",
          "report_out_is_a_file")


def test_fork_server_matches_python_m(tmp_path, outcomes):
    """The same cases through a fresh ``python -m workbench`` give the same exit code and message."""
    by_id = {c.id: c for c in CASES}
    with ThreadPoolExecutor(max_workers=3) as pool:
        fresh = dict(zip(SAMPLE, pool.map(lambda i: _run_case(by_id[i], tmp_path / i), SAMPLE), strict=True))
    for case_id, out in fresh.items():
        warm = outcomes[case_id]
        assert (out.returncode, out.stderr) == (warm.returncode, warm.stderr), case_id
