"""The report's first section: what was studied, on which data, how it was split, how the run went.

Unlike the stage sections it reads the run manifest (``.workbench/runs/<study>/latest.json``,
written by :func:`workbench.engine.runner.run_study`) rather than one stage result. Every
number comes from that manifest or from the dataset and splits of the run; nothing is typed in.
"""

from __future__ import annotations

from typing import Any

import pandas as pd

from workbench.report.model import ReportContext, Section, Table, Text

SIMULATED_TEXT = (
    "SIMULATED DATA: this study runs on data from the built-in simulator ({source}), not on "
    "measurements. Accuracies and rankings describe the simulator; they are not evidence about a real wheel."
)

# Libraries whose versions change results (the cache key includes them all; these are shown).
_KEY_LIBRARIES = ("numpy", "scipy", "pandas", "scikit-learn", "optuna", "statsmodels", "plotly", "joblib")


def format_seconds(seconds: float | None) -> str:
    """``0.42 s``, ``12.3 s``, ``2 min 05 s``, ``1 h 02 min``."""
    if seconds is None:
        return "unknown"
    s = float(seconds)
    if s < 10:
        return f"{s:.2f} s"
    if s < 60:
        return f"{s:.1f} s"
    if s < 3600:
        return f"{int(s // 60)} min {int(s % 60):02d} s"
    return f"{int(s // 3600)} h {int((s % 3600) // 60):02d} min"


def is_simulated(manifest: dict[str, Any], rc: ReportContext) -> bool:
    """Simulated if either the dataset or the manifest says so (either is enough to warn)."""
    return bool(getattr(rc.dataset, "simulated", False) or (manifest.get("data") or {}).get("simulated"))


def _class_counts(rc: ReportContext) -> str:
    ds = rc.dataset
    if ds is None or not getattr(ds, "classes", None) or ds.target not in ds.frame:
        return ""
    counts = ds.frame[ds.target].value_counts()
    return ", ".join(f"{c} ({int(counts.get(c, 0))})" for c in ds.classes)


def split_description(protocol: str, group: str | None) -> str:
    """What the protocol actually used keeps apart, in words (generated from the protocol, never assumed)."""
    g = group or "run"
    return {
        "group_kfold": f"grouped by '{g}': every '{g}' is wholly in the training or the test part of a fold",
        "leave_runs_out": f"leave one '{g}' out: each fold tests one whole '{g}'",
        "block_kfold": (f"blocks of '{g}' assigned to stratified folds: blocks of one run can fall in both the "
                        "training and the test part (runs are not held out)"),
        "repeated_kfold": "rows assigned to folds at random (neighbouring rows of one run can be split)",
        "holdout": "a random row-level hold-out, then k-fold on the rest",
        "repeated_holdout": "independent random row-level hold-outs",
        "dev_cv_test": "random row-level development / CV / test parts",
    }.get(protocol, "")


def _split_text(manifest: dict[str, Any], rc: ReportContext) -> str:
    sp = rc.splits
    info = manifest.get("splits") or {}
    protocol = getattr(sp, "protocol", None) or info.get("protocol", "?")
    n_folds = len(sp.folds) if sp is not None else info.get("folds", "?")
    parts = [f"{protocol}: {n_folds} folds"]
    if sp is not None:
        parts.append(f"{sp.n_repeats} x {sp.n_splits}")
        how = split_description(protocol, getattr(getattr(rc.config, "splits", None), "group", None))
        if how:
            parts.append(how)
        if getattr(sp, "test", None) is not None:
            parts.append(f"{len(sp.test)} untouched test rows")
        if getattr(sp, "dev", None) is not None:
            parts.append(f"{len(sp.dev)} development rows")
    return "; ".join(parts)


def info(manifest: dict[str, Any], rc: ReportContext) -> Section:
    """The overview section of a study report.

    Parameters
    ----------
    manifest
        The run manifest (see :func:`workbench.engine.runner.run_study`).
    rc
        The report context (config, dataset and splits of the cached run).
    """
    config = rc.config
    data = manifest.get("data") or {}
    ds = rc.dataset
    blocks: list[Any] = []
    source = getattr(ds, "source", None) or data.get("source", "unknown")
    if is_simulated(manifest, rc):
        blocks.append(Text(SIMULATED_TEXT.format(source=source), kind="warning"))
    description = getattr(config, "description", "") or ""
    if description:
        blocks.append(Text(description))

    features = list(getattr(ds, "features", None) or data.get("features") or [])
    classes = list(getattr(ds, "classes", None) or data.get("classes") or [])
    libraries = manifest.get("libraries") or {}
    shown = [f"{k} {libraries[k]}" for k in _KEY_LIBRARIES if k in libraries]
    facts = [
        ("Study", manifest.get("study", getattr(config, "name", ""))),
        ("Study file", manifest.get("study_file") or ""),
        ("Data source", source),
        ("Rows", str(getattr(ds, "n_rows", None) or data.get("rows", "?"))),
        ("Features", f"{len(features)}: {', '.join(map(str, features[:20]))}"
                     + (f", ... ({len(features) - 20} more)" if len(features) > 20 else "")),
        ("Target", f"{getattr(ds, 'target', '?')} ({getattr(ds, 'task', '?')})"),
        ("Classes", _class_counts(rc) or ", ".join(map(str, classes)) or "-"),
        ("Seed", str(manifest.get("seed", getattr(config, "seed", "?")))),
        ("Data hash", str(data.get("fingerprint", getattr(ds, "fingerprint", "")))[:12]),
        ("Splits", _split_text(manifest, rc)),
        ("Total run time", format_seconds(manifest.get("total_seconds"))),
        ("Run finished", manifest.get("finished", "")),
        ("Python", manifest.get("python", "")),
        ("Libraries", ", ".join(shown) or "-"),
    ]
    blocks.append(Table("Study", pd.DataFrame(facts, columns=["item", "value"]), decimals=4))

    stages = manifest.get("stages") or []
    if stages:
        frame = pd.DataFrame(
            {
                "stage": [s.get("name", "") for s in stages],
                "result": ["cached" if s.get("cache_hit") else "computed" for s in stages],
                "seconds": [float(s.get("seconds", float("nan"))) for s in stages],
                "cache key": [str(s.get("key", ""))[:12] for s in stages],
            }
        )
        hits = sum(bool(s.get("cache_hit")) for s in stages)
        blocks.append(
            Table(
                "Stages of the run",
                frame,
                caption=f"{hits} of {len(stages)} stages loaded from the cache; seconds are wall time of "
                "computing (or loading) each stage.",
                decimals=4,
            )
        )
    notes = list(getattr(ds, "notes", None) or data.get("notes") or [])
    for note in notes:
        blocks.append(Text(f"Data: {note}"))
    return Section(id="overview", title="Overview", blocks=tuple(blocks))
