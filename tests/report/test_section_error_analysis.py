"""Error-analysis section: confusion figure menus, slip chart, tables equal the result."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from tests.conftest import make_toy_context, make_toy_dataset
from workbench.evaluation import cross_validate
from workbench.report.model import Figure, ReportContext, Table, Text
from workbench.report.sections.error_analysis import info
from workbench.stages.decision import STAGE as DECISION
from workbench.stages.decision import DecisionParams
from workbench.stages.error_analysis import STAGE, ErrorAnalysisParams
from workbench.stages.significance import STAGE as SIGNIFICANCE
from workbench.stages.significance import SignificanceParams


@pytest.fixture(scope="module")
def section(tmp_path_factory):
    ds = make_toy_dataset()
    ds.frame["embedded"] = ds.frame["slip"] > 75
    ctx = make_toy_context(ds, workdir=tmp_path_factory.mktemp("se"))
    up = SimpleNamespace(scores={m: cross_validate(m, ds, ctx.splits, seed=0) for m in ("zero_r", "j48")}, specs={})
    sig = SIGNIFICANCE(ctx, SignificanceParams(), baselines=up)
    dec = DECISION(ctx, DecisionParams(), significance=sig)
    res = STAGE(ctx, ErrorAnalysisParams(), decision=dec, significance=sig)
    return res, info(res, ReportContext(ctx.config, ds, ctx.splits, {}, {}))


def test_confusion_figure_has_model_dropdown_and_counts_toggle(section):
    res, sec = section
    fig = next(b.figure for b in sec.blocks if isinstance(b, Figure) and "confusion" in b.title)
    models = list(res.confusion)
    assert len(fig.data) == len(models) and fig.data[0].visible
    dropdown, toggle = fig.layout.updatemenus
    assert [b.label for b in dropdown.buttons] == models
    assert [b.label for b in toggle.buttons] == ["counts", "row-normalised"]
    norm = toggle.buttons[1].args[0]["z"]
    assert np.allclose(np.asarray(norm[0]), res.confusion[models[0]].normalised.to_numpy())
    assert np.array_equal(np.asarray(fig.data[0].z), res.confusion[models[0]].counts.to_numpy())


def test_tables_and_verdicts_equal_the_result(section):
    res, sec = section
    tables = {b.title: b.frame for b in sec.blocks if isinstance(b, Table)}
    assert tables["Most-misclassified rows"].equals(res.misclassified)
    assert tables["Error rate per slip bin"].equals(res.slip_bins)
    assert tables["Where the embedded rows go"].equals(res.embedding.transition)
    assert tables["3-class vs 4-class: accuracy and kappa"].equals(res.embedding.summary)
    verdicts = [b.text for b in sec.blocks if isinstance(b, Text) and b.kind == "verdict"]
    assert res.slip_verdict in verdicts and res.embedding.verdict in verdicts
    bar = next(b.figure for b in sec.blocks if isinstance(b, Figure) and "slip" in b.title).data[0]
    assert np.allclose(np.asarray(bar.y, float), res.slip_bins["error_rate"].to_numpy(), equal_nan=True)
