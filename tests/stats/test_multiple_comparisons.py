"""Holm / Bonferroni / BH adjustment and the all-pairs table."""

import numpy as np
import pytest

from workbench.errors import UserError
from workbench.stats import adjust_pvalues, all_pairs, corrected_ttest, five_by_two_f_test

P = [0.01, 0.04, 0.03, 0.005]


def test_holm_textbook_example_by_hand():
    # Sorted: .005 (x4 = .02), .01 (x3 = .03), .03 (x2 = .06), .04 (x1 = .04 -> running max .06).
    expected = [0.03, 0.06, 0.06, 0.02]
    assert adjust_pvalues(P, "holm") == pytest.approx(expected, abs=1e-12)


def test_bonferroni_and_bh_by_hand():
    assert adjust_pvalues(P, "bonferroni") == pytest.approx([0.04, 0.16, 0.12, 0.02], abs=1e-12)
    # BH: m p_(i) / i = .02, .02, .04, .04, then running min from the top.
    assert adjust_pvalues(P, "bh") == pytest.approx([0.02, 0.04, 0.04, 0.02], abs=1e-12)
    assert adjust_pvalues(P, "none") == pytest.approx(P)


def test_adjusted_values_are_capped_at_one():
    assert adjust_pvalues([0.5, 0.9], "bonferroni").tolist() == [1.0, 1.0]


def test_bad_correction_and_pvalues():
    with pytest.raises(UserError, match=r"'correction'.*'holm'.*got 'sidak'"):
        adjust_pvalues(P, "sidak")
    with pytest.raises(UserError, match=r"'p_values'.*\[0, 1\]"):
        adjust_pvalues([0.1, 1.2])
    with pytest.raises(UserError, match=r"'p_values'.*finite"):
        adjust_pvalues([0.1, np.nan])


def _scores(seed=0, n=20):
    rng = np.random.default_rng(seed)
    base = rng.normal(0.8, 0.02, n)
    return {
        "good": base + 0.10 + rng.normal(0, 0.01, n),
        "mid": base + rng.normal(0, 0.01, n),
        "mid2": base + rng.normal(0, 0.01, n),
    }


def test_all_pairs_table():
    scores = _scores()
    table = all_pairs(scores, n_folds=10)
    assert list(table.columns) == [
        "model_a",
        "model_b",
        "mean_diff",
        "t",
        "p",
        "p_adjusted",
        "significant",
        "winner",
    ]
    assert list(zip(table.model_a, table.model_b, strict=True)) == [
        ("good", "mid"),
        ("good", "mid2"),
        ("mid", "mid2"),
    ]
    raw = [
        corrected_ttest(scores[a], scores[b], n_folds=10).p_value
        for a, b in zip(table.model_a, table.model_b, strict=True)
    ]
    assert table["p"].to_numpy() == pytest.approx(raw)
    assert table["p_adjusted"].to_numpy() == pytest.approx(adjust_pvalues(raw, "holm"))
    assert table.winner.tolist()[:2] == ["good", "good"]
    assert table.winner.iloc[2] is None
    assert table.significant.tolist() == [True, True, False]


def test_lower_is_better_flips_winner():
    scores = _scores()
    errors = {k: 1 - v for k, v in scores.items()}
    table = all_pairs(errors, n_folds=10, higher_is_better=False)
    assert table.winner.tolist()[:2] == ["good", "good"]


def test_baseline_mode_and_other_tests():
    scores = _scores()
    table = all_pairs(scores, baseline="mid", n_folds=10)
    assert list(zip(table.model_a, table.model_b, strict=True)) == [("mid", "good"), ("mid", "mid2")]
    assert table.winner.iloc[0] == "good"

    rng = np.random.default_rng(3)
    five = {"x": rng.normal(0.8, 0.01, (5, 2)), "y": rng.normal(0.8, 0.01, (5, 2))}
    ft = all_pairs(five, test=five_by_two_f_test)
    assert ft["t"].iloc[0] == pytest.approx(five_by_two_f_test(five["x"], five["y"]).statistic)


@pytest.mark.parametrize(
    ("scores", "kwargs", "match"),
    [
        ({"a": [0.1, 0.2]}, {}, r"at least 2 models"),
        ({"a": [0.1, 0.2, 0.3], "b": [0.1, 0.2]}, {}, r"'scores'.*same shape.*'a': \(3,\), 'b': \(2,\)"),
        ({"a": [0.1, np.nan], "b": [0.1, 0.2]}, {}, r"scores\['a'\].*finite"),
        ({"a": [0.1, 0.2], "b": [0.1, 0.3]}, {"baseline": "c"}, r"'baseline'.*'c'"),
        ({"a": [0.1, 0.2], "b": [0.1, 0.3]}, {"correction": "fdr"}, r"'correction'"),
        ({"a": [0.1, 0.2], "b": [0.1, 0.3]}, {"alpha": 0}, r"'alpha'"),
    ],
)
def test_bad_input(scores, kwargs, match):
    with pytest.raises(UserError, match=match):
        all_pairs(scores, n_folds=2, **kwargs)


def test_holm_equals_statsmodels_exactly_including_ties_and_caps():
    from statsmodels.stats.multitest import multipletests

    rng = np.random.default_rng(0)
    for m in (1, 2, 3, 7, 40):
        for _ in range(20):
            p = rng.random(m) ** 3
            p[rng.random(m) < 0.3] = p[0]          # ties
            np.testing.assert_array_equal(adjust_pvalues(p, "holm"), multipletests(p, alpha=0.05, method="holm")[1])
