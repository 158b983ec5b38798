"""The deployable model artefact: export the chosen model, load it back only after verifying it.

Format (``.wbm``, "workbench model"): one ZIP archive holding exactly two members,

``manifest.json``
    format name and version, the SHA-256 and size of the payload, and everything a rover team
    needs to run and audit the model: task, selected features (in the estimator's column order),
    classes and class edges, the feature-extraction recipe (window length, ``|T|``, variance
    signals, batch-name -> feature-name mapping), metrics, the training-data fingerprint, the study
    name, the ModelSpec, the estimator's type, the non-default types the payload needs, and library
    versions;
``model.skops``
    the fitted estimator serialised with :mod:`skops.io` (no pickle).

and the archive comment, the seal (:mod:`workbench.deploy.seal`): ``wbm-sha256:<64 hex>``, the SHA-256
of every byte of the file before the comment (all members *and* all ZIP headers, including the
comment-length field), or ``wbm-hmac-sha256:<64 hex>``, an HMAC-SHA256 of the same bytes keyed
with the model key when one is configured. So a change of any single byte of the file is
detected: in the body the tag no longer matches, in the comment the tag is no longer the one
stored.

Why one file rather than ``model.skops`` + a ``.json`` sidecar: a rover team copies one file, the
manifest cannot be separated from (or paired with the wrong) payload, and the whole-file digest
covers the manifest too, which a sidecar holding the payload hash cannot do for itself.

Loading order (:func:`load_model`), so that nothing from an unverified file is ever deserialised:

1. the file is a regular file within the size limit and starts with the ZIP magic (a pickle,
   ``.joblib`` or anything else is refused here, before any parsing);
2. the seal matches (streamed): with a model key configured, only a valid HMAC under that key;
   without one, the plain digest (and an HMAC-signed file is refused: it cannot be checked);
3. the ZIP holds exactly ``manifest.json`` and ``model.skops``, their declared sizes are within the
   limits and each is inflated in chunks with a running bound; the manifest parses and names this
   format, and the payload's SHA-256 matches ``payload_sha256``; the payload's own (skops) ZIP is
   bounded the same way -- member count, declared and actual sizes -- before skops opens it;
4. :func:`skops.io.get_untrusted_types` lists the types the payload would build; every one must be
   on the allow-list (:func:`is_allowed_type`: classes from scikit-learn, NumPy or
   ``workbench.estimators``) or the load is refused, naming the types;
5. only then :func:`skops.io.load` with exactly those trusted types;
6. the loaded estimator must agree with its manifest (type, kind, number and names of features,
   classes), or the file is refused.

The plain digest is an integrity check (corruption, truncation, accidental or naive edits, a wrong
file under the right name). It has no secret, so it is not a proof of origin against someone who
can recompute it; step 4 is what keeps such a file from running code on load. With a model key,
the HMAC is that proof.
"""

from __future__ import annotations

import hashlib
import importlib
import io
import json
import zipfile
from collections.abc import Mapping, Sequence
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from pydantic import ValidationError
from sklearn.base import is_regressor

from workbench.data.labels import LabelSpec
from workbench.data.recipe import FeatureRecipe
from workbench.deploy import seal
from workbench.deploy.manifest_check import check_agrees
from workbench.deploy.model import DeployedModel
from workbench.deploy.seal import resolve_key
from workbench.engine.atomic import write_atomic
from workbench.engine.fingerprint import library_versions
from workbench.errors import ArtefactError
from workbench.estimators.introspection import final_step, is_gp

FORMAT = "workbench-model"
FORMAT_VERSION = 1
SUFFIX = ".wbm"
MANIFEST = "manifest.json"
PAYLOAD = "model.skops"
_ZIP_MAGIC = b"PK\x03\x04"
MAX_MANIFEST_BYTES = 16 * 1024**2
#: Module prefixes whose *classes* a workbench artefact may contain (skops trusts its own
#: defaults -- builtins containers, numpy arrays -- without asking).
ALLOWED_MODULE_PREFIXES: tuple[str, ...] = ("sklearn.", "numpy.", "workbench.estimators.")
#: Exact classes from other libraries a payload may contain: the fitted Rocket transforms of
#: :class:`workbench.estimators.rocket.RocketTransform` (their state is numpy arrays and ints).
ALLOWED_TYPES: frozenset[str] = frozenset({
    "aeon.transformations.collection.convolution_based._minirocket.MiniRocket",
    "aeon.transformations.collection.convolution_based._multirocket.MultiRocket",
})


def _json_default(value: Any) -> Any:
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, tuple | set | frozenset):
        return list(value)
    if hasattr(value, "model_dump"):
        return value.model_dump(mode="json")
    if isinstance(value, pd.DataFrame):
        return value.to_dict(orient="list")
    return str(value)


def _sha256(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def is_allowed_type(name: str) -> bool:
    """Whether ``name`` (``module.Qualname`` as skops reports it) may be trusted on load.

    Allowed: the exact names of :data:`ALLOWED_TYPES`, and *classes* defined under
    :data:`ALLOWED_MODULE_PREFIXES`. The name must resolve, by
    importing its module (only modules under those prefixes are ever imported), to a class whose
    ``__module__`` is also under them -- so a re-exported foreign callable (``numpy.some_alias`` of
    a builtin function) or a function is refused.
    """
    if name in ALLOWED_TYPES:
        return True
    if not name.startswith(ALLOWED_MODULE_PREFIXES):
        return False
    module, _, qual = name.rpartition(".")
    try:
        obj = importlib.import_module(module)
    except Exception:  # noqa: BLE001 - any import failure means "not a type we know"
        return False
    for part in qual.split("."):
        obj = getattr(obj, part, None)
        if obj is None:
            return False
    return isinstance(obj, type) and str(obj.__module__).startswith(ALLOWED_MODULE_PREFIXES)


def _check_types(types: Sequence[str], source: str) -> list[str]:
    bad = sorted(t for t in types if not is_allowed_type(t))
    if bad:
        raise ArtefactError(
            f"the model payload would build type(s) {', '.join(bad)}, which are not on the allow-list "
            f"(classes from {', '.join(p.rstrip('.') for p in ALLOWED_MODULE_PREFIXES)}); refusing to load it",
            source=source)
    return sorted(types)


def estimator_kind(estimator: Any) -> str:
    """``"gpr"``, ``"regressor"``, ``"discretised"`` (regressor wrapped as a classifier) or ``"classifier"``."""
    last = final_step(estimator)
    if type(last).__name__ == "DiscretisedRegressor":
        return "discretised"
    if is_gp(last):
        return "gpr"
    return "regressor" if is_regressor(estimator) else "classifier"


def export_model(
    path: str | Path,
    *,
    estimator: Any,
    features: Sequence[str],
    classes: Sequence[str] | None = None,
    class_edges: Sequence[float] | None = None,
    recipe: FeatureRecipe | Mapping[str, Any] | None = None,
    task: str = "classification",
    metrics: Mapping[str, Any] | None = None,
    data_fingerprint: str | None = None,
    study: str | None = None,
    spec: Any = None,
    simulated: bool | None = None,
    key_file: str | Path | None = None,
) -> Path:
    """Write a fitted estimator and its metadata as a verified ``.wbm`` artefact (module docstring).

    Parameters
    ----------
    path : str or Path
        Output file; ``.wbm`` is appended when it has no suffix. Written to a temporary name and
        renamed, so a reader never sees half a file.
    estimator : fitted scikit-learn estimator
        The final model (a Pipeline with its scaler, a tree, a forest, a GPR, a DiscretisedRegressor...).
    features : sequence of str
        Feature columns in the order the estimator was fitted on.
    classes, class_edges : sequence, optional
        Ordered class names and the inner edges (percent slip) that cut a regressor's output into
        them (``edges[i-1] <= v < edges[i]``). A regressor on a classification task needs both.
    recipe : FeatureRecipe or mapping, optional
        How raw streams become the features: a :class:`~workbench.data.recipe.FeatureRecipe`
        or its model-file dict (``n_window``, ``abs_torque``, ``variance_signals``, ``names``
        (batch -> feature name), ``fs``; :meth:`FeatureRecipe.to_dict`).
        Without it the model predicts feature tables only.
    task : {"classification", "regression"}
    metrics, data_fingerprint, study, spec
        Provenance stored in the manifest (spec: a ModelSpec or a dict).
    simulated : bool, optional
        Whether the training data was simulated (stated in the manifest and by ``predict``).
    key_file : str or Path, optional
        File holding the model key; default the configured key (:func:`workbench.deploy.seal.resolve_key`).
        With a key the file is signed (HMAC-SHA256), otherwise sealed with a plain SHA-256.

    Returns
    -------
    Path
        The written file.
    """
    import skops.io as sio


    path = Path(path)
    if not path.suffix:
        path = path.with_suffix(SUFFIX)
    features = [str(f) for f in features]
    if not features:
        raise ArtefactError("features must list the estimator's input columns", location="features")
    n_in = getattr(estimator, "n_features_in_", None)
    if n_in is not None and int(n_in) != len(features):
        raise ArtefactError(f"the estimator was fitted on {n_in} columns but {len(features)} features were given: "
                            f"{features}", location="features")
    if task not in ("classification", "regression"):
        raise ArtefactError(f"task must be 'classification' or 'regression', got {task!r}", location="task")
    kind = estimator_kind(estimator)
    if class_edges is not None:
        class_edges = [float(e) for e in class_edges]
        if kind in ("regressor", "gpr"):  # the model gives a class by the label spec's edges
            if classes is None or len(classes) != len(class_edges) + 1:
                raise ArtefactError(f"{len(class_edges)} class edges need {len(class_edges) + 1} classes, got "
                                    f"{None if classes is None else list(classes)}", location="class_edges")
            try:
                LabelSpec.from_classes(classes, class_edges)
            except ValidationError as exc:
                msg = str(exc.errors(include_url=False)[0]["msg"]).removeprefix("Value error, ")
                raise ArtefactError(msg, location="class_edges") from None
    if task == "classification" and kind in ("regressor", "gpr") and class_edges is None:
        raise ArtefactError("a regressor on a classification task needs class_edges and classes to give a class",
                            location="class_edges")
    if isinstance(recipe, FeatureRecipe):
        recipe = recipe.to_dict()
    recipe_dict = FeatureRecipe.from_dict(recipe).to_dict() if recipe is not None else None
    if recipe_dict is not None:
        spec_r = FeatureRecipe.from_dict(recipe_dict)
        produced = {spec_r.feature_name(b) for b in spec_r.batch_names()}
        missing = [f for f in features if f not in produced]
        if missing:
            raise ArtefactError(f"the recipe does not produce feature(s) {missing}; it gives {sorted(produced)}",
                                location="recipe")

    payload = sio.dumps(estimator)
    types = _check_types(sio.get_untrusted_types(data=payload), str(path))
    spec_json = spec.model_dump(mode="json") if hasattr(spec, "model_dump") else spec
    manifest = {
        "format": FORMAT,
        "format_version": FORMAT_VERSION,
        "payload": PAYLOAD,
        "payload_sha256": _sha256(payload),
        "payload_bytes": len(payload),
        "created": datetime.now(UTC).isoformat(timespec="seconds"),
        "task": task,
        "kind": kind,
        "estimator_type": f"{type(estimator).__module__}.{type(estimator).__qualname__}",
        "features": features,
        "classes": [str(c) for c in classes] if classes is not None else None,
        "class_edges": class_edges,
        "recipe": recipe_dict,
        "metrics": dict(metrics or {}),
        "data_fingerprint": data_fingerprint,
        "simulated": simulated,
        "study": study,
        "spec": spec_json,
        "trusted_types": types,
        "libraries": {**library_versions(), **_extra_versions()},
    }
    manifest_bytes = json.dumps(manifest, indent=2, sort_keys=True, default=_json_default).encode("utf-8")
    data = _seal(manifest_bytes, payload, resolve_key(key_file))
    write_atomic(path, data)  # temp + rename; on a full disk no temp file is left and the path is named
    return path


def _extra_versions() -> dict[str, str]:
    from importlib import metadata

    out = {}
    for dist in ("skops", "scipy"):
        try:
            out[dist] = metadata.version(dist)
        except metadata.PackageNotFoundError:
            out[dist] = "absent"
    return out


def _seal(manifest: bytes, payload: bytes, key: bytes | None = None) -> bytes:
    """ZIP the two members and put the seal (SHA-256, or HMAC-SHA256 with ``key``) into the comment."""
    buf = io.BytesIO()
    # Fixed member timestamps: the outer layer adds no build-time noise of its own.
    with zipfile.ZipFile(buf, "w", compression=zipfile.ZIP_DEFLATED) as zf:
        for name, blob in ((MANIFEST, manifest), (PAYLOAD, payload)):
            info = zipfile.ZipInfo(name, date_time=(2000, 1, 1, 0, 0, 0))
            info.compress_type = zipfile.ZIP_DEFLATED
            zf.writestr(info, blob)
        # Placeholder of the final length: the EOCD comment-length field is then final.
        zf.comment = b"\0" * seal.comment_length(key)
    return seal.seal(buf.getvalue(), key)


def file_sha256(path: str | Path) -> str:
    """SHA-256 of a whole file (what a release note quotes), streamed."""
    h = hashlib.sha256()
    with Path(path).open("rb") as fh:
        for chunk in iter(lambda: fh.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


# --------------------------------------------------------------------------- load


def _verify(path: Path, key: bytes | None = None) -> tuple[dict[str, Any], bytes, str]:
    """Checks 1-3 of the module docstring; returns (manifest, payload bytes, file digest)."""
    source = str(path)
    expected = (f"expected a workbench model artefact ({SUFFIX}: a ZIP with {MANIFEST} and {PAYLOAD}, "
                "written by workbench.deploy.export_model)")
    if not path.exists():
        raise ArtefactError(f"no such file; {expected}", source=source)
    if not path.is_file():
        raise ArtefactError(f"is not a file; {expected}", source=source)
    fh, size = seal.open_bounded(path, source, expected)
    with fh:
        head = fh.read(len(_ZIP_MAGIC))
        if not head.startswith(_ZIP_MAGIC):
            what = "a Python pickle" if head[:1] == b"\x80" else "not a ZIP archive"
            raise ArtefactError(f"is {what}; {expected}. Nothing was loaded.", source=source)
        digest = seal.check_seal(fh, size, key, source, expected)
        try:
            with zipfile.ZipFile(fh) as zf:
                names = sorted(zf.namelist())
                if names != sorted([MANIFEST, PAYLOAD]):
                    raise ArtefactError(f"holds members {names}; {expected}", source=source)
                seal.check_declared(zf, "the model file", source)
                manifest_bytes = seal.read_member(zf, zf.getinfo(MANIFEST), "the model file", source,
                                                  cap=MAX_MANIFEST_BYTES)
                payload = seal.read_member(zf, zf.getinfo(PAYLOAD), "the model file", source)
        except (zipfile.BadZipFile, zipfile.LargeZipFile, OSError, EOFError, ValueError) as exc:
            raise ArtefactError(f"is not a readable ZIP archive ({exc}); {expected}", source=source) from None
    try:
        manifest = json.loads(manifest_bytes.decode("utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ArtefactError(f"{MANIFEST} is not valid JSON ({exc})", source=source) from None
    if not isinstance(manifest, dict) or manifest.get("format") != FORMAT:
        raise ArtefactError(f"{MANIFEST} does not name the format {FORMAT!r}; {expected}", source=source)
    if manifest.get("format_version") != FORMAT_VERSION:
        raise ArtefactError(f"format_version {manifest.get('format_version')!r} is not supported (this workbench "
                            f"reads version {FORMAT_VERSION}); re-export the model", source=source)
    if manifest.get("payload_sha256") != _sha256(payload):
        raise ArtefactError(f"{PAYLOAD} does not match the SHA-256 recorded in {MANIFEST}; the artefact was "
                            "modified. Nothing was loaded.", source=source)
    seal.check_inner_archive(payload, f"the model file's {PAYLOAD} archive", source)
    return manifest, payload, digest


def read_manifest(path: str | Path, key_file: str | Path | None = None) -> dict[str, Any]:
    """The verified manifest of an artefact, without deserialising the model."""
    return _verify(Path(path), resolve_key(key_file))[0]


def load_model(path: str | Path, key_file: str | Path | None = None) -> DeployedModel:
    """Verify an artefact (module docstring, steps 1-5) and return the model ready to predict.

    Parameters
    ----------
    path : str or Path
    key_file : str or Path, optional
        File holding the model key; default the configured key (:func:`workbench.deploy.seal.resolve_key`).

    Raises
    ------
    ArtefactError
        Naming the file and what was expected: missing file, not a ZIP (a pickle...), seal
        mismatch (any changed byte), an unsigned file while a key is configured, unexpected or
        oversized members, bad manifest, payload hash mismatch, a payload needing a type outside
        the allow-list, or a model that disagrees with its manifest.
    """
    import skops.io as sio

    path = Path(path)
    manifest, payload, digest = _verify(path, resolve_key(key_file))
    try:
        untrusted = sio.get_untrusted_types(data=payload)
    except Exception as exc:  # noqa: BLE001 - skops raises various errors on a malformed payload
        raise ArtefactError(f"{PAYLOAD} is not a valid skops file ({type(exc).__name__}: {exc})",
                            source=str(path)) from None
    trusted = _check_types(untrusted, str(path))
    try:
        estimator = sio.loads(payload, trusted=trusted)
    except Exception as exc:  # noqa: BLE001
        raise ArtefactError(f"{PAYLOAD} could not be loaded ({type(exc).__name__}: {exc})",
                            source=str(path)) from None
    check_agrees(manifest, estimator, str(path), kind=estimator_kind(estimator))
    return DeployedModel(estimator=estimator, manifest=manifest, source=str(path), file_sha256=digest)
