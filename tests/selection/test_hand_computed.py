"""Filter statistics on tiny cases computed by hand."""

import numpy as np
import pandas as pd
import pytest

from workbench.selection import (
    info_gain,
    mdl_cut_points,
    mutual_info_ranking,
    pearson_merits,
    pearson_ranking,
    rank_features,
)


def test_pearson_two_classes():
    # x centred (-1.5,-.5,.5,1.5), indicator centred (-.5,-.5,.5,.5): r = 2 / sqrt(5 * 1);
    # |r| is the same for both classes, weights 1/2 each -> 2 / sqrt(5)
    merits = pearson_merits(np.array([[1.0, 7.0], [2, 7], [3, 7], [4, 7]]), np.array(list("aabb")))
    np.testing.assert_allclose(merits, [2 / np.sqrt(5), 0.0])


def test_pearson_weights_and_absolute_values():
    # classes a,b,c with n = 2,1,1 and x = (0, 0, 1, -1): r(x, I_a) = 0, |r(x, I_b)| = |r(x, I_c)|
    x = np.array([0.0, 0.0, 1.0, -1.0])
    r_b = abs(np.corrcoef(x, [0, 0, 1, 0])[0, 1])
    merit = pearson_merits(x[:, None], np.array(list("aabc")))[0]
    assert merit == pytest.approx(0.25 * r_b + 0.25 * r_b)


def test_pearson_missing_values_become_the_mean():
    x = np.array([1.0, np.nan, 3.0, 4.0])
    imputed = np.array([1.0, 8 / 3, 3.0, 4.0])
    y = np.array(list("aabb"))
    assert pearson_merits(x[:, None], y)[0] == pytest.approx(pearson_merits(imputed[:, None], y)[0])


def test_pearson_ranking_table():
    X = pd.DataFrame({"weak": [1.0, 2, 1, 2], "strong": [1.0, 2, 3, 4]})
    table = pearson_ranking(X, list("aabb"))
    assert table.columns.tolist() == ["feature", "score", "rank"]
    assert table["feature"].tolist() == ["strong", "weak"]
    assert table["rank"].tolist() == [1, 2]


def test_mdl_accepts_a_clean_split():
    # N = 8, Ent(S) = 1, children pure: gain 1 > (log2 7 + log2(3^2 - 2) - 2) / 8 = 0.4518
    x = np.arange(1.0, 9.0)
    y = np.array(list("aaaabbbb"))
    assert mdl_cut_points(x, y) == [4.5]
    assert info_gain(x, y) == pytest.approx(1.0)


def test_mdl_rejects_a_weak_split():
    # x = 1..4, y = a b a b: best cut 1.5 (first of two equal minima), E = 3/4 * H(1/3) = 0.6887,
    # gain 0.3113; threshold = (log2 3 + log2 7 - (2*1 - 2*0.9183)) / 4 = 1.057 -> rejected
    x = np.arange(1.0, 5.0)
    y = np.array(list("abab"))
    assert mdl_cut_points(x, y) == []
    assert info_gain(x, y) == 0.0


def test_mdl_never_cuts_between_tied_values():
    x = np.array([1.0, 1, 1, 1, 2, 2, 2, 2, 3, 3])
    y = np.array(list("aaabbbbbbb"))
    for cut in mdl_cut_points(x, y):
        assert cut in (1.5, 2.5)


def test_info_gain_missing_merge_and_separate():
    # cut at 2.5; known table [[2,0],[0,2]], missing (1 a, 1 b).
    # merge: each interval gets half the missing -> rows (2.5,.5), (.5,2.5):
    #   IG = 1 - H(5/6) = 1 - 0.650022
    # separate: rows (2,0),(0,2),(1,1): IG = 1 - (2/6) * 1 = 2/3
    x = np.array([1.0, 2, 3, 4, np.nan, np.nan])
    y = np.array(list("aabbab"))
    h = -(5 / 6 * np.log2(5 / 6) + 1 / 6 * np.log2(1 / 6))
    assert info_gain(x, y) == pytest.approx(1 - h)
    assert info_gain(x, y, missing="separate") == pytest.approx(2 / 3)
    with pytest.raises(ValueError, match=r"missing must be one of \('merge', 'separate'\); received 'drop'"):
        info_gain(x, y, missing="drop")


def test_mutual_info_is_reproducible_and_ranks_signal_first():
    rng = np.random.default_rng(0)
    X = pd.DataFrame({"noise": rng.normal(size=300), "signal": rng.normal(size=300)})
    target = X["signal"] ** 2 + 0.1 * rng.normal(size=300)
    first = mutual_info_ranking(X, target)
    assert first["feature"].tolist() == ["signal", "noise"]
    pd.testing.assert_frame_equal(first, mutual_info_ranking(X, target))
    labels = np.where(X["signal"] > 0, "p", "n")
    assert mutual_info_ranking(X, labels, task="classification")["feature"].iloc[0] == "signal"


def test_rank_features_side_by_side():
    rng = np.random.default_rng(1)
    y = np.repeat(["low", "moderate", "high"], 40)
    X = pd.DataFrame(
        {"torque": np.repeat([0.0, 1.0, 2.0], 40) + rng.normal(0, 0.3, 120), "noise": rng.normal(size=120)}
    )
    table = rank_features(X, y)
    assert table.index.tolist() == ["torque", "noise"]
    assert {"pearson_score", "info_gain_score", "one_r_score", "irrelevant"} <= set(table.columns)
    assert table.loc["torque", "pearson_rank"] == 1 and table.loc["torque", "one_r_rank"] == 1
    assert table["irrelevant"].tolist() == [False, True]
    with pytest.raises(ValueError, match="methods must be a non-empty selection of"):
        rank_features(X, y, methods=("chi2",))
