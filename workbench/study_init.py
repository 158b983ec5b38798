"""``workbench init PATH``: write a commented, runnable study file from what :mod:`workbench.data.inspect` found.

The file is meant to run unedited (``workbench run`` straight after ``init``) and to be read: every
guess (target, task, classes and their order, run column, rates) is stated in a comment next to
the key it set, with the flag that overrides it. Choices:

* splits: whole runs held out (``group_kfold``, at most 5 folds) when there is a run column,
  because the rows of one run are autocorrelated and row-level folds flatter every model;
  otherwise 10-fold cross-validation repeated 10 times (5 x 2 on large tables);
* slip outside [0, 100] %: kept (``out_of_range: keep``; the class bins are open-ended);
* a continuous numeric target with ``--task classification``: cut into the slip classes
  (``data.labels``: ``low < 30 <= moderate < 60 <= high``), not one class per value;
* a time column (``t``, ``time``, ``timestamp``, ...) is written as ``data.time``: never a feature;
* stages: classification runs EDA, baselines, filter and wrapper selection, the paired tests and
  the decision; regression runs EDA, the regression baselines (mean = ZeroR, median), the filter
  ranking, the paired tests on RMSE and the decision (a region of practical equivalence of 1 % of
  the target's range); both end with the nested estimate, the honest headline.
"""

from __future__ import annotations

import json
import os
import re
from datetime import UTC, datetime
from pathlib import Path

import numpy as np
import yaml

from workbench.data.inspect import DataSummary
from workbench.errors import UserError
from workbench.study import parse_study

LARGE_TABLE = 50_000


def _q(value) -> str:
    """A YAML scalar or flow sequence, safe inside a flow mapping (strings with YAML syntax are quoted)."""
    if isinstance(value, str) and (re.search(r"[{}\[\],:#&*!|>'\"%@`]", value) or value != value.strip()):
        return json.dumps(value)
    if isinstance(value, list):
        return "[" + ", ".join(_q(v) for v in value) + "]"
    return yaml.safe_dump(value, default_flow_style=True, width=10_000).strip().removesuffix("...").strip()


def study_name(path: Path) -> str:
    """A valid study name from the data's file or folder name."""
    stem = re.sub(r"[^A-Za-z0-9_.-]+", "_", path.stem if path.is_file() else path.name).strip("_.-")
    return (stem or "my_study")[:80]


def _splits(s: DataSummary) -> list[str]:
    if s.group and (s.n_groups or 0) >= 2:
        k = min(5, s.n_groups)
        return [
            "splits:",
            f"  protocol: group_kfold      # whole runs held out: rows of one run are autocorrelated ({s.n_groups} runs)",
            f"  group: {_q(s.group)}",
            f"  n_splits: {k}",
            "  n_repeats: 1",
        ]
    large = (s.n_rows or 0) > LARGE_TABLE
    return [
        "splits:",
        "  protocol: repeated_kfold    # no run column found: row-level folds (they flatter models on time series;",
        "                              # add a run column and `--group COLUMN` if the rows come from runs)",
        f"  n_splits: {5 if large else 10}",
        f"  n_repeats: {2 if large else 10}",
    ]


def _run_splits(s: DataSummary) -> list[str]:
    k = max(2, min(5, min(s.runs_per_class.values() or [2])))
    return ["splits:", "  protocol: group_kfold      # whole runs held out (windows of one run are autocorrelated)",
            "  group: run", f"  n_splits: {k}", "  n_repeats: 1"]


#: The last stage of every written study: the honest headline (the whole selection re-run in outer folds).
NESTED = ("  nested_estimate: {}        # the honest figure: every choosing step re-run inside 5 outer folds,",
          "                             # scored on rows it never chose on (whole runs out when there is a run column)")


def _rope(s: DataSummary) -> float:
    """Region of practical equivalence for RMSE: 1 % of the target's range, two significant digits."""
    lo, hi = s.target_range or (0.0, 100.0)
    span = hi - lo if np.isfinite(hi - lo) and hi > lo else 1.0
    return float(f"{span / 100:.2g}")


def _stages(s: DataSummary) -> list[str]:
    if s.task == "regression":
        return [
            "stages:",
            "  eda: {}",
            "  baselines: {}              # regression line-up: zero_r_regressor (mean = ZeroR), median_regressor,",
            "                             # ridge, random_forest_regressor, knn_regressor; RMSE / MAE / R^2",
            "  filter_selection: {}       # Pearson and mutual-information rankings of the features",
            "  significance: {metric: rmse}",
            f"  decision: {{rope: {{rmse: {_rope(s):g}}}}}   # RMSE differences below this (1 % of the target's "
            "range) count as equivalent; set your own",
            *NESTED,
        ]
    model = "naive_bayes" if len(s.features) > 30 else "j48"
    return [
        "stages:",
        "  eda: {}",
        "  baselines: {}              # ZeroR, OneR, MLP, J48, random forest, SVM on the shared folds",
        "  filter_selection: {}",
        f"  wrapper_selection: {{model: {model}, sffs_max_features: 10}}",
        "  significance: {}",
        "  decision: {}",
        *NESTED,
    ]


def _header(s: DataSummary, source: Path) -> list[str]:
    when = datetime.now(UTC).strftime("%Y-%m-%d %H:%M UTC")
    lines = [f"# Study written by `workbench init {source}` on {when}.",
             "# It runs as it is; edit freely. `workbench validate THIS_FILE` checks it and opens the data.",
             "#"]
    if s.kind == "table":
        lines.append(f"# Inspected: {s.n_rows} rows, {len(s.columns)} columns ({len(s.features)} numeric features).")
        cands = ", ".join(s.target_candidates) or "none by name"
        lines.append(f"# Target: {s.target!r} ({s.columns.get(s.target)}; candidates: {cands}); change with --target.")
    else:
        lines.append(f"# Inspected: {len(s.classes or ())} class folders, {s.n_groups} runs "
                     f"({', '.join(f'{c} {n}' for c, n in s.runs_per_class.items())}).")
        for st in s.streams:
            rate = f"~{st.rate_hz:.3g} Hz" if st.rate_hz else "rate unknown"
            where = f"topic {st.topic} ({st.msgtype})" if st.topic else st.pattern
            lines.append(f"#   stream {st.name}: {where}, {rate}, columns {', '.join(st.columns)}")
    if s.task == "classification":
        counts = ", ".join(f"{c} {s.class_counts.get(c, 0)}" for c in s.classes or ())
        order = "ordered" if s.ordered else "unordered (alphabetical; set data.classes for an order)"
        lines.append(f"# Task: classification, classes {order}: {counts}; change with --task / --classes.")
    else:
        lo, hi = s.target_range or (float("nan"), float("nan"))
        lines.append(f"# Task: regression; {s.target!r} ranges {lo:g} .. {hi:g}; change with --task.")
    if s.kind == "table":
        lines.append(f"# Run column: {s.group!r} ({s.n_groups} runs)" if s.group else
                     "# Run column: none found (--group COLUMN names one)")
        if s.time:
            lines.append(f"# Time column: {s.time!r}" + (f", ~{s.rate_hz:.3g} Hz" if s.rate_hz else ""))
    lines += [f"# Note: {n}" for n in s.notes]
    return lines


def _table_data(s: DataSummary, rel: str) -> list[str]:
    lines = ["data:", "  source: table", f"  path: {_q(rel)}", f"  target: {_q(s.target)}", f"  task: {s.task}"]
    if s.group:
        lines.append(f"  group: {_q(s.group)}               # kept out of the features")
    if s.time:
        lines.append(f"  time: {_q(s.time)}                # the time within a run: kept out of the features")
    if s.labels is not None:
        edges, names = list(s.labels.edges), list(s.labels.names)
        lines.append(f"  labels: {{edges: {_q(edges)}, names: {_q(names)}}}   # the continuous target cut "
                     "into slip classes (low < 30 <= moderate < 60 <= high, %); edit the edges")
    elif s.task == "classification" and s.classes:
        lines.append(f"  classes: {_q(list(s.classes))}   # class order of the tables and figures")
        if s.other_classes == "drop":
            lines.append("  other_classes: drop          # rows of the classes not listed are removed (counted)")
    lo, hi = s.target_range or (0.0, 100.0)
    if (s.task == "regression" and "slip" in str(s.target).lower()) or s.labels is not None:
        n = "some" if (lo < 0 or hi > 100) else "no"
        lines.append(f"  out_of_range: keep          # {n} values outside slip_range ({lo:g} .. {hi:g} seen): "
                     "keep | clip | drop | error")
        lines.append("  slip_range: [0, 100]")
    return lines


def _runs_data(s: DataSummary, rel: str) -> list[str]:
    ref = s.streams[0]
    lines = ["data:", "  source: raw_runs", f"  path: {_q(rel)}", "  label_from: folder",
             f"  classes: {_q(list(s.classes or ()))}", "  streams:"]
    for st in s.streams:
        if st.topic:  # a ROS bag topic (workbench.data.inspect_bags)
            fields = ", ".join(f"{c}: {_q(f)}" for c, f in st.fields)
            lines.append(f"    {st.name}: {{topic: {_q(st.topic)}, type: {_q(st.msgtype)}, fields: {{{fields}}}, "
                         f"time: {st.time}}}")
            continue
        lines.append(f"    {st.name}: {{pattern: {_q(st.pattern)}, columns: {_q(list(st.columns))}, time: {_q(st.time)}}}")
    lines += ["  align:", f"    reference: {ref.name}            # the fastest stream's grid",
              "    method: linear"]
    slow = [st.name for st in s.streams[1:] if st.rate_hz and ref.rate_hz and st.rate_hz < ref.rate_hz / 4]
    if slow:
        lines.append(f"    per_stream: {{{', '.join(f'{n}: nearest' for n in slow)}}}   # hold the slow streams' samples")
    lines += ["  windows: {length_s: 1.0, stride_s: 0.5}"]
    return lines


def render_study(summary: DataSummary, *, study_file: Path, name: str | None = None) -> str:
    """The text of the study file for ``summary``, with paths relative to ``study_file``'s folder."""
    rel = os.path.relpath(summary.path.resolve(), study_file.resolve().parent)
    name = name or study_name(summary.path)
    data = _table_data(summary, rel) if summary.kind == "table" else _runs_data(summary, rel)
    what = "terrain/class" if summary.task == "classification" else "continuous"
    lines = [
        *_header(summary, summary.path),
        f"name: {_q(name)}",
        f"description: {_q(f'{what} study of {summary.path.name} (written by workbench init)')}",
        "seed: 0",
        *data,
        *(_splits(summary) if summary.kind == "table" else _run_splits(summary)),
        "executor: {backend: joblib, n_jobs: -1}",
        *_stages(summary),
    ]
    return "\n".join(lines) + "\n"


def write_study(summary: DataSummary, out: Path, *, force: bool = False, name: str | None = None) -> Path:
    """Write the study file (refusing to overwrite one unless ``force``) and return its path."""
    if out.exists() and not force:
        raise UserError(f"{out} exists; choose another --out or pass --force to overwrite it", source=str(out))
    text = render_study(summary, study_file=out, name=name)
    parse_study(yaml.safe_load(text), str(out))  # the file must validate as written (a failure is a bug here)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(text, encoding="utf-8")
    return out
