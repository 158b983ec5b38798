"""Parity with Weka 3.6.14 on its committed outputs (tests/fixtures/weka/weka_outputs.json).

Always runs (no Java needed). The same checks run against the installed Weka in test_weka_live.py.
"""

import pytest

from tests.selection import _weka_checks as checks
from tests.selection._weka_checks import ONE_R_EVAL, golden, tables

OUTPUTS = golden.load_outputs()


def test_fixtures_cover_every_table_and_job():
    keys = {job[0] for name in tables.TABLES for job in golden.table_jobs(name, golden.WEKA_DIR / "x.arff")}
    keys |= {job[0] for job in golden.ttest_jobs({c: golden.WEKA_DIR for c in golden.TTEST_CASES})}
    assert keys == set(OUTPUTS)
    assert not [k for k, v in OUTPUTS.items() if v.startswith("ERROR")]
    assert len(tables.TABLES) >= 8


@pytest.mark.parametrize("bucket", golden.BUCKETS)
@pytest.mark.parametrize("name", tables.TABLES)
def test_one_r_rule_and_counts(name, bucket):
    checks.check_one_r(OUTPUTS, name, bucket)


@pytest.mark.parametrize("name", tables.TABLES)
def test_zero_r_class(name):
    checks.check_zero_r(OUTPUTS, name)


@pytest.mark.parametrize("variant", list(ONE_R_EVAL))
@pytest.mark.parametrize("name", tables.TABLES)
def test_one_r_attribute_eval(name, variant):
    checks.check_one_r_eval(OUTPUTS, name, variant)


@pytest.mark.parametrize("missing", ["merge", "separate"])
@pytest.mark.parametrize("name", tables.TABLES)
def test_info_gain(name, missing):
    checks.check_info_gain(OUTPUTS, name, missing)


@pytest.mark.parametrize("better_encoding", [False, True])
@pytest.mark.parametrize("name", tables.TABLES)
def test_mdl_cut_points(name, better_encoding):
    checks.check_discretize(OUTPUTS, name, better_encoding)


@pytest.mark.parametrize("case", golden.TTEST_CASES)
def test_corrected_ttest(case):
    checks.check_ttest(OUTPUTS, case)
