"""C45Classifier (C4.5 as Weka's J48): hand-computed criteria, error estimate, pruning, contract.

Row-by-row parity with the real Weka J48 is in test_c45_weka.py (live, marked ``weka``).
"""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from sklearn.utils.estimator_checks import parametrize_with_checks

from workbench.estimators.c45 import C45Classifier
from workbench.estimators.c45_errors import added_errors
from workbench.estimators.c45_split import (
    best_numeric_split,
    gain_ratio,
    goes_left,
    info_gain,
    weka_split_point,
)
from workbench.estimators.c45_tree import Node, collapse, prune


@parametrize_with_checks([C45Classifier(), C45Classifier(min_obj=1, confidence=0.1, subtree_raising=False)])
def test_sklearn_compatible(estimator, check):
    check(estimator)


# ---- split criteria, by hand ---------------------------------------------------------------
# H(3/8, 5/8) = -(3/8 log2 3/8 + 5/8 log2 5/8) = 0.954434 bits; H(3/4, 1/4) = 0.811278;
# split [3a 1b | 0a 4b]: gain = 0.954434 - (4/8 * 0.811278 + 4/8 * 0) = 0.548795;
# split info H(4/8, 4/8) = 1 bit, so gain ratio = gain.
# split [2a 0b | 1a 5b]: H(1/6, 5/6) = 0.650022; gain = 0.954434 - 6/8 * 0.650022 = 0.466917;
# split info H(2/8, 6/8) = 0.811278; gain ratio = 0.466917 / 0.811278 = 0.575533.

def test_info_gain_and_gain_ratio_by_hand():
    assert info_gain(np.array([[3.0, 1.0], [0.0, 4.0]])) == pytest.approx(0.548795, abs=1e-6)
    assert gain_ratio(np.array([4.0, 4.0]), 0.548795) == pytest.approx(0.548795, abs=1e-6)
    gain = info_gain(np.array([[2.0, 0.0], [1.0, 5.0]]))
    assert gain == pytest.approx(0.466917, abs=1e-6)
    assert gain_ratio(np.array([2.0, 6.0]), float(gain)) == pytest.approx(0.575533, abs=1e-6)


def test_numeric_split_mdl_correction_by_hand():
    # x = 1..8, classes a a a b b b b b; -M 2: min split = max(2, 0.1 * 8 / 2) = 2, so cuts after
    # rows 2..6 are valid (5 cuts). Best: after row 3 (pure sides), gain = H(3/8, 5/8) = 0.954434;
    # MDL: 0.954434 - log2(5) / 8 = 0.954434 - 0.290241 = 0.664193; ratio = 0.664193 / 0.954434
    # = 0.695902; threshold = (3 + 4) / 2 = 3.5.
    x = np.arange(1.0, 9.0)
    codes = np.array([0, 0, 0, 1, 1, 1, 1, 1])
    split = best_numeric_split(x[::-1].copy(), codes[::-1].copy(), 2, 2)  # order of rows does not matter
    assert split.gain == pytest.approx(0.664193, abs=1e-6)
    assert split.ratio == pytest.approx(0.695902, abs=1e-6)
    assert split.threshold == 3.5 and split.n_left == 3


def test_numeric_split_needs_gap_and_min_obj():
    # values closer than 1e-5 are not a cut point: the pure cut after the first row is not
    # available at a 5e-6 gap (the next cut, after row 2, is taken), and is at a 0.1 gap
    codes = np.array([0, 1, 1, 1, 1, 1])
    assert best_numeric_split(np.array([1.0, 1.0 + 5e-6, 2, 2, 2, 2]), codes, 2, 1).n_left == 2
    assert best_numeric_split(np.array([1.0, 1.1, 2, 2, 2, 2]), codes, 2, 1).n_left == 1
    # with -M 4 no cut of 6 rows leaves 4 a side
    assert best_numeric_split(np.arange(6.0), np.array([0, 0, 0, 1, 1, 1]), 2, 4) is None
    assert best_numeric_split(np.arange(6.0), np.array([0, 0, 0, 1, 1, 1]), 2, 3) is not None


def test_split_point_is_a_training_value_scanned_as_weka():
    # largest training value <= 3.5 is 3; within 1e-6 above the midpoint counts as below (smOrEq)
    assert weka_split_point(np.array([5.0, 1.0, 3.0, 4.0, 2.0]), 3.5) == 3.0
    assert weka_split_point(np.array([5.0, 3.5000005, 3.0]), 3.5) == 3.5000005
    # training order decides between values closer than 1e-6: the first kept one is not replaced
    assert weka_split_point(np.array([3.0000004, 3.0]), 3.5) == 3.0000004
    assert weka_split_point(np.array([3.0, 3.0000004]), 3.5) == 3.0
    assert goes_left(np.array([1.0, 1.0000009, 1.000002]), 1.0).tolist() == [True, True, False]


# ---- the pessimistic error estimate (Stats.addErrs), by hand ---------------------------------
# Upper limit of the binomial's confidence interval (Quinlan 1993, 4.2) with CF = 0.25,
# z = Phi^-1(0.75) = 0.6744897501960817:
# n = 6, e = 1: f = 1.5 / 6 = 0.25;
#   r = (0.25 + z^2/12 + z sqrt(0.25/6 - 0.0625/6 + z^2/144)) / (1 + z^2/6)
#     = (0.25 + 0.0379113 + 0.6744897 * 0.1880136) / 1.0758227 = 0.3851 -> r n - e = 1.303507
# n = 4, e = 0: n (1 - CF^(1/n)) = 4 (1 - 0.25^0.25) = 4 (1 - 0.7071068) = 1.171573
# n = 10, e = 0.5: linear between e = 0 (10 (1 - 0.25^0.1) = 1.294494) and e = 1 (1.412562):
#   1.294494 + 0.5 * 0.118068 = 1.353528
# n = 3, e = 2.6: e + 0.5 >= n, so n - e = 0.4

@pytest.mark.parametrize(("n", "e", "expected"), [(6, 1, 1.303507), (4, 0, 1.171573), (10, 0.5, 1.353528),
                                                  (3, 2.6, 0.4)])
def test_added_errors_by_hand(n, e, expected):
    assert added_errors(n, e, 0.25) == pytest.approx(expected, abs=1e-6)


def test_added_errors_ignores_confidence_above_half():
    assert added_errors(10, 2, 0.6) == 0.0


# ---- pruning and collapsing on hand-made trees -----------------------------------------------

def _stump(left_codes: list[int], right_codes: list[int]) -> tuple[Node, np.ndarray, np.ndarray]:
    """x <= 0.5 goes left: rows with x = 0 (left_codes), then x = 1 (right_codes)."""
    codes = np.array(left_codes + right_codes)
    X = np.array([0.0] * len(left_codes) + [1.0] * len(right_codes))[:, None]
    rows = np.arange(len(codes))

    def node(r):
        return Node(rows=r, counts=np.bincount(codes[r], minlength=2).astype(float))

    root = node(rows)
    root.feature, root.threshold = 0, 0.5
    root.children = [node(rows[: len(left_codes)]), node(rows[len(left_codes):])]
    return root, X, codes


def test_pruning_turns_an_unhelpful_split_into_a_leaf():
    # leaves [7a 1b] and [4a 4b]: E(subtree) = (1 + 1.371210) + (4 + 1.394067) = 7.765277;
    # as a leaf [11a 5b]: 5 + added_errors(16, 5) = 5 + 1.834589 = 6.834589 <= 7.765277 + 0.1,
    # and the largest branch (a tie of 8 and 8: the last, a leaf) on all 16 rows is the same leaf.
    root, X, codes = _stump([0] * 7 + [1], [0] * 4 + [1] * 4)
    prune(root, X, codes, 2, 0.25, True)
    assert root.is_leaf and root.counts.tolist() == [11.0, 5.0]


def test_pruning_keeps_a_useful_split():
    # leaves [8a] and [8b]: E(subtree) = 2 * 8 (1 - 0.25^(1/8)) = 2.545657; as a leaf [8a 8b]:
    # 8 + 1.813849 = 9.813849 > 2.645657
    root, X, codes = _stump([0] * 8, [1] * 8)
    prune(root, X, codes, 2, 0.25, True)
    assert not root.is_leaf


def test_collapse_removes_a_split_that_does_not_reduce_training_errors():
    # [3a 1b] and [3a 1b]: 1 + 1 = 2 training errors, as many as the leaf [6a 2b]
    root, _, _ = _stump([0, 0, 0, 1], [0, 0, 0, 1])
    collapse(root)
    assert root.is_leaf
    kept, _, _ = _stump([0, 0, 0, 1], [1, 1, 1, 0])  # 2 errors below, 4 as a leaf
    collapse(kept)
    assert not kept.is_leaf


# ---- the estimator ---------------------------------------------------------------------------

def test_fit_predict_on_a_separable_table():
    X = np.array([[1.0], [2], [3], [4], [5], [6], [7], [8]])
    y = np.array(["lo", "lo", "lo", "hi", "hi", "hi", "hi", "hi"])
    model = C45Classifier().fit(X, y)
    assert model.tree_size_ == 3 and model.n_leaves_ == 2
    assert model.predict(X).tolist() == y.tolist()
    assert model.predict_proba(np.array([[0.0], [9.0]])).tolist() == [[0.0, 1.0], [1.0, 0.0]]  # classes hi, lo
    assert model.threshold_[0] == 3.0  # the midpoint 3.5 moved onto the training value 3


def test_class_order_breaks_ties_as_declared():
    X = np.array([[1.0], [2.0]])
    y = np.array(["b", "a"])
    assert C45Classifier().fit(X, y).predict(X).tolist() == ["a", "a"]
    assert C45Classifier(class_order=["b", "a"]).fit(X, y).predict(X).tolist() == ["b", "b"]


def test_missing_values_are_refused_by_column():
    X = pd.DataFrame({"torque": [1.0, 2.0, 3.0, 4.0], "accel": [1.0, np.nan, 0.0, 2.0]})
    with pytest.raises(ValueError, match="column 'accel' has 1"):
        C45Classifier().fit(X, [0, 0, 1, 1])
    model = C45Classifier().fit(X.fillna(0.0), [0, 0, 1, 1])
    with pytest.raises(ValueError, match="NaN"):
        model.predict(X)


def test_non_numeric_column_is_refused():
    X = pd.DataFrame({"torque": [1.0, 2.0, 3.0, 4.0], "surface": ["sand", "sand", "clay", "clay"]})
    with pytest.raises(ValueError, match="numeric features only; column 'surface'"):
        C45Classifier().fit(X, [0, 0, 1, 1])


@pytest.mark.parametrize(("params", "message"), [({"confidence": 0.0}, "confidence"), ({"confidence": 0.7}, "confidence"),
                                                 ({"min_obj": 0}, "min_obj"), ({"min_obj": 2.5}, "min_obj")])
def test_bad_parameters_are_named(params, message):
    with pytest.raises(ValueError, match=message):
        C45Classifier(**params).fit(np.arange(4.0)[:, None], [0, 0, 1, 1])


# ---- the zoo key -----------------------------------------------------------------------------

def test_zoo_c45_is_weka_j48_at_its_defaults_and_j48_is_unchanged():
    from workbench.evaluation.models import ModelSpec, build_model

    model = build_model("c45", n_features=2, classes=("low", "moderate", "high"))
    assert isinstance(model, C45Classifier) and model.class_order == ("low", "moderate", "high")
    assert (model.confidence, model.min_obj, model.subtree_raising, model.collapse) == (0.25, 2, True, True)
    tuned = build_model(ModelSpec(name="c45", params={"min_obj": 5, "confidence": 0.1}), n_features=2)
    assert (tuned.min_obj, tuned.confidence) == (5, 0.1)
    assert build_model("j48", n_features=2).get_params()["min_samples_leaf"] == 2  # still the stand-in


def test_zoo_c45_cross_validates_on_the_labels_in_declared_order():
    from tests.conftest import make_toy_context
    from workbench.evaluation.cross_validation import cross_validate

    ctx = make_toy_context(n_splits=3, n_repeats=1)
    ds = ctx.dataset
    scores = cross_validate("c45", ds, ctx.splits, seed=0)
    X = ds.frame.loc[:, list(ds.features)].to_numpy(dtype=np.float64)
    for fold in ctx.splits.folds:
        direct = C45Classifier(class_order=tuple(ds.classes)).fit(X[fold.train], ds.y[fold.train])
        expected = np.array([list(scores.labels).index(c) for c in direct.predict(X[fold.test])])
        assert scores.oof[0, fold.test].tolist() == expected.tolist()


# ---- a study that chooses c45 exports it -----------------------------------------------------

@pytest.mark.slow
def test_study_choosing_c45_exports_and_predicts_the_same(tmp_path, monkeypatch, capsys):
    """``workbench export`` writes the chosen c45 as a .wbm (skops, allow-listed ``workbench.estimators``
    class; no pickle); ``workbench predict`` then gives the refitted tree's predictions. ONNX export
    has no converter for it and says so, naming the model."""
    import yaml

    from workbench.cli import main
    from workbench.deploy.artefact import load_model

    monkeypatch.chdir(tmp_path)
    study = {
        "name": "c45_export", "data": {"source": "simulated_single_wheel", "runs": 3},
        "splits": {"protocol": "dev_cv_test", "n_splits": 3, "n_repeats": 1},
        "stages": {"baselines": {"models": ["zero_r", "c45"]}, "significance": {}, "decision": {}},
    }
    path = tmp_path / "c45_export.yaml"
    path.write_text(yaml.safe_dump(study))
    assert main(["run", str(path), "-q"]) == 0
    assert main(["export", str(path), "-q"]) == 0
    artefact = tmp_path / "reports" / "c45_export" / "model.wbm"
    deployed = load_model(artefact)
    assert isinstance(deployed.estimator, C45Classifier)
    assert deployed.manifest["spec"]["name"] == "c45"
    X = np.random.default_rng(0).uniform([0, 0, 0, 0], [60, 2, 0.01, 1], size=(50, 4))
    table = tmp_path / "rows.csv"
    pd.DataFrame(X, columns=list(deployed.features)).to_csv(table, index=False)
    out = tmp_path / "pred.csv"
    assert main(["predict", str(artefact), "--input", str(table), "--output", str(out), "-q"]) == 0
    predicted = pd.read_csv(out)
    label_column = next(c for c in predicted.columns if predicted[c].astype(str).isin(deployed.classes).all())
    assert predicted[label_column].astype(str).tolist() == [str(c) for c in deployed.estimator.predict(X)]
    capsys.readouterr()
    assert main(["export", str(path), "--format", "onnx", "-q"]) == 2
    assert "model 'c45' (C45Classifier) cannot be exported to ONNX" in capsys.readouterr().err


@pytest.mark.parametrize("seed", range(5))
def test_split_point_shortcut_agrees_with_the_scan(seed):
    rng = np.random.default_rng(seed)
    column = np.round(rng.uniform(0, 1e-4, 300), 8 + seed % 3)  # many values within 1e-6
    for midpoint in rng.uniform(0, 1e-4, 20):
        assert weka_split_point(column, midpoint, np.unique(column)) == weka_split_point(column, midpoint)
