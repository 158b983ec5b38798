"""Whether a study's exported model file is still the one its latest run would write (the warm ``run-all``).

``run-all`` writes ``reports/<study>/model.wbm`` after every run. Serialising and verifying the
model (skops) costs seconds, mostly importing skops' list of trusted scikit-learn types. When the
run reused every result, the file would come out the same but for its creation time, so it is
kept: a stamp beside it (``model.wbm.stamp.json``) records what it was made from, and the file is
written again as soon as any of these differ:

* the cache key of the run's ``decision`` stage (the chosen, fitted model and its metrics) and
  the store key of the run's dataset (classes, edges, fingerprint, recipe source);
* the study's name and data section (the feature recipe written into the file);
* the model key in force (its SHA-256, never the key: a new key signs the file anew);
* the export code (the bytes of ``workbench/deploy/*.py``) and the workbench version;
* the model file itself (its SHA-256: a file replaced or edited by hand is written again).
"""

from __future__ import annotations

import hashlib
from importlib import metadata
from pathlib import Path
from typing import Any

from workbench.engine.fingerprint import hash_json
from workbench.engine.stamps import STAMP_SUFFIX, is_current, record, stamp_path  # noqa: F401 - the API here


def _deploy_code() -> str:
    h = hashlib.sha256()
    for path in sorted(Path(__file__).resolve().parent.glob("*.py")):
        h.update(path.name.encode() + b"\0" + path.read_bytes() + b"\0")
    return h.hexdigest()


def model_stamp(config: Any, manifest: dict[str, Any], key: bytes | None) -> str | None:
    """What the model file of this run is made of (None: the run has no decision stage to export)."""
    decision = next((s.get("key") for s in manifest.get("stages") or [] if s.get("name") == "decision"), None)
    if not decision:
        return None
    try:
        version = metadata.version("slip-workbench")
    except metadata.PackageNotFoundError:
        version = "absent"
    return hash_json({
        "decision": decision,
        "dataset": (manifest.get("data") or {}).get("key"),
        "study": config.name,
        "data": config.data,
        "key": hashlib.sha256(key).hexdigest() if key is not None else None,
        "code": _deploy_code(),
        "workbench": version,
    })
