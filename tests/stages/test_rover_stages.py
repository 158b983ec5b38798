"""multi_output_regression and path_validation stages on a small simulated rover dataset."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from tests.conftest import make_toy_context
from workbench.data.rover_dataset import simulated_rover
from workbench.stages.multi_output_regression import STAGE as MULTI
from workbench.stages.multi_output_regression import MultiOutputParams
from workbench.stages.path_validation import STAGE as PATHS
from workbench.stages.path_validation import PathValidationParams
from workbench.stats import corrected_ttest

DATA = SimpleNamespace(seed=None, drives=4, distance_range=(1.0, 1.5), curvature_range=(-0.1, 0.1), options={},
                       align="linear", max_relative_change=0.15, redrives=True)


@pytest.fixture(scope="module")
def rover_ctx(tmp_path_factory):
    ds = simulated_rover(DATA, seed=0)
    return make_toy_context(ds, protocol="repeated_kfold", n_splits=3, n_repeats=1,
                            workdir=tmp_path_factory.mktemp("wb"), stratify=False)


@pytest.fixture(scope="module")
def multi(rover_ctx):
    return MULTI(rover_ctx, MultiOutputParams(models=["ridge", "tree_regressor"]))


def test_errors_equal_hand_fits(rover_ctx, multi):
    from sklearn.linear_model import Ridge
    from sklearn.pipeline import make_pipeline
    from sklearn.preprocessing import StandardScaler

    ds = rover_ctx.dataset
    X, Y = ds.X, ds.frame[["slip_x", "slip_y"]].to_numpy()
    for i, f in enumerate(rover_ctx.splits.folds):
        pred = make_pipeline(StandardScaler(), Ridge(alpha=1.0)).fit(X[f.train], Y[f.train]).predict(X[f.test])
        row = multi.per_repetition[(multi.per_repetition.model == "ridge") & (multi.per_repetition.repetition == i + 1)]
        assert row["slip_x_mae"].item() == pytest.approx(np.mean(np.abs(pred[:, 0] - Y[f.test, 0])))
        assert row["slip_y_rmse"].item() == pytest.approx(np.sqrt(np.mean((pred[:, 1] - Y[f.test, 1]) ** 2)))
    assert multi.means.set_index("model").loc["ridge", "slip_x_mae"] == pytest.approx(
        multi.per_repetition.loc[multi.per_repetition.model == "ridge", "slip_x_mae"].mean())


def test_pairs_are_corrected_t_tests(rover_ctx, multi):
    row = multi.pairs[multi.pairs.target == "slip_x"].iloc[0]
    a = multi.per_repetition.loc[multi.per_repetition.model == "ridge", "slip_x_mae"].to_numpy()
    b = multi.per_repetition.loc[multi.per_repetition.model == "tree_regressor", "slip_x_mae"].to_numpy()
    ref = corrected_ttest(a, b, test_train_ratio=rover_ctx.splits.test_train_ratio)
    assert row["t"] == pytest.approx(ref.t) and row["p"] == pytest.approx(ref.p_value)
    assert set(multi.final_models) == {"ridge", "tree_regressor"}


def test_classifier_is_refused(rover_ctx):
    from workbench.errors import ConfigError

    with pytest.raises(ConfigError, match="is a classifier"):
        MULTI(rover_ctx, MultiOutputParams(models=["j48"]))


def test_path_validation_on_published_tables(rover_ctx, multi):
    res = PATHS(rover_ctx, PathValidationParams(), multi_output_regression=multi)
    assert res.geometry["consistent"].all() and len(res.geometry) == 5
    # sol 27: the published ΔX_BP (-0.14) does not follow from X_BP - X_actual = 0.0999
    m = res.mismatches
    row = m[(m.sol == 27) & (m.quantity == "ΔX_BP (Table 5)")]
    assert len(row) == 1 and row["recomputed"].item() == pytest.approx(-4.8409 + 4.9408)
    # Table 4 deviations are consistent with Table 4 coordinates
    assert not m["quantity"].str.contains("Table 4").any()
    assert res.redrives is not None and set(res.redrives.model) == {"plan (no slip)", "ridge", "tree_regressor"}
    assert set(res.redrive_paths) == {27, 28, 29, 34, 36}


def test_sections_render_info(rover_ctx, multi):
    from workbench.report.model import ReportContext
    from workbench.report.sections.multi_output_regression import info as minfo
    from workbench.report.sections.multi_output_regression import table3
    from workbench.report.sections.path_validation import info as pinfo

    rc = ReportContext(rover_ctx.config, rover_ctx.dataset, rover_ctx.splits, {})
    sec = minfo(multi, rc)
    assert sec.id == "multi_output_regression"
    t3 = table3(multi)
    # two models and the two regression baselines (ZeroR = training mean, median), 3 repetitions each
    assert (t3.repetition == "mean").sum() == 4 and len(t3) == 4 * 3 + 4
    zero = multi.per_repetition[multi.per_repetition.model == "ZeroR (mean)"]
    f = rover_ctx.splits.folds[0]
    y = rover_ctx.dataset.frame[multi.targets[0]].to_numpy()
    assert zero[f"{multi.targets[0]}_mae"].iloc[0] == pytest.approx(np.mean(np.abs(y[f.test] - y[f.train].mean())))
    assert not {"ZeroR (mean)", "median (baseline)"} & (set(multi.pairs.model_a) | set(multi.pairs.model_b))
    from workbench.report.sections.multi_output_regression import boxplots

    names = [t.name for t in boxplots(multi, "mae").data]
    assert names == list(multi.labels)  # each model once in the legend, all targets in its trace
    res = PATHS(rover_ctx, PathValidationParams(), multi_output_regression=multi)
    psec = pinfo(res, rc)
    assert sum(1 for b in psec.blocks if type(b).__name__ == "Figure") == 10


def test_mislabelled_published_columns_are_identified(rover_ctx, multi):
    res = PATHS(rover_ctx, PathValidationParams(), multi_output_regression=None)
    m = res.mismatches.set_index(["sol", "quantity"])
    # sol 27: the value printed as ΔX_BP (-0.14) is X_GABP - X_actual
    assert m.loc[(27, "ΔX_BP (Table 5)"), "equals_recomputed"] == "ΔX_GA-BP (Table 5)"
    assert res.redrives is None and res.notes
