"""skl2onnx converters for the zoo's ``svm`` (:class:`~workbench.estimators.pairwise_svm.PairwiseLinearSVC`) and ``mlp``.

The svm is built by hand from its binary SVMs (skl2onnx's one-vs-one converter reproduces
scikit-learn's confidence tie-break, not the vote rule of :class:`PairwiseLinearSVC`, and ends in
an int64 class index): decision values ``X W + b`` of every pair, their wins, the votes with the
tie-break (``vote_matrix_``, ``vote_offset_``), arg-max, and ``ai.onnx.ml.LabelEncoder`` from
index to label (string or integer labels). Outputs ``label`` ``[N]`` and the vote scores.
The mlp is an ``MLPClassifier``: skl2onnx's own converter applies unchanged.
"""

from __future__ import annotations

import numpy as np
from skl2onnx import update_registered_converter
from skl2onnx.common.data_types import guess_proto_type
from skl2onnx.operator_converters.multilayer_perceptron import convert_sklearn_mlp_classifier
from skl2onnx.operator_converters.random_forest import (
    convert_sklearn_random_forest_classifier,
    convert_sklearn_random_forest_regressor_converter,
)
from skl2onnx.proto import onnx_proto
from skl2onnx.shape_calculators.linear_classifier import calculate_linear_classifier_output_shapes
from skl2onnx.shape_calculators.linear_regressor import calculate_linear_regressor_output_shapes

from workbench.estimators.batched_mlp import BatchedMLPClassifier
from workbench.estimators.onedal_forest import OneDALRandomForestClassifier, OneDALRandomForestRegressor
from workbench.estimators.pairwise_svm import PairwiseLinearSVC

ALIAS = "WorkbenchPairwiseLinearSVC"


def convert_pairwise_linear_svc(scope, operator, container) -> None:
    """skl2onnx converter: pairwise linear decision values, votes with the tie-break, arg-max, label.

    ``scores = (X W + b > 0) @ vote_matrix_ + vote_offset_`` (the estimator's ``decision_function``);
    ``label = classes_[argmax(scores)]``.
    """
    op = operator.raw_operator
    proto = guess_proto_type(operator.inputs[0].type)
    if proto != onnx_proto.TensorProto.DOUBLE:
        proto = onnx_proto.TensorProto.FLOAT
    dtype = np.float64 if proto == onnx_proto.TensorProto.DOUBLE else np.float32
    weights = np.column_stack([est.coef_.ravel() for est in op.estimators_]).astype(dtype)
    bias = np.array([float(est.intercept_[0]) for est in op.estimators_], dtype=dtype)

    def const(name, value):
        full = scope.get_unique_variable_name(name)
        container.add_initializer(full, proto, list(value.shape), value.ravel().tolist())
        return full

    def node(kind, inputs, **attrs):
        out = scope.get_unique_variable_name(kind.lower())
        container.add_node(kind, inputs, [out], name=scope.get_unique_operator_name(kind), **attrs)
        return out

    decision = node("Add", [node("MatMul", [operator.inputs[0].full_name, const("pair_w", weights)]),
                            const("pair_b", bias)])
    wins = node("Cast", [node("Greater", [decision, const("zero", np.zeros(1, dtype))])], to=proto)
    scores = node("Add", [node("MatMul", [wins, const("votes", op.vote_matrix_.astype(dtype))]),
                          const("vote_offset", op.vote_offset_.astype(dtype))])
    container.add_node("Identity", [scores], [operator.outputs[1].full_name], name=scope.get_unique_operator_name("Id"))
    index = node("ArgMax", [scores], axis=1, keepdims=0)
    classes = op.classes_
    if np.issubdtype(np.asarray(classes).dtype, np.integer):
        values = {"values_int64s": [int(c) for c in classes]}
    else:
        values = {"values_strings": [str(c) for c in classes]}
    container.add_node("LabelEncoder", [index], [operator.outputs[0].full_name], op_domain="ai.onnx.ml", op_version=2,
                       name=scope.get_unique_operator_name("LabelEncoder"), keys_int64s=list(range(len(classes))),
                       **values)


def register() -> None:
    """Make :func:`skl2onnx.convert_sklearn` convert :class:`PairwiseLinearSVC`, the zoo's forests and its ``mlp``
    (:class:`~workbench.estimators.batched_mlp.BatchedMLPClassifier`, an ``MLPClassifier``: its converter applies
    as it is). Idempotent."""
    update_registered_converter(BatchedMLPClassifier, "WorkbenchBatchedMLPClassifier",
                                calculate_linear_classifier_output_shapes, convert_sklearn_mlp_classifier,
                                options={"zipmap": [False, True, "columns"], "nocl": [False, True],
                                         "output_class_labels": [False, True]})
    # The zoo's forests are scikit-learn forests once fitted (workbench.estimators.onedal_forest):
    # skl2onnx's own forest converters apply to them unchanged.
    update_registered_converter(OneDALRandomForestClassifier, "WorkbenchOneDALRandomForestClassifier",
                                calculate_linear_classifier_output_shapes, convert_sklearn_random_forest_classifier,
                                options={"zipmap": [True, False, "columns"], "raw_scores": [True, False],
                                         "nocl": [True, False], "output_class_labels": [False, True],
                                         "decision_path": [True, False], "decision_leaf": [True, False]})
    update_registered_converter(OneDALRandomForestRegressor, "WorkbenchOneDALRandomForestRegressor",
                                calculate_linear_regressor_output_shapes,
                                convert_sklearn_random_forest_regressor_converter,
                                options={"decision_path": [True, False], "decision_leaf": [True, False]})
    update_registered_converter(PairwiseLinearSVC, ALIAS, calculate_linear_classifier_output_shapes,
                                convert_pairwise_linear_svc, options={"zipmap": [True, False, "columns"],
                                                                      "nocl": [True, False]})
