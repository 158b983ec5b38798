"""ZeroR/OneR built by the zoo break ties in the study's declared class order (Weka), everywhere."""

import numpy as np

from tests.conftest import make_toy_context, make_toy_dataset
from workbench.evaluation.cross_validation import cross_validate, fit_predict_holdout
from workbench.evaluation.models import ModelSpec, build_model
from workbench.stages._subset_scoring import SubsetBatch, fit_batch

# toy classes are declared (low, moderate, high); sorted they would be (high, low, moderate)
DECLARED = ("low", "moderate", "high")


def _tied_context():
    # 30 rows per class and stratified 3-fold CV: every training fold holds 20 of each class
    return make_toy_context(make_toy_dataset(n_per_class=30), n_splits=3, n_repeats=1)


def test_build_model_passes_the_declared_order_unless_the_spec_sets_one():
    assert build_model("zero_r", n_features=2, classes=DECLARED).class_order == DECLARED
    assert build_model("one_r", n_features=2, classes=DECLARED).class_order == DECLARED
    own = ModelSpec(name="one_r", params={"class_order": ["high", "low", "moderate"]})
    assert build_model(own, n_features=2, classes=DECLARED).class_order == ["high", "low", "moderate"]
    assert build_model("j48", n_features=2, classes=DECLARED).get_params()["criterion"] == "entropy"


def test_cross_validated_zero_r_tie_goes_to_the_first_declared_class():
    ctx = _tied_context()
    fs = cross_validate("zero_r", ctx.dataset, ctx.splits, seed=0)
    assert fs.labels == DECLARED
    predicted = fs.oof[fs.oof >= 0]
    assert predicted.size == len(ctx.dataset.y) and set(predicted.tolist()) == {0}  # "low", not "high"


def test_holdout_and_wrapper_fits_use_the_declared_order():
    ctx = _tied_context()
    fold = ctx.splits.folds[0]
    est, pred, _, _ = fit_predict_holdout("zero_r", ctx.dataset, fold.train, fold.test, seed=0)
    assert est.majority_class_ == "low"
    assert set(np.asarray(pred).tolist()) == {"low"}
    X = ctx.dataset.frame.loc[:, list(ctx.dataset.features)].to_numpy(dtype=float)
    batch = SubsetBatch(ModelSpec(name="zero_r"), X, ctx.dataset.y, 3, ((0,),), ((fold.train, fold.test, 0),),
                   None, DECLARED)
    [[(pred, _, _)]] = fit_batch(batch)
    assert set(np.asarray(pred).tolist()) == {"low"}


def test_weka_mlp_is_seeded_by_the_fold_and_fitted_on_the_declared_labels():
    est = build_model("weka_mlp", n_features=2, n_classes=3, seed=17, classes=DECLARED)
    assert (est.class_order, est.random_state, est.n_epochs, est.learning_rate) == (DECLARED, 17, 500, 0.3)
    ctx = _tied_context()
    fs = cross_validate(ModelSpec(name="weka_mlp", params={"n_epochs": 20}), ctx.dataset, ctx.splits, seed=0)
    assert fs.labels == DECLARED
    assert (fs.oof >= 0).all()
    fold = ctx.splits.folds[0]
    est, pred, _, _ = fit_predict_holdout("weka_mlp", ctx.dataset, fold.train, fold.test, seed=0)
    assert est.classes_.tolist() == list(DECLARED) and set(np.asarray(pred).tolist()) <= set(DECLARED)
    from workbench.stages._subset_scoring import SubsetEvaluator

    wrapper = SubsetEvaluator(ctx, ModelSpec(name="weka_mlp"), tuple(ctx.dataset.features))
    assert set(np.asarray(wrapper.y_fit).tolist()) == set(DECLARED)  # the labels, not integer codes
