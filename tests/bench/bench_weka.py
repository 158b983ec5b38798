"""Benchmark: the workbench against Weka 3.6.14's Experimenter on the same rows and folds (issue #22).

Run: ``.venv/bin/python tests/bench/bench_weka.py [--out reports/bench/weka.json] [--skip-weka]``
(also run by ``make bench`` through ``tests/bench/run_all.py``). Needs ``java`` and
``/usr/share/java/weka.jar`` (``make weka``); without them it writes ``{"skipped": reason}`` and
exits 0.

1. The default single-wheel study's modelling table (``pipelines/single_wheel_slip.yaml``: every
   row after the data source's filters, its four features and the slip class) is exported as ARFF
   by :func:`workbench.data.export.export_dataset` -- without the run column, which Weka's
   Experimenter would otherwise take as an input.
2. Weka: one ``weka.experiment.Experiment`` process per scheme (single-threaded), 3 runs x
   10-fold stratified cross-validation (``CrossValidationResultProducer -X 10``, runs 1-3) of
   ZeroR, OneR -B 6, J48, SMO, RandomForest -I 100 and MultilayerPerceptron, all at their
   defaults otherwise. Seconds = wall time of the process (JVM start and data loading
   included, as a user running it sees); accuracy = mean ``Percent_correct`` of the 30 folds.
3. Workbench, end to end: ``workbench -q run`` of a generated study (a temp dir) that reads the
   exported ARFF (``source: table``), 3 x 10 stratified CV (``repeated_kfold``), stages
   ``baselines`` (the six corresponding zoo models; Weka's J48 is matched by ``c45``, the C4.5
   re-implementation, :mod:`workbench.estimators.c45`, and its MultilayerPerceptron by ``weka_mlp``,
   :mod:`workbench.estimators.weka_mlp`, with Weka's seed 0 on every fold as the Experimenter: see
   :data:`SPECS`) and ``significance`` -- cold cache, first
   ``n_jobs: 1`` then ``n_jobs: 2``. Accuracy = mean fold accuracy of the significance stage's
   scores (all 30 folds).
4. Workbench, per model: :func:`workbench.evaluation.cross_validate` of each model alone on the
   same dataset and folds, wall seconds with the serial executor and with 2 joblib workers.
   The entropy tree the default studies use as ``j48`` (a CART stand-in) and their ``mlp`` (Adam,
   early stopping, mini-batches) are measured here too and shown beside Weka's J48 and
   MultilayerPerceptron as extra rows, outside the six-model totals and the targets.

5. Weka on the workbench's own folds (``--same-folds``; default every scheme but RandomForest,
   ~4 min more): ``tests/bench/weka/SameFolds.java``, compiled here with ``javac``, trains and
   tests each scheme on the 30 folds of step 4 in one JVM. The paired difference (workbench minus
   Weka, fold by fold) is the implementations' alone; Weka on these folds minus the Experimenter
   on its own is the part of the step-2 difference that is only the folds. OneR, an exact
   re-implementation, shows 0.00 on every fold: the harness's own check.

Targets (issue #22): end-to-end total >= 5x faster than Weka's total with 1 core and >= 10x with
2 workers; each model's accuracy within 0.5 points of Weka's (``pass``: against the Experimenter
on its folds; ``pass_same_folds``: on identical folds).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
WEKA_JAR = Path("/usr/share/java/weka.jar")
STUDY = ROOT / "pipelines" / "single_wheel_slip.yaml"
SAME_FOLDS_JAVA = Path(__file__).resolve().parent / "weka" / "SameFolds.java"
#: Weka schemes also run on the workbench's own folds by default (RandomForest, ~4 min, on request).
SAME_FOLDS_DEFAULT = ("ZeroR", "OneR", "J48", "SMO", "MultilayerPerceptron")

#: (name, Weka scheme and options, workbench zoo model)
SCHEMES: tuple[tuple[str, tuple[str, ...], str], ...] = (
    ("ZeroR", ("weka.classifiers.rules.ZeroR",), "zero_r"),
    ("OneR", ("weka.classifiers.rules.OneR", "-B", "6"), "one_r"),
    ("J48", ("weka.classifiers.trees.J48",), "c45"),
    ("SMO", ("weka.classifiers.functions.SMO",), "svm"),
    ("RandomForest", ("weka.classifiers.trees.RandomForest", "-I", "100"), "random_forest"),
    ("MultilayerPerceptron", ("weka.classifiers.functions.MultilayerPerceptron",), "weka_mlp"),
)
N_FOLDS, N_REPEATS = 10, 3
#: Models that are not a bare zoo name: the key used above -> the model spec the workbench runs.
#: Weka's Experimenter trains MultilayerPerceptron with its default seed ``-S 0`` on every fold, so
#: the parity row does the same (``weka_mlp`` then builds Weka's network on identical folds: 0.00 pt
#: on every fold); the zoo's default seeds each fold by the fold seed, shown as an extra row (one
#: network per seed: single folds moved by -1.7 to +3.7 pt against seed 0, the 30-fold mean by +0.09).
SPECS: dict[str, dict] = {
    "weka_mlp": {"name": "weka_mlp", "label": "weka_mlp", "params": {"random_state": 0}},
    "weka_mlp_fold_seeds": {"name": "weka_mlp", "label": "weka_mlp_fold_seeds"},
}
#: (Weka scheme, model key, row label) measured beside a Weka scheme but outside the six-model
#: totals: the entropy tree the default studies use as ``j48`` (a stand-in, not C4.5) against Weka's
#: J48, their ``mlp`` (Adam with early stopping, not Weka's 500 epochs of back-propagation) and the
#: fold-seeded ``weka_mlp`` against its MultilayerPerceptron.
EXTRA: tuple[tuple[str, str, str], ...] = (
    ("J48", "j48", "J48 (stand-in j48)"),
    ("MultilayerPerceptron", "mlp", "MultilayerPerceptron (stand-in mlp)"),
    ("MultilayerPerceptron", "weka_mlp_fold_seeds", "MultilayerPerceptron (weka_mlp, fold seeds)"),
)


def weka_missing() -> str | None:
    """Why the Weka side cannot run here, or None."""
    if shutil.which("java") is None:
        return "java is not installed (make weka)"
    if not WEKA_JAR.exists():
        return f"{WEKA_JAR} is not installed (make weka)"
    return None


def run_weka(table: Path, scheme: tuple[str, ...], work: Path) -> dict:
    """One Experimenter run of ``scheme``: wall seconds and the per-fold percent correct."""
    from workbench.data.arff import read_arff_text

    out = work / f"weka_{scheme[0].rsplit('.', 1)[-1]}.arff"
    cmd = ["java", "-XX:ActiveProcessorCount=1", "-cp", str(WEKA_JAR), "weka.experiment.Experiment", "-r",
           "-L", "1", "-U", str(N_REPEATS), "-T", str(table),
           "-D", f"weka.experiment.InstancesResultListener -O {out}",
           "-P", "weka.experiment.CrossValidationResultProducer", "--", "-X", str(N_FOLDS),
           "-W", "weka.experiment.ClassifierSplitEvaluator", "--", "-W", scheme[0]]
    if len(scheme) > 1:
        cmd += ["--", *scheme[1:]]
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, capture_output=True, text=True, cwd=work)
    wall = time.perf_counter() - t0
    if proc.returncode != 0 or not out.exists():
        raise RuntimeError(f"Weka failed on {' '.join(scheme)}: {proc.stderr[-2000:]}")
    results = read_arff_text(out.read_text(), source=str(out)).frame
    pct = results["Percent_correct"].astype(float).to_numpy()
    if len(pct) != N_FOLDS * N_REPEATS:
        raise RuntimeError(f"Weka wrote {len(pct)} fold results for {scheme[0]}, expected {N_FOLDS * N_REPEATS}")
    fit = results["Elapsed_Time_training"].astype(float).sum() + results["Elapsed_Time_testing"].astype(float).sum()
    return {"seconds": wall, "fit_predict_seconds": float(fit), "accuracy_pct": float(np.mean(pct)),
            "n_folds": len(pct)}


def write_folds(folds: list[tuple[np.ndarray, np.ndarray]], path: Path) -> Path:
    """The folds as SameFolds.java reads them: one line per fold, train and test positions."""
    with path.open("w") as fh:
        for train, test in folds:
            fh.write(" ".join(map(str, train)) + "\t" + " ".join(map(str, test)) + "\n")
    return path


def run_weka_same_folds(table: Path, scheme: tuple[str, ...], folds: Path, work: Path) -> dict:
    """Weka's ``scheme`` trained and tested on the workbench's own folds (SameFolds.java, one JVM)."""
    classes = work / "same_folds_classes"
    if not (classes / "SameFolds.class").exists():
        classes.mkdir(exist_ok=True)
        proc = subprocess.run(["javac", "-cp", str(WEKA_JAR), "-d", str(classes), str(SAME_FOLDS_JAVA)],
                              capture_output=True, text=True)
        if proc.returncode != 0:
            raise RuntimeError(f"javac SameFolds.java failed: {proc.stderr[-2000:]}")
    cmd = ["java", "-XX:ActiveProcessorCount=1", "-cp", f"{WEKA_JAR}{os.pathsep}{classes}", "SameFolds",
           str(table), str(folds), *scheme]
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, capture_output=True, text=True, cwd=work)
    wall = time.perf_counter() - t0
    if proc.returncode != 0:
        raise RuntimeError(f"SameFolds failed on {' '.join(scheme)}: {proc.stderr[-2000:]}")
    counts = np.array([[int(v) for v in line.split()[1:]] for line in proc.stdout.split("\n") if line.strip()])
    return {"seconds": wall, "fold_pct": 100.0 * counts[:, 0] / counts[:, 1]}


def same_folds_row(weka: dict, wb_fold_pct: np.ndarray, experimenter_pct: float | None) -> dict:
    """Weka and the workbench on identical folds: mean accuracies, the paired difference and its spread."""
    diff = np.asarray(wb_fold_pct) - weka["fold_pct"]
    return {"weka_same_folds_acc_pct": float(np.mean(weka["fold_pct"])),
            "same_folds_diff_pt": float(np.mean(diff)),
            "same_folds_diff_sd_pt": float(np.std(diff, ddof=1)),
            "weka_fold_noise_pt": None if experimenter_pct is None
            else float(np.mean(weka["fold_pct"]) - experimenter_pct),
            "weka_same_folds_s": weka["seconds"]}


def study_yaml(table: Path, n_jobs: int, target: str) -> str:
    models = ", ".join(json.dumps(SPECS[m]) if m in SPECS else m for _, _, m in SCHEMES)
    return (f"name: weka_side_by_side\nseed: 0\n"
            f"data: {{source: table, path: {json.dumps(str(table))}, target: {target}}}\n"
            f"splits: {{protocol: repeated_kfold, n_splits: {N_FOLDS}, n_repeats: {N_REPEATS}}}\n"
            f"executor: {{backend: joblib, n_jobs: {n_jobs}}}\n"
            f"stages:\n  baselines: {{models: [{models}]}}\n  significance: {{metric: accuracy}}\n")


def run_workbench(table: Path, n_jobs: int, work: Path, target: str) -> dict:
    """``workbench -q run`` of the generated study, cold cache: wall seconds, per-model accuracy and fit time."""
    from workbench.engine.runner import load_latest_manifest
    from workbench.engine.store import ResultStore
    from workbench.study import load_study

    folder = work / f"study_{n_jobs}"
    folder.mkdir()
    path = folder / "weka_side_by_side.yaml"
    path.write_text(study_yaml(table, n_jobs, target))
    home = folder / "home"
    env = {**os.environ, "WORKBENCH_HOME": str(home), "PYTHONPATH": str(ROOT)}
    if n_jobs == 1:  # one core: no BLAS/OpenMP threads either (2 workers: loky gives each worker one)
        env.update({k: "1" for k in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")})
    t0 = time.perf_counter()
    proc = subprocess.run([sys.executable, "-m", "workbench", "-q", "run", str(path)], cwd=folder, env=env,
                          capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if proc.returncode != 0:
        raise RuntimeError(f"workbench run failed: {proc.stderr[-2000:]}")
    config = load_study(path)
    manifest = load_latest_manifest(home, config.name)
    key = next(s["key"] for s in manifest["stages"] if s["name"] == "significance")
    sig = ResultStore(home / "cache").get(key)
    models = {}
    for label, scores in zip(sig.labels, (sig.scores[lab] for lab in sig.labels), strict=True):
        models[label] = {"accuracy_pct": 100.0 * scores.mean("accuracy"), "n_folds": len(scores.metrics["accuracy"]),
                         "fit_predict_seconds": float(np.sum(scores.fit_seconds) + np.sum(scores.predict_seconds))}
    return {"seconds": wall, "models": models}


def per_model_walls(table: Path, work: Path, target: str) -> dict:
    """Wall seconds of cross-validating each model alone (30 folds), serial and with 2 joblib workers."""
    from threadpoolctl import threadpool_limits

    from workbench.data.sources import load_dataset
    from workbench.data.splits import make_splits
    from workbench.engine.executor import JoblibExecutor, SerialExecutor
    from workbench.evaluation import cross_validate
    from workbench.study import load_study

    path = work / "per_model.yaml"
    path.write_text(study_yaml(table, 1, target))
    config = load_study(path)
    ds = load_dataset(config)
    splits = make_splits(config.splits, ds.y, seed=config.seed, groups=ds.groups, task=ds.task)
    out: dict[str, dict] = {"_folds": [(f.train, f.test) for f in splits.folds]}
    with JoblibExecutor(n_jobs=2) as warm:  # start the worker pool once (loky reuses it), outside the timings
        warm.map(abs, [0, 1])
    for model in [m for _, _, m in SCHEMES] + [m for _, m, _ in EXTRA]:
        out[model] = {}
        for workers, executor in (("1", SerialExecutor()), ("2", JoblibExecutor(n_jobs=2))):
            with threadpool_limits(1 if workers == "1" else None):
                t0 = time.perf_counter()
                scores = cross_validate(SPECS.get(model, model), ds, splits, executor=executor, seed=config.seed)
                out[model][workers] = time.perf_counter() - t0
            out[model]["accuracy_pct"] = 100.0 * scores.mean("accuracy")
            out[model]["fold_pct"] = 100.0 * np.asarray(scores.metrics["accuracy"], float)
            executor.close()
    return out


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(ROOT / "reports" / "bench" / "weka.json"))
    ap.add_argument("--skip-weka", action="store_true", help="workbench side only (no targets checked)")
    ap.add_argument("--weka-from", type=Path, help="reuse the Weka rows of an earlier weka.json (re-running the "
                    "workbench side only; the result says so)")
    ap.add_argument("--same-folds", default=",".join(SAME_FOLDS_DEFAULT),
                    help="Weka schemes also run on the workbench's own folds (comma-separated; 'all'; 'none')")
    args = ap.parse_args(argv)
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    reason = None if args.skip_weka or args.weka_from else weka_missing()
    if reason:
        print(f"bench_weka skipped: {reason}")
        out.write_text(json.dumps({"skipped": reason}, indent=2))
        return {"skipped": reason}

    from workbench.data.export import export_dataset
    from workbench.data.sources import load_dataset
    from workbench.study import load_study

    load = os.getloadavg()
    with tempfile.TemporaryDirectory(prefix="bench_weka_") as tmp:
        work = Path(tmp)
        ds = load_dataset(load_study(STUDY))
        table = export_dataset(ds, work / "single_wheel_slip.arff", include_group=False, relation="single_wheel_slip")
        if args.weka_from:
            earlier = json.loads(args.weka_from.read_text())
            weka = {r["model"]: {"seconds": r["weka_s"], "fit_predict_seconds": r["weka_fit_predict_s"],
                                 "accuracy_pct": r["weka_acc_pct"]} for r in earlier["rows"] if not r.get("extra")}
        elif args.skip_weka:
            weka = {}
        else:
            weka = {name: run_weka(table, scheme, work) for name, scheme, _ in SCHEMES}
        wb1 = run_workbench(table, 1, work, ds.target)
        wb2 = run_workbench(table, 2, work, ds.target)
        per_model = per_model_walls(table, work, ds.target)
        wanted = {n for n, _, _ in SCHEMES} if args.same_folds == "all" else \
            {n.strip() for n in args.same_folds.split(",") if n.strip() and n.strip() != "none"}
        same = {}
        if wanted and not args.skip_weka and weka_missing() is None:
            folds = write_folds(per_model["_folds"], work / "folds.txt")
            same = {name: run_weka_same_folds(table, scheme, folds, work) for name, scheme, _ in SCHEMES
                    if name in wanted}
    rows = []
    for name, _, model in SCHEMES:
        w = weka.get(name, {})
        acc = wb1["models"][model]["accuracy_pct"]
        rows.append({
            "model": name, "zoo": model,
            "weka_s": w.get("seconds"), "weka_fit_predict_s": w.get("fit_predict_seconds"),
            "workbench_1core_s": per_model[model]["1"], "workbench_2workers_s": per_model[model]["2"],
            "workbench_1core_fit_predict_s": wb1["models"][model]["fit_predict_seconds"],
            "weka_acc_pct": w.get("accuracy_pct"), "workbench_acc_pct": acc,
            "acc_diff_pt": None if not w else acc - w["accuracy_pct"],
            **(same_folds_row(same[name], per_model[model]["fold_pct"], w.get("accuracy_pct"))
               if name in same else {}),
        })
    for name, model, row_label in EXTRA:  # beside the six, not in the totals
        w = weka.get(name, {})
        acc = per_model[model]["accuracy_pct"]
        rows.append({
            "model": row_label, "zoo": model, "extra": True,
            "weka_s": None, "weka_fit_predict_s": None,
            "workbench_1core_s": per_model[model]["1"], "workbench_2workers_s": per_model[model]["2"],
            "workbench_1core_fit_predict_s": None,
            "weka_acc_pct": w.get("accuracy_pct"), "workbench_acc_pct": acc,
            "acc_diff_pt": None if not w else acc - w["accuracy_pct"],
            **(same_folds_row(same[name], per_model[model]["fold_pct"], w.get("accuracy_pct"))
               if name in same else {}),
        })
    weka_total = sum(w["seconds"] for w in weka.values()) if weka else None
    result = {
        "table": {"rows": ds.n_rows, "features": len(ds.features), "classes": list(ds.classes or ())},
        "protocol": f"{N_REPEATS} x {N_FOLDS}-fold stratified CV; Weka 3.6.14 Experimenter vs `workbench run` "
                    "(baselines + significance), cold cache",
        "rows": rows,
        "weka_total_s": weka_total,
        "workbench_run_1core_s": wb1["seconds"],
        "workbench_run_2workers_s": wb2["seconds"],
        "speedup_1core": None if weka_total is None else weka_total / wb1["seconds"],
        "speedup_2workers": None if weka_total is None else weka_total / wb2["seconds"],
        "max_abs_acc_diff_pt": None if not weka else max(abs(r["acc_diff_pt"]) for r in rows if not r.get("extra")),
        "targets": {"speedup_1core": 5.0, "speedup_2workers": 10.0, "max_abs_acc_diff_pt": 0.5},
        "weka_from": str(args.weka_from) if args.weka_from else None,
        "loadavg_at_start": [round(x, 2) for x in load],
        "loadavg_at_end": [round(x, 2) for x in os.getloadavg()],
        "cpus": os.cpu_count(),
        "python": platform.python_version(),
    }
    same_rows = [r for r in rows if "same_folds_diff_pt" in r and not r.get("extra")]
    result["max_abs_same_folds_diff_pt"] = max((abs(r["same_folds_diff_pt"]) for r in same_rows), default=None)
    result["same_folds_note"] = (
        "same folds: Weka's scheme trained and tested on the workbench's own 30 folds (SameFolds.java), so the "
        "difference is the implementations' alone; weka_fold_noise_pt is Weka on those folds minus Weka's "
        "Experimenter on its own folds (the part of acc_diff_pt that is only the folds)")
    if weka:
        speed = result["speedup_1core"] >= 5 and result["speedup_2workers"] >= 10
        result["pass"] = bool(speed and result["max_abs_acc_diff_pt"] <= 0.5)
        if same_rows:
            result["pass_same_folds"] = bool(speed and result["max_abs_same_folds_diff_pt"] <= 0.5)
    out.write_text(json.dumps(result, indent=2))
    _print(result)
    return result


def _print(r: dict) -> None:
    def f(x, spec=".1f"):
        return "-" if x is None else format(x, spec)

    print(f"table: {r['table']['rows']} rows x {r['table']['features']} features, {len(r['table']['classes'])} classes; "
          f"{r['protocol']}")
    print(f"{'model':<22}{'Weka s':>9}{'wb 1c s':>9}{'wb 2w s':>9}{'Weka %':>9}{'wb %':>9}{'diff':>8}")
    for row in r["rows"]:
        print(f"{row['model']:<22}{f(row['weka_s']):>9}{f(row['workbench_1core_s']):>9}"
              f"{f(row['workbench_2workers_s']):>9}{f(row['weka_acc_pct'], '.2f'):>9}"
              f"{f(row['workbench_acc_pct'], '.2f'):>9}{f(row['acc_diff_pt'], '+.2f'):>8}")
    for row in r["rows"]:
        if "same_folds_diff_pt" in row:
            print(f"  same folds {row['model']:<20} Weka {row['weka_same_folds_acc_pct']:.2f} %, workbench - Weka "
                  f"{row['same_folds_diff_pt']:+.2f} pt (sd over folds {row['same_folds_diff_sd_pt']:.2f}); "
                  f"Weka's own fold noise {f(row['weka_fold_noise_pt'], '+.2f')} pt")
    print(f"total: Weka {f(r['weka_total_s'])} s; `workbench run` {f(r['workbench_run_1core_s'])} s on 1 core "
          f"({f(r['speedup_1core'])}x), {f(r['workbench_run_2workers_s'])} s with 2 workers ({f(r['speedup_2workers'])}x); "
          f"load {r['loadavg_at_start']} -> {r['loadavg_at_end']}" + (f"; pass: {r['pass']}" if "pass" in r else ""))


if __name__ == "__main__":
    main()
