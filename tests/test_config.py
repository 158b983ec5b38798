"""Study config: each malformed study file gives one precise message (file, key path, hint)."""

from __future__ import annotations

import pytest
import yaml

from tests.engine.toy_stages import REGISTRY
from workbench.errors import ConfigError
from workbench.study import load_study, parse_study

BASE = {"name": "toy", "data": {"source": "table", "path": "x.csv", "target": "y"}}

CASES = [
    ({**BASE, "sede": 1}, "unknown key 'sede'; did you mean 'seed'?"),
    ({**BASE, "seed": "abc"}, "key 'seed': expected a valid integer"),
    ({"name": "toy"}, "missing required key 'data'"),
    ({**BASE, "data": {"source": "tabel", "path": "x"}}, "key 'data.source' must be one of 'simulated_single_wheel', 'table', 'raw_runs', 'simulated_rover' (got 'tabel')"),
    ({**BASE, "data": {"source": "table", "path": "x.csv"}}, "missing required key 'data.target'"),
    ({**BASE, "data": {**BASE["data"], "featurs": ["a"]}}, "unknown key 'data.featurs'; did you mean 'data.features'?"),
    ({**BASE, "splits": {"protocol": "kfold"}}, "key 'splits.protocol': expected 'repeated_kfold', 'holdout'"),
    ({**BASE, "splits": {"n_splits": 1}}, "key 'splits.n_splits': expected greater than or equal to 2, got 1"),
    ({**BASE, "stages": {"frist": {}}}, "unknown stage 'stages.frist'; did you mean 'stages.first'?"),
    ({**BASE, "stages": {"second": {"factr": 2}}}, "unknown key 'stages.second.factr'; did you mean 'stages.second.factor'?"),
    ({**BASE, "stages": {"second": {"factor": "big"}}}, "key 'stages.second.factor': expected a valid number"),
    ({**BASE, "stages": {"second": [1, 2]}}, "key 'stages.second' must be a mapping of parameters"),
    ({**BASE, "executor": {"backend": "dask"}}, "executor.address is required when backend is dask"),
    ({**BASE, "name": "../../etc"}, "key 'name': name must be 1-80 characters"),
    ({**BASE, "data": {"source": "simulated_single_wheel", "runs": 0}}, "key 'data.runs': expected greater than or equal to 1, got 0"),
    (
        {**BASE, "data": {"source": "simulated_single_wheel", "labels": {"edges": [30, 60], "names": ["a", "b"]}}},
        "labels.names must have one more entry than labels.edges",
    ),
    (
        {**BASE, "data": {"source": "simulated_single_wheel", "features": {"variance_windw": 3}}},
        "did you mean 'data.features.variance_window'?",
    ),
    ({**BASE, "splits": {"fractions": [0.5, 0.5, 0.5]}}, "fractions must be three positive numbers summing to 1"),
    ({**BASE, "stages": "first"}, "key 'stages': expected a valid dictionary"),
]


@pytest.mark.parametrize(("raw", "expected"), CASES, ids=[str(i) for i in range(len(CASES))])
def test_malformed_study_gives_expected_message(tmp_path, raw, expected):
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(raw))
    with pytest.raises(ConfigError) as info:
        load_study(path, REGISTRY)
    msg = str(info.value)
    assert msg.startswith(f"{path}: ")
    assert expected in msg
    assert "\n" not in msg


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("", "study file is empty"),
        ("- a\n- b\n", "expected a mapping of keys"),
        ("name: [unclosed\n", "invalid YAML"),
        ("name: a\n  bad: indent\n", "line 2"),
    ],
)
def test_unreadable_yaml(tmp_path, text, expected):
    path = tmp_path / "s.yaml"
    path.write_text(text)
    with pytest.raises(ConfigError, match=expected):
        load_study(path, REGISTRY)


def test_missing_file_and_directory(tmp_path):
    with pytest.raises(ConfigError, match="study file not found"):
        load_study(tmp_path / "nope.yaml", REGISTRY)
    with pytest.raises(ConfigError, match="got a directory"):
        load_study(tmp_path, REGISTRY)


def test_not_utf8(tmp_path):
    path = tmp_path / "s.yaml"
    path.write_bytes(b"name: \xff\xfe\n")
    with pytest.raises(ConfigError, match="not UTF-8"):
        load_study(path, REGISTRY)


def test_valid_study_is_frozen_and_typed():
    cfg = parse_study({**BASE, "seed": 7, "stages": {"first": None, "second": {"factor": 3}}}, "ok.yaml", REGISTRY)
    assert cfg.seed == 7 and cfg.stages["second"].factor == 3.0 and cfg.stages["first"].column == "f1"
    with pytest.raises(Exception):  # noqa: B017 - pydantic's frozen error
        cfg.seed = 1
