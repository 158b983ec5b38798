"""Bad-input catalogue, part 2 (issue #19): one case per hardening mechanism, beyond part 1.

Same contract as :mod:`tests.reliability.test_bad_inputs` (whose runner and builders it reuses):
the real CLI, in a child capped in memory and time (:mod:`tests.reliability._cli`), must exit 2
with one paragraph naming the file and what was expected -- never a traceback, a hang or an
out-of-memory death. Mechanisms: bounded YAML (alias expansion, depth, size, duplicate keys),
non-regular paths (FIFO, device, symlink loop), schema checks of values libraries reject late
(seeds, n_jobs, Dask address, Optuna URL, estimator parameters asked of scikit-learn), table
limits (bytes, columns), model-file bounds in both archive layers, the model key (HMAC), a
manifest that disagrees with its model, and one timestamp rule for ``predict --raw``/``stream``.

Limits are lowered per case through their ``WORKBENCH_MAX_*`` variables where a real-size input
would be slow to build; the alias bomb, the 10 001-column CSV and the 3 GB archive members use
the defaults.
"""

from __future__ import annotations

import os
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from tests.reliability import _wbm
from tests.reliability._cli import ForkServer
from tests.reliability.test_bad_inputs import (
    ARFF_HEAD,
    SIM_STUDY,
    WORKERS,
    Case,
    _run_case,
    arff_text,
    csv_text,
    good_frame,
    model_file,
    parquet,
    raw_files,
    table_study,
)

V = ("validate", "s.yaml")
R = ("run", "s.yaml")
T = {"s.yaml": table_study()}
GOOD = {"s.yaml": table_study(), "d.csv": csv_text()}
KEY_ENV = {"WORKBENCH_MODEL_KEY": _wbm.KEY}

BOMB = "".join(
    [f"l0: &l0 [{', '.join(['x'] * 9)}]\n"]
    + [f"l{i}: &l{i} [{', '.join([f'*l{i - 1}'] * 9)}]\n" for i in range(1, 9)]
)  # 9**9 ~ 387 million leaves from ~700 bytes


def _study(extra: str) -> str:
    return SIM_STUDY + extra


def fifo(path: Path) -> None:
    os.mkfifo(path)


def symlink_to(target: str):
    def make(path: Path) -> None:
        path.symlink_to(target)
    return make


def symlink_loop(path: Path) -> None:
    other = path.with_name(path.name + ".loop")
    other.symlink_to(path.name)
    path.symlink_to(other.name)


def directory(path: Path) -> None:
    path.mkdir()


def signed_model(key: str):
    def write(path: Path) -> None:
        model_file(path)
        manifest, payload = _wbm.members(path)
        _wbm.reseal(path, manifest, payload, key=key, fix_payload_hash=False)
    return write


def raw_input(t) -> str:
    """A raw run for the j48 test model (torque + the variance signals) with the given time column."""
    from tests.deploy.helpers import raw_run

    run = raw_run().iloc[: len(t)].copy()
    run["t"] = t
    return run.to_csv(index=False)


def _t(n=300, bad=None):
    t = list(np.arange(n) / 100.0)
    if bad == "decreasing":
        t[150] = t[148] - 0.001
    elif bad == "repeat":
        t[150] = t[149]
    return t


def wide_csv(n_cols: int) -> str:
    header = ",".join([f"f{i}" for i in range(n_cols)] + ["y"])
    row = ",".join(["1.0"] * n_cols)
    return header + "\n" + "".join(f"{row},{c}\n" for c in ("a", "b") * 6)


SWEEP = "stages: {{tuning: {{sweep: {{model: j48, parameter: {p}, values: {v}}}, search: {{}}}}}}\n"
SEARCH = "stages: {{tuning: {{sweep: null, search: {{j48: {{model: j48, space: {{{space}}}}}}}}}}}\n"

CASES: list[Case] = [
    # ----------------------------------------------------------------- bounded YAML
    Case("study_alias_bomb_under_description", {"s.yaml": _study(BOMB + "description: *l8\n")}, V,
         ("s.yaml", "after alias expansion", "WORKBENCH_MAX_YAML_NODES", "line")),
    Case("study_alias_bomb_under_stage_params", {"s.yaml": _study(BOMB + "stages: {eda: {x: *l8}}\n")}, V,
         ("s.yaml", "after alias expansion")),
    Case("study_alias_bomb_as_stage_list", {"s.yaml": _study(BOMB + "stages: *l8\n")}, V, ("s.yaml", "after alias expansion")),
    Case("study_recursive_alias", {"s.yaml": _study("description: &r [1, *r]\n")}, V, ("s.yaml", "recursive alias", "line 3")),
    Case("study_too_deep", {"s.yaml": _study("description: " + "[" * 200 + "]" * 200 + "\n")}, V,
         ("s.yaml", "nesting depth", "WORKBENCH_MAX_YAML_DEPTH")),
    Case("study_over_size_limit", {"s.yaml": _study("# " + "x" * 1_100_000 + "\n")}, V,
         ("s.yaml", "size of a study file", "1_048_576", "WORKBENCH_MAX_STUDY_BYTES")),
    Case("study_limit_lowered_by_env", {"s.yaml": SIM_STUDY}, V, ("s.yaml", "over the limit of 10 bytes"),
         env={"WORKBENCH_MAX_STUDY_BYTES": "10"}),
    Case("study_limit_env_not_a_number", {"s.yaml": SIM_STUDY}, V, ("WORKBENCH_MAX_YAML_NODES", "positive integer"),
         env={"WORKBENCH_MAX_YAML_NODES": "lots"}),
    Case("study_duplicate_top_level_key", {"s.yaml": _study("seed: 1\nseed: 2\n")}, V,
         ("s.yaml", "line 4", "key 'seed' appears twice", "first on line 3")),
    Case("study_stage_listed_twice", {"s.yaml": _study("stages:\n  eda: {}\n  baselines: {}\n  eda: {max_points: 1}\n")},
         V, ("s.yaml", "line 6", "'eda' appears twice")),
    Case("study_duplicate_nested_key", {"s.yaml": _study("splits: {n_splits: 3, n_splits: 5}\n")}, V,
         ("s.yaml", "'n_splits' appears twice")),
    Case("study_duplicate_key_via_quoting", {"s.yaml": _study("'seed': 1\n\"seed\": 2\n")}, V, ("s.yaml", "'seed' appears twice")),
    # ----------------------------------------------------------------- paths that are not regular files
    Case("study_is_fifo", {"s.yaml": fifo}, V, ("s.yaml", "is a FIFO")),
    Case("study_is_dev_zero", {}, ("validate", "/dev/zero"), ("/dev/zero", "is a device")),
    Case("study_symlink_to_dev_zero", {"s.yaml": symlink_to("/dev/zero")}, V, ("s.yaml", "is a device")),
    Case("study_symlink_loop", {"s.yaml": symlink_loop}, V, ("s.yaml", "symbolic link loop")),
    Case("table_is_fifo", {**T, "d.csv": fifo}, R, ("d.csv", "is a FIFO")),
    Case("table_is_dev_zero", {"s.yaml": table_study(path="/dev/zero")}, R, ("/dev/zero", "is a device")),
    Case("table_symlink_to_dev_zero", {**T, "d.csv": symlink_to("/dev/zero")}, R, ("/dev/zero", "is a device")),
    Case("table_symlink_loop", {**T, "d.csv": symlink_loop}, R, ("d.csv", "symbolic link loop")),
    Case("raw_stream_is_fifo", {**raw_files(), "raw/A/imu_00.csv": fifo, "raw/B/imu_00.csv": fifo}, R,
         ("imu_00.csv", "no run could be read")),
    Case("predict_model_is_fifo", {"m.wbm": fifo, "in.csv": csv_text()}, ("predict", "m.wbm", "--input", "in.csv"),
         ("m.wbm", "not a file")),
    Case("predict_input_is_dev_zero", {"m.wbm": model_file}, ("predict", "m.wbm", "--input", "/dev/zero"),
         ("/dev/zero", "is a device")),
    # ----------------------------------------------------------------- values a library would refuse late
    Case("study_name_trailing_newline", {"s.yaml": 'name: "t\\n"\ndata: {source: simulated_single_wheel}\n'}, V,
         ("s.yaml", "key 'name'", "'t\\n'")),
    Case("study_name_block_scalar", {"s.yaml": "name: |\n  t\ndata: {source: simulated_single_wheel}\n"}, V,
         ("s.yaml", "key 'name'")),
    Case("study_seed_true", {"s.yaml": _study("seed: true\n")}, V, ("s.yaml", "key 'seed'", "boolean")),
    Case("study_seed_yes", {"s.yaml": _study("seed: yes\n")}, V, ("s.yaml", "key 'seed'", "boolean")),
    Case("study_seed_negative", {"s.yaml": _study("seed: -1\n")}, V, ("s.yaml", "key 'seed'", "0..4294967295", "-1")),
    Case("study_seed_too_large", {"s.yaml": _study("seed: 4294967296\n")}, V, ("s.yaml", "key 'seed'", "4294967296")),
    Case("study_simulator_seed_negative", {"s.yaml": "name: x\ndata: {source: simulated_single_wheel, seed: -5}\n"}, V,
         ("s.yaml", "key 'data.seed'", "0..4294967295")),
    Case("study_rover_seed_bool", {"s.yaml": "name: x\ndata: {source: simulated_rover, seed: false}\n"}, V,
         ("s.yaml", "key 'data.seed'", "boolean")),
    Case("study_n_jobs_zero", {"s.yaml": _study("executor: {n_jobs: 0}\n")}, V, ("s.yaml", "key 'executor.n_jobs'", "got 0")),
    Case("study_n_jobs_bool", {"s.yaml": _study("executor: {n_jobs: true}\n")}, V, ("s.yaml", "key 'executor.n_jobs'")),
    Case("study_dask_garbage_address", {"s.yaml": _study("executor: {backend: dask, address: 'garbage::://x'}\n")}, V,
         ("s.yaml", "key 'executor.address'", "'garbage::://x'", "tcp://host:port")),
    Case("study_dask_port_out_of_range", {"s.yaml": _study("executor: {backend: dask, address: 'tcp://localhost:70000'}\n")},
         V, ("s.yaml", "key 'executor.address'", "70000")),
    Case("study_dask_no_port", {"s.yaml": _study("executor: {backend: dask, address: 'tcp://localhost'}\n")}, V,
         ("s.yaml", "key 'executor.address'", "port")),
    Case("study_dask_http_scheme", {"s.yaml": _study("executor: {backend: dask, address: 'http://localhost:8787'}\n")}, V,
         ("s.yaml", "key 'executor.address'", "unknown scheme 'http'")),
    Case("study_dask_refused_at_validate", {"s.yaml": _study("executor: {backend: dask, address: 'tcp://127.0.0.1:9'}\n")},
         V, ("s.yaml", "executor.address", "cannot reach")),
    Case("study_optuna_unknown_scheme", {"s.yaml": _study("optuna: {storage: 'foo://bar/db'}\n")}, V,
         ("s.yaml", "key 'optuna.storage'", "unknown database scheme 'foo'")),
    Case("study_optuna_not_a_url", {"s.yaml": _study("optuna: {storage: 'my database'}\n")}, V,
         ("s.yaml", "key 'optuna.storage'", "not a database URL")),
    Case("study_optuna_in_memory", {"s.yaml": _study("optuna: {storage: 'sqlite://'}\n")}, V,
         ("s.yaml", "key 'optuna.storage'", "in-memory")),
    Case("study_optuna_driver_missing", {"s.yaml": _study("optuna: {storage: 'mysql://u@localhost/db'}\n")}, V,
         ("s.yaml", "key 'optuna.storage'", "driver", "not installed")),
    Case("study_optuna_folder_missing", {"s.yaml": _study("optuna: {storage: 'sqlite:////nonexistent/dir/o.db'}\n")}, V,
         ("s.yaml", "optuna.storage", "/nonexistent/dir", "does not exist")),
    Case("study_optuna_path_is_a_directory", {"s.yaml": _study("optuna: {storage: 'sqlite:///adir'}\n"), "adir": directory},
         V, ("s.yaml", "optuna.storage", "cannot open the database")),
    Case("study_optuna_bad_at_run_too", {"s.yaml": _study("optuna: {storage: 'sqlite:////nonexistent/o.db'}\n"
                                                         "stages: {eda: {}}\n")}, R,
         ("s.yaml", "optuna.storage", "does not exist")),
    Case("study_features_empty_list", {"s.yaml": table_study(extra=", features: []"), "d.csv": csv_text()}, V,
         ("s.yaml", "key 'data.features'", "empty list")),
    Case("study_sweep_value_below_range", {"s.yaml": _study(SWEEP.format(p="min_samples_leaf", v="[0, 1, 2]"))}, V,
         ("s.yaml", "stages.tuning.sweep", "min_samples_leaf=0", "range [1, inf)")),
    Case("study_sweep_value_wrong_type", {"s.yaml": _study(SWEEP.format(p="max_depth", v="[3, deep]"))}, V,
         ("s.yaml", "stages.tuning.sweep", "max_depth='deep'")),
    Case("study_sweep_unknown_parameter", {"s.yaml": _study(SWEEP.format(p="max_dept", v="[1, 2]"))}, R,
         ("stages.tuning.sweep.parameter", "max_dept", "did you mean 'max_depth'")),
    Case("study_search_bound_out_of_range", {"s.yaml": _study(SEARCH.format(space="max_depth: {type: int, low: -3, high: 5}"))},
         V, ("s.yaml", "stages.tuning.search.j48", "space.max_depth", "-3")),
    Case("study_search_bad_choice", {"s.yaml": _study(SEARCH.format(
        space="criterion: {type: categorical, choices: [gini, bogus]}"))}, V,
         ("s.yaml", "stages.tuning.search.j48", "space.criterion", "'bogus'")),
    Case("study_search_log_from_zero", {"s.yaml": _study(SEARCH.format(
        space="ccp_alpha: {type: float, low: 0, high: 0.1, log: true}"))}, V, ("s.yaml", "space.ccp_alpha", "log dimension needs low > 0")),
    Case("study_model_param_out_of_range", {"s.yaml": _study("stages: {baselines: {models: [{name: j48, params: "
                                                             "{max_depth: 0}}]}}\n")}, V,
         ("s.yaml", "stages.baselines.models", "max_depth", "Got 0")),
    Case("study_base_params_rejected", {"s.yaml": _study("stages: {tuning: {sweep: null, search: {j48: {model: j48, "
                                                         "base_params: {splitter: sideways}}}}}\n")}, V,
         ("s.yaml", "stages.tuning.search.j48", "base_params", "'sideways'")),
    # ----------------------------------------------------------------- table limits and missing-value markers
    Case("csv_over_byte_limit", {**GOOD}, R, ("d.csv", "size of a data table", "WORKBENCH_MAX_TABLE_BYTES"),
         env={"WORKBENCH_MAX_TABLE_BYTES": "64"}),
    Case("csv_too_many_columns_default_limit", {**T, "d.csv": wide_csv(10_001)}, R,
         ("d.csv", "line 1", "columns of a data table is 10_002", "WORKBENCH_MAX_TABLE_COLUMNS")),
    Case("csv_columns_limit_lowered", {**GOOD}, R, ("d.csv", "line 1", "over the limit of 2 columns"),
         env={"WORKBENCH_MAX_TABLE_COLUMNS": "2"}),
    Case("arff_too_many_attributes", {"s.yaml": table_study(path="d.arff"), "d.arff": arff_text()}, R,
         ("d.arff", "line 4", "over the limit of 2 columns"), env={"WORKBENCH_MAX_TABLE_COLUMNS": "2"}),
    Case("arff_over_byte_limit", {"s.yaml": table_study(path="d.arff"), "d.arff": arff_text()}, R,
         ("d.arff", "size of a data table"), env={"WORKBENCH_MAX_TABLE_BYTES": "64"}),
    Case("parquet_too_many_columns", {"s.yaml": table_study(path="d.parquet"), "d.parquet": parquet(good_frame())}, R,
         ("d.parquet", "schema", "over the limit of 2 columns"), env={"WORKBENCH_MAX_TABLE_COLUMNS": "2"}),
    Case("raw_stream_over_byte_limit", raw_files(), R, ("imu_00.csv", "size of a data table"),
         env={"WORKBENCH_MAX_TABLE_BYTES": "300"}),
    Case("csv_empty_target_cell_is_still_missing", {**T, "d.csv": csv_text().replace(",a\n", ",\n", 1)}, R,
         ("d.csv", "column 'y'", "row 1", "missing value")),
    # ----------------------------------------------------------------- model files: key, manifest, both archive layers
    Case("predict_unsigned_model_with_key_configured", {"m.wbm": model_file, "in.csv": csv_text()},
         ("predict", "m.wbm", "--input", "in.csv"), ("m.wbm", "is not signed", "Nothing was loaded"), env=KEY_ENV),
    Case("predict_signed_model_without_key", {"m.wbm": signed_model(_wbm.KEY), "in.csv": csv_text()},
         ("predict", "m.wbm", "--input", "in.csv"), ("m.wbm", "is signed with a model key", "WORKBENCH_MODEL_KEY")),
    Case("predict_signed_with_another_key", {"m.wbm": signed_model(_wbm.OTHER_KEY), "in.csv": csv_text()},
         ("predict", "m.wbm", "--input", "in.csv"), ("m.wbm", "signature check failed"), env=KEY_ENV),
    Case("predict_key_file_too_short", {"m.wbm": model_file, "in.csv": csv_text(), "k.txt": "short\n"},
         ("predict", "m.wbm", "--input", "in.csv", "--key-file", "k.txt"), ("model key", "at least 16")),
    Case("predict_key_file_missing", {"m.wbm": model_file, "in.csv": csv_text()},
         ("predict", "m.wbm", "--input", "in.csv", "--key-file", "nokey.txt"), ("nokey.txt", "model key file")),
    Case("predict_resealed_after_tampering_with_key", {"m.wbm": _wbm.edited(
        lambda m, p: ({**m, "study": "evil"}, p), build=model_file), "in.csv": csv_text()},
         ("predict", "m.wbm", "--input", "in.csv"), ("m.wbm", "is not signed"), env=KEY_ENV),
    Case("predict_manifest_fewer_features_than_model", {"m.wbm": _wbm.edited(
        lambda m, p: ({**m, "features": m["features"][:-1]}, p), build=model_file), "in.csv": csv_text()},
         ("predict", "m.wbm", "--input", "in.csv"), ("m.wbm", "disagrees with the model", "number of features")),
    Case("predict_manifest_names_another_estimator", {"m.wbm": _wbm.edited(
        lambda m, p: ({**m, "estimator_type": "sklearn.svm._classes.SVC"}, p), build=model_file), "in.csv": csv_text()},
         ("predict", "m.wbm", "--input", "in.csv"), ("m.wbm", "disagrees", "estimator_type")),
    Case("predict_manifest_classes_disagree", {"m.wbm": _wbm.edited(
        lambda m, p: ({**m, "classes": ["x", "y", "z"]}, p), build=model_file), "in.csv": csv_text()},
         ("predict", "m.wbm", "--input", "in.csv"), ("m.wbm", "disagrees", "classes")),
    Case("predict_manifest_kind_disagrees", {"m.wbm": _wbm.edited(
        lambda m, p: ({**m, "kind": "gpr"}, p), build=model_file), "in.csv": csv_text()},
         ("predict", "m.wbm", "--input", "in.csv"), ("m.wbm", "disagrees", "kind")),
    Case("predict_outer_member_declares_3gb", {"m.wbm": _wbm.outer_bomb(model_file), "in.csv": csv_text()},
         ("predict", "m.wbm", "--input", "in.csv"), ("m.wbm", "model.skops", "inflated size of one archive member",
                                                      "3_221_225_472", "WORKBENCH_MAX_MODEL_MEMBER_BYTES")),
    Case("predict_inner_member_declares_3gb", {"m.wbm": _wbm.edited(
        lambda m, p: (m, _wbm.inner_bomb(p)), build=model_file), "in.csv": csv_text()},
         ("predict", "m.wbm", "--input", "in.csv"), ("m.wbm", "model.skops archive", "3_221_225_472")),
    Case("predict_inner_member_inflates_beyond_header", {"m.wbm": _wbm.edited(
        lambda m, p: (m, _wbm.inner_liar(p)), build=model_file), "in.csv": csv_text()},
         ("predict", "m.wbm", "--input", "in.csv"), ("m.wbm", "model.skops archive")),
    Case("predict_inner_too_many_members", {"m.wbm": model_file, "in.csv": csv_text()},
         ("predict", "m.wbm", "--input", "in.csv"), ("m.wbm", "members of a model's skops archive"),
         env={"WORKBENCH_MAX_MODEL_MEMBERS": "2"}),
    Case("predict_inner_total_over_limit", {"m.wbm": model_file, "in.csv": csv_text()},
         ("predict", "m.wbm", "--input", "in.csv"), ("m.wbm", "all members of an archive"),
         env={"WORKBENCH_MAX_MODEL_TOTAL_BYTES": "1000"}),
    Case("predict_model_over_file_limit", {"m.wbm": model_file, "in.csv": csv_text()},
         ("predict", "m.wbm", "--input", "in.csv"), ("m.wbm", "size of a .wbm model file"),
         env={"WORKBENCH_MAX_MODEL_FILE_BYTES": "1000"}),
    # ----------------------------------------------------------------- one timestamp rule for every raw reader
    Case("predict_raw_decreasing_time", {"m.wbm": model_file, "r.csv": lambda p: p.write_text(raw_input(_t(bad="decreasing")))},
         ("predict", "m.wbm", "--input", "r.csv", "--raw"), ("r.csv", "column 't'", "row 151", "earlier than row 150")),
    Case("predict_raw_repeated_time", {"m.wbm": model_file, "r.csv": lambda p: p.write_text(raw_input(_t(bad="repeat")))},
         ("predict", "m.wbm", "--input", "r.csv", "--raw"), ("r.csv", "column 't'", "row 151", "repeats row 150")),
    Case("stream_decreasing_time", {"m.wbm": model_file, "r.csv": lambda p: p.write_text(raw_input(_t(bad="decreasing")))},
         ("stream", "m.wbm", "--input", "r.csv"), ("r.csv", "column 't'", "row 151 (line 152)", "earlier than")),
    Case("stream_missing_time_value", {"m.wbm": model_file, "r.csv": lambda p: p.write_text(
        raw_input([*_t()[:10], float("nan"), *_t()[11:]]))},
         ("stream", "m.wbm", "--input", "r.csv"), ("r.csv", "column 't'", "missing value")),
]


@pytest.fixture(scope="module")
def outcomes(tmp_path_factory):
    root = tmp_path_factory.mktemp("bad_inputs_hardening")
    todo = [c for c in CASES if c.skip is None]
    server = ForkServer(root / "_server", max_jobs=WORKERS)
    try:
        with ThreadPoolExecutor(max_workers=WORKERS) as pool:
            futures = {c.id: pool.submit(_run_case, c, root / c.id, server.run) for c in todo}
            return {k: f.result() for k, f in futures.items()}
    finally:
        server.close()


def test_catalogue_covers_every_mechanism():
    ids = [c.id for c in CASES]
    assert len(ids) == len(set(ids)) and len(ids) >= 70
    for word in ("alias", "duplicate", "fifo", "dev_zero", "symlink", "seed", "n_jobs", "dask", "optuna", "sweep",
                 "search", "limit", "columns", "signed", "manifest", "3gb", "inner", "time"):
        assert any(word in i for i in ids), word


@pytest.mark.parametrize("case", CASES, ids=[c.id for c in CASES])
def test_hardening_case_is_one_paragraph_exit_2(case: Case, outcomes):
    out = outcomes[case.id]
    assert not isinstance(out, tuple), f"setup command {out[1]} failed: {out[2].stderr[-2000:]}"
    err = out.stderr
    assert out.returncode == 2, f"exit {out.returncode}; stderr:\n{err[-3000:]}"
    assert "Traceback" not in err, err[-3000:]
    assert err.startswith("error: "), err[-3000:]
    assert err.endswith("\n") and "\n" not in err[:-1], f"not one paragraph:\n{err}"
    missing = [frag for frag in case.expected if frag not in err]
    assert not missing, f"message lacks {missing}:\n{err}"


def test_labels_spelled_like_missing_markers_are_real_classes(tmp_path):
    """'NA', 'None', 'null' in a target column are labels (only an empty cell is missing)."""
    from workbench.data.io import load_table

    rows = "".join(f"{i * 0.1},{lab}\n" for i, lab in enumerate(["NA", "None", "null"] * 4))
    (tmp_path / "d.csv").write_text("f1,y\n" + rows)
    table = load_table(tmp_path / "d.csv", target="y")
    assert table.classes == ("NA", "None", "null")
    assert table.frame["y"].value_counts().to_dict() == {"NA": 4, "None": 4, "null": 4}
    # A feature column still reads 'NA' as missing: that is an error, not a silent label.
    (tmp_path / "e.csv").write_text("f1,y\n" + "NA,a\n" + "".join(f"{i},{'ab'[i % 2]}\n" for i in range(6)))
    with pytest.raises(Exception, match="missing value"):
        load_table(tmp_path / "e.csv", target="y")


def test_arff_nominal_labels_like_missing_markers(tmp_path):
    head = ARFF_HEAD.replace("{a,b}", "{NA,None}")
    rows = "".join(f"{i},{i * 2},{'NA' if i % 2 else 'None'}\n" for i in range(8))
    (tmp_path / "d.arff").write_text(head + rows)
    from workbench.data.io import load_table

    assert load_table(tmp_path / "d.arff", target="y").classes == ("NA", "None")


def test_dropped_non_numeric_columns_are_noted(tmp_path):
    """string, timestamp and list columns dropped from ``features: null`` each get a note."""
    from workbench.data.io import load_table

    frame = good_frame().assign(
        when=pd.date_range("2024-01-01", periods=12, freq="s"), label=["x"] * 12, seq=[[1, 2]] * 12)
    parquet(frame)(tmp_path / "d.parquet")
    table = load_table(tmp_path / "d.parquet", target="y")
    assert table.features == ["f1", "f2"]
    for c in ("when", "label", "seq"):
        assert any(f"'{c}'" in w and "not used as a feature" in w for w in table.warnings), (c, table.warnings)
