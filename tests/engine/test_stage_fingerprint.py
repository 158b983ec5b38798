"""Per-stage cache keys: a stage's key follows its own code closure and the data files it reads."""

from __future__ import annotations

import dataclasses
import importlib
import sys
import textwrap

import pytest

from tests.conftest import make_toy_dataset
from workbench.engine.fingerprint import code_closure, code_fingerprint
from workbench.engine.runner import stage_keys
from workbench.evaluation.calibration import PAPER_FIGURES
from workbench.stages import REGISTRY
from workbench.study import parse_study, run_study


def _write(path, text):
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(textwrap.dedent(text))


def test_closure_follows_imports_inside_functions_and_relative_ones(tmp_path):
    pkg = tmp_path / "pkgx"
    _write(pkg / "__init__.py", "")
    _write(pkg / "a.py", "def f():\n    from pkgx.b import g\n    return g()\n")
    _write(pkg / "b.py", "from .sub import h\ndef g():\n    return h()\n")
    _write(pkg / "sub" / "__init__.py", "from pkgx.sub.deep import h\n")
    _write(pkg / "sub" / "deep.py", "def h():\n    return 1\n")
    _write(pkg / "c.py", "import os\n")
    names = {p.relative_to(pkg).as_posix() for p in code_closure("pkgx.a", root=pkg)}
    assert names == {"a.py", "b.py", "sub/__init__.py", "sub/deep.py"}
    assert {p.name for p in code_closure("pkgx.c", root=pkg)} == {"c.py"}


def test_real_stage_closures_are_not_the_whole_package():
    eda_paths = code_closure("workbench.stages.eda")
    eda = {p.name for p in eda_paths}
    assert "eda.py" in eda and not any(p.parent.name == "tuning" for p in eda_paths) and "one_r.py" not in eda
    tuning = {p.name for p in code_closure("workbench.stages.tuning.stage")}  # the tuning package's stage module
    assert {"stage.py", "search.py", "sweep.py", "space.py", "cross_validation.py"} <= tuning and "eda.py" not in tuning


TOY = '''
from workbench.engine.stage import StageParams, stage

class P(StageParams):
    pass

@stage("{name}", version=1, params=P, reads={reads})
def {name}(ctx, params: P{inputs}):
    """Toy stage {tag}."""
    return {{"n": len(ctx.dataset.frame){plus}}}

STAGE = {name}
'''


def _toy_registry(root, tag_a="a", tag_b="b", reads="()"):
    _write(root / "toystages" / "__init__.py", "")
    _write(root / "toystages" / "s_first.py", TOY.format(name="first", inputs="", plus="", tag=tag_a, reads=reads))
    _write(root / "toystages" / "s_second.py",
           TOY.format(name="second", inputs=", *, first", plus=" + first['n']", tag=tag_b, reads="()"))
    code_fingerprint.cache_clear()
    mods = [importlib.reload(importlib.import_module(f"toystages.{m}")) for m in ("s_first", "s_second")]
    return {m.STAGE.name: m.STAGE for m in mods}


@pytest.fixture
def toy_path(tmp_path, monkeypatch):
    monkeypatch.syspath_prepend(str(tmp_path))
    yield tmp_path
    for name in [m for m in sys.modules if m.startswith("toystages")]:
        del sys.modules[name]
    code_fingerprint.cache_clear()


def _config(registry):
    raw = {"name": "toy", "seed": 1, "data": {"source": "table", "path": "toy.csv", "target": "slip_class"},
           "splits": {"protocol": "repeated_kfold", "n_splits": 3, "n_repeats": 1},
           "executor": {"backend": "joblib", "n_jobs": 1}, "stages": {"first": {}, "second": {}}}
    return parse_study(raw, "toy.yaml", registry)


def _hits(registry, workdir, ds):
    out = run_study(_config(registry), registry=registry, workdir=workdir, dataset=ds)
    return {r.name: r.cache_hit for r in out.records}


def test_editing_one_stage_reruns_it_and_its_dependants_only(toy_path):
    ds, work = make_toy_dataset(), toy_path / "work"
    assert _hits(_toy_registry(toy_path), work, ds) == {"first": False, "second": False}
    assert _hits(_toy_registry(toy_path), work, ds) == {"first": True, "second": True}
    assert _hits(_toy_registry(toy_path, tag_b="b edited"), work, ds) == {"first": True, "second": False}
    assert _hits(_toy_registry(toy_path, tag_a="a edited", tag_b="b edited"), work, ds) == {
        "first": False, "second": False}


def test_editing_a_data_file_a_stage_reads_reruns_it(toy_path):
    ds, work = make_toy_dataset(), toy_path / "work"
    table = toy_path / "figures.csv"
    table.write_text("quantity,paper\nx,1\n")
    reads = f"({str(table)!r},)"
    assert _hits(_toy_registry(toy_path, reads=reads), work, ds) == {"first": False, "second": False}
    assert _hits(_toy_registry(toy_path, reads=reads), work, ds) == {"first": True, "second": True}
    table.write_text("quantity,paper\nx,2\n")
    assert _hits(_toy_registry(toy_path, reads=reads), work, ds) == {"first": False, "second": False}


def test_calibration_key_covers_the_paper_figures_file(tmp_path):
    assert PAPER_FIGURES in REGISTRY["calibration"].reads
    copy = tmp_path / "paper_figures.csv"
    copy.write_bytes(PAPER_FIGURES.read_bytes())
    registry = dict(REGISTRY, calibration=dataclasses.replace(REGISTRY["calibration"], reads=(copy,)))
    raw = {"name": "cal", "data": {"source": "simulated_single_wheel", "runs": 2},
           "stages": {"calibration": {}, "eda": {}}}
    cfg = parse_study(raw, "cal.yaml", registry)
    before = stage_keys(cfg, ["calibration", "eda"], registry, "data", "splits")
    copy.write_text(copy.read_text().replace("0.49", "0.50", 1))
    after = stage_keys(cfg, ["calibration", "eda"], registry, "data", "splits")
    assert before["calibration"] != after["calibration"] and before["eda"] == after["eda"]


# --------------------------------------------------------------------------- the real stages of a default study

_SPLIT_HELPERS = [
    ("workbench.stages.error_analysis", {"_error_tables.py", "_embedding_class.py"}),
    ("workbench.stages.significance", {"_test_battery.py", "_candidate_scores.py"}),
    ("workbench.stages.wrapper_selection", {"_subset_scoring.py", "sffs.py"}),
]


@pytest.mark.parametrize(("module", "helpers"), _SPLIT_HELPERS)
def test_a_stage_closure_holds_the_helper_modules_it_is_split_into(module, helpers):
    # a stage split into sibling modules must still rerun when one of them is edited
    assert helpers <= {p.name for p in code_closure(module)}


def _single_wheel_keys():
    from pathlib import Path

    from workbench.engine.runner import stage_order
    from workbench.study import load_study

    path = Path(__file__).resolve().parents[2] / "pipelines" / "single_wheel_slip.yaml"
    cfg = load_study(path)
    code_fingerprint.cache_clear()
    try:
        return stage_keys(cfg, stage_order(cfg, REGISTRY, str(path)), REGISTRY, "data", "splits")
    finally:
        code_fingerprint.cache_clear()


@pytest.mark.parametrize(("edited", "rerun", "kept"), [
    # a stage's own file: that stage and its dependants
    ("stages/eda.py", {"eda"}, {"calibration", "baselines", "filter_selection", "wrapper_selection", "tuning",
                               "significance", "decision", "error_analysis"}),
    # a helper module a stage was split into: that stage (and whoever imports it) and the dependants
    ("stages/_test_battery.py", {"significance", "decision", "error_analysis"},
     {"calibration", "eda", "baselines", "filter_selection", "wrapper_selection", "tuning"}),
    ("stages/_error_tables.py", {"error_analysis"},
     {"calibration", "eda", "baselines", "filter_selection", "wrapper_selection", "tuning", "significance",
      "decision"}),
])
def test_editing_a_real_stage_source_reruns_it_and_its_dependants_only(monkeypatch, edited, rerun, kept):
    from pathlib import Path

    from workbench.engine import fingerprint

    target = (fingerprint._PACKAGE_ROOT / edited).resolve()
    before = _single_wheel_keys()
    assert rerun | kept <= set(before)
    real = Path.read_bytes

    def read_edited(self):  # the file as if a comment line were added to it (nothing on disk changes)
        data = real(self)
        return data + b"\n# edited\n" if self.resolve() == target else data

    monkeypatch.setattr(Path, "read_bytes", read_edited)
    after = _single_wheel_keys()
    changed = {name for name in before if before[name] != after[name]}
    assert rerun <= changed and not (kept & changed), changed
