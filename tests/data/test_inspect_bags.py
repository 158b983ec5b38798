"""`workbench init` on a folder of ROS bags: topics of known layout become streams; the study loads."""

from __future__ import annotations

import pytest

from tests.data.bag_writer import write_trees
from workbench.data.sources import load_dataset
from workbench.data.survey import inspect_path
from workbench.errors import DataError
from workbench.study import load_study


@pytest.fixture(scope="module")
def trees(tmp_path_factory):
    return write_trees(tmp_path_factory.mktemp("runs"), kinds=("mcap", "ros1"))


@pytest.mark.parametrize("kind", ["mcap", "ros1"])
def test_bag_folder_streams_by_topic(trees, kind):
    s = inspect_path(trees[kind])
    assert s.kind == "raw_runs" and s.classes == ("A", "B") and s.runs_per_class == {"A": 2, "B": 2}
    by = {st.topic: st for st in s.streams}
    assert set(by) == {"/imu/data", "/joint_states", "/odom"}
    assert by["/imu/data"].msgtype == "sensor_msgs/msg/Imu" and by["/imu/data"].rate_hz == pytest.approx(100, rel=0.02)
    assert dict(by["/imu/data"].fields)["wz"] == "angular_velocity.z"
    joints = dict(by["/joint_states"].fields)  # joint names read from the first message
    assert joints == {"vel_caster": "velocity[caster]", "eff_caster": "effort[caster]",
                      "vel_wheel": "velocity[wheel]", "eff_wheel": "effort[wheel]"}
    assert s.streams[0].topic == "/imu/data"  # fastest stream first: the alignment reference
    # the writer's odometry stamps are constant on purpose: init reads that topic by receive time
    assert (by["/odom"].time, by["/imu/data"].time) == ("receive", "header")


def test_init_writes_a_bag_study_that_loads(trees, tmp_path):
    from workbench.cli import main

    out = tmp_path / "bags.yaml"
    assert main(["init", str(trees["mcap"]), "--out", str(out)]) == 0
    text = out.read_text()
    assert "topic: /imu/data" in text and "velocity[wheel]" in text
    ds = load_dataset(load_study(out))
    assert tuple(ds.classes) == ("A", "B") and len(ds.y) > 0
    assert any("wz" in f for f in ds.features) and any("vel_wheel" in f for f in ds.features)


def test_folder_without_known_topics_or_bags(tmp_path):
    (tmp_path / "A").mkdir()
    with pytest.raises(DataError, match="found no run files"):
        inspect_path(tmp_path)
