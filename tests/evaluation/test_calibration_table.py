"""The calibration table is computed, not typed: paper side from the CSV, simulator side from data."""

from __future__ import annotations

import numpy as np
import pandas as pd

from workbench.data.cleaning import drop_out_of_range_slip
from workbench.data.features import build_feature_table
from workbench.evaluation.calibration import calibration_table, load_paper_figures
from workbench.sim.single_wheel import simulate_runs


def test_calibration_table_structure_and_sources():
    table, _ = drop_out_of_range_slip(build_feature_table(simulate_runs(3, seed=1)))
    cal = calibration_table(table, seed=0)
    assert list(cal.columns) == ["quantity", "paper", "simulator", "source", "note"]
    paper = load_paper_figures()
    merged = cal.merge(paper, on="quantity", suffixes=("", "_csv"))
    np.testing.assert_allclose(merged["paper"], merged["paper_csv"].astype(float))
    assert (merged["source"].str.contains("paper 00")).all()
    row = cal.set_index("quantity")
    counts = table["label"].value_counts(normalize=True)
    assert row.loc["majority_class_pct", "simulator"] == 100 * counts.max()
    assert row.loc["n_samples", "simulator"] == len(table)
    assert cal["simulator"].notna().all()
    assert isinstance(cal, pd.DataFrame)


def test_the_hold_out_fits_on_a_pool_give_the_same_figures():
    from workbench.engine.executor import JoblibExecutor

    table, _ = drop_out_of_range_slip(build_feature_table(simulate_runs(2, seed=3)))
    serial = calibration_table(table, seed=0)
    pooled = calibration_table(table, seed=0, executor=JoblibExecutor(n_jobs=2))
    assert serial["simulator"].tolist() == pooled["simulator"].tolist()
