"""Classification and regression scores agree with scikit-learn."""

import math

import numpy as np
import pytest
from sklearn import metrics as skm

from workbench.errors import UserError
from workbench.stats import (
    HIGHER_IS_BETTER,
    classification_scores,
    confusion_matrix,
    kappa_from_confusion,
    regression_scores,
)

LABELS = ["low", "medium", "high"]


def _sklearn_scores(y, p, labels):
    return {
        "accuracy": skm.accuracy_score(y, p),
        "kappa": skm.cohen_kappa_score(y, p, labels=labels),
        "weighted_kappa": skm.cohen_kappa_score(y, p, labels=labels, weights="linear"),
        "quadratic_weighted_kappa": skm.cohen_kappa_score(y, p, labels=labels, weights="quadratic"),
        "balanced_accuracy": skm.balanced_accuracy_score(y, p),
        "macro_f1": skm.f1_score(y, p, average="macro"),
    }


@pytest.mark.filterwarnings("ignore::UserWarning")
@pytest.mark.parametrize("seed", range(25))
def test_agrees_with_sklearn_on_random_cases(seed):
    rng = np.random.default_rng(seed)
    k = int(rng.integers(2, 6))
    labels = [f"c{i}" for i in rng.permutation(k)]
    n = int(rng.integers(5, 200))
    y = rng.choice(labels, n)
    # Mostly right, with some missing classes in small folds.
    p = np.where(rng.random(n) < 0.6, y, rng.choice(labels[: max(1, k - 1)], n))
    ours = classification_scores(y, p, labels)
    ref = _sklearn_scores(y, p, labels)
    assert ours.keys() == ref.keys()
    for key in ours:
        assert ours[key] == pytest.approx(ref[key], abs=1e-12), key
    np.testing.assert_array_equal(confusion_matrix(y, p, labels), skm.confusion_matrix(y, p, labels=labels))


def test_label_order_drives_weighted_kappa():
    y = ["low", "low", "low", "high", "medium", "medium"]
    p = ["medium", "medium", "low", "high", "medium", "high"]
    other = ["low", "high", "medium"]
    ordered = classification_scores(y, p, LABELS)
    shuffled = classification_scores(y, p, other)
    assert ordered["kappa"] == pytest.approx(shuffled["kappa"])  # unweighted: order-free
    assert ordered["weighted_kappa"] != pytest.approx(shuffled["weighted_kappa"])
    for labels, got in ((LABELS, ordered), (other, shuffled)):
        assert got["weighted_kappa"] == pytest.approx(
            skm.cohen_kappa_score(y, p, labels=labels, weights="linear")
        )


def test_hand_case():
    # Confusion (rows true low/med/high): [[1,1,0],[0,1,1],[1,0,1]]
    y = ["low", "low", "medium", "medium", "high", "high"]
    p = ["low", "medium", "medium", "high", "high", "low"]
    s = classification_scores(y, p, LABELS)
    assert s["accuracy"] == pytest.approx(3 / 6)
    # Unweighted: po = 1/2, pe = 3 * (2/6)^2 = 1/3, kappa = (1/2 - 1/3) / (2/3) = 1/4.
    assert s["kappa"] == pytest.approx(0.25)
    # Linear: observed weighted disagreement = (1 + 1 + 2) / 6; expected = (sum |i-j| / 9) = 8/9.
    assert s["weighted_kappa"] == pytest.approx(1 - (4 / 6) / (8 / 9))
    assert s["balanced_accuracy"] == pytest.approx(0.5)
    assert s["macro_f1"] == pytest.approx(0.5)


def test_integer_labels_and_absent_class():
    y = np.array([0, 0, 1, 1])
    p = np.array([0, 1, 1, 1])
    s = classification_scores(y, p, [0, 1, 2])
    # Class 2 is absent from truth and predictions: not averaged in as an F1 of 0.
    assert s["macro_f1"] == pytest.approx(skm.f1_score(y, p, average="macro"))
    assert s["balanced_accuracy"] == pytest.approx(0.75)


def test_undefined_kappa():
    s = classification_scores(["low"] * 4, ["low"] * 4, LABELS)
    assert s["accuracy"] == 1.0
    assert math.isnan(s["kappa"]) and math.isnan(s["weighted_kappa"])
    s = classification_scores(["low"] * 4, ["low"] * 4, LABELS, kappa_undefined=1.0)
    assert s["kappa"] == 1.0
    with pytest.raises(UserError, match=r"'weights'"):
        kappa_from_confusion(np.eye(2), "cubic")


@pytest.mark.parametrize(
    ("y", "p", "labels", "match"),
    [
        (["low", "oops"], ["low", "low"], LABELS, r"'y_true'.*'oops' at position 1.*not one of"),
        (["low", "low"], ["low", "big"], LABELS, r"'y_pred'.*'big'"),
        (["low", "low"], ["low"], LABELS, r"lengths 2 and 1"),
        ([], [], LABELS, r"at least one"),
        (["low"], ["low"], ["low", "low"], r"'labels'.*distinct"),
        (["low"], ["low"], [], r"'labels'.*non-empty"),
        ([1.0, np.nan], [1.0, 1.0], [1.0, 2.0], r"'y_true'.*nan"),
        ([1, 2], ["a", "b"], ["a", "b"], r"'y_true'"),
    ],
)
def test_bad_classification_input(y, p, labels, match):
    with pytest.raises(UserError, match=match):
        classification_scores(y, p, labels)



@pytest.mark.parametrize("seed", range(5))
def test_regression_agrees_with_sklearn(seed):
    rng = np.random.default_rng(seed)
    y = rng.normal(0, 1, 50)
    p = y + rng.normal(0, 0.3, 50)
    s = regression_scores(y, p)
    assert s["mae"] == pytest.approx(skm.mean_absolute_error(y, p), rel=1e-12)
    assert s["rmse"] == pytest.approx(skm.root_mean_squared_error(y, p), rel=1e-12)
    assert s["r2"] == pytest.approx(skm.r2_score(y, p), rel=1e-12)


def test_regression_constant_truth_and_errors():
    assert regression_scores([1.0, 1.0], [1.0, 1.0])["r2"] == 1.0
    assert regression_scores([1.0, 1.0], [1.0, 2.0])["r2"] == 0.0 == skm.r2_score([1.0, 1.0], [1.0, 2.0])
    with pytest.raises(UserError, match=r"'y_pred'.*finite.*position 1"):
        regression_scores([1.0, 2.0], [1.0, np.nan])
    with pytest.raises(UserError, match=r"lengths 2 and 3"):
        regression_scores([1.0, 2.0], [1.0, 2.0, 3.0])
    with pytest.raises(UserError, match=r"'y_true'.*numeric"):
        regression_scores(["a"], [1.0])


def test_direction_table_covers_every_key():
    keys = set(classification_scores(["low"], ["low"], LABELS)) | set(
        regression_scores([1.0, 2.0], [1.0, 2.0])
    )
    assert keys == set(HIGHER_IS_BETTER)
