"""Report section of the nested estimate: the headline sentence, the gap table and the folds (pure)."""

from __future__ import annotations

import numpy as np
import pandas as pd

from workbench.evaluation import ModelSpec
from workbench.report.sections.nested_estimate import estimates_frame, folds_frame, headline_text, info
from workbench.stages._nested_steps import NestedEstimateResult, OuterFoldResult
from workbench.stats.intervals import Interval


def _result() -> NestedEstimateResult:
    steps = pd.DataFrame([{"step": "decision", "paper_pick": "j48", "paper_accuracy": 0.87, "inner_accuracy": 0.86,
                           "outer_accuracy": 0.80, "gap": 0.06, "added": 0.06, "picks": "j48"}])
    folds = tuple(OuterFoldResult(fold=k, train_rows=80, test_rows=np.arange(20) + 20 * k, test_groups=(str(k),),
                                  inner_rows=np.arange(80), chosen="j48", spec=ModelSpec(name="j48"),
                                  features=("f1",), metrics={"accuracy": a, "kappa": a - 0.3}, steps=steps,
                                  confusion=None, stages=("decision",), seconds=1.0)
                  for k, a in enumerate((0.78, 0.80, 0.82)))
    return NestedEstimateResult(
        metric="accuracy", metrics=("accuracy", "kappa"), higher_is_better=True,
        estimates={"accuracy": Interval(0.80, 0.75, 0.85, 0.95, "t", 3), "kappa": Interval(0.5, 0.4, 0.6, 0.95, "t", 3)},
        optimistic={"accuracy": 0.87, "kappa": 0.6}, steps=steps, folds=folds, protocol="nested: 3 outer folds",
        grouped=True, group="run", chain=("decision",), choices=("j48",) * 3, classes=("a", "b"), cached_folds=0,
        row_level=pd.DataFrame([{"protocol": "row-level", "test_rows": 10, "accuracy": 0.9, "ci_low": 0.6,
                                 "ci_high": 0.98, "kappa": 0.8}]))


def test_nested_section_says_the_estimate_the_interval_and_the_gap():
    r = _result()
    assert headline_text(r) == ("Honest estimate of the whole selection procedure: accuracy 0.800 (95 % CI 0.750 to "
                                "0.850, 3 outer folds); the study's paper-style (non-nested) CV figure of the chosen "
                                "model is 0.870, an optimism gap of +0.070.")
    est = estimates_frame(r).set_index("metric")
    assert est.loc["accuracy", "gap"] == 0.87 - 0.80 and est.loc["kappa", "ci_low"] == 0.4
    f = folds_frame(r)
    assert list(f["accuracy"]) == [0.78, 0.80, 0.82] and list(f["test_groups"]) == ["0", "1", "2"]
    section = info(r, None)
    titles = [getattr(b, "title", "") for b in section.blocks]
    assert section.id == "nested_estimate" and "Optimism gap step by step" in titles
    assert "Row-level vs grouped test accuracy (paper 001 comparison)" in titles
    assert section.summary == "nested accuracy 0.800 [0.750, 0.850]"
