"""The zoo's ``svm`` against Weka 3.6.14's SMO (committed predictions, tests/fixtures/weka/weka_smo.json) and
against libsvm's exact linear SVC, on a reduced single-wheel table (1,000 training and 1,000 test rows)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import MinMaxScaler
from sklearn.svm import SVC

from workbench.data.arff import read_arff_text
from workbench.evaluation.models import build_model

WEKA = Path(__file__).resolve().parents[1] / "fixtures" / "weka"


def _table(split: str):
    frame = read_arff_text((WEKA / f"smo_{split}.arff").read_text(), source=split).frame
    return frame.drop(columns="class").to_numpy(dtype=float), frame["class"].to_numpy(dtype=str)


@pytest.fixture(scope="module")
def fitted():
    (X, y), (X_test, y_test) = _table("train"), _table("test")
    weka = np.asarray(json.loads((WEKA / "weka_smo.json").read_text())["predictions"])
    ours = build_model("svm", n_features=4, n_classes=3, seed=0).fit(X, y).predict(X_test)
    libsvm = make_pipeline(MinMaxScaler(), SVC(kernel="linear", C=1.0)).fit(X, y).predict(X_test)
    return y_test, weka, ours, libsvm


def test_svm_reproduces_weka_smo_decisions(fitted):
    y_test, weka, ours, _ = fitted
    assert len(weka) == len(y_test) == 1000
    assert np.mean(ours == weka) >= 0.99  # the same decision on at least 99 % of rows
    assert abs(np.mean(ours == y_test) - np.mean(weka == y_test)) <= 0.005  # accuracy within 0.5 pt


def test_svm_agrees_with_libsvm_linear_svc(fitted):
    y_test, _, ours, libsvm = fitted
    assert np.mean(ours == libsvm) >= 0.99
    assert abs(np.mean(ours == y_test) - np.mean(libsvm == y_test)) <= 0.005
