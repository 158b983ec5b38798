"""The stage -> report section link is an explicit registry of objects, complete for the built-in stages."""

from __future__ import annotations

import sys
import types
import typing

from workbench.report.build import _stage_section
from workbench.report.sections import SECTIONS, STAGE_SECTIONS, find_section
from workbench.stages import REGISTRY


def test_every_registered_stage_with_a_result_has_its_section():
    missing = [name for name, spec in REGISTRY.items() if spec.section not in SECTIONS]
    assert not missing, f"stages without a registered report section: {missing}"
    assert {spec.name for spec, _ in STAGE_SECTIONS} == set(REGISTRY)
    for spec, _ in STAGE_SECTIONS:  # the registry holds the very stage objects the runner runs
        assert REGISTRY[spec.name] is spec


def test_each_section_renders_its_stages_result_type():
    unannotated = []
    for spec, fn in STAGE_SECTIONS:
        assert callable(fn) and not isinstance(fn, str)
        hints = typing.get_type_hints(fn)
        first = next(iter(hints.keys() - {"rc", "return"}), None)
        if first is None:
            unannotated.append(spec.name)
            continue
        assert hints[first] is spec.result_type, (spec.name, hints[first], spec.result_type)
    assert set(unannotated) <= {"regression_vs_classification"}  # its info(result, rc) is not annotated yet


def test_the_lookup_is_not_by_module_name(monkeypatch):
    fake = types.ModuleType("workbench.report.sections.fake_stage")
    fake.info = lambda result, rc: None
    monkeypatch.setitem(sys.modules, fake.__name__, fake)
    assert find_section("fake_stage") is None  # a module of that name is not a registered section
    assert find_section("tuning") is SECTIONS["tuning"]
    assert find_section("../tuning") is None


def test_a_stage_without_a_section_shows_a_warning_block():
    section = _stage_section("first", None, None, find_section("first"), strict=False)
    assert "no report section is registered" in section.blocks[0].text
