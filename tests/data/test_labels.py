"""Slip classes, the embedding rule and cleaning, on hand-made streams."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from pydantic import ValidationError

from workbench.data.cleaning import drop_out_of_range_slip
from workbench.data.features import build_feature_table
from workbench.data.labels import EmbeddingRule, LabelSpec, add_labels, embedded_mask, slip_classes
from workbench.data.recipe import FeatureRecipe
from workbench.errors import DataError


def test_slip_classes_edges_inclusive_on_the_left():
    s = np.array([0.0, 29.999, 30.0, 45.0, 59.999, 60.0, 100.0])
    assert list(slip_classes(s)) == ["low", "low", "moderate", "moderate", "moderate", "high", "high"]


def test_custom_edges_and_names():
    got = slip_classes([5, 20, 50], edges=(10.0,), names=("ok", "slipping"))
    assert list(got) == ["ok", "slipping", "slipping"]
    with pytest.raises(ValidationError, match="one more entry than labels.edges"):
        LabelSpec(edges=(30.0,), names=("a", "b", "c"))
    with pytest.raises(ValidationError, match="strictly increasing"):
        LabelSpec(edges=(60.0, 30.0))
    with pytest.raises(ValidationError, match="reserved"):
        LabelSpec(names=("low", "moderate", "embedded"), embedding=True)
    with pytest.raises(DataError):
        slip_classes([np.nan])


def _stream(stall_after_high: bool, n=400):
    """Hand-made run at 100 Hz: 2 s at 20 % slip, 1 s at 95 % (or 20 %), 1 s stalled."""
    t = np.arange(n) / 100.0
    slip = np.full(n, 20.0)
    slip[200:300] = 95.0 if stall_after_high else 20.0
    torque = np.full(n, 20.0)
    torque[200:300] = 35.0
    omega = np.full(n, 1.0)
    slip[300:] = 0.0  # both velocities ~0: the testbed logs 0 %
    torque[300:] = 50.0
    omega[300:] = 0.0
    return pd.DataFrame({"run": 0, "t": t, "slip": slip, "torque": torque, "omega_wheel": omega})


def test_embedded_after_high_slip_episode():
    run = _stream(True)
    mask = embedded_mask(run)
    assert mask[300:].all() and not mask[:300].any()
    labels = add_labels(run, LabelSpec(embedding=True))
    assert (labels[300:] == "embedded").all()
    assert (labels[:200] == "low").all() and (labels[200:300] == "high").all()
    # Without the fourth class the stalled wheel looks like low slip (paper 001's artefact).
    assert (add_labels(run, LabelSpec())[300:] == "low").all()


def test_stall_without_high_slip_is_not_embedding():
    assert not embedded_mask(_stream(False)).any()


def test_embedding_rule_parameters():
    run = _stream(True)
    # Lookback shorter than the gap between the high-slip episode and the stall: not embedded.
    run2 = run.copy()
    run2.loc[200:299, "slip"] = 20.0
    run2.loc[150:159, "slip"] = 95.0  # high slip ended 1.4 s before the stall
    assert not embedded_mask(run2, EmbeddingRule(lookback=1.0)).any()
    assert embedded_mask(run2, EmbeddingRule(lookback=2.0))[300:].all()
    # Absolute torque limit above the plateau: nothing qualifies.
    assert not embedded_mask(run, EmbeddingRule(torque_limit=80.0)).any()
    # A stall shorter than min_duration is ignored.
    assert not embedded_mask(run, EmbeddingRule(min_duration=2.0)).any()


def test_feature_table_four_classes():
    run = _stream(True)
    for c in ("accel_x", "gyro_y", "accel_z"):
        run[c] = np.random.default_rng(0).standard_normal(len(run))
    ft = build_feature_table([run], FeatureRecipe(variance_window=10), LabelSpec(embedding=True))
    assert list(ft["label"].cat.categories) == ["low", "moderate", "high", "embedded"]
    assert (ft.loc[ft.t >= 3.0, "label"] == "embedded").all()


def test_cleaning_reports_dropped_count():
    df = pd.DataFrame({"slip": [-0.1, 0.0, 50.0, 100.0, 100.5, np.nan], "x": range(6)})
    kept, n = drop_out_of_range_slip(df)
    assert n == 3
    assert list(kept["x"]) == [1, 2, 3]
    with pytest.raises(DataError):
        drop_out_of_range_slip(pd.DataFrame({"a": [1]}))


def test_label_spec_scalar_and_vector_class_of_a_slip_estimate():
    # hand case: edges (30, 60) -> [-inf, 30) low, [30, 60) moderate, [60, inf) high
    spec = LabelSpec()
    values = [-5.0, 0.0, 29.999, 30.0, 59.999, 60.0, 150.0]
    expected = ["low", "low", "low", "moderate", "moderate", "high", "high"]
    assert [spec.class_of(v) for v in values] == expected
    assert list(spec.classes_of(np.array(values))) == expected
    # a NaN estimate falls in the last class, as numpy.searchsorted / digitize put it
    assert spec.class_of(float("nan")) == "high" and list(spec.classes_of(np.array([np.nan]))) == ["high"]


def test_label_spec_class_probabilities_hand_case():
    # N(30, 10^2): P(v < 30) = 0.5, P(30 <= v < 60) = Phi(3) - 0.5 = 0.49865, P(v >= 60) = 0.00135
    p = LabelSpec().class_probabilities(np.array([30.0]), np.array([10.0]))[0]
    np.testing.assert_allclose(p, [0.5, 0.4986501, 0.0013499], atol=1e-6)


def test_label_spec_from_a_model_files_classes_and_edges():
    three = LabelSpec.from_classes(["low", "moderate", "high"], [30, 60])
    assert three == LabelSpec() and three.manifest_fields() == {"classes": ["low", "moderate", "high"],
                                                                 "class_edges": [30.0, 60.0]}
    four = LabelSpec.from_classes(["low", "moderate", "high", "embedded"], [30.0, 60.0])
    assert four.embedding and four.names == ("low", "moderate", "high")
    assert LabelSpec.from_classes(**four.manifest_fields()) == four
    with pytest.raises(ValueError, match="one more entry"):
        LabelSpec.from_classes(["low", "high"], [30.0, 60.0])
