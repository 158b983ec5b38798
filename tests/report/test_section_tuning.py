"""Tuning report section: curve, history and best-params built from the stored result only."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from tests.conftest import make_toy_context
from workbench.report.model import Figure, ReportContext, Table, Text
from workbench.report.sections.tuning import info
from workbench.stages.tuning import STAGE, TuningParams


@pytest.fixture(scope="module")
def section(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("t")
    ctx = make_toy_context(workdir=tmp)
    optuna_cfg = ctx.config.optuna.model_copy(update={"storage": f"sqlite:///{tmp / 'o.sqlite3'}"})
    ctx = replace(ctx, config=ctx.config.model_copy(update={"optuna": optuna_cfg}))
    params = TuningParams.model_validate({"sweep": {"values": [1, 2, 4, 8]},
                                          "search": {"j48": {"model": "j48", "n_trials": 10}}})
    result = STAGE(ctx, params)
    rc = ReportContext(config=ctx.config, dataset=ctx.dataset, splits=ctx.splits, manifest={},
                       results={"tuning": result})
    # The section must not need the RDB: remove it before rendering.
    (tmp / "o.sqlite3").unlink()
    return result, info(result, rc)


def test_sweep_curve_figure_and_table(section):
    result, sec = section
    fig = next(b for b in sec.blocks if isinstance(b, Figure) and "sweep" in b.title).figure
    acc = next(t for t in fig.data if t.name == "accuracy mean")
    np.testing.assert_allclose(acc.y, result.sweep.curve["accuracy_mean"])
    band = next(t for t in fig.data if t.name == "accuracy ± std")
    n = len(result.sweep.curve)
    np.testing.assert_allclose(band.y[:n], result.sweep.curve["accuracy_mean"] + result.sweep.curve["accuracy_std"])
    best = next(t for t in fig.data if t.name == "best")
    assert best.x[0] == str(result.sweep.best_value)
    verdict = next(b for b in sec.blocks if isinstance(b, Text) and b.kind == "verdict")
    assert f"p = {result.sweep.test['accuracy']['p']:.4g}" in verdict.text


def test_history_importances_and_best_params(section):
    result, sec = section
    fam = result.families["j48"]
    hist = next(b for b in sec.blocks if isinstance(b, Figure) and "history" in b.title).figure
    best_line = next(t for t in hist.data if t.name == "best so far")
    np.testing.assert_allclose(best_line.y, fam.history["best_value"])
    assert best_line.y[-1] == pytest.approx(fam.best_value)
    best = next(b for b in sec.blocks if isinstance(b, Table) and "Best configuration" in b.title).frame
    assert best.loc[0, "inner_cv_objective"] == pytest.approx(fam.best_value)
    assert best.loc[0, "accuracy_mean"] == pytest.approx(fam.tuned_scores.mean("accuracy"))
    trials = next(b for b in sec.blocks if isinstance(b, Table) and b.title == "j48: trials").frame
    assert len(trials) == 10
    if fam.importances:
        imp = next(b for b in sec.blocks if isinstance(b, Figure) and "importances" in b.title).figure
        assert set(imp.data[0].y) == set(fam.importances)
