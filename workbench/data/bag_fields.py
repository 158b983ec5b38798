"""Field paths into deserialised ROS messages: ``twist.twist.linear.x``, ``velocity[left_wheel]``, ``position[0]``.

A path is dotted attribute names, each optionally indexed by position (``[3]``, ``[-1]``) or by
name (``[left_wheel]``: the entry whose position in the same message's ``name`` list matches --
the ``sensor_msgs/JointState`` convention, where the joint order may change between messages).
Used by :mod:`workbench.data.bags`.
"""

from __future__ import annotations

import re
from typing import Any

from workbench.errors import ConfigError, DataError

__all__ = ["FieldPath"]

_SEGMENT = re.compile(r"^(?P<attr>[A-Za-z_]\w*)(?:\[(?P<key>[^\[\]]+)\])?$")


class FieldPath:
    """A compiled field path (``twist.twist.linear.x``, ``velocity[left_wheel]``, ``position[0]``).

    Calling it on a deserialised message returns the field as a float. A segment's ``[name]``
    looks ``name`` up in the ``name`` list of the message holding that array.
    """

    def __init__(self, text: str):
        self.text = text
        self.segments: list[tuple[str, int | str | None]] = []
        for part in text.split("."):
            m = _SEGMENT.match(part)
            if m is None:
                raise ConfigError(f"{text!r} is not a field path (expected e.g. 'angular_velocity.x', "
                                  "'velocity[left_wheel]' or 'position[0]')")
            key = m.group("key")
            if key is not None and re.fullmatch(r"-?\d+", key.strip()):
                key = int(key)
            self.segments.append((m.group("attr"), key))

    def __call__(self, msg: Any) -> float:
        obj = msg
        for attr, key in self.segments:
            parent = obj
            obj = getattr(obj, attr)
            if isinstance(key, int):
                obj = obj[key]
            elif key is not None:
                obj = obj[list(parent.name).index(key)]
        return float(obj)

    def check(self, msg: Any, msgtype: str) -> None:
        """Explain why this path does not fit ``msg`` (ConfigError for the type, DataError for the values)."""
        obj = msg
        done = []
        for attr, key in self.segments:
            parent = obj
            if attr not in getattr(obj, "__dataclass_fields__", {}) and not hasattr(obj, attr):
                have = sorted(f for f in getattr(obj, "__dataclass_fields__", {}) if not f.startswith("__"))
                where = ".".join(done) or "the message"
                raise ConfigError(f"field path {self.text!r}: {msgtype} has no field {attr!r} in {where}"
                                  + (f" (fields there: {', '.join(have)})" if have else " (not a message)"))
            obj = getattr(obj, attr)
            done.append(attr)
            if key is None:
                continue
            if isinstance(obj, str | bytes) or not hasattr(obj, "__len__"):
                raise ConfigError(f"field path {self.text!r}: {'.'.join(done)} of {msgtype} is not an array")
            if isinstance(key, int):
                if not -len(obj) <= key < len(obj):
                    raise DataError(f"field path {self.text!r}: index {key} outside {'.'.join(done)} "
                                    f"(length {len(obj)})")
                obj = obj[key]
                continue
            names = getattr(parent, "name", None)
            if names is None or isinstance(names, str):
                raise ConfigError(f"field path {self.text!r}: [{key}] selects by name, but {msgtype} has no "
                                  "'name' list beside the array (use a position, e.g. [0])")
            names = [str(n) for n in names]
            if key not in names:
                raise DataError(f"field path {self.text!r}: no joint/entry named {key!r}; names are {names}")
            if len(obj) != len(names):
                raise DataError(f"field path {self.text!r}: {'.'.join(done)} has {len(obj)} entries for "
                                f"{len(names)} names")
            obj = obj[names.index(key)]
        try:
            float(obj)
        except (TypeError, ValueError):
            kind = getattr(obj, "__msgtype__", type(obj).__name__)
            raise ConfigError(f"field path {self.text!r}: {msgtype} field is a {kind}, not a "
                              "number (go one level deeper, e.g. '.x')") from None
