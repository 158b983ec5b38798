"""Write a simulated single-wheel run as CSV streams and as ROS bags (rosbags' writers), for the bag tests.

One run becomes three streams, each as a CSV file and as a bag topic:

- ``imu`` (100 Hz): ``sensor_msgs/msg/Imu`` on ``/imu/data`` (angular velocity, linear acceleration);
- ``wheel`` (20 Hz, every 5th sample): ``sensor_msgs/msg/JointState`` on ``/joint_states`` with two
  joints, ``caster`` and ``wheel``, whose order flips from message to message (so a field must be
  found by joint name);
- ``odom`` (50 Hz): ``nav_msgs/msg/Odometry`` on ``/odom`` (carriage speed in ``twist.twist.linear.x``),
  read by receive time.

Times are integer nanoseconds from the run start; the CSV holds ``ns / 1e9`` and the bag
``T0 + ns`` (an epoch-sized start), so both paths see the same times to the last bit.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
from rosbags.rosbag1 import Writer as Writer1
from rosbags.rosbag2 import StoragePlugin
from rosbags.rosbag2 import Writer as Writer2
from rosbags.typesys import Stores, get_typestore

from workbench.sim.single_wheel import simulate_runs

T0 = 1_700_000_000_123_456_789  # ns: a realistic epoch start, to show no precision is lost
IMU = ["gyro_x", "gyro_y", "gyro_z", "accel_x", "accel_y", "accel_z"]

CSV_STREAMS = {
    "imu": {"pattern": "imu_{run}.csv", "columns": IMU, "time": "time"},
    "wheel": {"pattern": "wheel_{run}.csv", "columns": ["omega", "torque"], "time": "time"},
    "odom": {"pattern": "odom_{run}.csv", "columns": ["v"], "time": "time"},
}
BAG_STREAMS = {
    "imu": {"topic": "/imu/data", "type": "sensor_msgs/msg/Imu", "fields": {
        "gyro_x": "angular_velocity.x", "gyro_y": "angular_velocity.y", "gyro_z": "angular_velocity.z",
        "accel_x": "linear_acceleration.x", "accel_y": "linear_acceleration.y", "accel_z": "linear_acceleration.z"}},
    "wheel": {"topic": "/joint_states", "type": "sensor_msgs/JointState",  # ROS 1 spelling on purpose
              "fields": {"omega": "velocity[wheel]", "torque": "effort[wheel]"}},
    "odom": {"topic": "/odom", "type": "nav_msgs/msg/Odometry", "fields": {"v": "twist.twist.linear.x"},
             "time": "receive"},
}


def simulated_streams(n_runs: int = 4, seed: int = 0, duration: float = 4.0) -> list[dict[str, pd.DataFrame]]:
    """Per run: stream -> frame with ``ns`` (int, from run start) and the stream's channels."""
    out = []
    for raw in simulate_runs(n_runs=n_runs, seed=seed, duration=duration):
        ns = np.rint(raw["t"].to_numpy() * 1e9).astype(np.int64)
        ns -= ns[0]
        imu = pd.DataFrame({"ns": ns, **{c: raw[c].to_numpy() for c in IMU}})
        w = raw.iloc[::5]
        wheel = pd.DataFrame({"ns": ns[::5], "omega": w["omega_wheel"].to_numpy(), "torque": w["torque"].to_numpy()})
        o = raw.iloc[1::2]  # starts 10 ms late: the run's t0 is still the IMU's first stamp
        odom = pd.DataFrame({"ns": ns[1::2], "v": o["v_carriage"].to_numpy()})
        out.append({"imu": imu, "wheel": wheel, "odom": odom})
    return out


def write_csv_run(folder: Path, run_id: str, streams: dict[str, pd.DataFrame]) -> None:
    folder.mkdir(parents=True, exist_ok=True)
    for name, frame in streams.items():
        table = frame.drop(columns="ns")
        table.insert(0, "time", frame["ns"].to_numpy() / 1e9)
        table.to_csv(folder / CSV_STREAMS[name]["pattern"].replace("{run}", run_id), index=False)


def _messages(ts, streams: dict[str, pd.DataFrame], ros1: bool, label: str | None):
    """(topic, msgtype, log time ns, message) in time order."""
    t = ts.types
    Time, Header = t["builtin_interfaces/msg/Time"], t["std_msgs/msg/Header"]
    V3, Q = t["geometry_msgs/msg/Vector3"], t["geometry_msgs/msg/Quaternion"]

    def header(ns: int, frame: str):
        stamp = Time(sec=int(ns // 1_000_000_000), nanosec=int(ns % 1_000_000_000))
        return Header(seq=0, stamp=stamp, frame_id=frame) if ros1 else Header(stamp=stamp, frame_id=frame)

    z9, z36 = np.zeros(9), np.zeros(36)
    msgs = []
    for r in streams["imu"].itertuples(index=False):
        ns = T0 + int(r.ns)
        m = t["sensor_msgs/msg/Imu"](
            header=header(ns, "imu"), orientation=Q(x=0.0, y=0.0, z=0.0, w=1.0), orientation_covariance=z9,
            angular_velocity=V3(x=r.gyro_x, y=r.gyro_y, z=r.gyro_z), angular_velocity_covariance=z9,
            linear_acceleration=V3(x=r.accel_x, y=r.accel_y, z=r.accel_z), linear_acceleration_covariance=z9)
        msgs.append(("/imu/data", "sensor_msgs/msg/Imu", ns, m))
    for k, r in enumerate(streams["wheel"].itertuples(index=False)):
        ns = T0 + int(r.ns)
        names = ["caster", "wheel"] if k % 2 == 0 else ["wheel", "caster"]
        vel = {"caster": -1.0 - k, "wheel": r.omega}
        eff = {"caster": 99.0, "wheel": r.torque}
        m = t["sensor_msgs/msg/JointState"](
            header=header(ns, "base"), name=names, position=np.zeros(2),
            velocity=np.array([vel[n] for n in names]), effort=np.array([eff[n] for n in names]))
        msgs.append(("/joint_states", "sensor_msgs/msg/JointState", ns, m))
    Pose, Point = t["geometry_msgs/msg/Pose"], t["geometry_msgs/msg/Point"]
    for r in streams["odom"].itertuples(index=False):
        ns = T0 + int(r.ns)
        pose = t["geometry_msgs/msg/PoseWithCovariance"](
            pose=Pose(position=Point(x=0.0, y=0.0, z=0.0), orientation=Q(x=0.0, y=0.0, z=0.0, w=1.0)), covariance=z36)
        twist = t["geometry_msgs/msg/TwistWithCovariance"](
            twist=t["geometry_msgs/msg/Twist"](linear=V3(x=r.v, y=0.0, z=0.0), angular=V3(x=0.0, y=0.0, z=0.0)),
            covariance=z36)
        # The header stamp is deliberately wrong (constant): the stream is read by receive time.
        m = t["nav_msgs/msg/Odometry"](header=header(T0, "odom"), child_frame_id="base", pose=pose, twist=twist)
        msgs.append(("/odom", "nav_msgs/msg/Odometry", ns, m))
    if label is not None:
        msgs.append(("/terrain", "std_msgs/msg/String", T0, t["std_msgs/msg/String"](data=label)))
    msgs.sort(key=lambda x: x[2])
    return msgs


def write_bag(path: Path, streams: dict[str, pd.DataFrame], kind: str, label: str | None = None) -> Path:
    """Write one run as a bag: ``kind`` is ``sqlite3`` / ``mcap`` (ROS 2 folder at ``path``) or ``ros1``
    (``path`` with ``.bag``). With ``label``, a ``std_msgs/String`` on ``/terrain`` carries it."""
    path.parent.mkdir(parents=True, exist_ok=True)
    if kind == "ros1":
        ts = get_typestore(Stores.ROS1_NOETIC)
        path = path.with_suffix(".bag")
        writer, serialize = Writer1(path), ts.serialize_ros1
    else:
        ts = get_typestore(Stores.ROS2_HUMBLE)
        plugin = StoragePlugin.MCAP if kind == "mcap" else StoragePlugin.SQLITE3
        writer, serialize = Writer2(path, version=9, storage_plugin=plugin), ts.serialize_cdr
    with writer:
        conns = {}
        for topic, msgtype, ns, msg in _messages(ts, streams, kind == "ros1", label):
            if topic not in conns:
                conns[topic] = writer.add_connection(topic, msgtype, typestore=ts)
            writer.write(conns[topic], ns, serialize(msg, msgtype))
    return path


def write_trees(root: Path, kinds: tuple[str, ...] = ("sqlite3", "mcap", "ros1"), n_runs: int = 4,
                ) -> dict[str, Path]:
    """The same simulated runs as a CSV tree and one bag tree per kind: class A = runs 0-1, B = runs 2-3."""
    runs = simulated_streams(n_runs=n_runs)
    trees = {"csv": root / "csv", **{k: root / k for k in kinds}}
    for i, streams in enumerate(runs):
        label = "A" if i < n_runs // 2 else "B"
        write_csv_run(trees["csv"] / label, str(i), streams)
        for k in kinds:
            write_bag(trees[k] / label / str(i), streams, k)
    return trees
