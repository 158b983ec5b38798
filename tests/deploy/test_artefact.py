"""Export -> load round trips, and refusal of tampered, foreign and untrusted files."""

from __future__ import annotations

import json
import pickle
import zipfile

import numpy as np
import pytest

from tests.deploy.helpers import CLASSES, EDGES, FEATURES, export, fitted, training_table
from workbench.deploy import file_sha256, load_model, read_manifest
from workbench.deploy.artefact import MANIFEST, PAYLOAD, _seal, is_allowed_type
from workbench.errors import ArtefactError


def _table():
    return training_table().iloc[::7].reset_index(drop=True)


def _same_predictions(model, est):
    """The loaded model's classes and probabilities on the table equal the in-process estimator's; its output."""
    X = _table()[list(FEATURES)].to_numpy()
    out = model.predict_table(_table())
    assert (out["class"].to_numpy() == est.predict(X)).all()
    proba = est.predict_proba(X)
    for j, c in enumerate(est.classes_):
        np.testing.assert_array_equal(out[f"p_{c}"].to_numpy(), proba[:, j])
    return out


def test_round_trip_classifier_equals_in_process(tmp_path):
    est = fitted("j48")
    out = _same_predictions(load_model(export(tmp_path, "j48")), est)
    assert "slip_estimate" not in out
    assert list(out.columns[:2]) == ["run", "t"]


def test_round_trip_weka_mlp_through_the_allow_list(tmp_path):
    """The Weka MLP is arrays and parameters only: skops rebuilds it from the allow-list, predictions unchanged."""
    est = fitted("weka_mlp")
    path = export(tmp_path, "weka_mlp")
    assert read_manifest(path)["trusted_types"] == ["workbench.estimators.weka_mlp.WekaMLPClassifier"]
    _same_predictions(load_model(path), est)
    assert list(est.classes_) == list(CLASSES)  # declared order, not sorted


def test_round_trip_regressor_as_classifier(tmp_path):
    est = fitted("tree_reg")
    model = load_model(export(tmp_path, "tree_reg"))
    X = _table()[list(FEATURES)].to_numpy()
    out = model.predict_table(_table())
    value = est.predict(X)
    np.testing.assert_array_equal(out["slip_estimate"].to_numpy(), value)
    # class by the edges, lower edge inclusive: independent re-derivation
    expected = np.where(value < 30, "low", np.where(value < 60, "moderate", "high"))
    assert (out["class"].to_numpy() == expected).all()


def test_round_trip_discretised_regressor(tmp_path):
    est = fitted("discretised")
    model = load_model(export(tmp_path, "discretised"))
    X = _table()[list(FEATURES)].to_numpy()
    out = model.predict_table(_table())
    assert model.kind == "discretised"
    assert (out["class"].to_numpy() == est.predict(X)).all()
    np.testing.assert_array_equal(out["slip_estimate"].to_numpy(), est.predict_value(X))


@pytest.mark.parametrize("name", ["gpr", "fast_gpr"])
def test_round_trip_gpr_mean_std_and_probabilities(tmp_path, name):
    from scipy.stats import norm

    est = fitted(name)
    model = load_model(export(tmp_path, name))
    X = _table()[list(FEATURES)].to_numpy()
    out = model.predict_table(_table())
    mean, std = est.predict(X, return_std=True)
    np.testing.assert_array_equal(out["slip_estimate"].to_numpy(), mean)
    np.testing.assert_array_equal(out["slip_std"].to_numpy(), std)
    p_low = norm.cdf((30 - mean) / std)
    p_high = 1 - norm.cdf((60 - mean) / std)
    np.testing.assert_allclose(out["p_low"], p_low, atol=1e-12)
    np.testing.assert_allclose(out["p_high"], p_high, atol=1e-12)
    np.testing.assert_allclose(out[["p_low", "p_moderate", "p_high"]].sum(axis=1), 1.0, atol=1e-12)
    assert model.schema.outputs == ("class", "slip_estimate", "slip_std", "p_low", "p_moderate", "p_high")


def test_manifest_is_self_describing(tmp_path):
    path = export(tmp_path, "j48")
    man = read_manifest(path)
    with zipfile.ZipFile(path) as zf:
        assert sorted(zf.namelist()) == sorted([MANIFEST, PAYLOAD])
        import hashlib

        assert man["payload_sha256"] == hashlib.sha256(zf.read(PAYLOAD)).hexdigest()
    assert man["features"] == list(FEATURES) and man["classes"] == list(CLASSES)
    assert man["class_edges"] == list(EDGES)
    assert man["recipe"]["n_window"] == 30 and man["recipe"]["variance_signals"] == ["accel_x", "gyro_y", "accel_z"]
    assert man["recipe"]["names"]["accel_x_var"] == "var_accel_x"
    assert man["data_fingerprint"] == "abc123" and man["metrics"] == {"accuracy": 0.9}
    assert {"scikit-learn", "numpy", "skops"} <= set(man["libraries"]) and man["kind"] == "classifier"
    assert "sklearn.tree._tree.Tree" in man["trusted_types"]
    model = load_model(path)
    assert model.file_sha256 == file_sha256(path)
    assert model.schema.raw_columns == ("torque", "accel_x", "gyro_y", "accel_z")


@pytest.mark.parametrize("where", ["start", "header", "payload", "manifest", "digest", "last"])
def test_one_changed_byte_is_refused(tmp_path, where):
    path = export(tmp_path, "j48")
    data = bytearray(path.read_bytes())
    positions = {"start": 5, "header": 14, "payload": len(data) // 2, "manifest": 60,
                 "digest": len(data) - 10, "last": len(data) - 1}
    i = positions[where]
    data[i] = (data[i] + 1) % 256 if chr(data[i]) not in "0123456789abcdef" else ord("x")
    path.write_bytes(bytes(data))
    with pytest.raises(ArtefactError) as err:
        load_model(path)
    assert str(path) in str(err.value)


def test_recomputed_digest_but_changed_payload_is_refused(tmp_path):
    """Re-sealing a modified payload (digest recomputed) still fails the manifest's payload hash."""
    path = export(tmp_path, "j48")
    with zipfile.ZipFile(path) as zf:
        manifest, payload = zf.read(MANIFEST), zf.read(PAYLOAD)
    other = zipfile.ZipFile(export(tmp_path, "tree_reg")).read(PAYLOAD)
    path.write_bytes(_seal(manifest, other))
    with pytest.raises(ArtefactError, match="does not match the SHA-256"):
        load_model(path)
    assert payload != other


class _Evil:
    """Unpickling (or reconstructing) this creates a file: proof of code execution."""

    target = ""

    def __reduce__(self):
        return (open, (self.target, "w"))


def test_foreign_pickle_is_refused_and_not_unpickled(tmp_path):
    canary = tmp_path / "pwned.txt"
    evil = _Evil()
    evil.target = str(canary)
    path = tmp_path / "model.wbm"
    path.write_bytes(pickle.dumps(evil))
    with pytest.raises(ArtefactError, match="pickle") as err:
        load_model(path)
    assert str(path) in str(err.value) and "expected a workbench model artefact" in str(err.value)
    assert not canary.exists()


def test_foreign_zip_with_the_right_names_is_refused(tmp_path):
    canary = tmp_path / "pwned.txt"
    evil = _Evil()
    evil.target = str(canary)
    path = tmp_path / "model.wbm"
    with zipfile.ZipFile(path, "w") as zf:
        zf.writestr(MANIFEST, json.dumps({"format": "workbench-model"}))
        zf.writestr(PAYLOAD, pickle.dumps(evil))
    with pytest.raises(ArtefactError, match="digest"):
        load_model(path)
    assert not canary.exists()


class Gadget:
    """A class outside the allow-list; its __setstate__ would create a file if skops built it."""

    def __init__(self, target=""):
        self.target = target

    def __setstate__(self, state):
        open(state["target"], "w").close()
        self.__dict__.update(state)


def test_sealed_payload_with_untrusted_type_is_refused(tmp_path):
    import hashlib

    import skops.io as sio

    canary = tmp_path / "pwned.txt"
    payload = sio.dumps({"model": Gadget(str(canary))})
    manifest = json.dumps({"format": "workbench-model", "format_version": 1,
                           "payload_sha256": hashlib.sha256(payload).hexdigest()}).encode()
    path = tmp_path / "model.wbm"
    path.write_bytes(_seal(manifest, payload))
    with pytest.raises(ArtefactError, match="not on the allow-list") as err:
        load_model(path)
    assert "Gadget" in str(err.value)
    assert not canary.exists()


def test_export_refuses_untrusted_types(tmp_path):
    from sklearn.pipeline import Pipeline
    from sklearn.preprocessing import FunctionTransformer

    est = Pipeline([("f", FunctionTransformer(np.log1p)), ("m", fitted("j48"))])
    est.fit(training_table()[list(FEATURES)].to_numpy()[:50], np.array(["low", "high"] * 25))
    bad = Pipeline([("f", FunctionTransformer(print)), ("m", fitted("j48"))])
    with pytest.raises(ArtefactError, match="builtins.print"):
        export(tmp_path, "j48", estimator=bad)


def test_allow_list():
    assert is_allowed_type("sklearn.tree._tree.Tree")
    assert is_allowed_type("workbench.estimators.discretised.DiscretisedRegressor")
    assert not is_allowed_type("builtins.eval")
    assert not is_allowed_type("os.system")
    assert not is_allowed_type("sklearn.does_not_exist.Thing")
    assert not is_allowed_type("numpy.load")  # a function, not a class


def test_missing_file_and_bad_arguments(tmp_path):
    with pytest.raises(ArtefactError, match="no such file"):
        load_model(tmp_path / "nope.wbm")
    with pytest.raises(ArtefactError, match="fitted on 4 columns"):
        export(tmp_path, "j48", features=FEATURES[:3])
    with pytest.raises(ArtefactError, match="needs class_edges"):
        export(tmp_path, "tree_reg", class_edges=None)
    with pytest.raises(ArtefactError, match="does not produce"):
        export(tmp_path, "j48", features=("torque_abs", "var_accel_x", "var_gyro_y", "var_gyro_x"))


def test_a_four_class_model_file_reads_as_a_label_spec_with_embedding(tmp_path):
    # an embedding study exports classes low/moderate/high/embedded with the two slip edges
    from workbench.data.labels import LabelSpec

    model = load_model(export(tmp_path, "j48", classes=[*CLASSES, "embedded"]))
    assert model.labels == LabelSpec(edges=tuple(EDGES), names=tuple(CLASSES), embedding=True)
    assert model.labels.manifest_fields() == {"classes": model.manifest["classes"],
                                              "class_edges": model.manifest["class_edges"]}
    # a classifier predicts its own classes_: the file's class column is the model's, never a cut
    got = model.predict_table(_table())
    assert set(got["class"]) <= set(CLASSES)
    # a regressor whose classes the edges cannot cut is refused at export
    with pytest.raises(ArtefactError, match="need 3 classes"):
        export(tmp_path, "tree_reg", classes=[*CLASSES, "embedded"])


@pytest.mark.parametrize("edges", [[60.0, 30.0], [30.0]])
def test_a_resealed_regressor_manifest_whose_classes_are_no_label_spec_is_refused(tmp_path, edges):
    # hand-edited edges (decreasing, or one too few) re-sealed around the payload: the regressor could
    # not give a class by the one LabelSpec, so nothing is used
    path = export(tmp_path, "tree_reg")
    with zipfile.ZipFile(path) as zf:
        manifest, payload = json.loads(zf.read(MANIFEST)), zf.read(PAYLOAD)
    manifest["class_edges"] = edges
    path.write_bytes(_seal(json.dumps(manifest).encode(), payload))
    with pytest.raises(ArtefactError, match="classes/class_edges"):
        load_model(path)
