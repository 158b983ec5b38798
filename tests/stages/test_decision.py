"""Decision stage: simpler model when not significantly worse, best when it is; test metrics = hand refit."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest
from sklearn.metrics import accuracy_score, cohen_kappa_score
from sklearn.metrics import confusion_matrix as sk_confusion
from sklearn.tree import DecisionTreeClassifier

from tests.conftest import make_toy_context
from workbench.evaluation import FoldScores, ModelSpec, cross_validate
from workbench.stages.decision import STAGE, DecisionParams, complexity_key
from workbench.stages.significance import STAGE as SIGNIFICANCE
from workbench.stages.significance import SignificanceParams, holdout_seed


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
    return SIGNIFICANCE(ctx, SignificanceParams(mcnemar=False), baselines=up)


def test_keeps_the_default_when_tuned_is_not_significantly_better(ctx):
    noise = np.array([0.01, -0.02, 0.015, -0.01, 0.02, -0.015])
    sig = _significance(ctx, [("j48", ModelSpec(name="j48"), 0.80 + noise),
                              ("j48 (tuned)", ModelSpec(name="j48", label="j48 (tuned)", params={"min_samples_leaf": 3}),
                               0.805 + noise[::-1])])
    res = STAGE(ctx, DecisionParams(), significance=sig)
    assert res.best == "j48 (tuned)" and res.chosen == "j48"
    assert "not significantly worse" in res.reasoning and "simpler" in res.reasoning
    assert res.tuned_vs_default is not None and len(res.tuned_vs_default) == 1


def test_picks_the_better_model_when_the_difference_is_significant(ctx):
    sig = _significance(ctx, [("zero_r", ModelSpec(name="zero_r"), [0.33, 0.34, 0.33, 0.32, 0.33, 0.34]),
                              ("j48", ModelSpec(name="j48"), [0.80, 0.82, 0.81, 0.79, 0.80, 0.81])])
    assert sig.primary.pairs["significant"].iloc[0]
    res = STAGE(ctx, DecisionParams(), significance=sig)
    assert res.chosen == "j48" and res.best == "j48"
    # ...and zero_r (simpler) would be chosen if the test were not significant at this alpha
    res_loose = STAGE(ctx, DecisionParams(alpha=1e-12), significance=sig)
    assert res_loose.chosen == "zero_r"


def test_preference_list_and_complexity_order():
    p = DecisionParams(preference=("svm",))
    assert complexity_key("svm", ModelSpec(name="svm"), p) < complexity_key("zero_r", ModelSpec(name="zero_r"), p)
    q = DecisionParams()
    assert complexity_key("j48", ModelSpec(name="j48"), q) < complexity_key(
        "j48 (tuned)", ModelSpec(name="j48", label="j48 (tuned)"), q)
    assert complexity_key("naive_bayes", ModelSpec(name="naive_bayes"), q) < complexity_key(
        "j48", ModelSpec(name="j48"), q)
    assert complexity_key("svr", ModelSpec(name="svr"), q)[1] == len(q.complexity)  # unlisted: most complex


def test_test_metrics_equal_a_hand_refit(ctx):
    scores = {m: cross_validate(m, ctx.dataset, ctx.splits, seed=ctx.seed) for m in ("zero_r", "j48")}
    sig = SIGNIFICANCE(ctx, SignificanceParams(mcnemar=True), baselines=SimpleNamespace(scores=scores))
    res = STAGE(ctx, DecisionParams(), significance=sig)
    assert res.chosen == "j48"
    ds, sp = ctx.dataset, ctx.splits
    est = DecisionTreeClassifier(criterion="entropy", min_samples_leaf=2, random_state=holdout_seed(ctx, "j48"))
    pred = est.fit(ds.X[sp.train], ds.y[sp.train]).predict(ds.X[sp.test])
    y = ds.y[sp.test]
    assert res.test_metrics["accuracy"] == pytest.approx(accuracy_score(y, pred))
    assert res.test_metrics["kappa"] == pytest.approx(cohen_kappa_score(y, pred))
    assert res.test_metrics["weighted_kappa"] == pytest.approx(cohen_kappa_score(y, pred, weights="linear", labels=list(ds.classes)))
    assert np.array_equal(res.test_confusion.to_numpy(), sk_confusion(y, pred, labels=list(ds.classes)))
    recall = np.diag(res.test_confusion.to_numpy()) / res.test_confusion.to_numpy().sum(axis=1)
    assert np.allclose(res.per_class["recall"], recall)
    assert np.array_equal(res.estimator.predict(ds.X[sp.test]), pred)
    # McNemar's refit used the same seed: the same predictions
    assert np.array_equal(sig.test_predictions["j48"], res.test_predictions)
    assert res.features == ("f1", "f2", "noise") and res.spec.name == "j48"


def test_without_a_test_set_reports_cv_only(tmp_path):
    ctx = make_toy_context(workdir=tmp_path)
    scores = {m: cross_validate(m, ctx.dataset, ctx.splits, seed=ctx.seed) for m in ("zero_r", "naive_bayes")}
    sig = SIGNIFICANCE(ctx, SignificanceParams(), baselines=SimpleNamespace(scores=scores))
    res = STAGE(ctx, DecisionParams(), significance=sig)
    assert not res.has_test and res.test_metrics is None
    assert any("no untouched test set" in n for n in res.notes)
    assert res.cv_summary["accuracy_mean"] == pytest.approx(scores[res.chosen].mean("accuracy"))
    res.estimator.predict(ctx.dataset.X[:3])  # fitted
