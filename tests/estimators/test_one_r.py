"""OneR on hand-made data sets whose rules are derived by hand (Weka's newNumericRule procedure)."""

import numpy as np
import pytest

from workbench.estimators import OneRClassifier


def test_two_clean_buckets():
    # a x6 then b x6, min bucket 6: bucket 1 closes after the 6th a (value 6), next class differs,
    # so the break point is (6 + 7) / 2.
    X = np.arange(1, 13, dtype=float)[:, None]
    y = np.array(["a"] * 6 + ["b"] * 6)
    model = OneRClassifier().fit(X, y)
    assert str(model.rule_) == "x0:\n\t< 6.5\t-> a\n\t>= 6.5\t-> b\n(12/12 instances correct)\n"
    assert model.attribute_scores_.tolist() == [1.0]
    assert model.predict([[6.49], [6.5], [100.0]]).tolist() == ["a", "b", "b"]


def test_bucket_growth_and_merge():
    # y = a a a b a a a a b b, min bucket 3.
    # bucket 1: a,a,a -> 3 a's at value 3; next is b -> stop. class a, break 3.5
    # bucket 2: b,a,a,a (3 a's at value 7), next (8) is a -> keep, next (9) is b -> stop: a; same
    #           class as bucket 1 -> merged, break moves to (8 + 9) / 2 = 8.5
    # bucket 3: b,b -> data ends: b.  correct = 3 + 4 + 2 = 9
    X = np.arange(1, 11, dtype=float)[:, None]
    y = np.array(list("aaabaaaabb"))
    model = OneRClassifier(min_bucket_size=3).fit(X, y)
    assert model.rule_.breakpoints.tolist() == [8.5]
    assert model.rule_.bucket_classes.tolist() == ["a", "b"]
    assert model.rule_.n_correct == 9
    assert model.attribute_scores_[0] == pytest.approx(0.9)


def test_ties_are_never_split_and_missing_branch():
    # values 1,1,1 | 2,2,2 | 3,3 and three missing; min bucket 2.
    # bucket 1: a,a reach 2 at the 2nd "1"; next class b differs, but its value is tied -> absorb:
    #           {a:2, b:1} -> a, break (1 + 2) / 2 = 1.5
    # bucket 2: a,b,b (b reaches 2), then b,b keep the class -> data ends: {a:1, b:4} -> b
    # missing: {b:2, a:1} -> "?" branch predicts b.  correct = 2 + 4 + 2 = 8 of 11
    X = np.array([1, 1, 1, 2, 2, 2, 3, 3, np.nan, np.nan, np.nan])[:, None]
    y = np.array(list("aababbbbbab"))
    model = OneRClassifier(min_bucket_size=2).fit(X, y)
    assert str(model.rule_) == "x0:\n\t< 1.5\t-> a\n\t>= 1.5\t-> b\n\t?\t-> b\n(8/11 instances correct)\n"
    assert model.predict([[1.4999], [1.5], [np.nan]]).tolist() == ["a", "b", "b"]


def test_majority_tie_goes_to_the_class_that_closed_the_bucket():
    # values 1,2,2,2 with classes a,b,a,b; min bucket 2: a reaches 2 at the first tied "2", the
    # tie group is absorbed -> {a:2, b:2}. Weka keeps a (the closing class) even though
    # class_order puts b first. One bucket -> "not ?".
    X = np.array([1, 2, 2, 2], dtype=float)[:, None]
    y = np.array(list("abab"))
    model = OneRClassifier(min_bucket_size=2, class_order=("b", "a")).fit(X, y)
    assert str(model.rule_) == "x0:\n\tnot ?\t-> a\n(2/4 instances correct)\n"


def test_missing_at_predict_time_without_training_missing_gets_first_class():
    X = np.arange(1, 13, dtype=float)[:, None]
    y = np.array(["b"] * 6 + ["a"] * 6)
    model = OneRClassifier(class_order=("b", "a")).fit(X, y)
    assert model.predict([[np.nan]]).tolist() == ["b"]


def test_best_attribute_and_first_wins_ties():
    rng = np.random.default_rng(0)
    y = np.array(["a"] * 10 + ["b"] * 10)
    informative = np.arange(20.0)
    X = np.column_stack([rng.normal(size=20), informative, informative])
    model = OneRClassifier().fit(X, y)
    assert model.best_feature_index_ == 1
    assert model.rule_.feature == "x1"
    assert model.attribute_scores_[1] == model.attribute_scores_[2] == 1.0


def test_feature_names_from_dataframe():
    pd = pytest.importorskip("pandas")
    X = pd.DataFrame({"torque": np.arange(1.0, 13.0)})
    model = OneRClassifier().fit(X, ["low"] * 6 + ["high"] * 6)
    assert str(model.rule_).startswith("torque:\n\t< 6.5\t-> low")


@pytest.mark.parametrize("bad", [0, -1, 2.5, True, "6"])
def test_min_bucket_size_error_names_parameter_and_value(bad):
    with pytest.raises(ValueError, match=r"min_bucket_size must be an integer >= 1; received"):
        OneRClassifier(min_bucket_size=bad).fit(np.zeros((4, 1)), [0, 1, 0, 1])


def test_class_order_error():
    with pytest.raises(ValueError, match=r"class_order must contain every label of y.*'c'"):
        OneRClassifier(class_order=("a", "b")).fit(np.zeros((3, 1)), ["a", "b", "c"])


def test_fit_is_fast_on_13k_rows():
    import time

    rng = np.random.default_rng(1)
    X = rng.normal(size=(13_000, 4))
    y = np.digitize(X[:, 0] + rng.normal(size=13_000), [-0.5, 0.5])
    model = OneRClassifier()
    model.fit(X, y)
    start = time.perf_counter()
    model.fit(X, y)
    assert time.perf_counter() - start < 0.25  # ~20 ms on a laptop; generous for CI
