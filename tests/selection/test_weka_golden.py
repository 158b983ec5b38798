"""Compare with Weka 3.6.14's own outputs (tests/fixtures/weka; Weka is not needed to run this).

Attributes ``acc_y`` (27 distinct values in 200 rows) and ``noise`` (one tied pair) are compared
only where tie order cannot matter: Weka sorts with an unstable quicksort, we sort stably, so
OneR buckets can differ where tied values of different classes sit on a bucket boundary.
"""

import importlib.util
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from workbench.estimators import OneRClassifier, ZeroRClassifier
from workbench.selection import info_gain, mdl_cut_points, one_r_scores

_GOLDEN = Path(__file__).resolve().parents[1] / "fixtures" / "weka" / "golden.py"
_spec = importlib.util.spec_from_file_location("weka_golden", _GOLDEN)
golden = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(golden)
FEATURES, WEKA_CLASS_ORDER, WEKA_DIR = golden.FEATURES, golden.WEKA_CLASS_ORDER, golden.WEKA_DIR
load_arff, ranked_merits = golden.load_arff, golden.ranked_merits
discretize_cuts, one_r_model_text = golden.discretize_cuts, golden.one_r_model_text


DATASETS = ["slip3", "slip3_missing"]
NO_TIES = ["torque", "pitch_rate"]


@pytest.mark.parametrize("name", DATASETS)
@pytest.mark.parametrize("bucket", [6, 3])
def test_one_r_rule_matches_weka(name, bucket):
    X, y = load_arff(name)
    suffix = "OneR" if bucket == 6 else "OneR_B3"
    frame = pd.DataFrame(X, columns=FEATURES)
    model = OneRClassifier(min_bucket_size=bucket, class_order=WEKA_CLASS_ORDER).fit(frame, y)
    assert str(model.rule_) == one_r_model_text(f"{name}.{suffix}.txt")


@pytest.mark.parametrize("name", DATASETS)
def test_one_r_training_scores_match_weka(name):
    X, y = load_arff(name)
    weka = ranked_merits(f"{name}.OneRAttributeEval_D.txt")
    ours = one_r_scores(X, y, mode="train", class_order=WEKA_CLASS_ORDER)
    for j, feature in enumerate(FEATURES):
        if feature in NO_TIES:
            assert ours[j] == pytest.approx(weka[feature])


def test_noise_tie_order_explains_the_only_difference():
    # noise has one tied pair (-0.9022: rows 147 'high', 191 'low'); Weka's quicksort puts the
    # 'low' row first. Giving our stable sort that order reproduces Weka's 58.5 %.
    X, y = load_arff("slip3")
    rows = np.arange(len(y))
    rows[[147, 191]] = [191, 147]
    score = one_r_scores(X[rows][:, [3]], y[rows], mode="train", class_order=WEKA_CLASS_ORDER)[0]
    assert score == pytest.approx(ranked_merits("slip3.OneRAttributeEval_D.txt")["noise"])


@pytest.mark.parametrize("name", DATASETS)
@pytest.mark.parametrize(("suffix", "folds", "seed"), [("cv", 10, 1), ("S7F5", 5, 7)])
def test_one_r_cross_validated_scores_match_weka(name, suffix, folds, seed):
    X, y = load_arff(name)
    weka = ranked_merits(f"{name}.OneRAttributeEval_{suffix}.txt")
    ours = one_r_scores(X, y, mode="cv", n_folds=folds, seed=seed, class_order=WEKA_CLASS_ORDER)
    for j, feature in enumerate(FEATURES):
        if feature in NO_TIES:
            assert ours[j] == pytest.approx(weka[feature])


@pytest.mark.parametrize("name", DATASETS)
@pytest.mark.parametrize("encoding", ["Discretize", "Discretize_E"])
def test_mdl_cut_points_match_weka(name, encoding):
    X, y = load_arff(name)
    weka = discretize_cuts(f"{name}.{encoding}.arff")
    for j, feature in enumerate(FEATURES):
        ours = mdl_cut_points(X[:, j], y, better_encoding=encoding.endswith("_E"))
        np.testing.assert_allclose(ours, weka[feature], rtol=0, atol=1e-9)


@pytest.mark.parametrize("name", DATASETS)
def test_info_gain_matches_weka(name):
    X, y = load_arff(name)
    weka = ranked_merits(f"{name}.InfoGainAttributeEval.txt")  # printed with 3 decimals
    for j, feature in enumerate(FEATURES):
        assert info_gain(X[:, j], y) == pytest.approx(weka[feature], abs=5e-4)


def test_zero_r_matches_weka():
    X, y = load_arff("slip3")
    text = (WEKA_DIR / "slip3.ZeroR.txt").read_text()
    assert "ZeroR predicts class value: low" in text
    model = ZeroRClassifier(class_order=WEKA_CLASS_ORDER, laplace=True).fit(X, y)
    assert model.majority_class_ == "low"
    # Weka's mean absolute error on the training data uses the Laplace-smoothed distribution
    onehot = (y[:, None] == np.array(WEKA_CLASS_ORDER)[None, :]).astype(float)
    mae = np.abs(model.predict_proba(X) - onehot).mean()
    assert mae == pytest.approx(0.4084, abs=5e-5)
