"""Turn a study's ``data:`` section into the one validated :class:`Dataset` its stages share.

Sources:

``simulated_single_wheel``
    the built-in terramechanics simulator of the MIT single-wheel testbed (papers 000/001):
    raw 100 Hz runs -> features (paper 000 eqs. 23-26) -> cleaning (slip outside [0, 100] %
    dropped, and counted) -> slip classes, plus a boolean ``embedded`` column from the stall
    rule so the error-analysis stage can build the 4-class labelling. Marked *simulated*.
``table``
    the user's CSV / Parquet / ARFF feature table, validated once at entry.
``raw_runs``
    multi-rate raw robot logs, one folder per class (e.g. BorealTC): streams read and aligned
    (:mod:`workbench.data.runs`; ROS 2 / ROS 1 bags by :mod:`workbench.data.bags`), cut into moving windows inside blocks
    (:mod:`workbench.data.windows`), one row of per-channel window features per window
    (:mod:`workbench.data.window_features`). Runs with a missing or unreadable stream are
    skipped and listed in ``Dataset.notes`` (and ``extra["skipped_runs"]``).

Paths (``data.path``) expand ``~``, ``$VAR`` and ``${VAR:-default}`` (the default applies when
``VAR`` is unset or empty, as in the shell); a relative path is relative to the study file.
E.g. ``path: ${WORKBENCH_BOREALTC_DIR:-../../shared/data/borealtc}`` lets that environment
variable point a study at another copy of the data.

The dataset is cached in the result store (key: the data section, the seed, the code version
and library versions), so re-rendering a report or re-running a study does not simulate again.
"""

from __future__ import annotations

import os
import re
from importlib import metadata
from pathlib import Path

import numpy as np
import pandas as pd

from workbench.data.cleaning import drop_out_of_range_slip
from workbench.data.dataset import Dataset
from workbench.data.features import build_feature_table
from workbench.data.inspect import TIME_HINTS
from workbench.data.io import load_table
from workbench.data.labels import LabelSpec, slip_classes
from workbench.data.rover_dataset import simulated_rover
from workbench.data.runs import StreamSpec, load_runs
from workbench.data.slip_range import apply_range_policy
from workbench.data.window_features import window_feature_table
from workbench.data.window_tensor import tensor_from_windows, trailing_tensor
from workbench.data.windows import RunExtent, make_windows
from workbench.engine.fingerprint import hash_frame, hash_json, library_versions
from workbench.errors import DataError
from workbench.sim.single_wheel import SimOptions, simulate_runs

#: Bump when the way a source becomes a Dataset changes (invalidates cached datasets).
DATA_VERSION = 2  # 2: datasets carry their raw window tensor (Dataset.windows)
SIMULATED_SOURCE = "simulated single-wheel testbed (built-in terramechanics simulator; not real data)"


def dataset_key(config) -> str:
    """Cache key of a study's dataset."""
    data = config.data
    extra = {}
    if data.source == "table":
        path = resolve_path(data.path, config.source_path)
        try:
            st = path.stat()
            extra = {"size": st.st_size, "mtime_ns": st.st_mtime_ns, "resolved": str(path)}
        except OSError:
            extra = {"resolved": str(path)}
    elif data.source == "raw_runs":
        extra = _folder_signature(resolve_path(data.path, config.source_path))
        if _is_bag_source(data):  # the bag reader's version can change what is read
            extra["rosbags"] = metadata.version("rosbags")
    return hash_json(
        {"what": "dataset", "version": DATA_VERSION, "data": data, "seed": config.seed, "file": extra,
         "libraries": library_versions()}
    )


def _folder_signature(root: Path) -> dict:
    """Names, sizes and mtimes of the files under ``root`` (a cheap change detector for the cache key)."""
    files = []
    try:
        for p in sorted(root.rglob("*")):
            if p.is_file():
                st = p.stat()
                files.append((str(p.relative_to(root)), st.st_size, st.st_mtime_ns))
    except OSError:
        pass
    return {"resolved": str(root), "files": files}


_DEFAULT_VAR = re.compile(r"\$\{([A-Za-z_][A-Za-z0-9_]*):-([^}]*)\}")


def expand_defaults(text: str) -> str:
    """Replace every ``${VAR:-default}`` by ``$VAR`` when set and non-empty, else by ``default``."""
    return _DEFAULT_VAR.sub(lambda m: os.environ.get(m.group(1)) or m.group(2), text)


def resolve_path(path: str, study_file: str | None) -> Path:
    """Expand ``~``, ``${VAR:-default}`` and ``$VARS``; a relative path is relative to the study file's folder."""
    expanded = Path(os.path.expandvars(os.path.expanduser(expand_defaults(path))))
    if expanded.is_absolute() or study_file is None:
        return expanded
    joined = Path(study_file).resolve().parent / expanded
    try:
        return joined.resolve()
    except (RuntimeError, OSError):  # a symlink loop: the reader reports it (ELOOP), naming the path
        return Path(os.path.abspath(joined))


def load_dataset(config, store=None) -> Dataset:
    """The study's dataset, from the store when cached, else built and stored.

    Each source's builder imports its readers or simulator inside it (start-up time: a cached
    dataset needs none of them); these imports hide no cycle (``tests/architecture``).
    """
    key = dataset_key(config)
    if store is not None:
        try:
            return store.get(key)
        except KeyError:
            pass
    if config.data.source == "simulated_single_wheel":
        dataset = simulated_single_wheel(config.data, seed=config.seed)
    elif config.data.source == "table":
        dataset = table_dataset(config.data, study_file=config.source_path, n_folds=config.splits.n_splits)
    elif config.data.source == "raw_runs":
        dataset = raw_runs_dataset(config.data, study_file=config.source_path)
    elif config.data.source == "simulated_rover":

        dataset = simulated_rover(config.data, seed=config.seed)
    else:  # pragma: no cover - the config schema only admits the sources above
        raise DataError(f"unknown data source {config.data.source!r}")
    if store is not None:
        store.put(key, dataset, {"stage": "dataset", "study": config.name})
    return dataset


def simulated_single_wheel(data, *, seed: int) -> Dataset:
    """Simulate the testbed and build the paper-000 feature table with slip classes."""

    sim_seed = data.seed if data.seed is not None else seed
    options = {"soil": data.soil}
    if data.scale != 1.0:
        options["duration"] = SimOptions().duration * data.scale
    runs = simulate_runs(n_runs=data.runs, seed=sim_seed, **options)
    recipe = data.features
    # The embedded class is always derived (the ``embedded`` column); it is a target class only
    # when the study's labels ask for it.
    labels = LabelSpec(edges=tuple(data.labels.edges), names=tuple(data.labels.names), embedding=True)
    table = build_feature_table(runs, recipe, labels).rename(columns=recipe.names)
    n_raw = len(table)
    slip_raw = table["slip"].to_numpy(dtype=float)
    table, n_dropped = drop_out_of_range_slip(table)
    # The raw window behind every kept row (the recipe's raw signals over the same trailing window).
    windows = trailing_tensor(runs, recipe.raw_columns(), recipe.n_window, rate=100.0,
                              keep=(slip_raw >= 0) & (slip_raw <= 100))
    embedded = (table["label"].astype(str) == "embedded").to_numpy()
    three = data.labels.classify(table["slip"].to_numpy())
    classes = tuple(data.labels.names)
    if data.labels.embedding:
        target_values = np.where(embedded, "embedded", three)
        classes = classes + ("embedded",)
    else:
        target_values = three
    features = tuple(recipe.features)
    frame = pd.DataFrame({f: table[f].to_numpy(dtype=np.float64) for f in features})
    frame["slip_class"] = pd.Categorical(target_values, categories=list(classes))
    frame["slip"] = table["slip"].to_numpy(dtype=np.float64)
    frame["embedded"] = embedded
    frame["run"] = table["run"].to_numpy()
    frame["t"] = table["t"].to_numpy(dtype=np.float64)
    notes = (
        f"{data.runs} simulated runs at 100 Hz, {n_raw} samples with a full {recipe.variance_window}-sample window",
        f"cleaning (paper 001): dropped {n_dropped} samples with logged slip outside [0, 100] %",
        f"{int(embedded.sum())} samples flagged embedded by the stall rule (labelled by logged slip in the 3-class target)",
    )
    return Dataset(
        frame=frame,
        features=features,
        target="slip_class",
        task="classification",
        fingerprint=hash_frame(frame),
        source=SIMULATED_SOURCE,
        classes=classes,
        continuous="slip",
        group="run",
        time="t",
        simulated=True,
        class_edges=tuple(float(e) for e in data.labels.edges),
        notes=notes,
        extra={"n_dropped": n_dropped, "n_raw": n_raw, "sim_seed": sim_seed},
        windows=windows,
    )


def _table_time(declared: str | bool | None, names: tuple[str, ...], frame: pd.DataFrame,
                features: tuple[str, ...], *, source: str) -> str | None:
    """The table's time column: the declared one (which must exist), else the first name-matched non-feature."""
    if isinstance(declared, str):
        if declared not in frame:
            raise DataError(f"data.time: no column {declared!r} in the table; columns: "
                            f"{', '.join(map(str, frame.columns))}", source=source)
        if declared in features:
            raise DataError(f"data.time: {declared!r} is also listed in data.features; a time column is "
                            "not a feature (drop it from one of the two)", source=source)
        return declared
    return next((c for c in names if c in frame and c not in features), None)


def table_dataset(data, *, study_file: str | None, n_folds: int | None = None) -> Dataset:
    """A user's feature table (CSV/Parquet/ARFF), validated at entry by :func:`workbench.data.io.load_table`."""

    path = resolve_path(data.path, study_file)
    # a time column is never a feature (within a run it only says when): the declared one, else any
    # column named like one (workbench.data.inspect.TIME_HINTS); time: false keeps none out
    times = (data.time,) if isinstance(data.time, str) else () if data.time is False else TIME_HINTS
    keep = tuple(dict.fromkeys(c for c in (data.group or "run", *times, data.continuous_target) if c))
    discretise = data.labels is not None and data.task == "classification"
    loaded = load_table(
        path,
        target=data.target,
        features=list(data.features) if data.features else None,
        task="regression" if discretise else data.task,
        keep=keep,
        n_folds=None if discretise else n_folds,
        class_order=list(data.classes) if data.classes else None,
        other_classes=data.other_classes,
    )
    frame = loaded.frame.copy()
    features = tuple(loaded.features)
    classes = loaded.classes
    time = _table_time(data.time, times, frame, features, source=str(path))
    continuous = data.continuous_target if data.continuous_target in frame else None
    edges = None
    target = data.target
    notes = list(loaded.warnings)
    if time is not None and data.time is None:
        notes.append(f"column {time!r} is taken as the time within a run (data.time) and kept out of the "
                     "features; set data.time: false to use it as a feature")
    changed = False
    if discretise or data.task == "regression":
        # The declared slip-range policy (workbench.data.slip_range): keep by default, never a
        # silent drop; every outcome is a note in the report.
        frame, note = apply_range_policy(frame, data.target, data.range_policy, tuple(data.slip_range),
                                         source=str(path))
        changed = data.range_policy in ("clip", "drop") and note is not None
        if note:
            notes.append(note)
    if discretise:
        edges = tuple(float(e) for e in data.labels.edges)
        classes = tuple(data.labels.names)
        values = frame[data.target].to_numpy(dtype=float)
        continuous = data.target
        target = f"{data.target}_class"
        frame[target] = pd.Categorical(slip_classes(values, edges, classes), categories=list(classes))
    elif data.labels is not None:
        edges = tuple(float(e) for e in data.labels.edges)
    return Dataset(
        frame=frame,
        features=features,
        target=target,
        task=data.task,
        fingerprint=loaded.fingerprint if not (discretise or changed) else hash_frame(frame),
        source=str(path),
        classes=tuple(classes) if classes else None,
        continuous=continuous,
        group=(data.group or "run") if (data.group or "run") in frame else None,
        time=time,
        simulated=False,
        class_edges=edges,
        notes=tuple(notes),
    )


def _read_published(path: Path) -> pd.DataFrame:
    """A shipped table of published figures: needs ``model`` and numeric ``accuracy_pct``, and a ``source``."""
    try:
        table = pd.read_csv(path)
    except (OSError, ValueError) as exc:
        raise DataError(f"cannot read the published-figures table ({exc})", source=str(path)) from None
    missing = [c for c in ("model", "accuracy_pct", "source") if c not in table.columns]
    if missing:
        raise DataError(f"published-figures table lacks column(s) {missing}; it has {list(table.columns)}",
                        source=str(path))
    if not pd.api.types.is_numeric_dtype(table["accuracy_pct"]):
        raise DataError("column 'accuracy_pct' must be numeric (percent)", source=str(path))
    return table


def _is_bag_source(data) -> bool:
    """Whether a raw-runs source reads ROS bags (its streams are topics) rather than files."""
    return any(hasattr(s, "topic") for s in data.streams.values())


def raw_runs_dataset(data, *, study_file: str | None) -> Dataset:
    """Windows of multi-rate raw runs with per-channel window features (see the module docstring).

    The frame holds the features, ``label`` (categorical, classes in folder order), ``run``
    (``"<class>/<run id>"``), ``block`` (int, unique per run x block: the published protocol's
    split unit), ``t`` (window start, s) and ``start`` (first grid sample of the window).
    """

    root = resolve_path(data.path, study_file)
    if _is_bag_source(data):
        # lazy: workbench.data.bags imports rosbags (~0.15 s); only a bag source pays it
        from workbench.data.bags import BagStreamSpec, LabelTopicSpec, load_bag_runs

        streams = [BagStreamSpec.from_config(name, s) for name, s in data.streams.items()]
        label = LabelTopicSpec(data.label_topic.topic, data.label_topic.field) if data.label_topic else None
        collection = load_bag_runs(
            root, streams, reference=data.align.reference, method=data.align.method,
            per_stream=dict(data.align.per_stream), rate=data.align.rate,
            classes=list(data.classes) if data.classes else None, label_from=data.label_from, label=label,
        )
    else:
        streams = [StreamSpec(name, s.pattern, tuple(s.columns), s.time) for name, s in data.streams.items()]
        collection = load_runs(
            root, streams, reference=data.align.reference, method=data.align.method,
            per_stream=dict(data.align.per_stream), rate=data.align.rate,
            classes=list(data.classes) if data.classes else None,
        )
    runs = collection.runs
    w = data.windows
    table = make_windows(
        [RunExtent(r.key, r.label, r.n_samples, r.rate) for r in runs],
        length_s=w.length_s, stride_s=w.stride_s, per_class_stride=w.per_class_stride, block_s=w.block_s,
    )
    spectral_streams = data.spectral_streams if data.spectral_streams is not None else (data.align.reference,)
    spectral_channels = tuple(c for s in spectral_streams for c in data.streams[s].columns)
    features = window_feature_table(runs, table, data.features, spectral_channels=spectral_channels,
                                    bands=tuple(tuple(b) for b in data.bands))
    wf = table.frame
    by_key = {r.key: r for r in runs}
    frame = features.copy()
    classes = collection.classes
    frame["label"] = pd.Categorical(wf["label"].to_numpy(), categories=list(classes))
    frame["run"] = wf["run"].to_numpy()
    frame["block"] = wf["block"].to_numpy()
    frame["t"] = np.fromiter((by_key[k].t[i] for k, i in zip(wf["run"], wf["start"], strict=True)), float, len(wf))
    frame["start"] = wf["start"].to_numpy()
    published = None
    if data.published:
        published = _read_published(resolve_path(data.published, study_file))
    rate = runs[0].rate
    per_class = collection.runs_per_class()
    counts = table.counts()
    notes = [
        f"{len(runs)} runs read from {root} ({', '.join(f'{c} {n}' for c, n in per_class.items())}); "
        f"streams {', '.join(f'{s.name} ~{runs[0].rates[s.name]:.3g} Hz' for s in streams)} aligned onto the "
        f"{data.align.reference} grid ({rate:.4g} Hz) by {data.align.method}"
        + (f" ({', '.join(f'{k}: {v}' for k, v in data.align.per_stream.items())})" if data.align.per_stream else ""),
        f"{len(collection.skipped)} run(s) skipped: " + ("; ".join(str(s) for s in collection.skipped) or "none"),
        f"windows of {w.length_s} s ({table.length} samples)"
        + (f" inside {w.block_s} s blocks ({table.block} samples, tail dropped)" if table.block else "")
        + f", stride {'per class ' if w.per_class_stride else ''}"
        + ", ".join(f"{c} {table.class_strides[c]}" for c in classes) + " samples; "
        + "windows per class: " + ", ".join(f"{c} {counts.get(c, 0)}" for c in classes),
    ]
    return Dataset(
        frame=frame,
        features=tuple(features.columns),
        target="label",
        task="classification",
        fingerprint=hash_frame(frame),
        source=str(root),
        classes=tuple(classes),
        group="run",
        time="t",
        simulated=False,
        notes=tuple(notes),
        extra={
            "skipped_runs": tuple((s.key, s.reason) for s in collection.skipped),
            "runs_per_class": per_class,
            "blocks_per_class": dict(table.blocks_per_class),
            "windows_per_class": counts,
            "class_strides": dict(table.class_strides),
            "windows_per_block": dict(table.windows_per_block) if table.windows_per_block else None,
            "window_samples": table.length,
            "block_samples": table.block,
            "grid_rate": rate,
            "stream_rates": {s.name: float(min(r.rates[s.name] for r in runs)) for s in streams},
            "published": published,
        },
        windows=tensor_from_windows(runs, table),
    )
