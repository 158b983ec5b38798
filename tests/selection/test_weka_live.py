"""Parity with the installed Weka 3.6.14, run live (skipped with a reason without java/weka.jar).

``make weka`` installs Debian's ``weka`` where apt is available. All jobs of the fixture suite
(tests/fixtures/weka/golden.py) run in one JVM per session; the same checks as
test_weka_fixtures.py then compare the workbench with what Weka printed just now, so a fixture
file that drifted from Weka, or a Weka that is not the one the fixtures came from, shows here.
"""

import subprocess

import numpy as np
import pandas as pd
import pytest

from tests.selection import _weka_checks as checks
from tests.selection._weka_checks import ONE_R_EVAL, golden, tables
from workbench.estimators import OneRClassifier, ZeroRClassifier

REASON = golden.java_available()
pytestmark = [pytest.mark.weka, pytest.mark.skipif(REASON is not None, reason=REASON or "")]

# Hand-made cases (issue 18): (name, declared classes, x values, classes, -B)
HAND_CASES = [
    ("small_joins_next", ("a", "b", "c"), [1, 2, 3, 4], "ccbc", 2),
    ("one_value_tie", ("a", "b"), [1, 1, 1, 1], "abab", 6),
    ("declared_tie", ("b", "a"), [1, 2, 2, 2], "abab", 2),
    ("missing_branch", ("a", "b"), [1, 1, 1, 2, 2, 2, 3, 3, None, None, None], "aababbbbbab", 2),
    ("zero_r_tie", ("high", "low", "moderate"), [1, 2, 3, 4, 5, 6], ["moderate", "low"] * 3, 1),
    ("zero_r_tie_unsorted", ("moderate", "low", "high"), [1, 2, 3, 4, 5, 6], ["low", "moderate"] * 3, 1),
]


def _hand_arff(classes, xs, ys) -> str:
    rows = [("?" if x is None else repr(float(x))) + f",{c}" for x, c in zip(xs, ys, strict=True)]
    return "@relation hand\n@attribute x numeric\n@attribute class {" + ",".join(classes) + "}\n@data\n" + (
        "\n".join(rows) + "\n")


@pytest.fixture(scope="session")
def live(tmp_path_factory) -> dict[str, str]:
    """Every Weka job, run once on the installed Weka."""
    tmp = tmp_path_factory.mktemp("weka_live")
    jobs = []
    for name in tables.TABLES:
        path = tmp / f"{name}.arff"
        path.write_text(tables.load(name).arff())
        jobs += golden.table_jobs(name, path)
    jobs += golden.ttest_jobs({case: golden.WEKA_DIR / f"ttest_{case}.arff" for case in golden.TTEST_CASES})
    for name, classes, xs, ys, bucket in HAND_CASES:
        path = tmp / f"hand_{name}.arff"
        path.write_text(_hand_arff(classes, xs, ys))
        for kind in ("OneR", "ZeroR"):
            jobs.append((f"hand|{name}|{kind}", "classifier", f"weka.classifiers.rules.{kind}", *(
                ("-B", str(bucket)) if kind == "OneR" else ()), "-no-cv", "-t", str(path)))
    try:
        return golden.run_weka(jobs)
    except subprocess.CalledProcessError as exc:  # a broken Weka install: fail, with Java's words
        pytest.fail(f"Weka could not run: {exc.stderr[-2000:]}")


def test_weka_is_the_fixture_version(live):
    assert golden.WEKA_JAR.resolve().name == golden.load_outputs_meta()["weka"]
    assert not [k for k, v in live.items() if v.startswith("ERROR")]


def test_committed_fixtures_are_what_weka_prints(live):
    committed = golden.load_outputs()
    differing = sorted(k for k in committed if committed[k].replace("TABLES", "") != _strip_paths(live[k]))
    assert not differing


def _strip_paths(text: str) -> str:
    import re

    return re.sub(r"/\S*/weka_live\d*", "", text)


@pytest.mark.parametrize("bucket", golden.BUCKETS)
@pytest.mark.parametrize("name", tables.TABLES)
def test_one_r_rule_and_counts(live, name, bucket):
    checks.check_one_r(live, name, bucket)


@pytest.mark.parametrize("name", tables.TABLES)
def test_zero_r_class(live, name):
    checks.check_zero_r(live, name)


@pytest.mark.parametrize("variant", list(ONE_R_EVAL))
@pytest.mark.parametrize("name", tables.TABLES)
def test_one_r_attribute_eval(live, name, variant):
    checks.check_one_r_eval(live, name, variant)


@pytest.mark.parametrize("missing", ["merge", "separate"])
@pytest.mark.parametrize("name", tables.TABLES)
def test_info_gain(live, name, missing):
    checks.check_info_gain(live, name, missing)


@pytest.mark.parametrize("better_encoding", [False, True])
@pytest.mark.parametrize("name", tables.TABLES)
def test_mdl_cut_points(live, name, better_encoding):
    checks.check_discretize(live, name, better_encoding)


@pytest.mark.parametrize("case", golden.TTEST_CASES)
def test_corrected_ttest(live, case):
    checks.check_ttest(live, case)


@pytest.mark.parametrize(("name", "classes", "xs", "ys", "bucket"), HAND_CASES, ids=[c[0] for c in HAND_CASES])
def test_hand_cases(live, name, classes, xs, ys, bucket):
    X = pd.DataFrame({"x": [np.nan if x is None else x for x in xs]}, dtype=float)
    y = np.array(list(ys), dtype=object)
    rule = OneRClassifier(min_bucket_size=bucket, class_order=classes).fit(X, y).rule_
    assert str(rule) == golden.one_r_rule(live[f"hand|{name}|OneR"])
    zero_r = ZeroRClassifier(class_order=classes).fit(X, y)
    assert zero_r.majority_class_ == golden.zero_r_class(live[f"hand|{name}|ZeroR"])
