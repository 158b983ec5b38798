"""Turn a study's ``data:`` section into the one validated :class:`Dataset` its stages share.

Sources:

``simulated_single_wheel``
    the built-in terramechanics simulator of the MIT single-wheel testbed (papers 000/001):
    raw 100 Hz runs -> features (paper 000 eqs. 23-26) -> cleaning (slip outside [0, 100] %
    dropped, and counted) -> slip classes, plus a boolean ``embedded`` column from the stall
    rule so the error-analysis stage can build the 4-class labelling. Marked *simulated*.
``table``
    the user's CSV / Parquet / ARFF feature table, validated once at entry.

The dataset is cached in the result store (key: the data section, the seed, the code version
and library versions), so re-rendering a report or re-running a study does not simulate again.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pandas as pd

from workbench.data.dataset import Dataset
from workbench.engine.fingerprint import hash_frame, hash_json, library_versions
from workbench.errors import DataError

#: Bump when the way a source becomes a Dataset changes (invalidates cached datasets).
DATA_VERSION = 1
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
    return hash_json(
        {"what": "dataset", "version": DATA_VERSION, "data": data, "seed": config.seed, "file": extra,
         "libraries": library_versions()}
    )


def resolve_path(path: str, study_file: str | None) -> Path:
    """Expand ``~`` and ``$VARS``; a relative path is taken relative to the study file's folder."""
    expanded = Path(os.path.expandvars(os.path.expanduser(path)))
    if expanded.is_absolute() or study_file is None:
        return expanded
    return (Path(study_file).resolve().parent / expanded).resolve()


def load_dataset(config, store=None) -> Dataset:
    """The study's dataset, from the store when cached, else built and stored."""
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
    else:  # pragma: no cover - the config schema only admits the sources above
        raise DataError(f"unknown data source {config.data.source!r}")
    if store is not None:
        store.put(key, dataset, {"stage": "dataset", "study": config.name})
    return dataset


def simulated_single_wheel(data, *, seed: int) -> Dataset:
    """Simulate the testbed and build the paper-000 feature table with slip classes."""
    from workbench.data.cleaning import drop_out_of_range_slip
    from workbench.data.features import FeatureConfig, build_feature_table
    from workbench.data.labels import LabelConfig, slip_classes
    from workbench.sim.single_wheel import SimOptions, simulate_runs

    sim_seed = data.seed if data.seed is not None else seed
    options = {"soil": data.soil}
    if data.scale != 1.0:
        options["duration"] = SimOptions().duration * data.scale
    runs = simulate_runs(n_runs=data.runs, seed=sim_seed, **options)
    recipe = data.features
    variance_signals = []
    names = {}
    for feat in recipe.features:
        if feat == "torque_abs":
            continue
        if not feat.startswith("var_"):
            raise DataError(
                f"data.features.features: unknown feature {feat!r}; expected 'torque_abs' or 'var_<raw column>' "
                "(e.g. var_accel_x, var_gyro_y, var_accel_z)"
            )
        variance_signals.append(feat.removeprefix("var_"))
        names[f"{feat.removeprefix('var_')}_var"] = feat
    labels = LabelConfig(edges=tuple(data.labels.edges), names=tuple(data.labels.names), embedded=True)
    fcfg = FeatureConfig(
        n_window=recipe.variance_window,
        abs_torque="torque_abs" in recipe.features,
        variance_signals=tuple(variance_signals),
        labels=labels,
    )
    table = build_feature_table(runs, fcfg).rename(columns=names)
    n_raw = len(table)
    table, n_dropped = drop_out_of_range_slip(table)
    embedded = (table["label"].astype(str) == "embedded").to_numpy()
    three = slip_classes(table["slip"].to_numpy(), tuple(data.labels.edges), tuple(data.labels.names))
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
    )


def table_dataset(data, *, study_file: str | None, n_folds: int | None = None) -> Dataset:
    """A user's feature table (CSV/Parquet/ARFF), validated at entry by :func:`workbench.data.io.load_table`."""
    from workbench.data.io import load_table
    from workbench.data.labels import slip_classes

    path = resolve_path(data.path, study_file)
    keep = tuple(c for c in ("run", "t", data.continuous_target) if c)
    discretise = data.labels is not None and data.task == "classification"
    loaded = load_table(
        path,
        target=data.target,
        features=list(data.features) if data.features else None,
        task="regression" if discretise else data.task,
        keep=keep,
        n_folds=None if discretise else n_folds,
    )
    frame = loaded.frame.copy()
    features = tuple(loaded.features)
    classes = loaded.classes
    continuous = data.continuous_target if data.continuous_target in frame else None
    edges = None
    target = data.target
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
        fingerprint=loaded.fingerprint if not discretise else hash_frame(frame),
        source=str(path),
        classes=tuple(classes) if classes else None,
        continuous=continuous,
        group="run" if "run" in frame else None,
        time="t" if "t" in frame else None,
        simulated=False,
        class_edges=edges,
        notes=tuple(loaded.warnings),
    )
