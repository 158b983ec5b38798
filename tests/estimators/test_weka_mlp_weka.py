"""WekaMLPClassifier against the real Weka 3.6.14 MultilayerPerceptron (defaults), weight by weight
and row by row.

Skipped with a reason without java/javac/weka.jar (``make weka``); all Weka jobs of a test run in
one JVM (``tests/fixtures/weka/WekaBatch.java`` through ``golden.run_weka``). Each case trains both
on the same ARFF rows (the workbench reads the numbers back from the ARFF Weka reads), then
compares every trained weight (Weka prints them with ``Double.toString``, which round-trips), the
predicted class of every test row and its probability (Weka prints 3 decimals).

The weights are not bit-identical: Java's ``Math.exp`` (HotSpot's intrinsic) and the C library's
``exp`` differ in the last bit on ~0.2 % of arguments, and those differences travel through
training. Measured here they stay below 1e-12 relative after 500 epochs, far below anything that
moves a prediction.
"""

from __future__ import annotations

import re
import subprocess
from pathlib import Path

import numpy as np
import pytest

from tests.estimators._weka_tables import read_arff, single_wheel_folds, write_arff
from tests.selection._weka_checks import golden
from workbench.estimators.weka_mlp import WekaMLPClassifier

REASON = golden.java_available()
pytestmark = [pytest.mark.weka, pytest.mark.skipif(REASON is not None, reason=REASON or "")]

MLP = "weka.classifiers.functions.MultilayerPerceptron"
_NODE = re.compile(r"Sigmoid Node (\d+)\n\s+Inputs\s+Weights\n((?:[ \t]+(?:Threshold|Attrib \S+|Node \d+)[ \t]+\S+\n)+)")
_PREDICTION = re.compile(r"^\s*\d+\s+\d+:\S+\s+\d+:(\S+)\s+\+?\s*(\S+)\s*$", re.M)


def _weka(cases: list[tuple[Path, Path, tuple[str, ...]]], *, weights: bool = True) -> list[dict]:
    """Weka's trained weights (by node id) and its (class, probability) per test row, per case."""
    jobs = []
    for i, (train, test, options) in enumerate(cases):
        if weights:
            jobs.append((f"{i}|model", "classifier", MLP, "-t", str(train), "-T", str(test), *options))
        jobs.append((f"{i}|pred", "classifier", MLP, "-t", str(train), "-T", str(test), "-p", "0", *options))
    try:
        out = golden.run_weka(jobs)
    except subprocess.CalledProcessError as exc:
        pytest.fail(f"Weka could not run: {exc.stderr[-2000:]}")
    results = []
    for i in range(len(cases)):
        nodes = {}
        if weights:
            nodes = {int(k): [float(line.split()[-1]) for line in block.strip().splitlines()]
                     for k, block in _NODE.findall(out[f"{i}|model"])}
        predictions = _PREDICTION.findall(out[f"{i}|pred"])
        results.append({"weights": nodes, "labels": [p[0] for p in predictions],
                        "proba": np.array([float(p[1]) for p in predictions])})
    return results


def _ours_by_node(model: WekaMLPClassifier) -> dict[int, list[float]]:
    """Our weights under Weka's node ids: outputs 0..K-1, then the hidden units."""
    k = len(model.classes_)
    nodes = {c: list(model.output_weights_[c]) for c in range(k)}
    return nodes | {k + h: list(w) for h, w in enumerate(model.hidden_weights_)}


def _generated(seed: int, n: int, n_features: int) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    X = np.round(rng.normal(size=(n, n_features)) * rng.uniform(0.5, 20, n_features), 3)
    score = X[:, 0] / np.std(X[:, 0]) + 0.7 * rng.normal(size=n)
    code = (score > 0).astype(int) + (X[:, 1] / np.std(X[:, 1]) + 0.5 * rng.normal(size=n) > 0.8)
    return X, code


# (seed, rows, features, class names in declared order, Weka options)
GENERATED = [
    (0, 300, 3, ("b", "a", "c"), ()),
    (1, 900, 4, ("low", "moderate", "high"), ()),
    (2, 400, 2, ("x", "y", "z"), ("-S", "7")),
    (3, 500, 5, ("p", "q", "r"), ("-N", "40", "-L", "0.1", "-M", "0.5", "-H", "4")),
    (4, 300, 3, ("b", "a", "c"), ("-N", "1")),
]


def _model_for(options: tuple[str, ...], classes: tuple[str, ...]) -> WekaMLPClassifier:
    flags = dict(zip(options[::2], options[1::2], strict=True))
    hidden = flags.get("-H", "a")
    return WekaMLPClassifier(learning_rate=float(flags.get("-L", 0.3)), momentum=float(flags.get("-M", 0.2)),
                             n_epochs=int(flags.get("-N", 500)), random_state=int(flags.get("-S", 0)),
                             hidden=int(hidden) if hidden.isdigit() else hidden, class_order=classes)


def test_generated_tables_match_weka_weight_by_weight(tmp_path):
    cases, ours = [], []
    for seed, n, p, names, options in GENERATED:
        X, code = _generated(seed, n, p)
        y = np.array(names)[code]
        cut = int(0.7 * n)
        train = write_arff(tmp_path / f"train{seed}.arff", X[:cut], y[:cut], names)
        test = write_arff(tmp_path / f"test{seed}.arff", X[cut:], y[cut:], names)
        Xtr, ytr, classes = read_arff(train)
        Xte, _, _ = read_arff(test)
        model = _model_for(options, classes).fit(Xtr, ytr)
        ours.append((model, Xte))
        cases.append((train, test, options))
    weka = _weka(cases)
    for (seed, n, _, _, options), (model, Xte), theirs in zip(GENERATED, ours, weka, strict=True):
        mine = _ours_by_node(model)
        assert sorted(theirs["weights"]) == sorted(mine), f"seed {seed}: Weka's nodes {sorted(theirs['weights'])}"
        for node, w in theirs["weights"].items():
            np.testing.assert_allclose(mine[node], w, rtol=1e-12, atol=1e-14, err_msg=f"seed {seed} node {node}")
        assert len(theirs["labels"]) == len(Xte) == n - int(0.7 * n)
        assert list(model.predict(Xte)) == theirs["labels"], f"seed {seed} {options}"
        proba = model.predict_proba(Xte).max(axis=1)
        assert np.max(np.abs(proba - theirs["proba"])) <= 0.0005 + 1e-12


def test_one_epoch_is_bit_for_bit_where_exp_agrees(tmp_path):
    """One epoch on 20 rows: the only rounding that can differ is exp's, so nearly every weight is equal."""
    X, code = _generated(5, 20, 2)
    y = np.array(["a", "b", "c"])[code]
    train = write_arff(tmp_path / "train.arff", X, y, ("a", "b", "c"))
    Xtr, ytr, classes = read_arff(train)
    (theirs,) = _weka([(train, train, ("-N", "1"))])
    mine = _ours_by_node(WekaMLPClassifier(n_epochs=1, class_order=classes).fit(Xtr, ytr))
    flat_mine = np.concatenate([mine[k] for k in sorted(mine)])
    flat_weka = np.concatenate([theirs["weights"][k] for k in sorted(mine)])
    assert np.mean(flat_mine == flat_weka) >= 0.8
    np.testing.assert_allclose(flat_mine, flat_weka, rtol=1e-14, atol=1e-17)


@pytest.mark.slow
def test_single_wheel_folds_match_weka(tmp_path):
    """2 folds (10-fold stratified, seed 0) of the default single-wheel table: 11.3k training rows, 500 epochs."""
    X, y, classes, folds = single_wheel_folds(tmp_path, 2)
    cases, ours = [], []
    for k, (tr, te) in enumerate(folds):
        cases.append((write_arff(tmp_path / f"tr{k}.arff", X[tr], y[tr], classes),
                      write_arff(tmp_path / f"te{k}.arff", X[te], y[te], classes), ()))
        ours.append(WekaMLPClassifier(class_order=classes).fit(X[tr], y[tr]))
    weka = _weka(cases)
    for (_, te), model, theirs in zip(folds, ours, weka, strict=True):
        mine = _ours_by_node(model)
        for node, w in theirs["weights"].items():
            np.testing.assert_allclose(mine[node], w, rtol=1e-9, atol=1e-11, err_msg=f"node {node}")
        labels = model.predict(X[te])
        assert np.mean(labels == np.array(theirs["labels"])) >= 0.999
        assert abs(np.mean(labels == y[te]) - np.mean(np.array(theirs["labels"]) == y[te])) <= 0.001
