"""ROS bags as raw runs: ROS 2 (SQLite3 or MCAP storage) and ROS 1 ``.bag``, read with ``rosbags``.

``rosbags`` is pure Python: no ROS installation is needed. A *run* is one bag -- a ROS 2 bag
folder (``metadata.yaml`` beside its ``.db3`` / ``.mcap`` files) or a ROS 1 ``.bag`` file; its
run id is the folder name or the file name without ``.bag``. A *stream* is a topic with its
message type and the fields taken from each message (:class:`BagStreamSpec`), e.g.::

    imu:    {topic: /imu/data, type: sensor_msgs/msg/Imu,
             fields: {wx: angular_velocity.x, ax: linear_acceleration.x}}
    wheels: {topic: /joint_states, type: sensor_msgs/JointState,
             fields: {velL: "velocity[left_wheel]", curL: "effort[left_wheel]"}}
    odom:   {topic: /odom, type: nav_msgs/Odometry, fields: {vx: twist.twist.linear.x}}

A field path is dotted attribute names, each optionally indexed: ``[3]`` by position, or
``[left_wheel]`` by name, which looks the name up in the same message's ``name`` list (the
``sensor_msgs/JointState`` convention; the joint order may differ between messages).

Time stamps: ``time: header`` (default) takes ``header.stamp``; ``time: receive`` takes the
time the recorder logged the message (declared, for types without a header). Both are integer
nanoseconds; a run's times are made relative to its earliest sample over all its streams (in
integer nanoseconds, so no precision is lost to epoch-sized floats), in seconds.

Labels come from the folder holding the bag (``label_from: folder``, as for file runs), or from
a topic (``label_from: topic``): the text of one field (e.g. a ``std_msgs/String``'s ``data``),
which must be one value over the bag. The aligned runs then go through the same alignment,
windows and features as file runs (:func:`workbench.data.runs.align_streams`).

Errors: a topic found in no bag, a declared type the bag's topic does not carry or nobody
defines, and a field the type lacks are :class:`~workbench.errors.ConfigError` (the study file is
wrong); a bag that cannot be read (corrupt, truncated) or lacks a topic that other bags have is
skipped with the reason, as a file run with a broken stream is, and no readable bag at all is a
:class:`~workbench.errors.DataError` listing the reasons.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore
from rosbags.typesys.msg import normalize_msgtype

from workbench.data.bag_fields import FieldPath
from workbench.data.runs import AlignedRun, RunCollection, SkippedRun, align_streams
from workbench.errors import ConfigError, DataError, WorkbenchError

__all__ = [
    "BagStreamSpec", "FieldPath", "LabelTopicSpec", "TopicSummary", "describe_bag", "describe_bag_folder", "find_bags",
    "load_bag_runs", "normalise_type", "read_bag",
]

#: Definitions used for a ROS 2 bag that stores none (older rosbag2 SQLite3 bags).
_DEFAULT_STORE = Stores.LATEST


def normalise_type(name: str) -> str:
    """``sensor_msgs/Imu`` (ROS 1 spelling) -> ``sensor_msgs/msg/Imu``; a ROS 2 name is kept."""
    return normalize_msgtype(name.strip())


def bag_kind(path: Path) -> str | None:
    """``"ros2"`` for a folder with ``metadata.yaml``, ``"ros1"`` for a ``.bag`` file, else None."""
    if path.is_dir() and (path / "metadata.yaml").is_file():
        return "ros2"
    if path.is_file() and path.suffix == ".bag":
        return "ros1"
    return None


def _run_sort_key(run_id: str) -> tuple[int, int | str]:
    return (0, int(run_id)) if run_id.isdigit() else (1, run_id)


def find_bags(folder: str | Path) -> list[tuple[str, Path]]:
    """Every (run id, bag path) directly inside ``folder``, numeric ids first, then by name."""
    found = []
    for p in sorted(Path(folder).iterdir()):
        if p.name.startswith("."):
            continue
        kind = bag_kind(p)
        if kind is not None:
            found.append((p.stem if kind == "ros1" else p.name, p))
    return sorted(found, key=lambda x: _run_sort_key(x[0]))


@dataclass(frozen=True)
class BagStreamSpec:
    """One bag stream: ``name`` (the study's key), ``topic``, normalised ``msgtype``, fields, time source."""

    name: str
    topic: str
    msgtype: str
    fields: tuple[tuple[str, str], ...]
    time: str = "header"

    @classmethod
    def from_config(cls, name: str, cfg: Any) -> BagStreamSpec:
        return cls(name, cfg.topic, normalise_type(cfg.type), tuple(cfg.fields.items()), cfg.time)

    @property
    def columns(self) -> tuple[str, ...]:
        return tuple(c for c, _ in self.fields)


@dataclass(frozen=True)
class LabelTopicSpec:
    """Where a bag's class label is published: ``topic`` and the ``field`` holding the text."""

    topic: str
    field: str = "data"


def _open_reader(path: Path) -> AnyReader:
    return AnyReader([path], default_typestore=get_typestore(_DEFAULT_STORE))


def _topic_types(reader: AnyReader) -> dict[str, set[str]]:
    types: dict[str, set[str]] = {}
    for c in reader.connections:
        types.setdefault(c.topic, set()).add(c.msgtype)
    return types


def _describe_topics(types: Mapping[str, set[str]]) -> str:
    return ", ".join(f"{t} ({'/'.join(sorted(v))})" for t, v in sorted(types.items())) or "none"


def _check_stream(spec: BagStreamSpec, types: Mapping[str, set[str]], known: Mapping[str, Any], bag: Path) -> None:
    if spec.topic not in types:
        raise DataError(f"stream {spec.name!r}: topic {spec.topic!r} is not in this bag; its topics are "
                        f"{_describe_topics(types)}", source=str(bag))
    have = types[spec.topic]
    if spec.msgtype not in have:
        raise ConfigError(f"stream {spec.name!r}: topic {spec.topic!r} carries {', '.join(sorted(have))}, the study "
                          f"declares type {spec.msgtype!r}", source=str(bag))
    if spec.msgtype not in known:
        raise ConfigError(f"stream {spec.name!r}: unknown message type {spec.msgtype!r}: the bag stores no "
                          "definition of it and it is not a standard ROS 2 type", source=str(bag))


def _stamp_ns(msg: Any, spec: BagStreamSpec, logged: int) -> int:
    if spec.time == "receive":
        return logged
    stamp = msg.header.stamp
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


def _read_messages(reader: AnyReader, spec: BagStreamSpec, bag: Path) -> tuple[np.ndarray, np.ndarray]:
    conns = [c for c in reader.connections if c.topic == spec.topic]
    paths = [FieldPath(p) for _, p in spec.fields]
    stamps: list[int] = []
    rows: list[list[float]] = []
    for k, (_, logged, raw) in enumerate(reader.messages(connections=conns)):
        msg = reader.deserialize(raw, spec.msgtype)
        if k == 0:
            if spec.time == "header" and "header" not in getattr(msg, "__dataclass_fields__", {}):
                raise ConfigError(f"stream {spec.name!r}: {spec.msgtype} has no header, so there is no header "
                                  "stamp; declare time: receive to use the bag's receive time", source=str(bag))
            for p in paths:
                p.check(msg, spec.msgtype)
        try:
            rows.append([p(msg) for p in paths])
        except (AttributeError, IndexError, ValueError, TypeError):
            for p in paths:  # explain the failing path (raises)
                p.check(msg, spec.msgtype)
            raise
        stamps.append(_stamp_ns(msg, spec, logged))
    if len(stamps) < 2:
        raise DataError(f"stream {spec.name!r}: topic {spec.topic!r} has {len(stamps)} message(s); a stream needs "
                        "at least 2", source=str(bag))
    ns = np.asarray(stamps, dtype=np.int64)
    order_bad = np.flatnonzero(np.diff(ns) <= 0)
    if len(order_bad):
        i = int(order_bad[0]) + 1
        raise DataError(f"stream {spec.name!r}: {spec.time} time stamps of {spec.topic!r} must strictly increase; "
                        f"message {i + 1} is at {ns[i]} ns after {ns[i - 1]} ns", source=str(bag))
    return ns, np.asarray(rows, dtype=np.float64).reshape(len(stamps), len(paths))


def _read_label(reader: AnyReader, label: LabelTopicSpec, types: Mapping[str, set[str]], bag: Path) -> str:
    if label.topic not in types:
        raise DataError(f"label topic {label.topic!r} is not in this bag; its topics are {_describe_topics(types)}",
                        source=str(bag))
    conns = [c for c in reader.connections if c.topic == label.topic]
    values: list[str] = []
    for c, _, raw in reader.messages(connections=conns):
        msg = reader.deserialize(raw, c.msgtype)
        if label.field not in getattr(msg, "__dataclass_fields__", {}):
            raise ConfigError(f"label_topic.field: {c.msgtype} on {label.topic!r} has no field {label.field!r} "
                              f"(fields: {', '.join(sorted(msg.__dataclass_fields__))})", source=str(bag))
        value = str(getattr(msg, label.field)).strip()
        if value not in values:
            values.append(value)
    if len(values) != 1 or not values[0]:
        raise DataError(f"label topic {label.topic!r} must carry one non-empty label per bag, found "
                        f"{values or 'no message'}", source=str(bag))
    return values[0]


def read_bag(path: str | Path, streams: Sequence[BagStreamSpec], label: LabelTopicSpec | None = None,
             ) -> tuple[dict[str, tuple[np.ndarray, pd.DataFrame]], str | None, int]:
    """Read the streams of one bag: name -> (time s from the bag's first sample, channels), label, t0 (ns).

    Raises
    ------
    ConfigError
        The study's stream does not fit the bag: wrong or unknown message type, missing field.
    DataError
        The bag is unreadable (corrupt, truncated, not a bag), lacks a topic, has fewer than two
        messages on one, or its stamps do not strictly increase.
    """
    path = Path(path)
    try:
        with _open_reader(path) as reader:
            types = _topic_types(reader)
            known = reader.typestore.fielddefs
            for spec in streams:
                _check_stream(spec, types, known, path)
            read = {spec.name: _read_messages(reader, spec, path) for spec in streams}
            text = _read_label(reader, label, types, path) if label is not None else None
    except WorkbenchError:
        raise
    except Exception as exc:  # noqa: BLE001 - rosbags parses untrusted bytes; any failure means "cannot read"
        raise DataError(f"cannot read the bag ({type(exc).__name__}: {exc}); is it complete and a ROS 1 .bag or a "
                        "ROS 2 bag folder (metadata.yaml + .db3/.mcap)?", source=str(path)) from None
    t0 = min(int(ns[0]) for ns, _ in read.values())
    out = {}
    for spec in streams:
        ns, values = read[spec.name]
        out[spec.name] = ((ns - t0).astype(np.float64) / 1e9, pd.DataFrame(values, columns=list(spec.columns)))
    return out, text, t0


def _discover(root: Path, label_from: str, classes: Sequence[str] | None) -> list[tuple[str | None, str, Path]]:
    if not root.is_dir():
        raise DataError("bag folder not found (set data.path, or the environment variable it names)", source=str(root))
    if label_from == "topic":
        found = [(None, run_id, p) for run_id, p in find_bags(root)]
    else:
        folders = sorted(p.name for p in root.iterdir() if p.is_dir() and not p.name.startswith(".")
                         and bag_kind(p) is None)
        if classes is not None:
            missing = [c for c in classes if c not in folders]
            if missing:
                raise DataError(f"class folder(s) {missing} not found; folders here: {folders}", source=str(root))
            folders = list(classes)
        found = [(label, run_id, p) for label in folders for run_id, p in find_bags(root / label)]
    if not found:
        where = "directly in the folder" if label_from == "topic" else "in its class sub-folders"
        raise DataError(f"no ROS bag found {where} (a ROS 2 bag is a folder with metadata.yaml, a ROS 1 bag a "
                        ".bag file)", source=str(root))
    return found


def load_bag_runs(root: str | Path, streams: Sequence[BagStreamSpec], *, reference: str, method: str = "linear",
                  per_stream: Mapping[str, str] | None = None, rate: float | None = None,
                  classes: Sequence[str] | None = None, label_from: str = "folder",
                  label: LabelTopicSpec | None = None) -> RunCollection:
    """Discover, read and align every bag under ``root`` (the bag counterpart of :func:`~workbench.data.runs.load_runs`).

    Raises
    ------
    ConfigError
        A stream's topic is in none of the bags (the message lists the topics found), or a
        stream does not fit its bag (see :func:`read_bag`).
    DataError
        No bag found, or none could be read (the message lists the first reasons).
    """
    root = Path(root)
    runs: list[AlignedRun] = []
    skipped: list[SkippedRun] = []
    files: list[str] = []
    for folder_label, run_id, path in _discover(root, label_from, classes):
        key = f"{folder_label}/{run_id}" if folder_label is not None else run_id
        try:
            loaded, topic_label, _ = read_bag(path, streams, label)
            run_label = folder_label if folder_label is not None else topic_label
            if classes is not None and run_label not in classes:
                raise DataError(f"label {run_label!r} is not among data.classes {list(classes)}")
            grid, data = align_streams(loaded, reference=reference, method=method, per_stream=per_stream, rate=rate)
        except DataError as exc:
            skipped.append(SkippedRun(key, f"unreadable: {exc}"))
            continue
        if folder_label is None:
            key = f"{run_label}/{run_id}"
        files.append(str(path.relative_to(root)))
        rates = {name: float(1.0 / np.median(np.diff(t))) for name, (t, _) in loaded.items()}
        channel_stream = {c: s.name for s in streams for c in s.columns}
        runs.append(AlignedRun(key, run_label, run_id, grid, data, rates, channel_stream))
    if not runs:
        missing = [s for s in streams if all(f"topic {s.topic!r} is not in" in r.reason for r in skipped)]
        if missing and len(skipped):
            raise ConfigError(f"data.streams.{missing[0].name}: topic {missing[0].topic!r} is in none of the "
                              f"{len(skipped)} bag(s); {skipped[0].reason.removeprefix('unreadable: ')}",
                              source=str(root))
        detail = "; ".join(str(s) for s in skipped[:3])
        raise DataError(f"no bag could be read ({len(skipped)} skipped: {detail})", source=str(root))
    if classes is not None:
        present = [c for c in classes if any(r.label == c for r in runs)]
    elif label_from == "topic":
        present = sorted({r.label for r in runs})
    else:
        present = []
        for r in runs:
            if r.label not in present:
                present.append(r.label)
    return RunCollection(tuple(runs), tuple(skipped), tuple(present), str(root), tuple(files))


@dataclass(frozen=True)
class TopicSummary:
    """One topic of a bag: its message type(s), message count and mean rate (Hz, from receive times)."""

    topic: str
    msgtype: str
    count: int
    rate_hz: float | None


def describe_bag(path: str | Path) -> list[TopicSummary]:
    """Topics, types, counts and rates of one bag (receive times only; no message is deserialised).

    For ``workbench init`` (engineer "ux") and users: what to write in ``data.streams``.
    Raises a :class:`~workbench.errors.DataError` for an unreadable bag.
    """
    path = Path(path)
    stamps: dict[str, list[int]] = {}
    try:
        with _open_reader(path) as reader:
            types = _topic_types(reader)
            for c, logged, _ in reader.messages():
                stamps.setdefault(c.topic, []).append(logged)
    except Exception as exc:  # noqa: BLE001 - as in read_bag: untrusted bytes
        raise DataError(f"cannot read the bag ({type(exc).__name__}: {exc})", source=str(path)) from None
    out = []
    for topic in sorted(types):
        ns = stamps.get(topic, [])
        span = (max(ns) - min(ns)) / 1e9 if len(ns) > 1 else 0.0
        out.append(TopicSummary(topic, "/".join(sorted(types[topic])), len(ns),
                                (len(ns) - 1) / span if span > 0 else None))
    return out


def describe_bag_folder(root: str | Path) -> dict[str, list[TopicSummary]]:
    """:func:`describe_bag` of every bag directly in ``root`` or in its sub-folders (key: relative path)."""
    root = Path(root)
    bags = [p for _, p in find_bags(root)]
    for sub in sorted(p for p in root.iterdir() if p.is_dir() and bag_kind(p) is None and not p.name.startswith(".")):
        bags += [p for _, p in find_bags(sub)]
    return {str(p.relative_to(root)): describe_bag(p) for p in bags}


def joint_names(path: str | Path, topic: str) -> tuple[str, ...]:
    """The joint names of the first ``sensor_msgs/JointState`` message on ``topic`` (for ``workbench init``).

    Deserialises one message only; an empty tuple when the topic has no message.
    """
    path = Path(path)
    try:
        with _open_reader(path) as reader:
            conns = [c for c in reader.connections if c.topic == topic]
            for c, _, raw in reader.messages(connections=conns):
                return tuple(str(n) for n in reader.deserialize(raw, c.msgtype).name)
    except Exception as exc:  # noqa: BLE001 - as in read_bag: untrusted bytes
        raise DataError(f"cannot read topic {topic!r} ({type(exc).__name__}: {exc})", source=str(path)) from None
    return ()


def header_stamps_increase(path: str | Path, topic: str, n: int = 50) -> bool:
    """Whether the first ``n`` messages on ``topic`` carry strictly increasing ``header.stamp`` times.

    ``workbench init`` uses it to choose ``time: header`` or ``time: receive`` for a stream (a
    recorder's stamps are sometimes constant or zero); a message without a header counts as False.
    """
    path = Path(path)
    last = None
    try:
        with _open_reader(path) as reader:
            conns = [c for c in reader.connections if c.topic == topic]
            for k, (c, _, raw) in enumerate(reader.messages(connections=conns)):
                if k >= n:
                    break
                stamp = getattr(reader.deserialize(raw, c.msgtype), "header", None)
                if stamp is None:
                    return False
                ns = int(stamp.stamp.sec) * 1_000_000_000 + int(stamp.stamp.nanosec)
                if last is not None and ns <= last:
                    return False
                last = ns
    except Exception as exc:  # noqa: BLE001 - as in read_bag: untrusted bytes
        raise DataError(f"cannot read topic {topic!r} ({type(exc).__name__}: {exc})", source=str(path)) from None
    return True

