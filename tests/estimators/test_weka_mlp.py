"""WekaMLPClassifier and its parts, by hand: java.util.Random against the JDK's numbers, Weka's row
shuffle and weight-drawing order, one back-propagation step worked out on paper, the
normalisation, Weka's distribution, the reset on divergence, and scikit-learn's estimator checks.
The comparison with the real Weka is tests/estimators/test_weka_mlp_weka.py."""

from __future__ import annotations

import math
import shutil
import subprocess

import numpy as np
import pytest
from sklearn.utils.estimator_checks import parametrize_with_checks

from workbench.estimators.java_random import JavaRandom
from workbench.estimators.weka_mlp import WekaMLPClassifier, _initial_weights
from workbench.estimators.weka_mlp_kernel import outputs, train

#: Printed by OpenJDK 17 for ``new Random(seed)``: three nextDouble(), then nextInt(bound) for
#: the bounds below (the program is JAVA_PROGRAM; test_java_random_matches_the_installed_jdk reruns it).
BOUNDS = (1, 2, 3, 7, 10, 16, 100, 1000, 12576, 1 << 30, 1500000000, 2147483647)
JAVA_OUTPUT = {
    0: ((0.730967787376657, 0.24053641567148587, 0.6374174253501083),
        (0, 0, 0, 2, 7, 4, 73, 262, 23, 1055294422, 49567875, 2021317241)),
    1: ((0.7308781907032909, 0.41008081149220166, 0.20771484130971707),
        (0, 1, 1, 6, 9, 2, 17, 263, 10746, 594930617, 1046012189, 852925376)),
    42: ((0.7275636800328681, 0.6832234717598454, 0.30871945533265976),
         (0, 1, 1, 3, 2, 7, 76, 292, 10940, 741339016, 995688456, 1636576170)),
    -7: ((0.2691218093260761, 0.6731811902798038, 0.5214896372918163),
         (0, 0, 0, 6, 7, 8, 26, 195, 33, 587971911, 1260374052, 272470848)),
}
JAVA_PROGRAM = """import java.util.Random;
public class R { public static void main(String[] a) { for (String s : a) { Random r = new Random(Long.parseLong(s));
  StringBuilder b = new StringBuilder(s);
  for (int i = 0; i < 3; i++) b.append(' ').append(Double.toString(r.nextDouble()));
  for (int bound : new int[]{BOUNDS}) b.append(' ').append(r.nextInt(bound));
  System.out.println(b); } } }
""".replace("BOUNDS", ", ".join(map(str, BOUNDS)))


def _ours(seed: int) -> tuple[tuple[float, ...], tuple[int, ...]]:
    r = JavaRandom(seed)
    return tuple(r.next_double() for _ in range(3)), tuple(r.next_int(b) for b in BOUNDS)


@pytest.mark.parametrize("seed", sorted(JAVA_OUTPUT))
def test_java_random_reproduces_the_jdk_sequence(seed):
    assert _ours(seed) == JAVA_OUTPUT[seed]


@pytest.mark.skipif(shutil.which("javac") is None or shutil.which("java") is None, reason="no JDK (make weka)")
def test_java_random_matches_the_installed_jdk(tmp_path):
    (tmp_path / "R.java").write_text(JAVA_PROGRAM)
    subprocess.run(["javac", "R.java"], cwd=tmp_path, check=True, capture_output=True)
    seeds = [0, 5, 99991, -123456789012, 2**40 + 3]
    run = subprocess.run(["java", "R", *map(str, seeds)], cwd=tmp_path, check=True, capture_output=True, text=True)
    for seed, line in zip(seeds, run.stdout.splitlines(), strict=True):
        fields = line.split()
        doubles, ints = _ours(seed)
        assert [float(v) for v in fields[1:4]] == list(doubles)  # Double.toString round-trips exactly
        assert [int(v) for v in fields[4:]] == list(ints)


def test_shuffle_is_wekas_randomize():
    # Java: for (j = 9; j > 0; j--) swap(j, random.nextInt(j + 1)), then one nextDouble()
    r = JavaRandom(0)
    assert r.shuffle_order(10).tolist() == [4, 8, 9, 6, 3, 5, 2, 1, 7, 0]
    assert r.next_double() == 0.7815346320453048
    assert JavaRandom(3).shuffle_order(10).tolist() == [6, 5, 1, 3, 8, 7, 9, 0, 2, 4]


def test_next_int_rejects_the_biased_tail_and_a_bad_bound():
    with pytest.raises(ValueError, match="bound must be positive"):
        JavaRandom(0).next_int(0)
    # bound 1500000000: next(31) values >= 2 * bound... are redrawn; the JDK agrees (BOUNDS above)
    assert all(0 <= JavaRandom(s).next_int(1_500_000_000) < 1_500_000_000 for s in range(50))


def test_initial_weights_follow_wekas_drawing_order():
    draws = JavaRandom(7)
    expected = [draws.next_double() * 0.1 - 0.05 for _ in range(3 + 2 + 4 * 2 + 2 * 3)]
    w_hidden, w_out = _initial_weights(JavaRandom(7), n_in=4, n_hidden=2, n_classes=3)
    got = list(w_out[:, 0]) + list(w_hidden[:, 0])  # output biases, then hidden biases
    got += [w_hidden[h, a + 1] for a in range(4) for h in range(2)]  # input by input
    got += [w_out[c, h + 1] for h in range(2) for c in range(3)]  # hidden unit by hidden unit
    assert got == expected
    assert np.all(np.abs(got) <= 0.05)


def test_one_backprop_step_by_hand():
    """2 inputs, 1 hidden unit, 2 classes, all weights 0: every unit outputs sigmoid(0) = 1/2.

    Output errors: class 0 (the row's) (1 - 1/2) * 1/2 * 1/2 = 1/8, class 1 -1/8; the hidden
    error is 0 (its output weights are 0). Updates at rate 0.3: output biases +-0.3/8, output
    weights +-0.3/8 * 1/2; the hidden unit does not move. Then a second row (class 1, same x):
    the momentum term 0.2 * previous change joins each change."""
    X = np.array([[0.5, -1.0]])
    w_hidden, w_out = np.zeros((1, 3)), np.zeros((2, 2))
    assert train(X, np.array([0]), w_hidden, w_out, 0.3, 0.2, 1, False)
    assert w_out.tolist() == [[0.3 / 8, 0.3 / 16], [-0.3 / 8, -0.3 / 16]]
    assert w_hidden.tolist() == [[0.0, 0.0, 0.0]]

    def s(v):
        return 1 / (1 + math.exp(-v))

    w_hidden, w_out = np.zeros((1, 3)), np.zeros((2, 2))
    assert train(np.vstack([X, X]), np.array([0, 1]), w_hidden, w_out, 0.3, 0.2, 1, False)
    prev = [[0.3 / 8, 0.3 / 16], [-0.3 / 8, -0.3 / 16]]  # the first row's changes (= its weights)
    o = [s(prev[c][0] + 0.5 * prev[c][1]) for c in range(2)]  # hidden output is still 1/2
    err = [(t - oc) * oc * (1 - oc) for t, oc in zip((0.0, 1.0), o, strict=True)]
    err_h = (err[0] * prev[0][1] + err[1] * prev[1][1]) * 0.25
    for c in range(2):
        assert w_out[c, 0] == pytest.approx(prev[c][0] + 0.3 * err[c] + 0.2 * prev[c][0], rel=1e-14)
        assert w_out[c, 1] == pytest.approx(prev[c][1] + 0.3 * err[c] * 0.5 + 0.2 * prev[c][1], rel=1e-14)
    assert w_hidden[0].tolist() == pytest.approx([0.3 * err_h, 0.3 * err_h * 0.5, -0.3 * err_h], rel=1e-14)
    assert err_h != 0


def test_a_nan_output_is_reported_as_divergence():
    X = np.array([[0.5, -1.0]])
    assert not train(X, np.array([0]), np.array([[np.nan, 0.0, 0.0]]), np.zeros((2, 2)), 0.3, 0.2, 1, False)
    # infinite weights alone are no divergence: the outputs saturate at 0 or 1
    assert train(X, np.array([0]), np.array([[np.inf, 0.0, 0.0]]), np.zeros((2, 2)), 0.3, 0.2, 1, False)


def test_sigmoid_clamps_below_minus_45():
    """Below -45 a unit outputs exactly 0 (1 / (1 + e^50) would be 2e-22); an output weight of 1e30 shows it."""
    w_hidden = np.array([[-50.0, 0.0], [-44.0, 0.0]])
    w_out = np.array([[0.0, 1e30, 0.0], [0.0, 0.0, 1e30]])
    values = outputs(np.array([[0.0]]), w_hidden, w_out)
    assert values[0, 0] == 0.5  # the hidden unit at -50 gave exactly 0
    assert values[0, 1] == 1.0  # at -44 it gave 1 / (1 + e^44) > 0, times 1e30: far above 45


def test_normalisation_is_wekas():
    X = np.array([[0.0, 5.0, 1.0], [4.0, 5.0, np.nan], [2.0, 5.0, 3.0]])
    m = WekaMLPClassifier(n_epochs=1).fit(X, ["a", "b", "a"])
    assert m.attribute_base_.tolist() == [2.0, 5.0, 2.0]
    assert m.attribute_range_.tolist() == [2.0, 0.0, 1.0]
    # (x - base) / range; a constant column: x - base; NaN (missing) enters as 0
    assert m._normalised(np.array([[4.0, 6.0, np.nan]])).tolist() == [[1.0, 1.0, 0.0]]
    assert np.isfinite(m.predict_proba(np.array([[np.nan, np.nan, np.nan]]))).all()


def test_distribution_is_outputs_over_their_sum_and_zero_r_when_all_zero():
    rng = np.random.default_rng(0)
    X = rng.normal(size=(60, 2))
    y = np.where(X[:, 0] > 0, "hi", "lo")
    m = WekaMLPClassifier(n_epochs=50).fit(X, y)
    values = m.output_values(X)
    np.testing.assert_allclose(m.predict_proba(X), values / values.sum(axis=1, keepdims=True), rtol=1e-15)
    assert (m.predict(X) == y).mean() > 0.9
    m.output_weights_ = np.full_like(m.output_weights_, -100.0)  # every output clamps to 0
    n_hi = int(np.sum(y == "hi"))
    np.testing.assert_allclose(m.predict_proba(X[:2]), [[(n_hi + 1) / 62, (60 - n_hi + 1) / 62]] * 2)


def test_class_order_decides_the_output_units():
    rng = np.random.default_rng(1)
    X = rng.normal(size=(80, 3))
    y = np.array(["low", "moderate", "high"])[np.digitize(X[:, 0], [-0.5, 0.5])]
    declared = WekaMLPClassifier(n_epochs=30, class_order=("low", "moderate", "high")).fit(X, y)
    assert declared.classes_.tolist() == ["low", "moderate", "high"]
    assert declared.output_weights_.shape == (3, (3 + 3) // 2 + 1)
    sorted_ = WekaMLPClassifier(n_epochs=30).fit(X, y)
    assert sorted_.classes_.tolist() == ["high", "low", "moderate"]
    assert not np.allclose(declared.hidden_weights_, sorted_.hidden_weights_)  # other draws per unit


def test_same_seed_same_network_other_seed_other_network():
    rng = np.random.default_rng(2)
    X, y = rng.normal(size=(50, 2)), rng.integers(0, 2, 50)
    a, b = (WekaMLPClassifier(n_epochs=5, random_state=s).fit(X, y) for s in (3, 3))
    assert np.array_equal(a.hidden_weights_, b.hidden_weights_)
    c = WekaMLPClassifier(n_epochs=5, random_state=4).fit(X, y)
    assert not np.array_equal(a.hidden_weights_, c.hidden_weights_)


def test_divergence_restarts_with_half_the_rate_or_refuses(monkeypatch):
    """Weka restarts from the seed with half the rate when an epoch's error is inf/NaN (-R: gives up)."""
    import workbench.estimators.weka_mlp as module

    rng = np.random.default_rng(3)
    X, y = rng.normal(size=(40, 2)), rng.integers(0, 2, 40)
    calls = []

    real = module.train
    monkeypatch.setattr(module, "train", lambda *a: (calls.append(a[4]), real(*a))[1] and len(calls) > 1)
    m = WekaMLPClassifier(n_epochs=20).fit(X, y)
    assert calls == [0.3, 0.15] and m.learning_rate_ == 0.15
    monkeypatch.setattr(module, "train", real)
    fresh = WekaMLPClassifier(n_epochs=20, learning_rate=0.15).fit(X, y)
    assert np.array_equal(m.hidden_weights_, fresh.hidden_weights_)  # restarted from the seed, not continued
    monkeypatch.setattr(module, "train", lambda *a: False)
    with pytest.raises(ValueError, match="cannot train"):
        WekaMLPClassifier(reset=False).fit(X, y)
    with pytest.raises(ValueError, match="learning rate got too small"):
        WekaMLPClassifier().fit(X, y)


@pytest.mark.parametrize(("param", "value", "match"), [
    ("learning_rate", 0, "'learning_rate' parameter of WekaMLPClassifier must be a float in the range \\(0.0, inf\\)"),
    ("learning_rate", float("inf"), "'learning_rate' parameter of WekaMLPClassifier must be a float in the range"),
    ("momentum", 1.0, "'momentum' parameter of WekaMLPClassifier must be a float in the range \\[0.0, 1.0\\)"),
    ("n_epochs", 0, "'n_epochs' parameter of WekaMLPClassifier must be an int in the range \\[1, inf\\)"),
    ("hidden", "x", "'hidden' parameter of WekaMLPClassifier must be a str among"),
    ("hidden", 0, "'hidden' parameter of WekaMLPClassifier must be a str among"),
    ("random_state", None, "'random_state' parameter of WekaMLPClassifier must be an int"),
])
def test_bad_parameters_are_named(param, value, match):
    with pytest.raises(ValueError, match=match):
        WekaMLPClassifier(**{param: value}).fit(np.zeros((4, 1)), [0, 1, 0, 1])


def test_a_study_file_value_is_refused_before_any_fit():
    from workbench.evaluation.models import param_problem

    assert param_problem("weka_mlp", {"n_epochs": 100, "hidden": 4}) is None
    assert "'momentum' parameter" in param_problem("weka_mlp", {"momentum": 2})
    assert "not a parameter of WekaMLPClassifier" in param_problem("weka_mlp", {"epochs": 100})


def test_hidden_wildcards():
    X, y = np.random.default_rng(4).normal(size=(30, 5)), np.arange(30) % 3
    sizes = {h: WekaMLPClassifier(hidden=h, n_epochs=1).fit(X, y).hidden_weights_.shape for h in ("a", "i", "o", "t", 2)}
    assert sizes == {"a": (4, 6), "i": (5, 6), "o": (3, 6), "t": (8, 6), 2: (2, 6)}


def test_non_numeric_column_is_refused_by_name():
    import pandas as pd

    frame = pd.DataFrame({"x": [1.0, 2.0], "terrain": ["sand", "clay"]})
    with pytest.raises(ValueError, match="column 'terrain'"):
        WekaMLPClassifier().fit(frame, [0, 1])


@parametrize_with_checks([WekaMLPClassifier(n_epochs=100)])
def test_sklearn_compatible(estimator, check):
    check(estimator)
