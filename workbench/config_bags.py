"""Study-file schema of ROS bag streams (``data.streams`` of a ``raw_runs`` source whose runs are bags).

Kept beside :mod:`workbench.config`, which uses these models in :class:`~workbench.config.RawRunsSource`;
read by :mod:`workbench.data.bags`.
"""

from __future__ import annotations

import re
from typing import Literal

from pydantic import field_validator

from workbench.data.spec_model import SpecModel as _Strict

__all__ = ["BagStream", "LabelTopic"]


class BagStream(_Strict):
    """One stream of a ROS bag run (ROS 2 SQLite3/MCAP or ROS 1): a topic, its type, the fields taken.

    Read with ``rosbags`` by :mod:`workbench.data.bags`; ``time`` is ``header`` (the message's
    ``header.stamp``) or ``receive`` (the time the recorder logged it: a declared choice for
    messages without a header, or with unreliable stamps).
    """

    topic: str
    """Topic name, e.g. ``/imu/data``."""
    type: str
    """Message type, ``sensor_msgs/msg/Imu`` or ``sensor_msgs/Imu`` (ROS 1 spelling; same type)."""
    fields: dict[str, str]
    """Channel name -> field path in the message: ``angular_velocity.x``, ``twist.twist.linear.x``,
    ``velocity[left_wheel]`` (a JointState array entry by joint name), ``position[0]`` (by index)."""
    time: Literal["header", "receive"] = "header"
    """Time stamp of a sample: the message's ``header.stamp``, or the bag's receive (log) time."""

    @field_validator("fields")
    @classmethod
    def _some_fields(cls, v: dict[str, str]) -> dict[str, str]:
        if not v:
            raise ValueError("fields must map at least one channel name to a field path (e.g. {wx: angular_velocity.x})")
        for name, path in v.items():
            if not re.fullmatch(r"[A-Za-z_]\w*(\[[^\[\]]+\])?(\.[A-Za-z_]\w*(\[[^\[\]]+\])?)*", path):
                raise ValueError(f"fields.{name}: {path!r} is not a field path (expected e.g. 'angular_velocity.x', "
                                 "'velocity[left_wheel]' or 'position[0]')")
        return v

    @property
    def columns(self) -> tuple[str, ...]:
        """Channel names, in declaration order (the same role as a file stream's ``columns``)."""
        return tuple(self.fields)


class LabelTopic(_Strict):
    """The class label of a bag run read from a topic (e.g. a ``std_msgs/String`` the operator published)."""

    topic: str
    field: str = "data"
    """Field of the message holding the label (its value, as text, is the class)."""
