"""Report wording follows the study: paper citations only in paper studies, ordinal metrics only for ordered classes."""

from __future__ import annotations

from types import SimpleNamespace

import pandas as pd

from workbench.report.adapt import adapt_sections, generic_text, is_paper_study
from workbench.report.model import ReportContext, Section, Table, Text


def test_generic_text_drops_paper_citations():
    assert generic_text("Learning model selection (paper 001 Table I layout)") == "Learning model selection"
    assert generic_text("kept (as paper 001 kept default J48 over its tuned variant).") == "kept."
    assert generic_text("Torque only (a) vs all (b), paper 000 Fig. 6: MAE 1 vs 2") == "Torque only (a) vs all (b): MAE 1 vs 2"
    assert generic_text("Regression vs classification (paper 000)") == "Regression vs classification"
    assert generic_text("no citation (here)") == "no citation (here)"


def _rc(source: str, published=None, edges=None, simulated=False):
    config = SimpleNamespace(data=SimpleNamespace(source=source, published=published))
    ds = SimpleNamespace(classes=("a", "b"), class_edges=edges, simulated=simulated)
    return ReportContext(config=config, dataset=ds, splits=None, manifest={})


def test_paper_studies_keep_their_wording_others_do_not():
    assert is_paper_study(_rc("simulated_single_wheel").config) and is_paper_study(_rc("simulated_rover").config)
    assert not is_paper_study(_rc("raw_runs", "published.csv").config)  # BorealTC has its own publication
    assert not is_paper_study(_rc("table").config) and not is_paper_study(_rc("raw_runs").config)
    sec = Section("s", "S (paper 001)", (Text("x (paper 001, IV.D)."),))
    assert adapt_sections([sec], _rc("table"))[0].title == "S"
    assert adapt_sections([sec], _rc("simulated_single_wheel", edges=(30.0,), simulated=True))[0] is sec


def test_ordinal_metrics_only_for_ordered_classes():
    frame = pd.DataFrame({"model": ["m"], "kappa_mean": [0.5], "weighted_kappa_mean": [0.6],
                          "quadratic_weighted_kappa_std": [0.1]})
    sec = Section("s", "S", (Table("t", frame, highlight_max=("weighted_kappa_mean",)),))
    (out,) = adapt_sections([sec], _rc("raw_runs"))
    assert list(out.blocks[0].frame.columns) == ["model", "kappa_mean"] and out.blocks[0].highlight_max == ()
    assert "no order" in out.blocks[0].caption
    (kept,) = adapt_sections([sec], _rc("table", edges=(30.0, 60.0)))
    assert "weighted_kappa_mean" in kept.blocks[0].frame.columns


def test_ordinal_metric_rows_go_too():
    frame = pd.DataFrame({"metric": ["accuracy", "weighted_kappa", "quadratic_weighted_kappa"], "cv_mean": [1, 2, 3]})
    (out,) = adapt_sections([Section("s", "S", (Table("t", frame),))], _rc("raw_runs"))
    assert out.blocks[0].frame["metric"].tolist() == ["accuracy"]
