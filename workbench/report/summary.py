"""The answer on the first screen: one summary per study, from its cached stage results (pure).

:func:`build_summary` turns a study's results into the dictionary written as
``reports/<study>/summary.json`` (schema in the README), :func:`summary_section` into the report's
first section and :func:`summary_text` into what ``workbench run`` prints. Nothing here fits a
model or reads a file: every figure was computed by the run.

The *headline* is the honest figure -- where it exists, in this order:

1. the ``nested_estimate`` stage: the whole selection procedure estimated on outer folds it never
   chose on (whole runs out where runs exist), mean with its t interval;
2. ``regression_vs_classification``: the leave-runs-out figure of the model best under it (a
   best-of-k pick on the same folds: flagged as mildly optimistic);
3. ``multi_output_regression``: the best model's mean MAE over the study's folds with the
   corrected repeated-CV interval (grouped when the study's folds are);
4. ``decision`` alone: its test figure (Wilson interval) or its CV mean (corrected interval).

*optimistic* is the paper-style figure beside it (the chosen model's mean on the shared folds
that also chose it, or the random-split figure), and *gap* = optimistic - headline (for errors,
headline - optimistic): how much the paper-style figure flatters.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from workbench.report import misleading
from workbench.report.model import ReportContext, Section, Table, Text
from workbench.stats import HIGHER_IS_BETTER
from workbench.stats.intervals import corrected_cv_interval, range_cut, t_interval, wilson_interval
from workbench.stats.metrics import METRIC_RANGE

_PAPER_ROWS = {"j48": "tree_accuracy_pct", "mlp": "mlp_accuracy_pct", "one_r": "oner_accuracy_pct"}


def _num(v: Any) -> float | None:
    try:
        f = float(v)
    except (TypeError, ValueError):
        return None
    return f if math.isfinite(f) else None


def _figure(metric: str, value: Any, protocol: str, ci: Any = None) -> dict[str, Any]:
    """One figure of the answer; an interval past the metric's range is cut at the bound (an MAE above 0)."""
    out = {"metric": metric, "value": _num(value), "protocol": protocol}
    if ci is not None:
        lo, hi = _num(ci[0]), _num(ci[1])
        if lo is not None and hi is not None:
            lo, hi, cut = range_cut(lo, hi, metric)
            if cut:
                low, high = METRIC_RANGE[metric]
                out["protocol"] = (f"{protocol}; the interval's {' and '.join(cut)} end is cut at the range of "
                                   f"{metric} ({low:g} to {high:g}): the t interval is wide (few repetitions)")
        out["ci"] = [lo, hi]
    return out


def _jsonable(v: Any) -> Any:
    if isinstance(v, bool | int | str) or v is None:
        return v
    if isinstance(v, float | np.floating):
        return _num(v)
    if isinstance(v, np.integer):
        return int(v)
    if isinstance(v, list | tuple) and all(isinstance(x, bool | int | float | str) for x in v):
        return list(v)
    return repr(v)


def model_params(decision: Any) -> dict[str, Any]:
    """Full parameters of the chosen, fitted estimator (``get_params()``), JSON-able; else the spec's overrides."""
    est = getattr(decision, "estimator", None)
    if est is not None and hasattr(est, "get_params"):
        params = est.get_params(deep=True)
        return {k: _jsonable(v) for k, v in sorted(params.items()) if not hasattr(v, "get_params")
                and k != "steps"}
    return {k: _jsonable(v) for k, v in dict(getattr(decision.spec, "params", {}) or {}).items()}


def _zero_r(results: Mapping[str, Any], dataset: Any) -> dict[str, Any] | None:
    base = results.get("baselines")
    if base is not None and base.baseline in base.scores:
        fs = base.scores[base.baseline]
        metric = "accuracy" if "accuracy" in fs.metrics else "mae"
        return _figure(metric, fs.mean(metric), f"ZeroR on the study's shared folds ({len(fs.metrics[metric])} folds)")
    if dataset is None or dataset.target not in dataset.frame:
        return None
    y = dataset.frame[dataset.target]
    if dataset.task == "classification":
        return _figure("accuracy", y.value_counts(normalize=True).max(), "majority-class share of all rows (ZeroR)")
    yv = pd.to_numeric(y, errors="coerce").dropna().to_numpy(float)
    return _figure("mae", np.mean(np.abs(yv - np.median(yv))) if len(yv) else None,
                   "MAE of predicting the median of all rows (ZeroR)")


def _published(results: Mapping[str, Any], model_name: str | None) -> dict[str, Any] | None:
    cal = results.get("calibration")
    if cal is not None:
        t = cal.table.set_index("quantity")
        row = _PAPER_ROWS.get(model_name or "", "tree_accuracy_pct")
        if row in t.index and _num(t.loc[row, "paper"]) is not None:
            return {"metric": "accuracy", "value": _num(t.loc[row, "paper"]) / 100.0,
                    "source": str(t.loc[row, "source"]), "protocol": "paper 001 (Weka, row-level 10-fold CV)"}
    pc = results.get("protocol_comparison")
    if pc is not None and "published_pct" in pc.table:
        rows = pc.table[pc.table["published_pct"].notna()]
        if len(rows):
            r = rows.iloc[0]
            src = ""
            if pc.published is not None and "source" in pc.published:
                src = str(pc.published["source"].iloc[0])
            return {"metric": "accuracy", "value": float(r["published_pct"]) / 100.0, "model": str(r["model"]),
                    "source": src, "protocol": "published protocol (5 s blocks, stratified 5-fold)"}
    return None


def _worst_cell(confusion: np.ndarray | None, classes: Any) -> dict[str, Any] | None:
    if confusion is None or classes is None:
        return None
    cm = np.asarray(confusion, float)
    off = cm.copy()
    np.fill_diagonal(off, 0)
    if off.sum() <= 0:
        return None
    i, j = np.unravel_index(int(np.argmax(off)), off.shape)
    return {"kind": "confusion", "true": str(classes[i]), "predicted": str(classes[j]), "count": int(cm[i, j]),
            "share_of_true": _num(cm[i, j] / cm[i].sum()) if cm[i].sum() else None}


def _from_nested(ne: Any, dec: Any, rc: ReportContext) -> dict[str, Any]:
    m = ne.metric
    est = ne.estimates[m]
    sp = rc.splits
    pooled = None
    if ne.folds and ne.folds[0].confusion is not None:
        pooled = np.sum([f.confusion for f in ne.folds], axis=0)
    return {
        "headline": _figure(m, est.estimate, ne.protocol, (est.low, est.high)),
        "optimistic": _figure(m, ne.optimistic.get(m), f"paper-style: the chosen model's mean over the study's own "
                              f"shared folds ({sp.protocol}, {len(sp.folds)} folds), which also chose it"),
        "confusion": pooled, "choices": list(ne.choices),
    }


def _from_decision(dec: Any, rc: ReportContext) -> dict[str, Any]:
    fs, sp = dec.fold_scores, rc.splits
    m = "accuracy" if "accuracy" in fs.metrics else "mae"
    cv = corrected_cv_interval(fs.metrics[m], sp.test_train_ratio)
    out = {"optimistic": _figure(m, cv.estimate, f"mean over the study's shared folds ({sp.protocol}, "
                                 f"{len(sp.folds)} folds), which also chose the model", (cv.low, cv.high)),
           "confusion": getattr(dec, "test_confusion", None)}
    tm = getattr(dec, "test_metrics", None) or {}
    if m == "accuracy" and tm.get("accuracy") is not None and getattr(dec, "test_rows", None) is not None:
        n = len(dec.test_rows)
        w = wilson_interval(int(round(tm["accuracy"] * n)), n)
        out["headline"] = _figure(m, tm["accuracy"], f"untouched test set of {n} rows read once after the decision "
                                  f"({'grouped' if sp.grouped else 'row-level'}; Wilson interval)", (w.low, w.high))
    else:  # no estimate on data the selection never saw: no honest figure (a warning says so)
        out["headline"] = None
        out["no_honest_figure"] = True
    if out["confusion"] is not None:
        out["confusion"] = np.asarray(out["confusion"])
    return out


def _from_rvc(r: Any) -> dict[str, Any] | None:
    honest = r.protocols.get("leave_runs_out")
    flat = r.protocols.get("holdout") or r.protocols.get("repeated_cv")
    if honest is None:
        return None
    best = max(honest.models.values(), key=lambda run: run.mean("accuracy"))
    ci = t_interval(best.metrics["accuracy"])
    out = {"model": best.label, "features": list(r.features),
           "headline": _figure("accuracy", best.mean("accuracy"),
                               f"leave-runs-out ({honest.n_folds} folds of whole runs); the best of "
                               f"{len(honest.models)} models on these folds (a mildly optimistic pick)",
                               (ci.low, ci.high)),
           "confusion": best.confusion}
    if flat is not None:
        top = max(flat.models.values(), key=lambda run: run.mean("accuracy"))
        out["optimistic"] = _figure("accuracy", top.mean("accuracy"),
                                    f"{flat.title}: best model '{top.label}' (paper-style, row-level)")
    return out


def _from_multi(r: Any, rc: ReportContext) -> dict[str, Any] | None:
    per = r.per_repetition
    cols = [f"{t}_mae" for t in r.targets if f"{t}_mae" in per]
    if not cols:
        return None
    per = per.assign(_mae=per[cols].mean(axis=1))
    means = per.groupby("model", sort=False)["_mae"].mean()
    best = str(means.idxmin())
    ci = corrected_cv_interval(per.loc[per["model"] == best, "_mae"].to_numpy(), r.test_train_ratio)
    sp = rc.splits
    what = f"{sp.protocol}, {len(sp.folds)} {'grouped (whole runs out)' if sp.grouped else 'row-level'} repetitions"
    return {"model": best, "headline": _figure("mae", ci.estimate, f"mean MAE over {', '.join(r.targets)}; {what}; "
                                               "corrected repeated-CV interval", (ci.low, ci.high)),
            "optimistic": _figure("mae", float(means.min()), f"best of {len(means)} models by its own mean ({what})")}


def build_summary(rc: ReportContext, *, links: Mapping[str, str] | None = None,
                  reproduce: str | None = None) -> dict[str, Any]:
    """The study's answer as a JSON-able dict (``summary.json``; schema in the README)."""
    results, ds, cfg = rc.results, rc.dataset, rc.config
    dec = results.get("decision")
    part: dict[str, Any] = {}
    if results.get("nested_estimate") is not None and dec is not None:
        part = _from_nested(results["nested_estimate"], dec, rc)
    elif results.get("regression_vs_classification") is not None:
        part = _from_rvc(results["regression_vs_classification"]) or {}
    elif results.get("multi_output_regression") is not None:
        part = _from_multi(results["multi_output_regression"], rc) or {}
    elif dec is not None:
        part = _from_decision(dec, rc)
    head, opt = part.get("headline"), part.get("optimistic")
    gap = None
    if head and opt and head.get("value") is not None and opt.get("value") is not None:
        sign = 1.0 if HIGHER_IS_BETTER.get(head["metric"], True) else -1.0
        gap = sign * (opt["value"] - head["value"])
    model = dec.chosen if dec is not None else part.get("model")
    spec_name = dec.spec.name if dec is not None else None
    stages = [s.get("name") for s in (rc.manifest.get("stages") or [])]
    ne = results.get("nested_estimate")
    confusion = part.get("confusion")
    warnings = misleading.study_warnings(cfg, ds, rc.splits, stages, confusion=confusion,
                                         nested_grouped=bool(ne is not None and ne.grouped)) if ds is not None else []
    if part.get("no_honest_figure"):
        warnings = [*misleading.no_honest_figure(opt), *warnings]
    test = None
    if dec is not None and getattr(dec, "test_metrics", None) and ne is not None:
        n = len(dec.test_rows)
        acc = dec.test_metrics.get("accuracy")
        if acc is not None:
            w = wilson_interval(int(round(acc * n)), n)
            test = _figure("accuracy", acc, f"test set of {n} rows, read once after the decision "
                           f"({'grouped' if rc.splits.grouped else 'row-level'})", (w.low, w.high))
    row_level = None
    if ne is not None and ne.row_level is not None:
        for _, r in ne.row_level.iterrows():
            fig = _figure("accuracy", r["accuracy"], f"{r['protocol']}, {int(r['test_rows'])} test rows, Wilson "
                          "interval", (r["ci_low"], r["ci_high"]))
            if str(r["protocol"]).startswith("row-level"):
                row_level = fig
            elif test is None:
                test = fig
    return {
        "study": cfg.name,
        "model": model,
        "params": model_params(dec) if dec is not None else {},
        "features": list(dec.features) if dec is not None else list(part.get("features") or []),
        "headline": head,
        "optimistic": opt,
        "gap": _num(gap),
        "test": test,
        "row_level_test": row_level,
        "zero_r": _zero_r(results, ds),
        "published": _published(results, spec_name),
        "failure_mode": _worst_cell(confusion, getattr(ds, "classes", None)),
        "outer_choices": part.get("choices"),
        "warnings": warnings,
        "links": dict(links or {}),
        "reproduce": reproduce or f"workbench run {cfg.source_path or f'pipelines/{cfg.name}.yaml'} --report",
    }


#: The answer's "Honest figure" when the study has no estimate on data its selection never saw.
NOT_ESTIMATED = (" (not estimated: no nested_estimate stage and no untouched test set; add "
                 "`nested_estimate: {}` to the study's stages)")


def _fmt(fig: Mapping[str, Any] | None) -> str:
    if not fig or fig.get("value") is None:
        return "-"
    text = f"{fig['metric']} {fig['value']:.3f}"
    ci = fig.get("ci")
    if ci and ci[0] is not None and ci[1] is not None:
        text += f" (95 % CI {ci[0]:.3f} to {ci[1]:.3f})"
    return text


def summary_lines(s: Mapping[str, Any]) -> list[tuple[str, str]]:
    """``(item, value)`` rows of the answer, in reading order."""
    fm = s.get("failure_mode")
    pub = s.get("published")
    rows = [
        ("Chosen model", str(s.get("model") or "-")),
        ("Features", ", ".join(s.get("features") or []) or "-"),
        ("Parameters", ", ".join(f"{k}={v}" for k, v in (s.get("params") or {}).items()) or "(defaults)"),
        ("Honest figure", _fmt(s.get("headline")) + (f" -- {s['headline']['protocol']}" if s.get("headline") else
                                                     NOT_ESTIMATED if s.get("optimistic") else "")),
        ("Optimistic figure", _fmt(s.get("optimistic"))
         + (f" -- {s['optimistic']['protocol']}" if s.get("optimistic") else "")),
        ("Gap (optimistic - honest)", "-" if s.get("gap") is None else f"{s['gap']:+.3f}"),
    ]
    if s.get("test"):
        rows.append(("Test set", _fmt(s["test"]) + f" -- {s['test']['protocol']}"))
    if s.get("row_level_test"):
        rows.append(("Row-level test (paper 001)", _fmt(s["row_level_test"])
                     + f" -- {s['row_level_test']['protocol']}"))
    rows += [
        ("ZeroR", _fmt(s.get("zero_r")) + (f" -- {s['zero_r']['protocol']}" if s.get("zero_r") else "")),
        ("Published", "none" if not pub else f"{pub['metric']} {pub['value']:.3f}"
         + (f" ({pub['model']})" if pub.get("model") else "") + f" -- {pub.get('source', '')}"),
        ("Main failure mode", "-" if not fm else f"true '{fm['true']}' predicted '{fm['predicted']}' ({fm['count']} "
         f"rows" + (f", {fm['share_of_true']:.1%} of '{fm['true']}'" if fm.get("share_of_true") is not None else "")
         + ")"),
    ]
    rows += [(k.replace("_", " ").capitalize(), v) for k, v in (s.get("links") or {}).items()]
    rows.append(("Reproduce", s.get("reproduce") or ""))
    return rows


def summary_section(s: Mapping[str, Any]) -> Section:
    """The report's first section ("summary", open by default): the answer and its warnings."""
    honest = _fmt(s.get("headline")) if s.get("headline") else "figure not estimated"
    verdict = f"{s.get('model') or 'No model chosen'}: honest {honest}"
    if s.get("optimistic") and s["optimistic"].get("value") is not None:
        verdict += f"; paper-style {_fmt(s['optimistic'])}"
    blocks: list = [Text(verdict + ".", kind="verdict")]
    blocks.append(Table("The answer", pd.DataFrame(summary_lines(s), columns=["item", "value"]), decimals=4))
    for w in s.get("warnings") or []:
        blocks.append(Text(f"Warning ({w['kind']}): {w['message']}", kind="warning"))
    return Section("summary", "Answer", tuple(blocks), summary=index_verdict(s))


def index_verdict(s: Mapping[str, Any]) -> str:
    """The one line the study index shows."""
    head = s.get("headline")
    return f"{s.get('model') or '-'}; {_fmt(head)}" + (f", gap {s['gap']:+.3f}" if s.get("gap") is not None else "")


def summary_text(s: Mapping[str, Any]) -> str:
    """Plain text printed at the end of ``workbench run``."""
    width = max(len(k) for k, _ in summary_lines(s))
    lines = [f"Answer for study '{s.get('study')}':"]
    lines += [f"  {k:<{width}}  {v}" for k, v in summary_lines(s)]
    lines += [f"  warning: {w['message']}" for w in s.get("warnings") or []]
    return "\n".join(lines)


#: Columns of the study index that compare the studies' answers.
INDEX_COLUMNS = ("Model", "Honest figure", "95 % CI", "Optimistic", "Gap", "ZeroR", "Published", "Warnings")


def index_columns(s: Mapping[str, Any]) -> tuple[str, ...]:
    """The :data:`INDEX_COLUMNS` of one study, formatted (``"-"`` where the study has no such figure)."""
    def val(fig: Any) -> str:
        if not isinstance(fig, Mapping) or fig.get("value") is None:
            return "-"
        return f"{fig.get('metric', '')} {fig['value']:.3f}"

    head = s.get("headline") if isinstance(s.get("headline"), Mapping) else None
    ci = head.get("ci") if head else None
    ci_text = f"{ci[0]:.3f} to {ci[1]:.3f}" if ci and None not in ci else "-"
    gap = s.get("gap")
    return (str(s.get("model") or "-"), val(head), ci_text, val(s.get("optimistic")),
            "-" if gap is None else f"{gap:+.3f}", val(s.get("zero_r")), val(s.get("published")),
            str(len(s.get("warnings") or [])))


def run_summary(outcome: Any, out_root: str = "reports") -> dict[str, Any]:
    """The answer of a finished :func:`~workbench.engine.runner.run_study` (what ``workbench run`` prints)."""
    ctx = outcome.context
    cfg = ctx.config
    rc = ReportContext(config=cfg, dataset=ctx.dataset, splits=ctx.splits, manifest=outcome.manifest,
                       results=outcome.results)
    links = {"study_file": cfg.source_path or f"pipelines/{cfg.name}.yaml", "manifest": str(outcome.manifest_path)}
    if "decision" in outcome.results:
        links = {"model_file": str(Path(out_root) / cfg.name / "model.wbm"), **links}
    return build_summary(rc, links=links)
