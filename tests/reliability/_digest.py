"""Canonical digests of stage results, and reading a run's results back from its cache.

A stage result is a frozen dataclass that may hold wall-clock measurements (``fit_seconds``,
``predict_seconds``, ``seconds``, trial ``duration_s``...): they differ between two identical
runs, so byte equality of ``result.joblib`` is too strict. :func:`digest` walks the result --
dataclasses, mappings, sequences, DataFrames/Series, arrays, pydantic models, scalars -- and
hashes everything except fields, keys and columns whose name says it is a time measurement
(:func:`is_timing`). Floats are hashed by their exact bits (no rounding): determinism means
identical numbers.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import re
from pathlib import Path
from typing import Any

import joblib
import numpy as np
import pandas as pd

_TIMING = re.compile(r"(second|timing|duration|elapsed|wall|_time$|^time_|finished|written)", re.I)


def is_timing(name: Any) -> bool:
    """True for names of wall-time measurements (excluded from the digest)."""
    return isinstance(name, str) and bool(_TIMING.search(name))


def _feed(h, value: Any, depth: int = 0) -> None:
    if depth > 60:
        raise RecursionError("result nests too deeply")
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        h.update(b"D" + type(value).__qualname__.encode())
        for f in dataclasses.fields(value):
            if not is_timing(f.name):
                h.update(f.name.encode())
                _feed(h, getattr(value, f.name), depth + 1)
        return
    if hasattr(value, "model_dump") and callable(value.model_dump):
        _feed(h, value.model_dump(mode="python"), depth + 1)
        return
    if isinstance(value, pd.DataFrame):
        keep = [c for c in value.columns if not is_timing(str(c))]
        h.update(b"F" + json.dumps([str(c) for c in keep]).encode())
        h.update(json.dumps([str(i) for i in value.index]).encode())
        for c in keep:
            _feed(h, value[c], depth + 1)
        return
    if isinstance(value, pd.Series):
        h.update(b"S" + str(value.dtype).encode())
        if value.dtype == object or isinstance(value.dtype, pd.CategoricalDtype):
            for v in value.tolist():
                _feed(h, v, depth + 1)
        else:
            _feed(h, value.to_numpy(), depth + 1)
        return
    if isinstance(value, np.ndarray):
        h.update(b"A" + str(value.dtype).encode() + str(value.shape).encode())
        if value.dtype == object:
            for v in value.ravel().tolist():
                _feed(h, v, depth + 1)
        elif value.dtype.names:  # structured (e.g. a tree's nodes): field by field, padding bytes excluded
            for name in value.dtype.names:
                h.update(name.encode())
                _feed(h, np.ascontiguousarray(value[name]), depth + 1)
        else:
            h.update(np.ascontiguousarray(value).tobytes())
        return
    if isinstance(value, dict):
        h.update(b"M")
        for k in sorted(value, key=repr):
            if not is_timing(k):
                h.update(repr(k).encode())
                _feed(h, value[k], depth + 1)
        return
    if isinstance(value, list | tuple | set | frozenset):
        items = sorted(value, key=repr) if isinstance(value, set | frozenset) else value
        h.update(b"L" + str(len(items)).encode())
        for v in items:
            _feed(h, v, depth + 1)
        return
    if isinstance(value, float | np.floating):
        h.update(b"f" + np.float64(value).tobytes())
        return
    if value is None or isinstance(value, bool | int | str | bytes | np.integer | np.bool_):
        h.update(b"v" + repr(value).encode())
        return
    if hasattr(value, "get_params"):  # a fitted estimator: its parameters and learned arrays
        h.update(b"E" + type(value).__qualname__.encode())
        _feed(h, {k: v for k, v in vars(value).items() if not k.startswith("_")}, depth + 1)
        return
    if hasattr(value, "__dict__"):
        h.update(b"O" + type(value).__qualname__.encode())
        _feed(h, vars(value), depth + 1)
        return
    try:  # extension types (e.g. sklearn's Cython Tree): their pickled state, never an address-bearing repr
        state = value.__getstate__()
    except Exception:
        state = None
    if state is not None:
        h.update(b"G" + type(value).__qualname__.encode())
        _feed(h, state, depth + 1)
        return
    text = repr(value)
    if " at 0x" in text:
        raise TypeError(f"cannot digest {type(value).__qualname__}: its repr holds a memory address")
    h.update(b"r" + text.encode())


def digest(value: Any) -> str:
    """SHA-256 of a result's content, wall-time fields excluded (see the module docstring)."""
    h = hashlib.sha256()
    _feed(h, value)
    return h.hexdigest()


def latest_manifest(home: Path, study: str) -> dict:
    return json.loads((home / "runs" / study / "latest.json").read_text())


def entry_dir(home: Path, key: str) -> Path:
    return home / "cache" / key[:2] / key


def result_digests(home: Path, study: str) -> dict[str, str]:
    """Stage name -> digest of its cached result, for the study's latest run."""
    manifest = latest_manifest(home, study)
    return {s["name"]: digest(joblib.load(entry_dir(home, s["key"]) / "result.joblib")) for s in manifest["stages"]}


def file_hashes(home: Path, study: str) -> dict[str, str]:
    """Stage name -> SHA-256 of its ``result.joblib`` bytes."""
    manifest = latest_manifest(home, study)
    return {s["name"]: hashlib.sha256((entry_dir(home, s["key"]) / "result.joblib").read_bytes()).hexdigest()
            for s in manifest["stages"]}
