"""skl2onnx converters for the zoo's ``svm`` (:class:`~workbench.estimators.pairwise_svm.PairwiseLinearSVC`) and ``mlp``.

The estimator is a scikit-learn ``OneVsOneClassifier`` of ``LinearSVC``s, so skl2onnx's own
one-vs-one converter builds the graph (every pairwise decision value, the votes plus normalised
confidences of ``_ovr_decision_function``, their arg-max). That converter ends in the *index*
of the winning class (``int64``) whatever the labels are; this wrapper maps the index to the
label (``ai.onnx.ml.LabelEncoder``: index ``k`` -> ``classes_[k]``, string or integer labels)
and flattens it to ``[N]``, as every other classifier's ``label`` output.
"""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
from skl2onnx import update_registered_converter
from skl2onnx.common.data_types import Int64TensorType
from skl2onnx.operator_converters.multilayer_perceptron import convert_sklearn_mlp_classifier
from skl2onnx.operator_converters.one_vs_one_classifier import convert_one_vs_one_classifier
from skl2onnx.shape_calculators.linear_classifier import calculate_linear_classifier_output_shapes

from workbench.estimators.batched_mlp import BatchedMLPClassifier
from workbench.estimators.pairwise_svm import PairwiseLinearSVC

ALIAS = "WorkbenchPairwiseLinearSVC"


def convert_pairwise_linear_svc(scope, operator, container) -> None:
    """skl2onnx converter: the one-vs-one graph, then class index -> class label."""
    index = scope.declare_local_variable("ovo_class_index", Int64TensorType())
    inner = SimpleNamespace(inputs=operator.inputs, outputs=[index, operator.outputs[1]],
                            raw_operator=operator.raw_operator)
    convert_one_vs_one_classifier(scope, inner, container)
    classes = operator.raw_operator.classes_
    flat = scope.get_unique_variable_name("ovo_class_index_flat")
    shape = scope.get_unique_variable_name("flat_shape")
    container.add_initializer(shape, 7, [1], [-1])  # 7 = TensorProto.INT64
    container.add_node("Reshape", [index.onnx_name, shape], [flat], name=scope.get_unique_operator_name("Reshape"))
    keys = list(range(len(classes)))
    if np.issubdtype(np.asarray(classes).dtype, np.integer):
        values = {"values_int64s": [int(c) for c in classes]}
    else:
        values = {"values_strings": [str(c) for c in classes]}
    container.add_node("LabelEncoder", [flat], [operator.outputs[0].full_name], op_domain="ai.onnx.ml", op_version=2,
                       name=scope.get_unique_operator_name("LabelEncoder"), keys_int64s=keys, **values)


def register() -> None:
    """Make :func:`skl2onnx.convert_sklearn` convert :class:`PairwiseLinearSVC` and the zoo's ``mlp``
    (:class:`~workbench.estimators.batched_mlp.BatchedMLPClassifier`, an ``MLPClassifier``: its converter applies
    as it is). Idempotent."""
    update_registered_converter(BatchedMLPClassifier, "WorkbenchBatchedMLPClassifier",
                                calculate_linear_classifier_output_shapes, convert_sklearn_mlp_classifier,
                                options={"zipmap": [False, True, "columns"], "nocl": [False, True],
                                         "output_class_labels": [False, True]})
    update_registered_converter(PairwiseLinearSVC, ALIAS, calculate_linear_classifier_output_shapes,
                                convert_pairwise_linear_svc, options={"zipmap": [True, False, "columns"],
                                                                      "nocl": [True, False]})
