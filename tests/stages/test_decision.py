"""Decision stage: ROPE rule with Holm beside it, the pure rule, and the post-decision test-set step."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest
from sklearn.metrics import accuracy_score, cohen_kappa_score
from sklearn.metrics import confusion_matrix as sk_confusion
from sklearn.tree import DecisionTreeClassifier
from statsmodels.stats.proportion import proportion_confint

from tests.conftest import make_toy_context
from workbench.errors import ConfigError
from workbench.evaluation import FoldScores, ModelSpec, cross_validate, fit_predict_holdout
from workbench.stages.decision import STAGE, DecisionParams, choose_model, complexity_key
from workbench.stages.significance import STAGE as SIGNIFICANCE
from workbench.stages.significance import SignificanceParams, holdout_seed
from workbench.stats import corrected_ttest, probability_not_worse

SPECS = {m: ModelSpec(name=m) for m in ("zero_r", "naive_bayes", "j48", "gradient_boosting")}


def _fake(label, spec, splits, acc):
    """FoldScores with hand-set per-fold accuracy (the refit still uses the real spec)."""
    n = len(splits.folds)
    acc = np.asarray(acc, float)
    return FoldScores(label, spec, {"accuracy": acc, "kappa": acc - 0.3}, np.zeros(n), np.zeros(n), None, None,
                      ("low", "moderate", "high"), ("f1", "f2", "noise"),
                      np.array([len(f.train) for f in splits.folds]), np.array([len(f.test) for f in splits.folds]))


@pytest.fixture(scope="module")
def ctx(tmp_path_factory):
    return make_toy_context(protocol="holdout", n_splits=3, n_repeats=2, workdir=tmp_path_factory.mktemp("dec"))


def _significance(ctx, entries):
    scores = {lab: _fake(lab, spec, ctx.splits, acc) for lab, spec, acc in entries}
    up = SimpleNamespace(scores=scores, specs={lab: spec for lab, spec, _ in entries})
    return SIGNIFICANCE(ctx, SignificanceParams(), baselines=up)


# --- the rule, as a pure function ------------------------------------------------------------------

#: 5 folds (one run of 5-fold CV, n_test/n_train = 1/4): naive Bayes 4 points below gradient boosting.
GB = np.array([0.90, 0.84, 0.93, 0.80, 0.94])
NB = GB - 0.04 + np.array([0.06, -0.05, 0.04, -0.06, 0.01])


def test_four_points_worse_with_p_03_is_not_equivalent():
    assert corrected_ttest(NB, GB, test_train_ratio=0.25).p_value == pytest.approx(0.3, abs=0.05)
    c = choose_model({"naive_bayes": NB, "gradient_boosting": GB}, SPECS, DecisionParams(), metric="accuracy",
                     test_train_ratio=0.25)
    cand = c.candidates.set_index("model")
    assert c.best == "gradient_boosting" and c.chosen == "gradient_boosting" and c.rope_choice == "gradient_boosting"
    assert not cand.loc["naive_bayes", "equivalent"] and not cand.loc["naive_bayes", "significantly_worse"]
    direct = probability_not_worse(GB, NB, rope=0.01, test_train_ratio=0.25)
    assert cand.loc["naive_bayes", "p_not_worse"] == pytest.approx(1 - direct.p_a_better)
    assert cand.loc["naive_bayes", "p_not_worse"] < 0.5
    # The Holm rule would have taken naive Bayes; the result says so and why.
    assert c.holm_choice == "naive_bayes" and c.disagree
    assert "Not significant, but probably worse: low power with 5 folds" in c.agreement
    assert cand.loc["naive_bayes", "diff_vs_best"] == pytest.approx(-0.04)
    # rule: holm reproduces paper 001's choice
    holm = choose_model({"naive_bayes": NB, "gradient_boosting": GB}, SPECS, DecisionParams(rule="holm"),
                        metric="accuracy", test_train_ratio=0.25)
    assert holm.chosen == "naive_bayes" and "not significantly worse" in holm.reasoning


def test_practically_equivalent_simpler_model_is_chosen_even_when_significantly_worse():
    rng = np.random.default_rng(0)
    best = 0.85 + rng.normal(0, 0.01, 100)  # 10 x 10-fold CV
    simple = best - 0.002 + rng.normal(0, 0.0005, 100)
    c = choose_model({"j48": simple, "gradient_boosting": best}, SPECS, DecisionParams(), metric="accuracy",
                     test_train_ratio=1 / 9)
    cand = c.candidates.set_index("model")
    assert cand.loc["j48", "significantly_worse"] and cand.loc["j48", "p_not_worse"] > 0.95
    assert c.chosen == "j48" and c.holm_choice == "gradient_boosting"
    assert "practically negligible" in c.agreement


def test_weka_boundary_p_equal_to_alpha_is_significant():
    p = corrected_ttest(NB, GB, test_train_ratio=0.25).p_value  # one comparison: Holm leaves p unchanged
    at = choose_model({"naive_bayes": NB, "gradient_boosting": GB}, SPECS, DecisionParams(rule="holm", alpha=p),
                      metric="accuracy", test_train_ratio=0.25)
    assert at.candidates.set_index("model").loc["naive_bayes", "significantly_worse"]
    assert at.chosen == "gradient_boosting"
    above = choose_model({"naive_bayes": NB, "gradient_boosting": GB}, SPECS,
                         DecisionParams(rule="holm", alpha=p * 0.999), metric="accuracy", test_train_ratio=0.25)
    assert above.chosen == "naive_bayes"


def test_rope_and_min_probability_are_study_settings():
    p = DecisionParams.model_validate({"rope": {"accuracy": 0.1}, "min_probability": 0.9})
    c = choose_model({"naive_bayes": NB, "gradient_boosting": GB}, SPECS, p, metric="accuracy", test_train_ratio=0.25)
    assert c.rope == 0.1 and c.chosen == "naive_bayes"  # within 10 points with probability >= 0.9
    with pytest.raises(ValueError, match="unknown metric"):
        DecisionParams.model_validate({"rope": {"acuracy": 0.01}})
    with pytest.raises(ConfigError, match="decision.rope.mae"):
        choose_model({"a": [1.0, 2.0], "b": [1.5, 2.5]}, {"a": ModelSpec(name="svr"), "b": ModelSpec(name="gpr")},
                     DecisionParams(), metric="mae", test_train_ratio=0.25)
    reg = choose_model({"a": [1.0, 2.0, 1.5], "b": [1.1, 2.1, 1.6]}, {"a": ModelSpec(name="svr"),
                                                                     "b": ModelSpec(name="gpr")},
                       DecisionParams(rope={"mae": 0.5}), metric="mae", test_train_ratio=0.25)
    assert reg.best == "a"  # lower MAE is better


def test_pure_rule_matches_the_significance_ranking(ctx):
    noise = np.array([0.01, -0.02, 0.015, -0.01, 0.02, -0.015])
    sig = _significance(ctx, [("zero_r", SPECS["zero_r"], 0.5 + noise), ("j48", SPECS["j48"], 0.8 + noise[::-1]),
                              ("naive_bayes", SPECS["naive_bayes"], 0.79 + noise)])
    c = choose_model({lab: sig.scores[lab].metrics["accuracy"] for lab in sig.labels}, sig.specs, DecisionParams(),
                     metric="accuracy", test_train_ratio=sig.test_train_ratio)
    cand = c.candidates.set_index("model")
    ranking = sig.primary.ranking
    assert list(cand.index) == list(ranking.index)
    np.testing.assert_allclose(cand["p_vs_best"], ranking["p_vs_best"], equal_nan=True)
    np.testing.assert_allclose(cand["ci_low"], ranking["ci_low"])


def test_preference_list_and_complexity_order():
    p = DecisionParams(preference=("svm",))
    assert complexity_key("svm", ModelSpec(name="svm"), p) < complexity_key("zero_r", ModelSpec(name="zero_r"), p)
    q = DecisionParams()
    assert complexity_key("j48", ModelSpec(name="j48"), q) < complexity_key(
        "j48 (tuned)", ModelSpec(name="j48", label="j48 (tuned)"), q)
    assert complexity_key("naive_bayes", ModelSpec(name="naive_bayes"), q) < complexity_key(
        "j48", ModelSpec(name="j48"), q)
    assert complexity_key("svr", ModelSpec(name="svr"), q)[1] == len(q.complexity)  # unlisted: most complex


# --- the stage -------------------------------------------------------------------------------------

def test_default_kept_when_practically_equivalent_to_tuned(ctx):
    tuned = ModelSpec(name="j48", label="j48 (tuned)", params={"min_samples_leaf": 3})
    tiny = np.array([0.001, -0.001, 0.0005, -0.0005, 0.001, -0.001])
    sig = _significance(ctx, [("j48", SPECS["j48"], 0.80 + tiny), ("j48 (tuned)", tuned, 0.801 + tiny[::-1])])
    res = STAGE(ctx, DecisionParams(), significance=sig)
    assert res.best == "j48 (tuned)" and res.chosen == "j48"
    assert "practically equivalent" in res.reasoning and "simpler" in res.reasoning
    assert res.tuned_vs_default is not None and len(res.tuned_vs_default) == 1


def test_noisy_tuned_vs_default_the_rules_disagree_and_say_so(ctx):
    tuned = ModelSpec(name="j48", label="j48 (tuned)", params={"min_samples_leaf": 3})
    noise = np.array([0.01, -0.02, 0.015, -0.01, 0.02, -0.015])
    sig = _significance(ctx, [("j48", SPECS["j48"], 0.80 + noise), ("j48 (tuned)", tuned, 0.805 + noise[::-1])])
    res = STAGE(ctx, DecisionParams(), significance=sig)
    assert res.chosen == "j48 (tuned)" and res.choice.holm_choice == "j48" and res.choice.disagree
    assert STAGE(ctx, DecisionParams(rule="holm"), significance=sig).chosen == "j48"


def test_picks_the_better_model_when_the_difference_is_large(ctx):
    sig = _significance(ctx, [("zero_r", SPECS["zero_r"], [0.33, 0.34, 0.33, 0.32, 0.33, 0.34]),
                              ("j48", SPECS["j48"], [0.80, 0.82, 0.81, 0.79, 0.80, 0.81])])
    res = STAGE(ctx, DecisionParams(), significance=sig)
    assert res.chosen == "j48" and res.best == "j48" and not res.choice.disagree
    assert STAGE(ctx, DecisionParams(rule="holm", alpha=1e-12), significance=sig).chosen == "zero_r"


def test_test_metrics_equal_a_hand_refit_and_post_decision_mcnemar(ctx):
    scores = {m: cross_validate(m, ctx.dataset, ctx.splits, seed=ctx.seed) for m in ("zero_r", "naive_bayes", "j48")}
    sig = SIGNIFICANCE(ctx, SignificanceParams(), baselines=SimpleNamespace(scores=scores, specs={}))
    res = STAGE(ctx, DecisionParams(rope={"accuracy": 1.0}, preference=("j48",)), significance=sig)
    assert res.chosen == "j48"
    ds, sp = ctx.dataset, ctx.splits
    est = DecisionTreeClassifier(criterion="entropy", min_samples_leaf=2, random_state=holdout_seed(ctx, sig.specs["j48"]))
    pred = est.fit(ds.X[sp.train], ds.y[sp.train]).predict(ds.X[sp.test])
    y = ds.y[sp.test]
    assert res.test_metrics["accuracy"] == pytest.approx(accuracy_score(y, pred))
    assert res.test_metrics["kappa"] == pytest.approx(cohen_kappa_score(y, pred))
    assert res.test_metrics["weighted_kappa"] == pytest.approx(cohen_kappa_score(y, pred, weights="linear",
                                                                                 labels=list(ds.classes)))
    assert np.array_equal(res.test_confusion.to_numpy(), sk_confusion(y, pred, labels=list(ds.classes)))
    recall = np.diag(res.test_confusion.to_numpy()) / res.test_confusion.to_numpy().sum(axis=1)
    assert np.allclose(res.per_class["recall"], recall)
    assert np.array_equal(res.estimator.predict(ds.X[sp.test]), pred)
    assert res.features == ("f1", "f2", "noise") and res.spec.name == "j48"
    post = res.post_decision
    fig = post.figures.set_index("model")
    assert fig.loc["j48", "role"] == "chosen"
    correct = int(np.sum(pred == y))
    lo, hi = proportion_confint(correct, len(y), alpha=0.05, method="wilson")
    assert (fig.loc["j48", "test_ci_low"], fig.loc["j48", "test_ci_high"]) == pytest.approx((lo, hi))
    # McNemar: chosen vs the runner-up (best mean among the others), counts equal a hand refit
    runner = next(m for m in res.candidates["model"] if m != "j48")
    row = post.mcnemar.set_index("model_b").loc[runner]
    other = fit_predict_holdout(runner, ds, sp.train, sp.test, seed=holdout_seed(ctx, sig.specs[runner]))[1]
    assert row["b"] == np.sum((pred == y) & (other != y)) and row["c"] == np.sum((pred != y) & (other == y))
    assert row["diff"] == pytest.approx(np.mean(pred == y) - np.mean(other == y))
    assert row["diff_ci_low"] <= row["diff"] <= row["diff_ci_high"]
    assert any("Post-decision" in n for n in res.notes)


def test_tuned_choice_is_compared_with_its_default_after_the_decision(ctx):
    tuned = ModelSpec(name="j48", label="j48 (tuned)", params={"min_samples_leaf": 7})
    scores = {"zero_r": cross_validate("zero_r", ctx.dataset, ctx.splits, seed=ctx.seed),
              "j48 (tuned)": cross_validate(tuned, ctx.dataset, ctx.splits, seed=ctx.seed)}
    up = SimpleNamespace(scores=scores, specs={"zero_r": SPECS["zero_r"], "j48 (tuned)": tuned})
    sig = SIGNIFICANCE(ctx, SignificanceParams(), baselines=up)
    res = STAGE(ctx, DecisionParams(), significance=sig)
    assert res.chosen == "j48 (tuned)"
    roles = dict(zip(res.post_decision.figures["model"], res.post_decision.figures["role"], strict=True))
    assert roles == {"j48 (tuned)": "chosen", "zero_r": "runner-up", "j48 (default)": "default configuration"}
    assert set(res.post_decision.mcnemar["model_b"]) == {"zero_r", "j48 (default)"}


def test_without_a_test_set_reports_cv_only(tmp_path):
    ctx = make_toy_context(workdir=tmp_path)
    scores = {m: cross_validate(m, ctx.dataset, ctx.splits, seed=ctx.seed) for m in ("zero_r", "naive_bayes")}
    sig = SIGNIFICANCE(ctx, SignificanceParams(), baselines=SimpleNamespace(scores=scores, specs={}))
    res = STAGE(ctx, DecisionParams(), significance=sig)
    assert not res.has_test and res.test_metrics is None and res.post_decision is None
    assert any("no untouched test set" in n for n in res.notes)
    assert res.cv_summary["accuracy_mean"] == pytest.approx(scores[res.chosen].mean("accuracy"))
    lo, hi = res.cv_intervals["accuracy"]
    assert lo < res.cv_summary["accuracy_mean"] < hi
    res.estimator.predict(ctx.dataset.X[:3])  # fitted


def test_refit_off_without_a_test_set_fits_nothing_and_chooses_the_same(tmp_path, monkeypatch):
    # The nested estimate's inner chain: the choice is the same, the deployable fit is skipped.
    from workbench.evaluation import cross_validation  # where the refit jobs call fit_predict_holdout

    ctx = make_toy_context(workdir=tmp_path)
    scores = {m: cross_validate(m, ctx.dataset, ctx.splits, seed=ctx.seed) for m in ("zero_r", "naive_bayes")}
    sig = SIGNIFICANCE(ctx, SignificanceParams(), baselines=SimpleNamespace(scores=scores, specs={}))
    full = STAGE(ctx, DecisionParams(), significance=sig)
    calls = []
    monkeypatch.setattr(cross_validation, "fit_predict_holdout", lambda *a, **k: calls.append(a))
    light = STAGE(ctx, DecisionParams(refit=False), significance=sig)
    assert calls == [] and light.estimator is None and full.estimator is not None
    assert (light.chosen, light.spec, light.features) == (full.chosen, full.spec, full.features)
    assert light.cv_summary == full.cv_summary and any("refit: false" in n for n in light.notes)


def test_refit_off_still_reads_the_test_set_when_there_is_one(ctx):
    sig = _significance(ctx, [("zero_r", SPECS["zero_r"], [0.4] * len(ctx.splits.folds)),
                              ("naive_bayes", SPECS["naive_bayes"], [0.8] * len(ctx.splits.folds))])
    res = STAGE(ctx, DecisionParams(refit=False), significance=sig)
    assert res.has_test and res.estimator is not None and res.test_metrics is not None


def test_rope_eligibility_does_not_move_with_the_number_of_candidates():
    rng = np.random.default_rng(3)
    best = 0.85 + rng.normal(0, 0.01, 100)
    simple = best - 0.03 + rng.normal(0, 0.004, 100)  # 3 points worse, precisely: not equivalent
    base = {"naive_bayes": simple, "gradient_boosting": best}
    more = {**base, **{f"also-ran {i}": best - 0.001 * (i + 1) + rng.normal(0, 0.004, 100) for i in range(3)}}
    specs = {**SPECS, **{f"also-ran {i}": ModelSpec(name="mlp") for i in range(3)}}
    one = choose_model(base, specs, DecisionParams(), metric="accuracy", test_train_ratio=1 / 9)
    many = choose_model(more, specs, DecisionParams(), metric="accuracy", test_train_ratio=1 / 9)
    p1 = one.candidates.set_index("model").loc["naive_bayes", "p_not_worse"]
    p2 = many.candidates.set_index("model").loc["naive_bayes", "p_not_worse"]
    assert p1 == p2 and one.chosen == many.chosen == "gradient_boosting"
    # the Holm-adjusted p of the same comparison grows with the family
    h1 = one.candidates.set_index("model").loc["naive_bayes", "p_vs_best"]
    h2 = many.candidates.set_index("model").loc["naive_bayes", "p_vs_best"]
    assert h2 >= h1


def test_holm_rule_on_an_error_metric_needs_no_rope():
    scores = {"a": [1.0, 2.0, 1.5, 1.2], "b": [1.1, 2.2, 1.6, 1.3]}
    specs = {"a": ModelSpec(name="svr"), "b": ModelSpec(name="gpr")}
    c = choose_model(scores, specs, DecisionParams(rule="holm"), metric="mae", test_train_ratio=0.25)
    assert c.best == "a" and c.chosen == c.rope_choice == c.holm_choice and not c.disagree
    assert np.isnan(c.rope) and "only the Holm rule" in c.agreement
    assert np.isnan(c.candidates.set_index("model").loc["b", "p_not_worse"])
    from workbench.report.sections.decision import candidates_frame, equivalence_figure

    assert not equivalence_figure(c).layout.shapes and len(candidates_frame(c)) == 2
