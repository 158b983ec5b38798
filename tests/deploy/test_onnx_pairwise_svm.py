"""The zoo's ``svm`` (one-vs-one liblinear SVMs) under ONNX Runtime: the same label on every row for
string and integer labels and four classes (skl2onnx's one-vs-one converter alone gives the class
index, and only as int64)."""

from __future__ import annotations

import numpy as np
import pytest

from workbench.deploy.onnx_export import check_parity, onnx_session, to_onnx
from workbench.evaluation.models import build_model


@pytest.mark.parametrize("labels", [np.array(["b", "a", "d", "c"]), np.array([3, 10, 0, 7])])
def test_pairwise_svm_graph_gives_the_labels(labels):
    rng = np.random.default_rng(1)
    X = rng.normal(size=(800, 3))
    y = labels[np.digitize(X[:, 0] + 0.7 * X[:, 1] + rng.normal(0, 0.4, 800), [-1.0, 0.0, 1.0])]
    est = build_model("svm", n_features=3, n_classes=4, seed=0).fit(X[:400], y[:400])
    model = to_onnx(est, ("f0", "f1", "f2"), label="svm")
    report = check_parity(model, est, X[400:])
    assert report["label_mismatches"] == 0
    label = onnx_session(model).run(["label"], {"features": X[400:410]})[0]
    assert label.shape == (10,)
    assert list(label) == list(est.predict(X[400:410]))
