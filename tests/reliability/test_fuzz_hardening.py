"""Fuzzing the hardened parsers (issue #19): YAML with aliases and duplicate keys, re-sealed model
files with mutated bytes and archive headers, and tables against randomly set limits.

Contract, as in :mod:`tests.reliability.test_fuzz`: every generated input gives a valid result or
the workbench's own user error (one paragraph) -- never another exception -- and, for the bounded
parsers, within a time bound that does not grow with what the input *expands* to.
"""

from __future__ import annotations

import hashlib
import io
import json
import tempfile
import time
import zipfile
from functools import cache
from pathlib import Path

import pytest
from hypothesis import given
from hypothesis import strategies as st

from tests.reliability import _wbm
from tests.reliability.test_fuzz import _file, fuzz
from workbench.cli import one_paragraph
from workbench.errors import ArtefactError, UserError, WorkbenchError
from workbench.study import load_study

# --------------------------------------------------------------------------- YAML

SCALARS = st.sampled_from(["1", "x", "true", "null", "-1", "4294967296", "[]", "{}", "'a'", '"b\\n"', "~", "yes"])
KEYS = st.sampled_from(["name", "seed", "data", "stages", "eda", "description", "splits", "n_splits", "x", "<<"])


@st.composite
def yaml_with_aliases(draw):
    """A study-like YAML text with anchors, aliases (nested fan-out), duplicate and merge keys."""
    lines = ["name: fz", "data: {source: simulated_single_wheel, runs: 2}"]
    n_levels = draw(st.integers(0, 9))
    fan = draw(st.integers(1, 12))
    if n_levels:
        lines.append(f"a0: &a0 [{', '.join(draw(st.lists(SCALARS, min_size=1, max_size=fan)))}]")
        for i in range(1, n_levels):
            lines.append(f"a{i}: &a{i} [{', '.join([f'*a{i - 1}'] * fan)}]")
    for _ in range(draw(st.integers(0, 4))):
        key = draw(KEYS)
        value = f"*a{draw(st.integers(0, n_levels - 1))}" if n_levels and draw(st.booleans()) else draw(SCALARS)
        lines.append(f"{key}: {value}")
    if draw(st.booleans()):
        lines.append("stages:\n  eda: {}\n" + ("  eda: {}\n" if draw(st.booleans()) else ""))
    return "\n".join(lines) + "\n"


@fuzz(120)
@given(text=yaml_with_aliases())
def test_study_yaml_with_aliases_is_config_or_user_error_fast(text):
    path = _file(".yaml", text)
    t0 = time.perf_counter()
    try:
        load_study(path)
    except WorkbenchError as exc:
        assert isinstance(exc, UserError) and str(exc).startswith(str(path))
        assert "\n" not in one_paragraph(str(exc)) and len(str(exc)) < 2000
    # The bound is on work, not on the expanded size (up to 12**9 nodes here): a second or so
    # even on a loaded machine; the unbounded loader took minutes on 9**9.
    assert time.perf_counter() - t0 < 20


@fuzz(40)
@given(depth=st.integers(1, 400), kind=st.sampled_from(["flow_list", "flow_map", "block"]))
def test_deep_yaml_is_config_or_user_error(depth, kind):
    if kind == "flow_list":
        body = "description: " + "[" * depth + "]" * depth
    elif kind == "flow_map":
        body = "description: " + "{a: " * depth + "1" + "}" * depth
    else:
        body = "description:\n" + "".join("  " * (i + 1) + "a:\n" for i in range(depth)) + "  " * (depth + 1) + "b: 1"
    path = _file(".yaml", "name: fz\ndata: {source: simulated_single_wheel}\n" + body + "\n")
    try:
        load_study(path)
    except WorkbenchError as exc:
        assert isinstance(exc, UserError)


# --------------------------------------------------------------------------- model files


@cache
def _model_bytes() -> bytes:
    from tests.deploy.helpers import export

    return export(Path(tempfile.mkdtemp(prefix="wb-fuzz-model-")), "j48").read_bytes()


def _load(data: bytes):
    from workbench.deploy.artefact import load_model

    path = _file(".wbm", data)
    try:
        return load_model(path)
    except WorkbenchError as exc:
        assert isinstance(exc, ArtefactError) and str(path) in str(exc), exc
        assert "\n" not in one_paragraph(str(exc))
        return None


@pytest.fixture(scope="module")
def model_bytes():
    return _model_bytes()


@fuzz(60)
@given(where=st.sampled_from(["manifest", "payload"]), offsets=st.lists(st.integers(0, 10**6), min_size=1, max_size=4),
       value=st.integers(0, 255))
def test_resealed_mutations_are_refused_or_load(model_bytes, where, offsets, value):
    """Byte edits inside a member, re-sealed with a valid plain digest (and payload hash): the
    loader still refuses (manifest parse/format, skops, allow-list, manifest-vs-model) or loads."""
    with zipfile.ZipFile(io.BytesIO(model_bytes)) as zf:
        manifest, payload = zf.read("manifest.json"), zf.read("model.skops")
    blob = bytearray(manifest if where == "manifest" else payload)
    for off in offsets:
        blob[off % len(blob)] = value
    from workbench.deploy.artefact import _seal

    if where == "manifest":
        data = _seal(bytes(blob), payload)
    else:
        m = json.loads(manifest)
        m["payload_sha256"] = hashlib.sha256(bytes(blob)).hexdigest()
        data = _seal(json.dumps(m).encode(), bytes(blob))
    _load(data)


@fuzz(40)
@given(layer=st.sampled_from(["outer", "inner"]), size=st.one_of(st.integers(0, 2**32 - 1), st.sampled_from([0, 1, 2**31, 2**32 - 1])))
def test_declared_member_sizes_are_bounded(model_bytes, layer, size):
    """Any declared size in either archive layer: refused or loaded, never read beyond its bound."""
    from workbench.deploy import seal

    if layer == "outer":
        data = _wbm.resealed_outer(_wbm.set_declared_size(model_bytes, "model.skops", size))
    else:
        with zipfile.ZipFile(io.BytesIO(model_bytes)) as zf:
            manifest, payload = json.loads(zf.read("manifest.json")), zf.read("model.skops")
        bad = _wbm.inner_bomb(payload, size)
        m = {**manifest, "payload_sha256": hashlib.sha256(bad).hexdigest()}
        from workbench.deploy.artefact import _seal

        data = _seal(json.dumps(m).encode(), bad)
    t0 = time.perf_counter()
    model = _load(data)
    assert time.perf_counter() - t0 < 30
    if size > seal.limits.MODEL_MEMBER_BYTES.value:
        assert model is None


# --------------------------------------------------------------------------- tables against limits


@fuzz(60)
@given(n_cols=st.integers(1, 30), n_rows=st.integers(1, 20), max_cols=st.integers(1, 30),
       max_bytes=st.integers(1, 4000), fmt=st.sampled_from(["csv", "arff"]))
def test_tables_within_or_beyond_limits(monkeypatch_session, n_cols, n_rows, max_cols, max_bytes, fmt):
    from workbench.data.io import load_table

    header = [f"f{i}" for i in range(n_cols)] + ["y"]
    rows = [[str(r * 0.5 + c) for c in range(n_cols)] + ["ab"[r % 2]] for r in range(n_rows)]
    if fmt == "csv":
        text = ",".join(header) + "\n" + "".join(",".join(r) + "\n" for r in rows)
    else:
        text = ("@relation r\n" + "".join(f"@attribute {h} numeric\n" for h in header[:-1]) + "@attribute y {a,b}\n"
                "@data\n" + "".join(",".join(r) + "\n" for r in rows))
    path = _file(f".{fmt}", text)
    monkeypatch_session.setenv("WORKBENCH_MAX_TABLE_COLUMNS", str(max_cols))
    monkeypatch_session.setenv("WORKBENCH_MAX_TABLE_BYTES", str(max_bytes))
    try:
        load_table(path, target="y")
    except WorkbenchError as exc:
        assert isinstance(exc, UserError)
        if len(text.encode()) > max_bytes:
            assert "WORKBENCH_MAX_TABLE_BYTES" in str(exc)
        elif n_cols + 1 > max_cols:
            assert "WORKBENCH_MAX_TABLE_COLUMNS" in str(exc)
        return
    assert len(text.encode()) <= max_bytes and n_cols + 1 <= max_cols


@pytest.fixture(scope="module")
def monkeypatch_session():
    mp = pytest.MonkeyPatch()
    yield mp
    mp.undo()
