"""OneR on hand-made data sets whose rules are derived by hand (Weka 3.6.14's newNumericRule).

Each case was also run through the real Weka (``OneR -B b -t case.arff``) and printed the same rule.
"""

import numpy as np
import pytest

from workbench.estimators import OneRClassifier


def test_two_clean_buckets():
    # twelve distinct values, a x6 then b x6, B = 6: the first interval absorbs values until a
    # has 6 members (value 6); value 7's class differs -> break point (6 + 7) / 2.
    X = np.arange(1, 13, dtype=float)[:, None]
    y = np.array(["a"] * 6 + ["b"] * 6)
    model = OneRClassifier().fit(X, y)
    assert str(model.rule_) == "x0:\n\t< 6.5\t-> a\n\t>= 6.5\t-> b\n(12/12 instances correct)\n"
    assert model.attribute_scores_.tolist() == [1.0]
    assert model.predict([[6.49], [6.5], [100.0]]).tolist() == ["a", "b", "b"]


def test_bucket_growth_and_merge():
    # y = a a a b a a a a b b on x = 1..10, B = 3 (one distribution per value).
    # pass 1: {a:3} (values 1-3; value 4 is b and a already has 3) | values 4-7 absorbed until a
    #         has 3 -> {b:1, a:3}, value 8 is also a -> absorbed: {a:4, b:1} | {b:2} at the end.
    # score = 3 + 4 + 2 = 9; pass 2 merges the two a intervals: break (8 + 9) / 2 = 8.5.
    X = np.arange(1, 11, dtype=float)[:, None]
    y = np.array(list("aaabaaaabb"))
    model = OneRClassifier(min_bucket_size=3).fit(X, y)
    assert model.rule_.breakpoints.tolist() == [8.5]
    assert model.rule_.bucket_classes.tolist() == ["a", "b"]
    assert model.rule_.n_correct == 9
    assert model.attribute_scores_[0] == pytest.approx(0.9)


def test_ties_are_never_split_and_missing_branch():
    # values 1,1,1 | 2,2,2 | 3,3 and three missing; B = 2. Distributions per value:
    # 1: {a:2, b:1} -> a, 2: {a:1, b:2} -> b, 3: {b:2} -> b.
    # pass 1: interval 1 has a:2 >= B and value 2's class differs -> closed; value 3 joins value 2
    # (same class): {a:1, b:4}. missing {b:2, a:1} -> "?" predicts b. correct = 2 + 4 + 2 = 8 of 11
    X = np.array([1, 1, 1, 2, 2, 2, 3, 3, np.nan, np.nan, np.nan])[:, None]
    y = np.array(list("aababbbbbab"))
    model = OneRClassifier(min_bucket_size=2).fit(X, y)
    assert str(model.rule_) == "x0:\n\t< 1.5\t-> a\n\t>= 1.5\t-> b\n\t?\t-> b\n(8/11 instances correct)\n"
    assert model.predict([[1.4999], [1.5], [np.nan]]).tolist() == ["a", "b", "b"]


def test_majority_tie_goes_to_the_first_class_in_declared_order():
    # values 1,2,2,2 with classes a,b,a,b; B = 2, declared order (b, a).
    # value 1: {a:1} is below B, so it absorbs value 2 {b:2, a:1}: {b:2, a:2}, a tie that the
    # first class in declared order wins (Utils.maxIndex) -> b.
    X = np.array([1, 2, 2, 2], dtype=float)[:, None]
    y = np.array(list("abab"))
    model = OneRClassifier(min_bucket_size=2, class_order=("b", "a")).fit(X, y)
    assert str(model.rule_) == "x0:\n\tnot ?\t-> b\n(2/4 instances correct)\n"
    sorted_order = OneRClassifier(min_bucket_size=2).fit(X, y)
    assert str(sorted_order.rule_) == "x0:\n\tnot ?\t-> a\n(2/4 instances correct)\n"


def test_a_small_interval_joins_the_next_and_may_take_its_class():
    # issue 18: x = 1,2,3,4, classes c,c,b,c, declared {a,b,c}, B = 2. Weka 3.6.14 prints
    # "< 2.5 -> c, >= 2.5 -> b": {c:2} is closed (value 3 is b); {b:1} is below B and absorbs
    # value 4: {b:1, c:1} -> b (first maximum). correct = 2 + 1 = 3.
    X = np.array([1, 2, 3, 4], dtype=float)[:, None]
    y = np.array(list("ccbc"))
    model = OneRClassifier(min_bucket_size=2, class_order=("a", "b", "c")).fit(X, y)
    assert str(model.rule_) == "x0:\n\t< 2.5\t-> c\n\t>= 2.5\t-> b\n(3/4 instances correct)\n"


def test_one_distinct_value_predicts_the_first_maximum_whatever_the_row_order():
    # issue 18: x = 1,1,1,1 with classes a,b,a,b declared {a,b}, B = 6: one distribution
    # {a:2, b:2} -> a (Weka 3.6.14: "not ? -> a"), in any row order.
    X = np.ones((4, 1))
    for y in (list("abab"), list("baba"), list("bbaa")):
        model = OneRClassifier(min_bucket_size=6, class_order=("a", "b")).fit(X, np.array(y))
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



def test_predict_with_feature_is_the_rule_of_that_column_alone():
    rng = np.random.default_rng(4)
    X = np.round(rng.normal(size=(60, 3)), 1)
    X[rng.random(X.shape) < 0.1] = np.nan
    y = np.array(["a", "b", "c"])[rng.integers(0, 3, 60)]
    both = OneRClassifier(min_bucket_size=3).fit(X, y)
    for j in range(3):
        alone = OneRClassifier(min_bucket_size=3).fit(X[:, [j]], y)
        assert both.predict_with_feature(X, j).tolist() == alone.predict(X[:, [j]]).tolist()
    X[:, 2] = np.nan
    with pytest.raises(ValueError, match="feature 2 had only missing values"):
        OneRClassifier().fit(X, y).predict_with_feature(X, 2)


def test_predict_each_feature_is_every_column_rule_at_once():
    rng = np.random.default_rng(5)
    X = np.round(rng.normal(size=(80, 4)), 1)
    X[rng.random(X.shape) < 0.1] = np.nan
    y = np.array(["a", "b", "c"])[rng.integers(0, 3, 80)]
    fitted = OneRClassifier(min_bucket_size=3).fit(X, y)
    each = fitted.predict_each_feature(X[:30])
    assert each.shape == (30, 4)
    for j in range(4):
        assert each[:, j].tolist() == fitted.predict_with_feature(X[:30], j).tolist()
    X[:, 1] = np.nan
    with pytest.raises(ValueError, match="feature 1 had only missing values"):
        OneRClassifier().fit(X, y).predict_each_feature(X)
