"""Win/tie/loss matrix, Weka marks, ranking and compact letter display."""

import numpy as np
import pytest

from workbench.errors import UserError
from workbench.stats import (
    all_pairs,
    baseline_marks,
    compact_letter_display,
    rank_models,
    win_tie_loss,
    win_tie_loss_from_pairs,
)

OPPOSITE = {"win": "loss", "loss": "win", "tie": "tie", "": ""}


def _clear_case(seed=0, n=30):
    rng = np.random.default_rng(seed)
    base = rng.normal(0.80, 0.02, n)  # shared fold difficulty
    return {
        "zero_r": base - 0.30 + rng.normal(0, 0.01, n),
        "tree": base + rng.normal(0, 0.01, n),
        "forest": base + 0.10 + rng.normal(0, 0.01, n),
        "tree2": base + rng.normal(0, 0.01, n),
    }


@pytest.mark.parametrize("seed", range(5))
def test_matrix_is_antisymmetric(seed):
    rng = np.random.default_rng(seed)
    scores = {f"m{i}": rng.normal(0.8 + 0.01 * i, 0.02, 20) for i in range(5)}
    table = win_tie_loss(scores, n_folds=10)
    m = table.matrix
    assert list(m.index) == list(m.columns) == list(scores)
    for r in m.index:
        assert m.loc[r, r] == ""
        for c in m.columns:
            assert m.loc[c, r] == OPPOSITE[m.loc[r, c]]
    assert (table.counts.sum(axis=1) == len(scores) - 1).all()
    assert table.counts["wins"].sum() == table.counts["losses"].sum()


def test_clearly_better_model_wins_everything():
    table = win_tie_loss(_clear_case(), n_folds=10)
    assert (table.matrix.loc["forest"].drop("forest") == "win").all()
    assert table.counts.loc["forest"].tolist() == [3, 0, 0]
    assert table.counts.loc["zero_r"].tolist() == [0, 0, 3]
    assert table.matrix.loc["tree", "tree2"] == "tie"
    assert table.counts.loc["tree"].tolist() == [1, 1, 1]


def test_from_pairs_rejects_foreign_tables():
    with pytest.raises(UserError, match=r"'pairs'.*missing column"):
        import pandas as pd

        win_tie_loss_from_pairs(pd.DataFrame({"a": [1]}))
    pairs = all_pairs(_clear_case(), n_folds=10)
    with pytest.raises(UserError, match=r"'models'.*missing"):
        win_tie_loss_from_pairs(pairs, ["tree"])


def test_baseline_mode_matrix_and_weka_marks():
    scores = _clear_case()
    table = win_tie_loss(scores, baseline="tree", n_folds=10)
    assert table.matrix.loc["forest", "zero_r"] == ""  # not tested
    assert table.matrix.loc["tree", "forest"] == "loss"
    marks = baseline_marks(scores, "tree", n_folds=10)
    assert marks.to_dict() == {"zero_r": "*", "tree": "", "forest": "v", "tree2": ""}


def test_ranking_and_best_group():
    scores = _clear_case()
    scores["forest_b"] = scores["forest"] + np.random.default_rng(9).normal(0, 0.01, 30)
    ranking = rank_models(scores, n_folds=10)
    assert ranking.index[0] in {"forest", "forest_b"}
    assert ranking["rank"].tolist() == [1.0, 2.0, 3.0, 4.0, 5.0]
    assert set(ranking.index[ranking.in_best_group]) == {"forest", "forest_b"}
    assert np.isnan(ranking["p_vs_best"].iloc[0])
    assert (ranking.loc[~ranking.in_best_group, "p_vs_best"] < 0.05).all()
    assert ranking.loc["forest", "letters"] == ranking.loc["forest_b", "letters"] == "a"
    assert ranking.loc["tree", "letters"] == ranking.loc["tree2", "letters"] == "b"
    assert ranking.loc["zero_r", "letters"] == "c"


def test_ranking_lower_is_better_and_no_letters():
    errors = {k: 1 - v for k, v in _clear_case().items()}
    ranking = rank_models(errors, n_folds=10, higher_is_better=False, letters=False)
    assert ranking.index[0] == "forest"
    assert "letters" not in ranking.columns
    assert ranking.in_best_group.tolist() == [True, False, False, False]


def test_ranking_bad_input():
    with pytest.raises(UserError, match=r"at least 2"):
        rank_models({"a": [0.1, 0.2]}, n_folds=2)
    with pytest.raises(UserError, match=r"scores\['b'\].*finite"):
        rank_models({"a": [0.1, 0.2], "b": [0.1, np.nan]}, n_folds=2)


def test_compact_letter_display_overlapping_groups():
    # A differs from C only: A and B share "a", B and C share "b".
    letters = compact_letter_display(["A", "B", "C"], [("A", "C")])
    assert letters == {"A": "a", "B": "ab", "C": "b"}
    assert compact_letter_display(["A", "B"], []) == {"A": "a", "B": "a"}
    assert compact_letter_display(["A", "B", "C"], [("A", "B"), ("A", "C"), ("B", "C")]) == {
        "A": "a",
        "B": "b",
        "C": "c",
    }
    with pytest.raises(UserError, match=r"'significant_pairs'"):
        compact_letter_display(["A"], [("A", "Z")])


def test_compact_letter_display_is_consistent():
    """Two models share a letter exactly when they are not significantly different."""
    rng = np.random.default_rng(4)
    models = [f"m{i}" for i in range(7)]
    for _ in range(30):
        sig = {(a, b) for i, a in enumerate(models) for b in models[i + 1 :] if rng.random() < 0.4}
        letters = compact_letter_display(models, sig)
        for i, a in enumerate(models):
            for b in models[i + 1 :]:
                share = bool(set(letters[a]) & set(letters[b]))
                assert share == ((a, b) not in sig), (sig, letters)
