"""ROS bags as raw runs: the same simulated runs as CSV files and as ROS 2 (SQLite3, MCAP) and ROS 1
bags give the same feature table through a study; bad bags and bad stream specs are clear errors."""

from __future__ import annotations

import copy
import re

import numpy as np
import pytest
import yaml

from tests.data.bag_writer import BAG_STREAMS, CSV_STREAMS, simulated_streams, write_bag, write_trees
from workbench.data.bags import FieldPath, describe_bag, describe_bag_folder, normalise_type
from workbench.data.sources import load_dataset
from workbench.errors import ConfigError, DataError
from workbench.study import load_study

KINDS = ("sqlite3", "mcap", "ros1")


def _study(tmp_path, name, root, streams, **data):
    per_stream = {"wheel": "nearest"} if "wheel" in streams else {}
    raw = {
        "name": name,
        "data": {"source": "raw_runs", "path": str(root), "streams": streams,
                 "align": {"reference": "imu", "method": "linear", "per_stream": per_stream},
                 "windows": {"length_s": 0.5, "stride_s": 0.25, "block_s": 1.0},
                 "features": ["mean", "std", "rms", "welch_bands"], "bands": [[0, 5], [5, 20], [20, 50]], **data},
        "splits": {"protocol": "group_kfold", "group": "run", "n_splits": 2},
        "stages": {"baselines": {"models": ["zero_r", "j48"]}},
    }
    path = tmp_path / f"{name}.yaml"
    path.write_text(yaml.safe_dump(raw, sort_keys=False))
    return path


@pytest.fixture(scope="module")
def trees(tmp_path_factory):
    return write_trees(tmp_path_factory.mktemp("runs"))


@pytest.fixture(scope="module")
def csv_dataset(trees, tmp_path_factory):
    return load_dataset(load_study(_study(tmp_path_factory.mktemp("s"), "csv", trees["csv"], CSV_STREAMS)))


@pytest.mark.parametrize("kind", KINDS)
def test_bag_study_gives_the_csv_feature_table(kind, trees, csv_dataset, tmp_path):
    ds = load_dataset(load_study(_study(tmp_path, kind, trees[kind], BAG_STREAMS)))
    ref = csv_dataset
    assert ds.features == ref.features and len(ds.features) == 9 * 3 + 6 * 3  # 3 stats per channel + 3 bands per IMU channel
    assert len(ds.frame) == len(ref.frame) > 20
    np.testing.assert_allclose(ds.frame[list(ds.features)].to_numpy(), ref.frame[list(ref.features)].to_numpy(),
                               rtol=0, atol=1e-9)
    for col in ("label", "run", "block", "start"):
        assert ds.frame[col].astype(str).tolist() == ref.frame[col].astype(str).tolist()
    np.testing.assert_allclose(ds.frame["t"], ref.frame["t"], rtol=0, atol=1e-9)
    assert ds.classes == ("A", "B") and ds.extra["skipped_runs"] == ()
    assert "~20 Hz" in ds.notes[0] and "~50 Hz" in ds.notes[0]


def test_labels_from_a_topic(tmp_path, csv_dataset):
    root = tmp_path / "flat"
    for i, streams in enumerate(simulated_streams()):
        write_bag(root / f"run{i}", streams, "mcap", label="A" if i < 2 else "B")
    path = _study(tmp_path, "topic", root, BAG_STREAMS, label_from="topic",
                  label_topic={"topic": "/terrain", "field": "data"})
    ds = load_dataset(load_study(path))
    np.testing.assert_allclose(ds.frame[list(ds.features)].to_numpy(),
                               csv_dataset.frame[list(ds.features)].to_numpy(), rtol=0, atol=1e-9)
    assert ds.frame["label"].astype(str).tolist() == csv_dataset.frame["label"].astype(str).tolist()
    assert sorted(set(ds.frame["run"])) == ["A/run0", "A/run1", "B/run2", "B/run3"]


def _with(change):
    streams = copy.deepcopy(BAG_STREAMS)
    change(streams)
    return streams


@pytest.mark.parametrize("change, error, expected", [
    (lambda s: s["imu"].update(topic="/imu/dta"), ConfigError,
     r"data.streams.imu: topic '/imu/dta' is in none of the 2 bag\(s\).*its topics are /imu/data \(sensor_msgs/msg/Imu\)"),
    (lambda s: s["imu"].update(type="sensor_msgs/msg/MagneticField"), ConfigError,
     r"topic '/imu/data' carries sensor_msgs/msg/Imu, the study declares type 'sensor_msgs/msg/MagneticField'"),
    (lambda s: s["imu"]["fields"].update(gyro_x="angular_velocity.w"), ConfigError,
     r"'angular_velocity.w': sensor_msgs/msg/Imu has no field 'w' in angular_velocity \(fields there: x, y, z\)"),
    (lambda s: s["imu"]["fields"].update(gyro_x="angular_velocity"), ConfigError, r"field is a geometry_msgs/msg/Vector3, not a number"),
    (lambda s: s["wheel"]["fields"].update(omega="velocity[front_wheel]"), DataError,
     r"no joint/entry named 'front_wheel'; names are \['caster', 'wheel'\]"),
    (lambda s: s["imu"]["fields"].update(gyro_x="angular_velocity[x]"), ConfigError, r"is not an array"),
], ids=["missing-topic", "wrong-type", "missing-field", "not-a-number", "unknown-joint", "not-an-array"])
def test_bad_stream_specs_are_clear_errors(tmp_path, change, error, expected):
    root = tmp_path / "bags"
    streams = simulated_streams(n_runs=2)
    write_bag(root / "A" / "0", streams[0], "mcap")
    write_bag(root / "B" / "1", streams[1], "sqlite3")
    with pytest.raises(error, match=expected):
        load_dataset(load_study(_study(tmp_path, "bad", root, _with(change))))


def test_unknown_message_type_and_headerless_type(tmp_path):
    import sqlite3

    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    ts = get_typestore(Stores.ROS2_HUMBLE)
    ts.register(get_types_from_msg("float64 value", "slip_msgs/msg/Slip"))
    bag = tmp_path / "bags" / "A" / "0"
    bag.parent.mkdir(parents=True)
    with Writer(bag, version=8, storage_plugin=StoragePlugin.SQLITE3) as w:
        c = w.add_connection("/slip", "slip_msgs/msg/Slip", typestore=ts)
        f = w.add_connection("/torque", "std_msgs/msg/Float64", typestore=ts)
        for k in range(5):
            w.write(c, 10**9 + k, ts.serialize_cdr(ts.types["slip_msgs/msg/Slip"](value=float(k)), "slip_msgs/msg/Slip"))
            w.write(f, 10**9 + k, ts.serialize_cdr(ts.types["std_msgs/msg/Float64"](data=float(k)), "std_msgs/msg/Float64"))
    # Old rosbag2 SQLite3 bags store no message definitions: drop them, as such a recorder would.
    with sqlite3.connect(next(bag.glob("*.db3"))) as con:
        con.execute("delete from message_definitions")
    con.close()
    custom = {"imu": {"topic": "/slip", "type": "slip_msgs/Slip", "fields": {"s": "value"}, "time": "receive"}}
    with pytest.raises(ConfigError, match=r"unknown message type 'slip_msgs/msg/Slip': the bag stores no definition"):
        load_dataset(load_study(_study(tmp_path, "u", tmp_path / "bags", custom)))
    headerless = {"imu": {"topic": "/torque", "type": "std_msgs/Float64", "fields": {"tq": "data"}}}
    with pytest.raises(ConfigError, match=r"std_msgs/msg/Float64 has no header.*declare time: receive"):
        load_dataset(load_study(_study(tmp_path, "h", tmp_path / "bags", headerless)))
    receive = {"imu": {**headerless["imu"], "time": "receive"}}  # ... which reads it
    with pytest.raises(ConfigError, match=r"no run long enough for one block"):  # read: 5 samples 1 ns apart
        load_dataset(load_study(_study(tmp_path, "r", tmp_path / "bags", receive)))


def test_corrupt_bags_are_skipped_with_the_reason_and_all_corrupt_is_an_error(tmp_path):
    root = tmp_path / "bags"
    streams = simulated_streams(n_runs=3)
    for i, label in enumerate("AAB"):
        write_bag(root / label / str(i), streams[i], "ros1")
    good = (root / "A" / "1.bag").read_bytes()
    (root / "A" / "1.bag").write_bytes(good[: len(good) // 2])  # truncated mid-chunk
    ds = load_dataset(load_study(_study(tmp_path, "c", root, BAG_STREAMS)))
    (key, reason), = ds.extra["skipped_runs"]
    assert key == "A/1" and "cannot read the bag" in reason and "1.bag" in reason
    assert sorted(set(ds.frame["run"])) == ["A/0", "B/2"]
    for p in root.rglob("*.bag"):
        p.write_bytes(b"#ROSBAG V2.0\n" + bytes(range(256)) * 4)
    with pytest.raises(DataError, match=r"no bag could be read \(3 skipped: A/0: unreadable: .*cannot read the bag"):
        load_dataset(load_study(_study(tmp_path, "c2", root, BAG_STREAMS)))
    mcap = tmp_path / "m" / "A" / "0"
    write_bag(mcap, streams[0], "mcap")
    for f in mcap.glob("*.mcap"):
        f.write_bytes(f.read_bytes()[:200])
    with pytest.raises(DataError, match=r"no bag could be read.*cannot read the bag"):
        load_dataset(load_study(_study(tmp_path, "c3", tmp_path / "m", BAG_STREAMS)))


def test_no_bags_and_mixed_streams_are_errors(tmp_path):
    (tmp_path / "empty" / "A").mkdir(parents=True)
    with pytest.raises(DataError, match="no ROS bag found in its class sub-folders"):
        load_dataset(load_study(_study(tmp_path, "e", tmp_path / "empty", BAG_STREAMS)))
    mixed = {"imu": BAG_STREAMS["imu"], "wheel": CSV_STREAMS["wheel"]}
    with pytest.raises(ConfigError, match="mixes bag topics"):
        load_study(_study(tmp_path, "m", tmp_path, mixed))
    with pytest.raises(ConfigError, match=r"key 'data.streams.imu.fields': fields.gyro_x: 'a..b' is not a field path"):
        load_study(_study(tmp_path, "f", tmp_path, _with(lambda s: s["imu"]["fields"].update(gyro_x="a..b"))))
    with pytest.raises(ConfigError, match="label_from: topic needs bag streams and label_topic"):
        load_study(_study(tmp_path, "l", tmp_path, BAG_STREAMS, label_from="topic"))


def test_field_paths_and_type_names():
    assert normalise_type("sensor_msgs/Imu") == "sensor_msgs/msg/Imu" == normalise_type("sensor_msgs/msg/Imu")

    class M:  # duck-typed message
        def __init__(self, **kw):
            self.__dict__.update(kw)

    msg = M(name=["b", "a"], velocity=np.array([2.0, 3.0]), twist=M(linear=M(x=1.5)))
    assert FieldPath("velocity[a]")(msg) == 3.0 and FieldPath("velocity[0]")(msg) == 2.0
    assert FieldPath("velocity[-1]")(msg) == 3.0 and FieldPath("twist.linear.x")(msg) == 1.5


def test_describe_lists_topics_types_and_rates(trees):
    info = describe_bag(next((trees["mcap"] / "A").iterdir()))
    by_topic = {t.topic: t for t in info}
    assert set(by_topic) == {"/imu/data", "/joint_states", "/odom"}
    assert by_topic["/imu/data"].msgtype == "sensor_msgs/msg/Imu"
    assert by_topic["/imu/data"].rate_hz == pytest.approx(100.0, rel=1e-6)
    assert by_topic["/joint_states"].rate_hz == pytest.approx(20.0, rel=1e-6)
    assert by_topic["/odom"].count == 200
    folder = describe_bag_folder(trees["ros1"])
    assert sorted(folder) == ["A/0.bag", "A/1.bag", "B/2.bag", "B/3.bag"]


@pytest.mark.slow
def test_a_bag_study_runs_end_to_end_through_the_cli(trees, tmp_path, monkeypatch):
    from workbench.cli import main

    monkeypatch.chdir(tmp_path)
    path = _study(tmp_path, "bag_e2e", trees["mcap"], BAG_STREAMS)
    assert main(["run", str(path), "-q"]) == 0
    assert main(["report", str(path), "-q"]) == 0
    assert (tmp_path / "reports" / "bag_e2e" / "index.html").exists()
    # a CLI user error for a bad spec is exit code 2, not a traceback
    bad = _study(tmp_path, "bag_bad", trees["mcap"], _with(lambda s: s["imu"].update(topic="/nope")))
    assert main(["run", str(bad), "-q"]) == 2


def test_csv_reference_has_the_expected_windows(csv_dataset):
    # 4 runs x (3 full blocks of 1 s in ~4 s) x 3 windows of 0.5 s at a 0.25 s stride
    assert csv_dataset.frame.groupby("run").size().tolist() == [9, 9, 9, 9]


@pytest.mark.parametrize("stream, expected", [
    ({"topic": "/imu", "type": "sensor_msgs/Imu"}, "missing required key 'data.streams.imu.fields'"),
    ({"topic": "/imu", "type": "t", "fields": {"a": "x"}, "time": "stamp"},
     "key 'data.streams.imu.time': expected 'header' or 'receive', got 'stamp'"),
    ({"topic": "/imu", "type": "t", "fields": {"a": "x"}, "colums": 1}, "unknown key 'data.streams.imu.colums'"),
    ({"topic": "/imu", "type": "t", "fields": {}}, "fields must map at least one channel"),
])
def test_bag_stream_config_errors_name_the_key(stream, expected):
    from workbench.study import parse_study

    raw = {"name": "x", "data": {"source": "raw_runs", "path": "p", "align": {"reference": "imu"},
                                 "streams": {"imu": stream}}}
    with pytest.raises(ConfigError, match=re.escape(expected)):
        parse_study(raw, "s.yaml", registry={})
