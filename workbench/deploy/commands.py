"""CLI commands ``workbench predict`` and ``workbench stream`` (their arguments: :mod:`workbench.commands.predicting`).

``predict MODEL --input FILE [--output FILE] [--raw | --table] [--strict-columns]``
    A feature table (CSV / Parquet / ARFF; the model's feature columns, validated against its
    schema) or a raw run log (CSV / Parquet with the recipe's raw columns: torque, accel_x, ...).
    The kind is detected from the columns unless ``--raw`` / ``--table`` says it.
``stream MODEL --input FILE [--output FILE]``
    Replays a raw run log sample by sample through :class:`workbench.deploy.online.OnlineSlipEstimator`
    and writes the estimates with the per-sample latency.

Output: CSV (or Parquet for a ``.parquet`` / ``.pq`` name); without ``--output``, CSV on stdout.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd

from workbench.data.validation import check_finite, to_float_column
from workbench.deploy.artefact import load_model
from workbench.deploy.online import OnlineSlipEstimator
from workbench.deploy.seal import authenticity_note, resolve_key
from workbench.deploy.window_stream import OnlineWindowEstimator, window_feature_frame, window_layout
from workbench.errors import DataError


def _write(frame: pd.DataFrame, output: str | None) -> None:
    if output is None:
        frame.to_csv(sys.stdout, index=False)
        return
    out = Path(output)
    out.parent.mkdir(parents=True, exist_ok=True)
    if out.suffix.lower() in (".parquet", ".pq"):
        frame.to_parquet(out, index=False)
    elif out.suffix.lower() == ".csv":
        frame.to_csv(out, index=False)
    else:
        raise DataError(f"output must end in .csv, .parquet or .pq, got {out.suffix or 'no suffix'!r}",
                        source=str(out))


def _note(args, text: str) -> None:
    # Notes go to stderr so that stdout stays a clean CSV when no --output is given.
    if not getattr(args, "quiet", False):
        print(text, file=sys.stderr)


def _note_seal(args) -> None:
    """Say what the seal proved: a signature under the model key, or integrity only."""
    _note(args, f"{args.model}: {authenticity_note(resolve_key(getattr(args, 'key_file', None)))}")


def _read_feature_table(model, path: str, *, strict: bool) -> pd.DataFrame:
    """The input table, validated against the model's schema (errors name file, column, row and line)."""
    # lazy, here and below: data.io loads pyarrow.parquet (~30 ms), which `workbench --help` need not pay
    from workbench.data.io import SUPPORTED_SUFFIXES, _read_any

    source, raw = _read_any(path, SUPPORTED_SUFFIXES)
    model.check_table(raw.frame.iloc[:0], source=source, strict=strict)  # column-level checks first
    frame = raw.frame.copy()
    for f in model.features:
        frame[f] = to_float_column(raw.frame[f], column=f, source=source, locate=raw.locate)
    check_finite(frame, list(model.features), source=source, locate=raw.locate, missing_hint=raw.missing_hint)
    return frame


def _raw_columns(model) -> tuple[str, ...] | None:
    """Raw columns a model reads: its recipe's, or a raw-window model's channels (None: neither)."""
    layout = window_layout(model.features)
    if layout is not None and not layout[2]:
        return layout[0]
    return model.recipe.raw_columns() if model.recipe is not None else None


def _read_raw_run(model, path: str) -> pd.DataFrame:
    from workbench.data.io import SUPPORTED_SUFFIXES, _read_any, read_raw_table

    raw_cols = _raw_columns(model)
    if raw_cols is None:
        raise DataError("the model has no feature recipe and does not read raw windows; it predicts feature tables "
                        "only", source=path)
    _, raw = _read_any(path, {k: v for k, v in SUPPORTED_SUFFIXES.items() if v != "arff"})
    columns = [str(c) for c in raw.frame.columns]
    missing = [c for c in raw_cols if c not in columns]
    if missing:
        raise DataError(f"raw run is missing column(s) {', '.join(map(repr, missing))}; the model reads "
                        f"{list(raw_cols)}", source=path)
    wanted = list(raw_cols) + [c for c in ("run", "t", "slip") if c in columns]
    # The same timestamp rule as training: strictly increasing within each run.
    return read_raw_table(path, columns=wanted, time="t" if "t" in columns else None, by="run")


def _input_kind(model, path: str, args) -> str:
    if getattr(args, "raw", False):
        return "raw"
    raw_cols = _raw_columns(model)
    if getattr(args, "table", False) or raw_cols is None:
        return "table"
    from workbench.data.io import SUPPORTED_SUFFIXES, _read_any

    _, raw = _read_any(path, SUPPORTED_SUFFIXES)
    columns = set(map(str, raw.frame.columns))
    if set(model.features) <= columns:
        return "table"
    if set(raw_cols) <= columns:
        return "raw"
    missing_f = sorted(set(model.features) - columns)
    missing_r = sorted(set(raw_cols) - columns)
    raise DataError(f"is neither a feature table (missing feature column(s) {missing_f}) nor a raw run (missing raw "
                    f"column(s) {missing_r}); columns are {sorted(columns)}", source=path)


def cmd_predict(args) -> int:
    """``workbench predict``: predict a feature table or a raw run with an exported model."""
    model = load_model(args.model, key_file=getattr(args, "key_file", None))
    _note_seal(args)
    kind = _input_kind(model, str(args.input), args)
    t0 = time.perf_counter()
    if kind == "raw" and model.recipe is None:  # a raw-window model: one row per full trailing window
        runs = _read_raw_run(model, str(args.input))
        table, last = window_feature_frame(model, runs)
        out = model.predict_table(table, source=str(args.input))
        for c in ("t", "run"):
            if c in runs:
                out.insert(0, c, runs[c].to_numpy()[last])
    elif kind == "raw":
        out = model.predict_raw(_read_raw_run(model, str(args.input)), source=str(args.input))
    else:
        frame = _read_feature_table(model, str(args.input), strict=getattr(args, "strict_columns", False))
        out = model.predict_table(frame, source=str(args.input))
    seconds = time.perf_counter() - t0
    _write(out, args.output)
    sim = " (trained on simulated data)" if model.manifest.get("simulated") else ""
    _note(args, f"{args.model}{sim}: predicted {len(out)} rows from the {kind} input {args.input} in {seconds:.3f} s"
          + (f"; wrote {args.output}" if args.output else ""))
    return 0


def replay(model, runs: pd.DataFrame) -> pd.DataFrame:
    """Feed a raw log sample by sample through the online estimator; one row per estimate.

    Columns: ``run``/``t`` when logged, ``index`` (sample within its run), the outputs of the
    model's schema, and ``latency_us`` (update + prediction of that sample).
    """
    est = OnlineSlipEstimator(model) if model.recipe is not None else OnlineWindowEstimator(model)
    cols = list(est.columns)
    values = runs[cols].to_numpy(dtype=float)
    run_ids = runs["run"].to_numpy() if "run" in runs else np.zeros(len(runs), dtype=int)
    times = runs["t"].to_numpy(dtype=float) if "t" in runs else None
    rows = []
    clock = time.perf_counter
    previous = None
    for i in range(len(values)):
        if run_ids[i] != previous:  # windows never cross runs (as in the batch features)
            est.reset()
            previous = run_ids[i]
        t0 = clock()
        e = est.update(values[i])
        dt = clock() - t0
        if e is None:
            continue
        row = {"run": run_ids[i]}
        if times is not None:
            row["t"] = times[i]
        row["index"] = e.index
        if e.slip_class is not None:
            row["class"] = e.slip_class
        if e.slip is not None:
            row["slip_estimate"] = e.slip
        if e.slip_std is not None:
            row["slip_std"] = e.slip_std
        if e.proba is not None:
            row.update({f"p_{k}": v for k, v in e.proba.items()})
        row["latency_us"] = dt * 1e6
        rows.append(row)
    return pd.DataFrame(rows)


def cmd_stream(args) -> int:
    """``workbench stream``: replay a raw run through the online estimator."""
    model = load_model(args.model, key_file=getattr(args, "key_file", None))
    _note_seal(args)
    runs = _read_raw_run(model, str(args.input))
    out = replay(model, runs)
    _write(out, args.output)
    if len(out):
        lat = out["latency_us"].to_numpy()
        _note(args, f"{args.model}: {len(out)} estimates from {len(runs)} samples; per-sample latency median "
              f"{np.median(lat):.1f} us, p99 {np.percentile(lat, 99):.1f} us"
              + (f"; wrote {args.output}" if args.output else ""))
    else:
        n_window = model.recipe.n_window if model.recipe is not None else len(model.features) // len(_raw_columns(model))
        _note(args, f"{args.model}: no estimates: no run has the {n_window} samples of one window")
    return 0
