"""Unit tests of the hardening mechanisms (issue #19), in process: each fails without its fix.

The CLI-level catalogue (``test_bad_inputs_hardening.py``) shows the user-visible outcome; these
pin the mechanisms themselves: the bounded YAML loader, the model key (HMAC), the manifest check,
the sticky interrupt guard, the self-healing store, the Dask handshake probe.
"""

from __future__ import annotations

import os
import signal
import socket
import threading
import time

import pytest

from tests.conftest import make_toy_dataset
from tests.deploy.helpers import export
from tests.engine.toy_stages import REGISTRY as TOY
from tests.reliability import _wbm
from workbench.engine.connections import probe_dask_scheduler
from workbench.engine.interrupt import CheckingProgress, InterruptGuard
from workbench.engine.progress import Progress
from workbench.engine.stage import StageParams, stage
from workbench.engine.store import ResultStore
from workbench.errors import ArtefactError, ConfigError
from workbench.study import load_study, parse_study, run_study

# --------------------------------------------------------------------------- YAML


def _yaml(tmp_path, text: str):
    path = tmp_path / "s.yaml"
    path.write_text("name: x\ndata: {source: simulated_single_wheel}\n" + text)
    return path


def test_alias_bomb_is_refused_fast_and_without_building_it(tmp_path):
    bomb = "".join([f"l0: &l0 [{', '.join(['x'] * 9)}]\n"]
                   + [f"l{i}: &l{i} [{', '.join([f'*l{i - 1}'] * 9)}]\n" for i in range(1, 9)])
    path = _yaml(tmp_path, bomb + "description: *l8\n")
    t0 = time.perf_counter()
    with pytest.raises(ConfigError, match="after alias expansion"):
        load_study(path)
    assert time.perf_counter() - t0 < 5


def test_aliases_within_the_limit_still_work(tmp_path):
    config = load_study(_yaml(tmp_path, "report: {title: &t hello}\ndescription: *t\n"))
    assert config.description == "hello" == config.report.title


def test_merge_keys_are_not_duplicates(tmp_path):
    config = load_study(_yaml(tmp_path, "splits: {<<: {n_splits: 3, n_repeats: 1}, n_splits: 4}\n"))
    assert (config.splits.n_splits, config.splits.n_repeats) == (4, 1)  # YAML's merge override


def test_node_limit_is_raised_by_its_variable(tmp_path, monkeypatch):
    path = _yaml(tmp_path, "x_list: &a [x, x, x, x]\ny_list: [*a, *a, *a]\n")
    monkeypatch.setenv("WORKBENCH_MAX_YAML_NODES", "10")
    with pytest.raises(ConfigError, match="WORKBENCH_MAX_YAML_NODES"):
        load_study(path)
    monkeypatch.setenv("WORKBENCH_MAX_YAML_NODES", "1000")
    with pytest.raises(ConfigError, match="unknown key 'x_list'"):  # within the bound: the schema's own error
        load_study(path)


def test_error_message_of_a_huge_value_is_short(tmp_path):
    with pytest.raises(ConfigError) as info:
        parse_study({"name": "x", "data": {"source": "simulated_single_wheel"}, "description": [[list(range(10**4))] * 50] * 50},
                    "s.yaml")
    assert len(str(info.value)) < 300


# --------------------------------------------------------------------------- the model key


@pytest.fixture(scope="module")
def model_path(tmp_path_factory):
    return export(tmp_path_factory.mktemp("m"), "j48")


def test_signed_model_loads_only_with_its_key(tmp_path, model_path, monkeypatch):
    from workbench.deploy.artefact import load_model

    key = tmp_path / "k"
    key.write_text(_wbm.KEY + "\n")
    signed = export(tmp_path, "j48", key_file=key)
    assert signed.read_bytes()[-80:].startswith(b"wbm-hmac-sha256:")
    assert load_model(signed, key_file=key).features == load_model(model_path).features
    monkeypatch.setenv("WORKBENCH_MODEL_KEY", _wbm.KEY)
    load_model(signed)  # the key from the environment
    with pytest.raises(ArtefactError, match="is not signed"):
        load_model(model_path)  # an unsigned file, while a key is configured
    monkeypatch.setenv("WORKBENCH_MODEL_KEY", _wbm.OTHER_KEY)
    with pytest.raises(ArtefactError, match="signature check failed"):
        load_model(signed)
    monkeypatch.delenv("WORKBENCH_MODEL_KEY")
    with pytest.raises(ArtefactError, match="is signed with a model key"):
        load_model(signed)


def test_any_changed_byte_of_a_signed_file_is_refused(tmp_path, monkeypatch):
    from workbench.deploy.artefact import load_model

    monkeypatch.setenv("WORKBENCH_MODEL_KEY", _wbm.KEY)
    signed = export(tmp_path, "j48")
    data = bytearray(signed.read_bytes())
    for i in (10, len(data) // 2, len(data) - 70):
        bad = bytearray(data)
        bad[i] ^= 0x01
        path = tmp_path / f"bad{i}.wbm"
        path.write_bytes(bytes(bad))
        with pytest.raises(ArtefactError):
            load_model(path)


def test_manifest_that_disagrees_with_the_model_is_refused(tmp_path, model_path):
    from workbench.deploy.artefact import load_model

    manifest, payload = _wbm.members(model_path)
    for edit, word in (({"features": manifest["features"][:2]}, "number of features"),
                       ({"estimator_type": "sklearn.tree._classes.DecisionTreeRegressor"}, "estimator_type"),
                       ({"classes": ["p", "q", "r"]}, "classes")):
        path = tmp_path / f"{word.replace(' ', '_')}.wbm"
        _wbm.reseal(path, {**manifest, **edit}, payload)
        with pytest.raises(ArtefactError, match=word):
            load_model(path)


def test_inner_archive_bounds_are_checked_before_skops_opens_it(tmp_path, model_path, monkeypatch):
    from workbench.deploy.artefact import load_model

    manifest, payload = _wbm.members(model_path)
    path = tmp_path / "bomb.wbm"
    _wbm.reseal(path, manifest, _wbm.inner_bomb(payload))
    with pytest.raises(ArtefactError, match="model.skops archive member .* 3_221_225_472"):
        load_model(path)
    monkeypatch.setenv("WORKBENCH_MAX_MODEL_MEMBER_BYTES", "64")
    with pytest.raises(ArtefactError, match="WORKBENCH_MAX_MODEL_MEMBER_BYTES"):
        load_model(model_path)


# --------------------------------------------------------------------------- interrupts


class _Swallow(StageParams):
    pass


@stage("swallow", version=1, params=_Swallow)
def swallow(ctx, params):
    """Like Optuna's trial loop: catches the KeyboardInterrupt, then carries on and ticks."""
    try:
        os.kill(os.getpid(), signal.SIGINT)
        time.sleep(1.0)
    except KeyboardInterrupt:
        pass
    with ctx.progress.task("more work", total=3) as advance:
        for _ in range(3):
            advance(1)
    return {"done": True}


def _toy(stages):
    raw = {"name": "toy", "seed": 3, "data": {"source": "table", "path": "toy.csv", "target": "slip_class"},
           "splits": {"protocol": "repeated_kfold", "n_splits": 3, "n_repeats": 1},
           "executor": {"backend": "joblib", "n_jobs": 1}, "stages": stages}
    return parse_study(raw, "toy.yaml", {**TOY, "swallow": swallow})


def test_swallowed_interrupt_still_stops_the_run_and_caches_nothing(tmp_path):
    # The handler in place before the run (Python's default_int_handler; SIG_IGN when the tests run as
    # a background job, which inherits an ignored SIGINT) is the one the run must put back.
    before = signal.getsignal(signal.SIGINT)
    config = _toy({"first": {}, "swallow": {}})
    with pytest.raises(KeyboardInterrupt):
        run_study(config, registry={**TOY, "swallow": swallow}, workdir=tmp_path, dataset=make_toy_dataset())
    store = ResultStore(tmp_path / "cache")
    metas = [p.read_text() for p in (tmp_path / "cache").rglob("meta.json")]
    assert any('"first"' in m for m in metas) and not any('"swallow"' in m for m in metas)
    assert store.clean_tmp(older_than_s=-1) == 0  # no staging folder left
    assert signal.getsignal(signal.SIGINT) is before  # handler restored


def test_checking_progress_raises_once_requested():
    guard = InterruptGuard()
    progress = CheckingProgress(Progress(), guard)
    reached = []
    # The whole block: a finished task now ticks its bar to full on exit, which checks too.
    with pytest.raises(KeyboardInterrupt):
        with progress.task("t", total=2) as advance:
            advance(1)
            guard.requested = True
            advance(1)
            reached.append("after the tick")
    assert reached == []  # raised by the tick itself, not only when the task closed


# --------------------------------------------------------------------------- store


def test_store_replaces_an_entry_without_a_whole_result(tmp_path):
    store = ResultStore(tmp_path)
    store.put("ab" * 32, {"v": 1})
    result = tmp_path / "ab" / ("ab" * 32) / "result.joblib"
    result.unlink()
    assert not store.has("ab" * 32)
    with pytest.raises(KeyError):
        store.get("ab" * 32)
    store.put("ab" * 32, {"v": 1})
    assert store.get("ab" * 32) == {"v": 1}
    result.write_bytes(result.read_bytes()[:5])  # partial
    assert not store.is_whole("ab" * 32)
    store.put("ab" * 32, {"v": 1})
    assert store.get("ab" * 32) == {"v": 1}


def test_store_write_failure_names_the_store_and_leaves_no_staging(tmp_path, monkeypatch):
    import errno

    import joblib

    def full(*a, **k):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(joblib, "dump", full)
    store = ResultStore(tmp_path / "cache")
    with pytest.raises(OSError) as info:
        store.put("cd" * 32, {"v": 1})
    assert info.value.filename == str(tmp_path / "cache") and info.value.errno == errno.ENOSPC
    assert list((tmp_path / "cache" / "tmp").iterdir()) == []


# --------------------------------------------------------------------------- Dask handshake probe


def test_probe_refuses_a_silent_port_and_a_banner():
    with socket.socket() as silent, socket.socket() as banner:
        for s in (silent, banner):
            s.bind(("127.0.0.1", 0))
            s.listen()

        def serve_banner():
            conn, _ = banner.accept()
            conn.sendall(b"SSH-2.0-OpenSSH_9.6\r\n")
            time.sleep(2)
            conn.close()

        threading.Thread(target=serve_banner, daemon=True).start()
        with pytest.raises(ConfigError, match="sent no Dask handshake"):
            probe_dask_scheduler(f"tcp://127.0.0.1:{silent.getsockname()[1]}", timeout=1.0)
        with pytest.raises(ConfigError, match="not the Dask protocol"):
            probe_dask_scheduler(f"tcp://127.0.0.1:{banner.getsockname()[1]}", timeout=5.0)
