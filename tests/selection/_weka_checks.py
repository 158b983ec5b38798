"""The Weka parity checks, shared by the fixture suite and the live suite.

Each ``check_*`` compares the workbench with one Weka output (``outputs[key]``: Weka's raw text,
from ``tests/fixtures/weka/weka_outputs.json`` or from a live Weka run of the same jobs).
"""

from __future__ import annotations

import importlib.util
import sys
from functools import cache
from pathlib import Path

import numpy as np
import pandas as pd

from workbench.estimators import OneRClassifier, ZeroRClassifier
from workbench.selection import info_gain, info_gain_ranking, mdl_cut_points, one_r_scores
from workbench.selection._weka_cv import weka_cv_splits
from workbench.stats import corrected_ttest

WEKA_DIR = Path(__file__).resolve().parents[1] / "fixtures" / "weka"


def _load(name: str):
    key = f"weka_fixture_{name}"
    if key not in sys.modules:
        spec = importlib.util.spec_from_file_location(key, WEKA_DIR / f"{name}.py")
        module = importlib.util.module_from_spec(spec)
        sys.modules[key] = module
        spec.loader.exec_module(module)
    return sys.modules[key]


golden = _load("golden")
tables = _load("tables")

ONE_R_EVAL = {  # key suffix -> (mode, folds, seed, bucket)
    "cv": ("cv", 10, 1, 6),
    "D": ("train", 10, 1, 6),
    "D|B3": ("train", 10, 1, 3),
    "S7F5": ("cv", 5, 7, 6),
}


@cache
def table(name: str):
    return tables.load(name)


def _one_r(t, bucket: int) -> OneRClassifier:
    return OneRClassifier(min_bucket_size=bucket, class_order=t.classes)


def check_one_r(outputs: dict[str, str], name: str, bucket: int) -> None:
    """Printed rule, training and 10-fold CV (Weka's folds, seed 1) correct counts."""
    t = table(name)
    text = outputs[f"{name}|OneR|B{bucket}"]
    frame = pd.DataFrame(t.X, columns=list(t.features))
    model = _one_r(t, bucket).fit(frame, t.y)
    assert str(model.rule_) == golden.one_r_rule(text)
    assert int(np.sum(model.predict(frame) == t.y)) == golden.correct_count(text, "training")
    correct = 0
    for train, test in weka_cv_splits(t.y, n_folds=10, seed=1):
        fitted = _one_r(t, bucket).fit(t.X[train], t.y[train])
        correct += int(np.sum(fitted.predict(t.X[test]) == t.y[test]))
    assert correct == golden.correct_count(text, "cv")


def check_zero_r(outputs: dict[str, str], name: str) -> None:
    t = table(name)
    model = ZeroRClassifier(class_order=t.classes).fit(t.X, t.y)
    assert model.majority_class_ == golden.zero_r_class(outputs[f"{name}|ZeroR"])


def check_one_r_eval(outputs: dict[str, str], name: str, variant: str) -> None:
    """OneRAttributeEval merits (percent correct) for every attribute."""
    t = table(name)
    mode, folds, seed, bucket = ONE_R_EVAL[variant]
    weka = golden.attribute_scores(outputs[f"{name}|OneRAttributeEval|{variant}"])
    ours = one_r_scores(t.X, t.y, mode=mode, n_folds=folds, seed=seed, min_bucket_size=bucket,
                        class_order=t.classes)
    np.testing.assert_allclose(ours, [weka[f] for f in t.features], rtol=0, atol=1e-9)


def check_info_gain(outputs: dict[str, str], name: str, missing: str) -> None:
    """InfoGainAttributeEval merits within 1e-12 and the Ranker's order (default settings)."""
    t = table(name)
    suffix = "" if missing == "merge" else "|M"
    weka = golden.attribute_scores(outputs[f"{name}|InfoGain{suffix}"])
    ours = np.array([info_gain(t.X[:, j], t.y, missing=missing) for j in range(len(t.features))])
    np.testing.assert_allclose(ours, [weka[f] for f in t.features], rtol=0, atol=1e-12)
    ranking = info_gain_ranking(t.X, t.y, list(t.features), missing=missing)
    order = golden.ranker_order(outputs[f"{name}|InfoGain{suffix}|ranking"])
    # Identical ranking; where merits tie exactly, either order of the tied attributes is one ranking.
    score = dict(zip(ranking.feature, ranking.score, strict=True))
    ours_by_weka = [score[f] for f in order]
    assert all(a >= b for a, b in zip(ours_by_weka[:-1], ours_by_weka[1:], strict=True)), (order, list(ranking.feature))
    assert sorted(order) == sorted(t.features)


def check_discretize(outputs: dict[str, str], name: str, better_encoding: bool) -> None:
    t = table(name)
    weka = golden.cut_points(outputs[f"{name}|Discretize" + ("|E" if better_encoding else "")])
    for j, feature in enumerate(t.features):
        assert mdl_cut_points(t.X[:, j], t.y, better_encoding=better_encoding) == weka[feature], feature


def check_ttest(outputs: dict[str, str], case: str) -> None:
    """corrected_ttest p within 1e-12 of PairedCorrectedTTester on the same fold results."""
    cols = golden.read_results(WEKA_DIR / f"ttest_{case}.arff")
    weka = golden.attribute_values(outputs[f"ttest|{case}"])
    res = corrected_ttest(cols["a"], cols["b"], n_train=cols["n_train"], n_test=cols["n_test"])
    assert abs(res.p_value - float(weka["p"])) <= 1e-12
    assert abs(res.mean_diff - float(weka["t_mean_diff"])) <= 1e-12
    # Weka: significant when p <= alpha (sign = which scheme is better)
    significant = res.p_value <= 0.05
    assert (int(weka["significance"]) != 0) == significant
