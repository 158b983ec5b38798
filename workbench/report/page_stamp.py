"""Whether a study's report page is still the one its latest run would render (the warm ``run-all``).

``run-all`` renders every study's page after its run. When the run reused every result and
nothing the page is made from has changed, the new page would differ from the one on disk only
in its timestamps and run-time table, so it is kept, as ``make`` keeps an up-to-date target:
a stamp beside it (``index.html.stamp.json``) records what it was rendered from, and the page is
rendered again as soon as any of these differ:

* the cache key of every stage of the run, and the store keys of its dataset and folds (the
  results the page shows);
* the whole study settings (title, report options, stage parameters, the study file's path);
* the workbench's code (every ``.py`` file of the package: report sections call into statistics),
  its version and the versions of the libraries a page is built with (plotly among them);
* the reports folder and the workbench folder (the page links into both);
* the page and its ``summary.json`` themselves (a file edited or removed by hand is written again).

A kept page is the one rendered from the earlier run of the same results: its header shows that
run's finish time and stage timings. ``workbench report`` always renders anew.
"""

from __future__ import annotations

import hashlib
from importlib import metadata
from pathlib import Path
from typing import Any

from workbench.engine.fingerprint import hash_json, library_versions

_PACKAGE_ROOT = Path(__file__).resolve().parents[1]


def _package_code() -> str:
    """SHA-256 of every ``.py`` file of the workbench package (relative paths and bytes)."""
    h = hashlib.sha256()
    for path in sorted(_PACKAGE_ROOT.rglob("*.py")):
        h.update(str(path.relative_to(_PACKAGE_ROOT)).encode() + b"\0" + path.read_bytes() + b"\0")
    return h.hexdigest()


def _version(dist: str) -> str:
    try:
        return metadata.version(dist)
    except metadata.PackageNotFoundError:
        return "absent"


def page_stamp(config: Any, manifest: dict[str, Any], out_root: Path, workdir: Path) -> str | None:
    """What the report page of this run is made of (None: a run without stages, always rendered)."""
    stages = [[s.get("name"), s.get("key"), s.get("section")] for s in manifest.get("stages") or []]
    if not stages or not all(key for _, key, _ in stages):
        return None
    return hash_json({
        "stages": stages,
        "data": (manifest.get("data") or {}).get("key"),
        "splits": (manifest.get("splits") or {}).get("key"),
        "config": config.model_dump(mode="json"),
        "code": _package_code(),
        "libraries": {**library_versions(), "plotly": _version("plotly")},
        "out": str(Path(out_root).resolve()),
        "workdir": str(Path(workdir).resolve()),
    })
