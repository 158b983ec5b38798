import numpy as np
import pytest
from sklearn.linear_model import LinearRegression

from workbench.estimators import DiscretisedRegressor, discretise


def test_edges_lower_inclusive_upper_exclusive():
    values = [-5.0, 29.999, 30.0, 59.999, 60.0, 250.0]
    assert discretise(values).tolist() == ["low", "low", "moderate", "moderate", "high", "high"]


def test_custom_edges_and_labels():
    assert discretise([0.5, 1.0, 1.5], edges=[1.0], labels=[0, 1]).tolist() == [0, 1, 1]


@pytest.mark.parametrize(
    ("edges", "labels", "message"),
    [
        ((60, 30), ("l", "m", "h"), "edges must be strictly increasing"),
        ((30, 60), ("l", "h"), "labels must have len\\(edges\\) \\+ 1 = 3 entries; received 2"),
        ((), ("l",), "edges must be a non-empty"),
    ],
)
def test_bad_edges(edges, labels, message):
    with pytest.raises(ValueError, match=message):
        discretise([1.0], edges, labels)


def test_nan_rejected():
    with pytest.raises(ValueError, match="NaN"):
        discretise([np.nan])


def test_exact_regressor_gives_accuracy_one():
    rng = np.random.default_rng(0)
    slip = rng.uniform(0, 100, 300)
    X = np.column_stack([slip / 2.0, rng.normal(size=300)])  # slip is exactly 2 * x0
    model = DiscretisedRegressor(LinearRegression()).fit(X, slip)
    truth = discretise(slip)
    assert (model.predict(X) == truth).mean() == 1.0
    assert model.score(X, truth) == 1.0
    assert model.score(X, slip) == 1.0
    np.testing.assert_allclose(model.predict_value(X), slip, atol=1e-8)
    np.testing.assert_allclose(model.predict_continuous(X), slip, atol=1e-8)
    assert model.classes_.tolist() == ["low", "moderate", "high"]
