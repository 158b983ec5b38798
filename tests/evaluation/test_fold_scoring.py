"""score_folds' classifier path: metrics from codes equal classification_scores on the labels."""

import numpy as np
import pytest

from workbench.evaluation.fold_scoring import _codes
from workbench.stats.metrics import (
    UNDEFINED_KAPPA,
    classification_scores,
    confusion_from_codes,
    scores_from_confusion,
)


def test_codes_index_labels_and_mark_strangers():
    values = np.array(["b", "c", "a", "zz", "b"], dtype=object)
    np.testing.assert_array_equal(_codes(values, ("c", "b", "a")), [1, 0, 2, -1, 1])
    np.testing.assert_array_equal(_codes(np.array([3, 1, 7]), (1, 3)), [1, 0, -1])
    assert _codes(np.array([], dtype=object), ("a",)).dtype == np.int16


@pytest.mark.parametrize("seed", range(5))
def test_confusion_from_codes_gives_classification_scores(seed):
    rng = np.random.default_rng(seed)
    labels = ("low", "moderate", "high", "embedded")
    n = int(rng.integers(1, 300))
    k = int(rng.integers(1, 5))  # some folds hold only a few of the classes
    y = np.asarray(labels, object)[rng.integers(0, k, n)]
    p = np.asarray(labels, object)[rng.integers(0, 4, n)]
    cm = confusion_from_codes(_codes(y, labels), _codes(p, labels), 4)
    fast = scores_from_confusion(cm, kappa_undefined=UNDEFINED_KAPPA)
    slow = classification_scores(y, p, labels, kappa_undefined=UNDEFINED_KAPPA)
    assert fast.keys() == slow.keys()
    for name in fast:
        assert fast[name] == slow[name] or (np.isnan(fast[name]) and np.isnan(slow[name])), name
