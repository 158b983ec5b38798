"""Reading a study file's YAML, bounded and strict.

:func:`read_study_yaml` refuses, each with one :class:`~workbench.errors.ConfigError` naming the
file and the line:

* a path that is not a regular file (a directory, ``/dev/zero``, a FIFO with no writer, a
  symlink loop) -- checked with ``stat`` before anything is opened, so nothing can block;
* a file over :data:`workbench.limits.STUDY_BYTES`, text that is not UTF-8;
* YAML whose node count *after alias expansion* exceeds :data:`workbench.limits.YAML_NODES`
  (an alias bomb: a 1 KB file that expands to billions of nodes), nesting deeper than
  :data:`workbench.limits.YAML_DEPTH`, or recursive aliases -- counted while the document is
  composed, before any value is built, so the cost is linear in the file's size;
* a key that appears twice in one mapping (PyYAML silently keeps the last one; a stage listed
  twice would silently lose its first parameters).

The loader is PyYAML's ``SafeLoader`` (no arbitrary objects) with those checks added.
"""

from __future__ import annotations

import errno
import os
import stat
from pathlib import Path
from typing import Any

import yaml
from yaml.nodes import MappingNode, ScalarNode, SequenceNode

from workbench import limits
from workbench.errors import ConfigError
from workbench.file_kind import non_regular_kind

_MERGE_TAG = "tag:yaml.org,2002:merge"


class _Refused(yaml.YAMLError):
    """A bound or strictness rule broken while composing (carries the mark of the node)."""

    def __init__(self, problem: str, mark: Any = None):
        super().__init__(problem)
        self.problem = problem
        self.problem_mark = mark


class BoundedSafeLoader(yaml.SafeLoader):
    """``yaml.SafeLoader`` that counts expanded nodes and depth, and refuses duplicate keys."""

    def __init__(self, stream: Any):
        super().__init__(stream)
        self._depth = 0
        self._sizes: dict[int, int] = {}
        self._max_nodes = limits.YAML_NODES.value
        self._max_depth = limits.YAML_DEPTH.value

    def compose_node(self, parent: Any, index: Any) -> Any:  # noqa: D102 - PyYAML hook
        event = self.peek_event()
        mark = event.start_mark
        if isinstance(event, yaml.AliasEvent):
            target = self.anchors.get(event.anchor)
            # Every finished node has a size; an anchored node without one is still being composed.
            if target is not None and id(target) not in self._sizes:
                raise _Refused(f"alias '*{event.anchor}' refers to the node that contains it (a recursive "
                               "alias); a study file must be a tree", mark)
        self._depth += 1
        if self._depth > self._max_depth:
            raise _Refused(limits.exceeded(limits.YAML_DEPTH, self._depth, at_least=True), mark)
        try:
            node = super().compose_node(parent, index)
        finally:
            self._depth -= 1
        if id(node) not in self._sizes:
            self._sizes[id(node)] = self._expanded_size(node, mark)
        return node

    def _expanded_size(self, node: Any, mark: Any) -> int:
        if isinstance(node, ScalarNode):
            return 1
        children = node.value if isinstance(node, SequenceNode) else [c for kv in node.value for c in kv]
        size = 1
        for child in children:
            size += self._sizes[id(child)]
            if size > self._max_nodes:
                raise _Refused(limits.exceeded(limits.YAML_NODES, f"more than {self._max_nodes:_}") +
                               " (YAML aliases '*name' are counted each time they are used)", mark)
        return size

    def construct_mapping(self, node: Any, deep: bool = False) -> Any:  # noqa: D102 - PyYAML hook
        if isinstance(node, MappingNode):
            seen: dict[Any, Any] = {}
            for key_node, _ in node.value:
                if not isinstance(key_node, ScalarNode) or key_node.tag == _MERGE_TAG:
                    continue
                key = self.construct_object(key_node, deep=False)
                try:
                    first = seen.setdefault(key, key_node)
                except TypeError:  # unhashable: pydantic reports it
                    continue
                if first is not key_node:
                    raise _Refused(f"key {_short(key)} appears twice in the same mapping (first on line "
                                   f"{first.start_mark.line + 1}); remove or merge one of them",
                                   key_node.start_mark)
        return super().construct_mapping(node, deep=deep)


def _short(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def _check_regular_file(path: Path) -> int:
    """Size of ``path`` if it is a regular file; ConfigError otherwise (never opens it)."""
    source = str(path)
    try:
        st = os.stat(path)
    except OSError as exc:
        if exc.errno == errno.ELOOP:
            raise ConfigError("is a symbolic link loop (too many levels of symbolic links); "
                              "expected a study file (YAML)", source=source) from None
        if exc.errno in (errno.ENOENT, errno.ENOTDIR):
            raise ConfigError("study file not found", source=source) from None
        raise ConfigError(f"cannot read the study file ({exc.strerror})", source=source) from None
    if stat.S_ISDIR(st.st_mode):
        raise ConfigError("expected a study file (YAML), got a directory", source=source)
    if not stat.S_ISREG(st.st_mode):
        kind = non_regular_kind(st.st_mode)
        raise ConfigError(f"is {kind}; expected a regular study file (YAML)", source=source)
    return st.st_size


def read_study_yaml(path: str | Path) -> dict[str, Any]:
    """The top-level mapping of a study file, read with every bound of the module docstring.

    Raises
    ------
    ConfigError
        Naming the file (and the line where YAML has one) for every refusal listed above, for
        invalid YAML, an empty file, or a top level that is not a mapping.
    """
    path = Path(path)
    source = str(path)
    size = _check_regular_file(path)
    cap = limits.STUDY_BYTES.value
    if size > cap:
        raise ConfigError(limits.exceeded(limits.STUDY_BYTES, size), source=source)
    try:
        with open(path, "rb") as fh:
            data = fh.read(min(cap, size) + 1)  # read(n) allocates n bytes: the size, not the cap
    except OSError as exc:
        raise ConfigError(f"cannot read the study file ({exc.strerror})", source=source) from None
    if len(data) > cap:  # grew after the stat
        raise ConfigError(limits.exceeded(limits.STUDY_BYTES, len(data), at_least=True), source=source)
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise ConfigError(f"not UTF-8 text (byte {exc.start})", source=source) from None
    try:
        raw = yaml.load(text, Loader=BoundedSafeLoader)  # noqa: S506 - a SafeLoader subclass
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f"line {mark.line + 1}, column {mark.column + 1}" if mark else None
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        prefix = "" if isinstance(exc, _Refused) else "invalid YAML: "
        raise ConfigError(f"{prefix}{problem}", source=source, location=where) from None
    except RecursionError:
        raise ConfigError(limits.exceeded(limits.YAML_DEPTH, "too deep to parse"), source=source) from None
    if raw is None:
        raise ConfigError("study file is empty; expected a mapping with at least 'name' and 'data'", source=source)
    if not isinstance(raw, dict):
        raise ConfigError(
            f"expected a mapping of keys (name, data, stages, ...) at the top level, got {type(raw).__name__}",
            source=source,
        )
    return raw
