"""The fitted-model panel: every parameter of the chosen, fitted model; the wrapper's scorer named when it differs."""

from __future__ import annotations

from types import SimpleNamespace

from sklearn.pipeline import Pipeline
from sklearn.preprocessing import StandardScaler
from sklearn.svm import SVC

from workbench.report.fitted_model import fitted_model_section, parameter_frame
from workbench.report.model import ReportContext, Table, Text


def test_parameter_frame_lists_nested_parameters():
    est = Pipeline([("scale", StandardScaler()), ("model", SVC(C=3.0, kernel="poly", degree=4))])
    frame = parameter_frame(est).set_index("parameter")["value"]
    assert frame["model__C"] == "3.0" and frame["model__degree"] == "4" and frame["model__kernel"] == "'poly'"
    assert frame["model"] == "SVC" and frame["scale__with_mean"] == "True"
    assert "steps" not in frame.index


def test_panel_names_the_model_and_the_wrapper_scorer():
    decision = SimpleNamespace(estimator=SVC(C=2.0), chosen="svm", features=("a", "b"))
    rc = ReportContext(config=None, dataset=None, splits=None, manifest={},
                       results={"wrapper_selection": SimpleNamespace(model="naive_bayes")})
    sec = fitted_model_section(decision, rc)
    texts = [b.text for b in sec.blocks if isinstance(b, Text)]
    assert "Chosen model: svm = SVC, fitted on 2 feature(s): a, b." in texts[0]
    assert any("scored with naive_bayes; the decision then chose svm" in t for t in texts)
    table = next(b for b in sec.blocks if isinstance(b, Table))
    assert "C" in set(table.frame["parameter"])
    assert fitted_model_section(None, rc) is None
    assert fitted_model_section(SimpleNamespace(estimator=None, chosen="svm", features=()), rc) is None
