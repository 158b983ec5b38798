"""ONNX export of a study's chosen model (skl2onnx), checked against ONNX Runtime before it is written.

For robots whose nodes run C++ or Python without scikit-learn: ``workbench export STUDY.yaml
--format onnx`` writes ``reports/<study>/model.onnx`` beside the ``.wbm`` artefact.

The graph
    input ``features``: ``tensor(double)`` of shape ``[N, n_features]``, columns in the order of
    the metadata key ``workbench.features``.
    Classifiers: output ``label`` (``tensor(string)`` ``[N]``) and ``probabilities`` (``[N,
    n_classes]``, columns in the order of ``workbench.classes``) when the model has
    ``predict_proba``; an SVM without probabilities gives ``scores`` instead (the converter's
    decision values, not probabilities). Regressors: output ``variable`` (``[N, 1]``).
Metadata (``ModelProto.metadata_props``)
    ``workbench.features``, ``workbench.classes`` (JSON lists), ``workbench.class_edges``,
    ``workbench.task``, ``workbench.model``, ``workbench.study``, ``workbench.data_fingerprint``,
    ``workbench.simulated`` and ``workbench.parity`` (the check below).

Tree models (decision trees, J48, random forests, histogram gradient boosting) are converted
with a float input -- ONNX Runtime's tree-ensemble operator computes in float -- behind one
``Cast`` from the double input, so every model reads the same input type; scikit-learn's trees
also compare features in float32, so their splits agree. So is any graph ONNX Runtime cannot
run in double (its ``SVMRegressor`` has a float kernel only). Everything else (scaling pipelines,
SVM classifiers, MLPs, logistic regression, k-NN, naive Bayes, ridge, GPR) is converted in double
precision. The parity check below decides whether the result is written.

Not convertible: the workbench's own estimators (ZeroR, OneR, the discretised regressors, BP /
GA-BP) and kernel ridge (``krr``): skl2onnx has no converter for them and they are exported as
``.wbm`` only; the error names the model. The project's own estimators get no hand-written graph:
ZeroR and OneR are baselines that a decision keeps only when nothing beats them, and BP / GA-BP
are the rover study's networks, which has no decision stage to export. Before writing, the graph is run with ONNX Runtime on the study's rows (at most
``max_check_rows``): every class label must equal scikit-learn's and every probability be within
``1e-5`` (regressors: values within ``1e-4`` relative, see :data:`VALUE_TOLERANCE`), else nothing
is written.
"""

from __future__ import annotations

import json
import os
import tempfile
import warnings
from pathlib import Path
from typing import Any

import numpy as np
import onnx
import onnxruntime as ort
from onnx import helper
from skl2onnx import convert_sklearn
from skl2onnx.common.data_types import DoubleTensorType, FloatTensorType
from skl2onnx.common.exceptions import MissingConverter, MissingShapeCalculator
from sklearn.base import is_classifier
from sklearn.ensemble import (
    ExtraTreesClassifier,
    HistGradientBoostingClassifier,
    HistGradientBoostingRegressor,
    RandomForestClassifier,
    RandomForestRegressor,
)
from sklearn.pipeline import Pipeline
from sklearn.tree import DecisionTreeClassifier, DecisionTreeRegressor

from workbench.deploy.onnx_pairwise_svm import register as register_zoo_converters
from workbench.errors import UserError, WorkbenchError
from workbench.estimators.batched_mlp import BatchedMLPClassifier
from workbench.estimators.introspection import final_step
from workbench.estimators.onedal_forest import OneDALRandomForestClassifier, OneDALRandomForestRegressor
from workbench.estimators.pairwise_svm import PairwiseLinearSVC
from workbench.evaluation.models import model_label

__all__ = ["PROBA_TOLERANCE", "VALUE_TOLERANCE", "OnnxParityError", "check_parity", "export_onnx", "onnx_session", "to_onnx"]

PROBA_TOLERANCE = 1e-5
#: Regressors: |onnx - sklearn| / max(|sklearn|, 1). Looser than the probabilities' bound because
#: ONNX Runtime's SVMRegressor sums its kernel terms in float32 (measured ~3e-5 on slip in percent).
VALUE_TOLERANCE = 1e-4
TARGET_OPSET = {"": 17, "ai.onnx.ml": 3}
INPUT = "features"
_TREES = (DecisionTreeClassifier, DecisionTreeRegressor, RandomForestClassifier, RandomForestRegressor,
          ExtraTreesClassifier, HistGradientBoostingClassifier, HistGradientBoostingRegressor)


register_zoo_converters()  # the zoo's svm and mlp classes (workbench.deploy.onnx_pairwise_svm)
#: The workbench's own estimators that convert anyway (a registered skl2onnx converter).
_CONVERTIBLE_OWN = (PairwiseLinearSVC, BatchedMLPClassifier, OneDALRandomForestClassifier, OneDALRandomForestRegressor)


class OnnxParityError(WorkbenchError):
    """The converted graph does not reproduce the model (a converter problem, not the user's)."""


def _steps(estimator: Any) -> list[Any]:
    if isinstance(estimator, Pipeline):
        return [s for _, step in estimator.steps for s in _steps(step)]
    return [estimator]


def _is_tree_model(estimator: Any) -> bool:
    return isinstance(final_step(estimator), _TREES)


def _refuse(label: str, estimator: Any, why: str) -> UserError:
    name = type(final_step(estimator)).__name__
    return UserError(
        f"model {label!r} ({name}) cannot be exported to ONNX: {why}. ONNX export covers scikit-learn's trees, "
        "forests, gradient boosting, linear and kernel SVMs, MLPs, logistic regression, k-NN, naive Bayes and "
        "scaling pipelines of them; export this model as .wbm (workbench export STUDY.yaml) instead"
    )


def _cast_input_to_float(model: onnx.ModelProto) -> onnx.ModelProto:
    """Make a float-input graph read the double input ``features`` through one Cast node."""
    graph = model.graph
    (inp,) = graph.input
    inner = f"{INPUT}_float32"
    for node in graph.node:
        node.input[:] = [inner if i == inp.name else i for i in node.input]
    n_features = inp.type.tensor_type.shape.dim[1].dim_value
    graph.input.remove(inp)
    graph.input.append(helper.make_tensor_value_info(INPUT, onnx.TensorProto.DOUBLE, [None, n_features]))
    graph.node.insert(0, helper.make_node("Cast", [INPUT], [inner], to=onnx.TensorProto.FLOAT, name="cast_to_float"))
    return model


def to_onnx(estimator: Any, features: tuple[str, ...], *, label: str = "model",
            metadata: dict[str, Any] | None = None) -> onnx.ModelProto:
    """Convert a fitted scikit-learn estimator (or pipeline) to an ONNX graph with the workbench's metadata.

    Raises
    ------
    UserError
        When skl2onnx cannot convert the model (the message names it and the convertible families).
    """
    own = [type(s).__name__ for s in _steps(estimator)
           if type(s).__module__.startswith("workbench.") and not isinstance(s, _CONVERTIBLE_OWN)]
    if own:
        raise _refuse(label, estimator, f"{own[0]} is the workbench's own estimator and has no ONNX converter")
    final = final_step(estimator)
    model = _convert(estimator, len(features), label, double=not _is_tree_model(estimator))
    if not _runs_in_double(model):  # e.g. ONNX Runtime's SVMRegressor: float only
        model = _convert(estimator, len(features), label, double=False)
    if is_classifier(final) and not hasattr(estimator, "predict_proba"):
        _rename_output(model, "probabilities", "scores")  # decision values, not probabilities: say so
    meta = {"features": list(features), **(metadata or {})}
    if is_classifier(final):
        meta["classes"] = [str(c) for c in final.classes_]
    for key, value in meta.items():
        entry = model.metadata_props.add()
        entry.key, entry.value = f"workbench.{key}", value if isinstance(value, str) else json.dumps(value)
    model.doc_string = f"Slip workbench model {label!r}: input 'features' (double, columns {list(features)})"
    onnx.checker.check_model(model)
    return model


def _convert(estimator: Any, n: int, label: str, *, double: bool) -> onnx.ModelProto:
    final = final_step(estimator)
    options = {id(final): {"zipmap": False}} if is_classifier(final) else None
    kind = DoubleTensorType if double else FloatTensorType
    try:
        with warnings.catch_warnings():
            # skl2onnx reads attributes scikit-learn 1.9 deprecates (SVC.probA_) and hands protobuf a
            # bool for an int: its own noise, not the user's; the parity check judges the result.
            warnings.simplefilter("ignore", FutureWarning)
            warnings.simplefilter("ignore", DeprecationWarning)
            model = convert_sklearn(estimator, initial_types=[(INPUT, kind([None, n]))], options=options,
                                    target_opset=TARGET_OPSET)
    except (MissingConverter, MissingShapeCalculator, NotImplementedError, RuntimeError, ValueError) as exc:
        raise _refuse(label, estimator, f"skl2onnx cannot convert it ({str(exc).splitlines()[0]})") from None
    return model if double else _cast_input_to_float(model)


def _runs_in_double(model: onnx.ModelProto) -> bool:
    """Whether ONNX Runtime has kernels for every node of a double-input graph."""
    try:
        onnx_session(model)
    except Exception:  # noqa: BLE001 - ORT raises its own NotImplemented/Fail types for a missing kernel
        return False
    return True


def _rename_output(model: onnx.ModelProto, old: str, new: str) -> None:
    for node in model.graph.node:
        node.output[:] = [new if o == old else o for o in node.output]
    for out in model.graph.output:
        if out.name == old:
            out.name = new


def onnx_session(model: onnx.ModelProto | bytes | str | Path) -> ort.InferenceSession:
    """An ONNX Runtime CPU session of a model (object, bytes or file)."""
    if isinstance(model, onnx.ModelProto):
        model = model.SerializeToString()
    elif isinstance(model, Path):
        model = str(model)
    return ort.InferenceSession(model, providers=["CPUExecutionProvider"])


def check_parity(model: onnx.ModelProto | ort.InferenceSession, estimator: Any, X: np.ndarray) -> dict[str, Any]:
    """Run the graph on ``X`` and compare it with the estimator.

    Returns ``rows``, ``label_mismatches`` (classifiers), ``max_proba_diff`` (models with
    ``predict_proba``; else None) and ``max_value_rel_diff`` (regressors).
    """
    session = model if isinstance(model, ort.InferenceSession) else onnx_session(model)
    X = np.ascontiguousarray(X, dtype=np.float64)
    outputs = dict(zip([o.name for o in session.get_outputs()], session.run(None, {INPUT: X}), strict=True))
    report: dict[str, Any] = {"rows": int(len(X)), "label_mismatches": None, "max_proba_diff": None,
                              "max_value_rel_diff": None}
    if is_classifier(final_step(estimator)):
        expected = np.asarray(estimator.predict(X)).astype(str)
        report["label_mismatches"] = int((np.asarray(outputs["label"]).astype(str) != expected).sum())
        if hasattr(estimator, "predict_proba") and "probabilities" in outputs:
            report["max_proba_diff"] = float(np.abs(outputs["probabilities"] - estimator.predict_proba(X)).max())
    else:
        expected = np.asarray(estimator.predict(X), float).reshape(len(X), -1)
        got = np.asarray(next(iter(outputs.values())), float).reshape(len(X), -1)
        scale = np.maximum(np.abs(expected), 1.0)
        report["max_value_rel_diff"] = float((np.abs(got - expected) / scale).max())
    return report


def _parity_ok(report: dict[str, Any]) -> bool:
    return (report["label_mismatches"] in (None, 0)
            and (report["max_proba_diff"] is None or report["max_proba_diff"] <= PROBA_TOLERANCE)
            and (report["max_value_rel_diff"] is None or report["max_value_rel_diff"] <= VALUE_TOLERANCE))


def export_onnx(path: str | Path, decision: Any, dataset: Any, *, config: Any = None,
                max_check_rows: int = 20_000) -> Path:
    """Write the decision stage's chosen model as ONNX after checking it against ONNX Runtime.

    Raises
    ------
    UserError
        The chosen model cannot be converted (named in the message).
    OnnxParityError
        ONNX Runtime disagrees with the model on the study's rows (nothing is written).
    """
    features = tuple(decision.features)
    label = model_label(decision.spec) if getattr(decision, "spec", None) is not None else str(decision.chosen)
    metadata = {
        "task": dataset.task, "model": label, "study": getattr(config, "name", None) or "",
        "class_edges": list(dataset.class_edges) if dataset.class_edges else None,
        "data_fingerprint": dataset.fingerprint, "simulated": bool(getattr(dataset, "simulated", False)),
    }
    model = to_onnx(decision.estimator, features, label=label, metadata=metadata)
    X = dataset.frame.loc[:, list(features)].to_numpy(dtype=np.float64)[:max_check_rows]
    report = check_parity(model, decision.estimator, X)
    if not _parity_ok(report):
        raise OnnxParityError(f"the ONNX graph of {label!r} disagrees with the model on the study's rows ({report}); "
                              "not written")
    entry = model.metadata_props.add()
    entry.key, entry.value = "workbench.parity", json.dumps(
        {**report, "proba_tolerance": PROBA_TOLERANCE, "value_tolerance": VALUE_TOLERANCE})
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(model.SerializeToString())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path
