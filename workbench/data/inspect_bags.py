"""What ``workbench init`` sees in a folder of ROS bags: class folders of bags, their topics and rates.

The bag counterpart of :func:`workbench.data.inspect.inspect_runs`: one folder per class holding
bags (ROS 2 folders or ROS 1 ``.bag`` files, read by :mod:`workbench.data.bags`). The first bag's
topics (:func:`~workbench.data.bags.describe_bag`) become the streams of the study: message types
with a known field layout (IMU, odometry, twist, joint states by joint name) get their channels
written out; every other topic is listed in a note so the user can add it.
"""

from __future__ import annotations

import re
from pathlib import Path

from workbench.data.bags import describe_bag, find_bags, header_stamps_increase, joint_names, normalise_type
from workbench.data.inspect import DataSummary, StreamSummary, class_order
from workbench.errors import DataError

# Channel name -> field path of the message types whose layout is fixed (sensor_msgs/nav_msgs/geometry_msgs).
KNOWN_FIELDS: dict[str, dict[str, str]] = {
    "sensor_msgs/msg/Imu": {"wx": "angular_velocity.x", "wy": "angular_velocity.y", "wz": "angular_velocity.z",
                            "ax": "linear_acceleration.x", "ay": "linear_acceleration.y",
                            "az": "linear_acceleration.z"},
    "nav_msgs/msg/Odometry": {"vx": "twist.twist.linear.x", "vy": "twist.twist.linear.y",
                              "wz": "twist.twist.angular.z"},
    "geometry_msgs/msg/TwistStamped": {"vx": "twist.linear.x", "vy": "twist.linear.y", "wz": "twist.angular.z"},
}
JOINT_STATE = "sensor_msgs/msg/JointState"


def _name(text: str) -> str:
    """An identifier from a topic or joint name (``/imu/data`` -> ``imu_data``)."""
    out = re.sub(r"\W+", "_", text).strip("_") or "stream"
    return out if out[0].isalpha() else f"s_{out}"


def _fields(bag: Path, topic: str, msgtype: str) -> dict[str, str]:
    if msgtype in KNOWN_FIELDS:
        return dict(KNOWN_FIELDS[msgtype])
    if msgtype == JOINT_STATE:
        out = {}
        for joint in joint_names(bag, topic):
            out[f"vel_{_name(joint)}"] = f"velocity[{joint}]"
            out[f"eff_{_name(joint)}"] = f"effort[{joint}]"
        return out
    return {}


def inspect_bag_runs(root: Path, *, classes: tuple[str, ...] | None = None) -> DataSummary:
    """Inspect ``root/<class>/<bag>``: class folders, runs per class and the first bag's usable topics."""
    folders = sorted(p for p in root.iterdir() if p.is_dir() and not p.name.startswith(".") and find_bags(p))
    if classes:
        missing = [c for c in classes if c not in {p.name for p in folders}]
        if missing:
            raise DataError(f"--classes: no folder of bags {missing[0]!r}; folders with bags: "
                            f"{', '.join(p.name for p in folders) or 'none'}", source=str(root))
        folders = [root / c for c in classes]
    runs = {p.name: find_bags(p) for p in folders}
    if not folders:
        raise DataError("found no bags in class folders: expected root/<class>/<bag> (a ROS 2 bag folder with "
                        "metadata.yaml, or a ROS 1 .bag file)", source=str(root))
    first = runs[folders[0].name][0][1]
    streams, notes, used = [], [], set()
    for topic in sorted(describe_bag(first), key=lambda t: -(t.rate_hz or 0)):
        kind = normalise_type(topic.msgtype)
        fields = _fields(first, topic.topic, kind)
        if not fields:
            notes.append(f"topic {topic.topic} ({topic.msgtype}) has no known field layout; add it to "
                         "data.streams by hand if you need it")
            continue
        name = _name(topic.topic)
        # channel names are unique across streams: a repeated one (wz of IMU and odometry) gets its stream's name
        fields = {(f"{name}_{c}" if c in used else c): f for c, f in fields.items()}
        used.update(fields)
        time = "header" if header_stamps_increase(first, topic.topic) else "receive"
        if time == "receive":
            notes.append(f"topic {topic.topic}: header stamps do not increase in the first messages; read by "
                         "receive time (time: receive)")
        streams.append(StreamSummary(name=name, pattern="", columns=tuple(fields), time=time,
                                     rate_hz=topic.rate_hz, topic=topic.topic, msgtype=kind,
                                     fields=tuple(fields.items())))
    if not streams:
        raise DataError(f"the first bag ({first.name}) has no topic of a known layout (" +
                        ", ".join(sorted(KNOWN_FIELDS) + [JOINT_STATE]) + "); write data.streams by hand",
                        source=str(root))
    streams.sort(key=lambda s: -(s.rate_hz or 0))
    counts = {name: len(found) for name, found in runs.items()}
    order, ordered = class_order(list(counts)) if not classes else (tuple(classes), False)
    return DataSummary(kind="raw_runs", path=root, target="label", task="classification", classes=order,
                       ordered=ordered, class_counts=counts, group="run", n_groups=sum(counts.values()),
                       streams=tuple(streams), runs_per_class=counts, notes=tuple(notes))


def has_bag_runs(root: Path) -> bool:
    """Whether some class folder of ``root`` holds bags (and so :func:`inspect_bag_runs` applies)."""
    return any(p.is_dir() and not p.name.startswith(".") and find_bags(p) for p in root.iterdir())
