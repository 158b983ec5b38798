"""C45Classifier against the real Weka 3.6.14 J48 (defaults -C 0.25 -M 2), row by row.

Skipped with a reason without java/javac/weka.jar (``make weka``); all Weka jobs of a test run in
one JVM (``tests/fixtures/weka/WekaBatch.java`` through ``golden.run_weka``). Each case trains
both on the same ARFF rows (the workbench reads the numbers back from the ARFF Weka reads), then
compares the tree size, the number of leaves and the predicted class of every test row.
"""

from __future__ import annotations

import re
import subprocess
from pathlib import Path

import numpy as np
import pytest

from tests.estimators._weka_tables import read_arff, single_wheel_folds, write_arff
from tests.selection._weka_checks import golden
from workbench.estimators.c45 import C45Classifier

REASON = golden.java_available()
pytestmark = [pytest.mark.weka, pytest.mark.skipif(REASON is not None, reason=REASON or "")]

J48 = "weka.classifiers.trees.J48"


def _leaves(model: C45Classifier) -> list[str]:
    """Our leaves as Weka prints them, left to right: ``class (n/errors)``."""
    out = []
    for node in np.flatnonzero(model.feature_ < 0):
        counts = model.node_counts_[node]
        n, wrong = counts.sum(), counts.sum() - counts.max()
        out.append(f"{model.classes_[int(np.argmax(counts))]} ({n:.1f}" + (f"/{wrong:.1f})" if wrong > 0 else ")"))
    return out


def _weka_j48(cases: list[tuple[Path, Path]]) -> list[tuple[list[str], int, int, list[str]]]:
    """Weka's predicted labels, tree size, leaves and printed leaves for each (train, test) pair."""
    jobs = []
    for i, (train, test) in enumerate(cases):
        jobs.append((f"{i}|tree", "classifier", J48, "-t", str(train), "-T", str(test)))
        jobs.append((f"{i}|pred", "classifier", J48, "-t", str(train), "-T", str(test), "-p", "0"))
    try:
        out = golden.run_weka(jobs)
    except subprocess.CalledProcessError as exc:
        pytest.fail(f"Weka could not run: {exc.stderr[-2000:]}")
    results = []
    for i in range(len(cases)):
        tree, pred = out[f"{i}|tree"], out[f"{i}|pred"]
        labels = re.findall(r"^\s*\d+\s+\d+:\S+\s+\d+:(\S+)", pred, re.M)
        size = int(re.search(r"Size of the tree :\s*(\d+)", tree).group(1))
        leaves = int(re.search(r"Number of Leaves\s*:\s*(\d+)", tree).group(1))
        printed = re.findall(r":\s*(\S+ \([\d.]+(?:/[\d.]+)?\))\s*$", tree.split("Number of Leaves")[0], re.M)
        results.append((labels, size, leaves, printed))
    return results


def _generated(seed: int, n: int, decimals: int) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    X = np.round(rng.normal(size=(n, 3)), decimals)
    code = (X[:, 0] + 0.7 * rng.normal(size=n) > 0).astype(int) + (X[:, 1] + 0.5 * rng.normal(size=n) > 0.8)
    return X, np.array(["a", "b", "c"])[code]


# (seed, rows, decimals): decimals=1 gives many tied values, 6 almost none
GENERATED = [(0, 300, 3), (1, 2000, 3), (2, 1500, 1), (3, 600, 6)]


def test_generated_tables_match_weka_row_by_row(tmp_path):
    cases, ours = [], []
    for seed, n, decimals in GENERATED:
        X, y = _generated(seed, n, decimals)
        cut = int(0.7 * n)
        train = write_arff(tmp_path / f"train{seed}.arff", X[:cut], y[:cut], ("a", "b", "c"))
        test = write_arff(tmp_path / f"test{seed}.arff", X[cut:], y[cut:], ("a", "b", "c"))
        Xtr, ytr, classes = read_arff(train)
        Xte, _, _ = read_arff(test)
        model = C45Classifier(class_order=classes).fit(Xtr, ytr)
        ours.append((list(model.predict(Xte)), model.tree_size_, model.n_leaves_, _leaves(model)))
        cases.append((train, test))
    weka = _weka_j48(cases)
    for (seed, n, _), mine, theirs in zip(GENERATED, ours, weka, strict=True):
        assert len(theirs[0]) == len(mine[0]) == n - int(0.7 * n)
        assert mine[1:3] == theirs[1:3], f"seed {seed}: ours size/leaves {mine[1:3]}, Weka {theirs[1:3]}"
        assert len(theirs[3]) == theirs[2]  # Weka's printed leaves were all read
        assert mine[3] == theirs[3]  # every leaf's class, instances and errors, in order
        assert mine[0] == theirs[0]


@pytest.mark.slow
def test_single_wheel_folds_match_weka(tmp_path):
    """3 folds (10-fold stratified, seed 0) of the default single-wheel table: 11.3k training rows."""
    X, y, classes, folds = single_wheel_folds(tmp_path, 3)
    cases, ours = [], []
    for k, (tr, te) in enumerate(folds):
        cases.append((write_arff(tmp_path / f"tr{k}.arff", X[tr], y[tr], classes),
                      write_arff(tmp_path / f"te{k}.arff", X[te], y[te], classes)))
        model = C45Classifier(class_order=classes).fit(X[tr], y[tr])
        ours.append((model.predict(X[te]), model.tree_size_, model.n_leaves_, _leaves(model)))
    weka = _weka_j48(cases)
    same = sum(int(np.sum(mine[0] == np.array(theirs[0]))) for mine, theirs in zip(ours, weka, strict=True))
    total = sum(len(te) for _, te in folds)
    assert same / total >= 0.995, f"{same} of {total} test rows predicted as Weka does"
    assert [len(w[3]) for w in weka] == [w[2] for w in weka]
    assert [m[1:] for m in ours] == [w[1:] for w in weka]  # sizes, leaves, every printed leaf
