"""Stable content hashes: cache keys, data fingerprints, library versions."""

from __future__ import annotations

import hashlib
import json
from functools import lru_cache
from importlib import metadata
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from pydantic import BaseModel

#: Libraries whose version changes what a stage computes; part of every cache key.
TRACKED_LIBRARIES = ("workbench", "numpy", "scipy", "pandas", "scikit-learn", "optuna", "statsmodels")


#: Parts of the package that cannot change a computed result (rendering, CLI, deployment).
_PRESENTATION = ("report", "deploy", "cli.py", "__main__.py")


@lru_cache(maxsize=1)
def source_fingerprint() -> str:
    """SHA-256 of the workbench's own computing code (every ``.py`` except presentation parts).

    Part of every cache key: a release that changes how data is simulated or a model is scored
    must not reuse results computed by the old code, even if the stage author forgot to bump a
    stage ``version``. Report, CLI and deployment code are excluded, so re-styling a report does
    not invalidate results.
    """
    root = Path(__file__).resolve().parents[1]
    h = hashlib.sha256()
    for path in sorted(root.rglob("*.py")):
        rel = path.relative_to(root)
        if rel.parts[0] in _PRESENTATION:
            continue
        h.update(str(rel).encode() + b"\0" + path.read_bytes() + b"\0")
    return h.hexdigest()


def library_versions() -> dict[str, str]:
    """Installed versions of the libraries in :data:`TRACKED_LIBRARIES` and the source fingerprint."""
    out = {"workbench_source": source_fingerprint()[:16]}
    for name in TRACKED_LIBRARIES:
        dist = "slip-workbench" if name == "workbench" else name
        try:
            out[name] = metadata.version(dist)
        except metadata.PackageNotFoundError:
            out[name] = "absent"
    return out


def _canonical(value: Any) -> Any:
    if isinstance(value, BaseModel):
        return _canonical(value.model_dump(mode="json"))
    if isinstance(value, dict):
        return {str(k): _canonical(v) for k, v in sorted(value.items(), key=lambda kv: str(kv[0]))}
    if isinstance(value, list | tuple):
        return [_canonical(v) for v in value]
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, float) and value != value:
        return "NaN"
    return value


def hash_json(value: Any) -> str:
    """SHA-256 of the canonical JSON form of ``value`` (sorted keys, models dumped)."""
    text = json.dumps(_canonical(value), sort_keys=True, separators=(",", ":"), default=str)
    return hashlib.sha256(text.encode()).hexdigest()


def hash_frame(frame: pd.DataFrame) -> str:
    """SHA-256 of a DataFrame's content, column names and dtypes (order-sensitive)."""
    h = hashlib.sha256()
    h.update(json.dumps([[str(c), str(t)] for c, t in frame.dtypes.items()]).encode())
    h.update(pd.util.hash_pandas_object(frame, index=True).to_numpy().tobytes())
    return h.hexdigest()


def hash_arrays(*arrays: np.ndarray) -> str:
    h = hashlib.sha256()
    for a in arrays:
        a = np.ascontiguousarray(a)
        h.update(str(a.dtype).encode() + str(a.shape).encode())
        h.update(a.tobytes() if a.dtype != object else json.dumps(a.tolist(), default=str).encode())
    return h.hexdigest()
