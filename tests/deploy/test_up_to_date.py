"""The warm run-all keeps a model file written from the same decision, data, key and code."""

from __future__ import annotations

from types import SimpleNamespace

from workbench.deploy import up_to_date

MANIFEST = {"data": {"key": "d1"}, "stages": [{"name": "eda", "key": "e1"}, {"name": "decision", "key": "k1"}]}
CONFIG = SimpleNamespace(name="toy", data={"source": "table", "path": "toy.csv"})


def test_no_decision_stage_has_no_stamp():
    assert up_to_date.model_stamp(CONFIG, {"stages": [{"name": "eda", "key": "e1"}]}, None) is None
    assert not up_to_date.is_current(__file__, None)


def test_stamp_changes_with_decision_data_key_and_study():
    base = up_to_date.model_stamp(CONFIG, MANIFEST, None)
    assert base == up_to_date.model_stamp(CONFIG, dict(MANIFEST), None)
    other_decision = {**MANIFEST, "stages": [{"name": "decision", "key": "k2"}]}
    assert up_to_date.model_stamp(CONFIG, other_decision, None) != base
    assert up_to_date.model_stamp(CONFIG, {**MANIFEST, "data": {"key": "d2"}}, None) != base
    assert up_to_date.model_stamp(CONFIG, MANIFEST, b"k" * 32) != base
    assert up_to_date.model_stamp(CONFIG, MANIFEST, b"k" * 32) != up_to_date.model_stamp(CONFIG, MANIFEST, b"j" * 32)
    assert up_to_date.model_stamp(SimpleNamespace(name="other", data=CONFIG.data), MANIFEST, None) != base


def test_file_is_current_only_with_its_stamp_and_unchanged(tmp_path):
    model = tmp_path / "model.wbm"
    stamp = up_to_date.model_stamp(CONFIG, MANIFEST, None)
    assert not up_to_date.is_current(model, stamp)  # no file
    model.write_bytes(b"payload")
    assert not up_to_date.is_current(model, stamp)  # no stamp written
    up_to_date.record(model, stamp)
    assert up_to_date.stamp_path(model).name == "model.wbm.stamp.json"
    assert up_to_date.is_current(model, stamp)
    assert not up_to_date.is_current(model, up_to_date.model_stamp(CONFIG, {**MANIFEST, "data": {"key": "x"}}, None))
    model.write_bytes(b"edited by hand")
    assert not up_to_date.is_current(model, stamp)
    up_to_date.stamp_path(model).write_text("{not json")
    assert not up_to_date.is_current(model, stamp)
