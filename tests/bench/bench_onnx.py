"""Benchmark: ONNX Runtime latency per row of every convertible zoo model, with its parity.

Run: ``python tests/bench/bench_onnx.py``; writes ``reports/bench/onnx.json`` and prints a table
(``tests/bench/run_all.py`` runs it with the others: ``make bench``).

Data: the default single-wheel study's table (``pipelines/single_wheel_slip.yaml``: 10 simulated
runs, 4 features; ``regression_vs_classification.yaml`` reads the same table with the continuous
slip as the regressors' target). Each model is fitted on a seeded 70 % of the rows (GPR on 2,000
of them), converted with :func:`workbench.deploy.onnx_export.to_onnx`, and on the other 30 %:

- parity: class labels equal on every row, max |p_onnx - p_sklearn| (classifiers), max relative
  value difference (regressors);
- latency per row: one ``session.run`` per row (batch of 1, as a robot node calls it), median and
  p99 over up to 2,000 rows (at most 5 s of them per model), on one intra-op thread; and the per-row cost of one batched call over all
  test rows; scikit-learn's own ``predict`` per row beside it for scale.

The machine's load average is recorded: on a shared machine the tail reflects other processes.
"""

from __future__ import annotations

import json
import os
import sys
import time
import warnings
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))

import onnxruntime as ort  # noqa: E402
from threadpoolctl import threadpool_limits  # noqa: E402

from workbench.data.sources import load_dataset  # noqa: E402
from workbench.deploy.onnx_export import INPUT, PROBA_TOLERANCE, VALUE_TOLERANCE, check_parity, to_onnx  # noqa: E402
from workbench.errors import UserError  # noqa: E402
from workbench.evaluation.models import ZOO, build_model  # noqa: E402
from workbench.study import load_study  # noqa: E402

LATENCY_ROWS = 2000
BUDGET_S = 5.0  # per model and side: k-NN graphs take ~0.1 s a row against 9,000 training rows


def _session(model) -> ort.InferenceSession:
    opts = ort.SessionOptions()
    opts.intra_op_num_threads = 1
    opts.inter_op_num_threads = 1
    return ort.InferenceSession(model.SerializeToString(), opts, providers=["CPUExecutionProvider"])


def _per_row_ms(fn, X: np.ndarray, budget_s: float = BUDGET_S) -> np.ndarray:
    """Milliseconds of ``fn`` on each row (batch of 1), stopping after ``budget_s`` (at least 50 rows)."""
    clock = time.perf_counter
    out = []
    start = clock()
    for i in range(len(X)):
        row = X[i:i + 1]
        t0 = clock()
        fn(row)
        out.append(clock() - t0)
        if i >= 49 and clock() - start > budget_s:
            break
    return np.asarray(out) * 1e3


def main() -> dict:
    warnings.filterwarnings("ignore")
    ds = load_dataset(load_study(ROOT / "pipelines" / "single_wheel_slip.yaml"))
    X = ds.frame[list(ds.features)].to_numpy(dtype=np.float64)
    targets = {"classification": ds.frame["slip_class"].astype(str).to_numpy(), "regression": ds.frame["slip"].to_numpy()}
    order = np.random.default_rng(0).permutation(len(X))
    cut = int(0.7 * len(X))
    train, test = order[:cut], order[cut:]
    rows, refused = [], []
    for name, (_, task) in ZOO.items():
        y = targets[task]
        fit_rows = train[:2000] if name == "gpr" else train
        est = build_model(name, n_features=X.shape[1], n_classes=len(ds.classes), seed=0)
        with threadpool_limits(1):
            est.fit(X[fit_rows], y[fit_rows])
        try:
            model = to_onnx(est, tuple(ds.features), label=name)
        except UserError as exc:
            refused.append({"model": name, "reason": str(exc).split(": ", 1)[1].split(". ")[0]})
            continue
        session = _session(model)
        parity = check_parity(session, est, X[test])
        run = lambda row, s=session: s.run(None, {INPUT: row})  # noqa: E731
        rows_x = np.ascontiguousarray(X[test[:LATENCY_ROWS]])
        _per_row_ms(run, rows_x[:50], budget_s=1.0)  # warm-up
        onnx_ms = _per_row_ms(run, rows_x)
        with threadpool_limits(1):
            sk_ms = _per_row_ms(est.predict, rows_x[:500])
        t0 = time.perf_counter()
        run(np.ascontiguousarray(X[test]))
        batch_us = (time.perf_counter() - t0) / len(test) * 1e6
        ok = (parity["label_mismatches"] in (None, 0)
              and (parity["max_proba_diff"] is None or parity["max_proba_diff"] <= PROBA_TOLERANCE)
              and (parity["max_value_rel_diff"] is None or parity["max_value_rel_diff"] <= VALUE_TOLERANCE))
        rows.append({"model": name, "task": task, "test_rows": int(len(test)), **parity, "parity_ok": bool(ok),
                     "latency_rows": int(len(onnx_ms)),
                     "onnx_median_us": float(np.median(onnx_ms) * 1e3), "onnx_p99_us": float(np.percentile(onnx_ms, 99) * 1e3),
                     "onnx_batched_us_per_row": float(batch_us), "sklearn_median_us": float(np.median(sk_ms) * 1e3),
                     "model_bytes": len(model.SerializeToString())})
    print(f"{'model':<24}{'test':>6}{'label !=':>9}{'max |dp|':>11}{'max rel dv':>12}"
          f"{'ort med us':>11}{'ort p99 us':>11}{'batched us':>11}{'sklearn us':>11}")
    for r in rows:
        dp = "-" if r["max_proba_diff"] is None else f"{r['max_proba_diff']:.1e}"
        dv = "-" if r["max_value_rel_diff"] is None else f"{r['max_value_rel_diff']:.1e}"
        mism = "-" if r["label_mismatches"] is None else str(r["label_mismatches"])
        print(f"{r['model']:<24}{r['test_rows']:>6}{mism:>9}{dp:>11}{dv:>12}{r['onnx_median_us']:>11.1f}"
              f"{r['onnx_p99_us']:>11.1f}{r['onnx_batched_us_per_row']:>11.2f}{r['sklearn_median_us']:>11.1f}"
              + ("" if r["parity_ok"] else "  PARITY FAILED"))
    for r in refused:
        print(f"{r['model']:<24}not convertible: {r['reason']}")
    load = os.getloadavg()
    print(f"load average {load[0]:.2f} on {os.cpu_count()} cpus; onnxruntime {ort.__version__}; simulated data")
    res = {"rows": rows, "refused": refused, "load_average": load, "cpus": os.cpu_count(),
           "onnxruntime": ort.__version__, "data": "simulated (single_wheel_slip.yaml)", "train_rows": int(cut)}
    out = ROOT / "reports" / "bench" / "onnx.json"
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(res, indent=2))
    if not all(r["parity_ok"] for r in rows):
        raise SystemExit(1)
    return res


if __name__ == "__main__":
    main()
