"""Significance section: tables carry the result's numbers and intervals; the heatmap shows adjusted p."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from tests.conftest import make_toy_context
from workbench.evaluation import cross_validate
from workbench.report.model import Figure, ReportContext, Table, Text
from workbench.report.sections.significance import info
from workbench.stages.significance import STAGE, SignificanceParams


@pytest.fixture(scope="module")
def section(tmp_path_factory):
    ctx = make_toy_context(protocol="holdout", workdir=tmp_path_factory.mktemp("ss"))
    up = SimpleNamespace(scores={m: cross_validate(m, ctx.dataset, ctx.splits, seed=0) for m in ("zero_r", "j48")}, specs={})
    res = STAGE(ctx, SignificanceParams(models=["naive_bayes"]), baselines=up)
    rc = ReportContext(ctx.config, ctx.dataset, ctx.splits, {}, {"significance": res})
    return res, info(res, rc)


def _tables(section):
    return {b.title: b for b in section.blocks if isinstance(b, Table)}


def test_pairs_and_ranking_tables_equal_the_result_with_intervals_and_no_mcnemar(section):
    res, sec = section
    tables = _tables(sec)
    pairs = tables["All pairs on accuracy"].frame
    assert np.allclose(pairs["p_adjusted"], res.primary.pairs["p_adjusted"])
    assert np.allclose(pairs["t"], res.primary.pairs["t"])
    ranking = tables["Ranking on accuracy"].frame
    assert list(ranking["model"]) == list(res.primary.ranking.index)
    assert (ranking["best_group"] == "★").sum() == len(res.primary.best_group)
    assert np.allclose(pairs["ci_low"], res.primary.pairs["ci_low"])
    assert list(pairs.columns[2:5]) == ["mean_diff", "ci_low", "ci_high"]
    assert np.allclose(ranking["ci_high"], res.primary.ranking["ci_high"])
    assert not any("McNemar" in title for title in tables)  # the test set is read after the decision
    assert "All pairs on kappa" in tables
    assert any(isinstance(b, Text) and b.kind == "verdict" and res.primary.best in b.text for b in sec.blocks)


def test_heatmap_codes_outcomes_and_shows_adjusted_p(section):
    res, sec = section
    fig = next(b for b in sec.blocks if isinstance(b, Figure) and "accuracy" in b.title).figure
    heat = fig.data[0]
    labels = list(heat.x)
    matrix = res.primary.wtl.matrix
    code = {"loss": 0, "tie": 1, "win": 2}
    for i, r in enumerate(labels):
        for j, c in enumerate(labels):
            if r != c:
                assert heat.z[i][j] == code[matrix.loc[r, c]]
    row = res.primary.pairs.iloc[0]
    i, j = labels.index(row["model_a"]), labels.index(row["model_b"])
    assert f"p={row['p_adjusted']:.3g}" in heat.text[i][j]
