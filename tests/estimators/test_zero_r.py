import numpy as np
import pytest

from workbench.estimators import ZeroRClassifier


def test_majority_and_frequencies():
    y = np.array(["b", "a", "b", "c", "b", "a"])
    model = ZeroRClassifier().fit(np.zeros((6, 2)), y)
    assert model.predict(np.zeros((2, 2))).tolist() == ["b", "b"]
    np.testing.assert_allclose(model.predict_proba(np.zeros((1, 2))), [[2 / 6, 3 / 6, 1 / 6]])


def test_tie_goes_to_first_class_in_order():
    y = np.array(["x", "y", "y", "x"])
    assert ZeroRClassifier().fit(np.zeros((4, 1)), y).majority_class_ == "x"
    assert ZeroRClassifier(class_order=("y", "x")).fit(np.zeros((4, 1)), y).majority_class_ == "y"


def test_laplace_matches_weka_counts():
    # Weka starts each class count at 1: (n_k + 1) / (n + K)
    y = np.array([0, 0, 0, 1])
    model = ZeroRClassifier(laplace=True).fit(np.zeros((4, 1)), y)
    np.testing.assert_allclose(model.class_prior_, [4 / 6, 2 / 6])


def test_sample_weight():
    model = ZeroRClassifier().fit(np.zeros((3, 1)), [0, 1, 1], sample_weight=[5.0, 1.0, 1.0])
    assert model.majority_class_ == 0


def test_laplace_type_error():
    with pytest.raises(ValueError, match="laplace must be True or False; received 'yes'"):
        ZeroRClassifier(laplace="yes").fit(np.zeros((2, 1)), [0, 1])
