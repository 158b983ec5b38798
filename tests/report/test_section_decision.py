"""Decision section: verdict, the two rules, candidates with intervals, post-decision test tables."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np

from tests.conftest import make_toy_context
from workbench.evaluation import ModelSpec, cross_validate
from workbench.report.model import Figure, ReportContext, Table, Text
from workbench.report.sections.decision import info
from workbench.stages.decision import STAGE, DecisionParams, choose_model
from workbench.stages.significance import STAGE as SIGNIFICANCE
from workbench.stages.significance import SignificanceParams


def _run(ctx):
    up = SimpleNamespace(scores={m: cross_validate(m, ctx.dataset, ctx.splits, seed=0) for m in ("zero_r", "j48")}, specs={})
    sig = SIGNIFICANCE(ctx, SignificanceParams(), baselines=up)
    res = STAGE(ctx, DecisionParams(), significance=sig)
    return res, info(res, ReportContext(ctx.config, ctx.dataset, ctx.splits, {}, {}))


def test_verdict_candidates_and_post_decision_tables(tmp_path):
    res, sec = _run(make_toy_context(protocol="holdout", workdir=tmp_path))
    verdict = [b for b in sec.blocks if isinstance(b, Text) and b.kind == "verdict"]
    assert verdict and res.chosen in verdict[0].text
    tables = {b.title: b.frame for b in sec.blocks if isinstance(b, Table)}
    cand = tables["Candidates"].set_index("model")
    assert np.allclose(cand["ci_low"], res.candidates.set_index("model")["ci_low"])
    assert cand.loc[res.chosen, "chosen"] == "✓"
    metrics = tables["Post-decision: test-set metrics of the chosen model"].set_index("metric")
    for k, v in res.test_metrics.items():
        assert metrics.loc[k, "test"] == v
    assert metrics.loc["accuracy", "cv_ci_low"] == res.cv_intervals["accuracy"][0]
    cm = tables["Post-decision: test confusion matrix (counts)"].set_index("true")
    assert np.array_equal(cm.to_numpy(), res.test_confusion.to_numpy())
    figs = tables["Post-decision: chosen, runner-up and default configuration on the test set"]
    assert {"test_accuracy", "test_ci_low", "test_ci_high", "cv_ci_low"} <= set(figs.columns)
    assert "Post-decision: McNemar, chosen vs runner-up and vs default" in tables
    assert str(round(res.test_metrics["accuracy"], 3)) in sec.summary and "post-decision" in sec.summary
    # every test-set table comes after the candidates (read once, after the choice)
    titles = [b.title for b in sec.blocks if isinstance(b, Table)]
    assert all(titles.index(t) > titles.index("Candidates") for t in titles if "test" in t.lower())


def test_disagreement_is_a_warning_and_the_rope_figure_shows_the_band():
    gb = np.array([0.90, 0.84, 0.93, 0.80, 0.94])
    nb = gb - 0.04 + np.array([0.06, -0.05, 0.04, -0.06, 0.01])
    choice = choose_model({"naive_bayes": nb, "gradient_boosting": gb},
                          {m: ModelSpec(name=m) for m in ("naive_bayes", "gradient_boosting")}, DecisionParams(),
                          metric="accuracy", test_train_ratio=0.25)
    from workbench.report.sections.decision import equivalence_figure

    fig = equivalence_figure(choice)
    assert fig.layout.shapes[0].x0 == -1.0 and fig.layout.shapes[0].x1 == 1.0  # +-1 point
    assert list(fig.data[0].x) == list(100 * choice.candidates["diff_vs_best"])
    assert choice.disagree


def test_no_test_set_warns(tmp_path):
    res, sec = _run(make_toy_context(workdir=tmp_path))
    assert any(isinstance(b, Text) and b.kind == "warning" for b in sec.blocks)
    assert any(isinstance(b, Figure) for b in sec.blocks)
    cv = next(b.frame for b in sec.blocks if isinstance(b, Table) and b.title == "Cross-validated metrics")
    row = cv.set_index("metric").loc["accuracy"]
    assert row["cv_mean"] == res.cv_summary["accuracy_mean"]
    assert row["cv_ci_low"] < row["cv_mean"] < row["cv_ci_high"]
