"""Typed stage contracts: annotations read from the signature, checked at validate."""

from __future__ import annotations

from dataclasses import dataclass

import pytest

import workbench.study as study_module
from workbench.cli import main
from workbench.engine.contracts import ChosenModel, ScoredModels, satisfies
from workbench.engine.stage import StageParams, stage


@dataclass(frozen=True)
class Counts:
    total: int


@dataclass(frozen=True)
class Scores:
    scores: dict
    metric: str = "kappa"


class P(StageParams):
    pass


@stage("produce", version=1, params=P)
def produce(ctx, params: P) -> Counts:
    """Counts, no scores."""
    return Counts(1)


@stage("score", version=1, params=P)
def score(ctx, params: P) -> Scores:
    """Scores of models."""
    return Scores({})


@stage("consume", version=1, params=P)
def consume(ctx, params: P, *, produce: ScoredModels, score: ScoredModels | None = None) -> dict:
    """Reads scores from 'produce' (which has none: a mismatch)."""
    return {}


@stage("consume_ok", version=1, params=P)
def consume_ok(ctx, params: P, *, score: ScoredModels, produce: Counts) -> dict:
    """Well typed."""
    return {}


def test_inputs_of_reads_annotations():
    assert consume.input_types["produce"] is ScoredModels
    assert consume.required == ("produce",) and consume.optional == ("score",)
    assert produce.result_type is Counts


def test_satisfies_classes_protocols_and_optionals():
    assert satisfies(Scores, ScoredModels)  # structural: Scores has .scores
    assert not satisfies(Counts, ScoredModels)
    assert satisfies(Counts, Counts) and not satisfies(Scores, Counts)
    assert satisfies(Scores, ScoredModels | None)
    assert not satisfies(Scores, ChosenModel)
    assert satisfies(None, ScoredModels)  # an undeclared result type is not checked


STUDY = "name: typed\ndata: {source: simulated_single_wheel, runs: 2}\nstages: {produce: {}, score: {}, %s: {}}\n"


@pytest.mark.parametrize(("consumer", "code"), [("consume", 2), ("consume_ok", 0)])
def test_validate_rejects_a_mismatched_upstream_type_with_exit_2(tmp_path, monkeypatch, capsys, consumer, code):
    registry = {s.name: s for s in (produce, score, consume, consume_ok)}
    monkeypatch.setattr(study_module, "REGISTRY", registry)
    path = tmp_path / "typed.yaml"
    path.write_text(STUDY % consumer)
    assert main(["validate", "--no-data", str(path)]) == code
    err = capsys.readouterr().err
    if code:
        assert "stage 'consume' reads input 'produce' as ScoredModels, but stage 'produce' returns Counts" in err
        assert "typed.yaml" in err
    else:
        assert err == ""


def test_the_built_in_stages_are_well_typed():
    from workbench.engine.contracts import check_contracts
    from workbench.stages import REGISTRY

    check_contracts(list(REGISTRY), REGISTRY)


def test_the_result_protocols_hold_for_the_results_that_feed_them():
    from workbench.engine.contracts import ScoredSpecs, SubsetSearch
    from workbench.stages.baselines import BaselinesResult
    from workbench.stages.decision import DecisionResult
    from workbench.stages.eda import EdaResult
    from workbench.stages.tuning import TuningResult
    from workbench.stages.wrapper_selection import WrapperResult

    assert satisfies(BaselinesResult, ScoredSpecs) and satisfies(TuningResult, ScoredSpecs)
    assert satisfies(DecisionResult, ChosenModel) and satisfies(WrapperResult, SubsetSearch)
    assert not satisfies(EdaResult, ScoredSpecs) and not satisfies(EdaResult, SubsetSearch)
    assert not satisfies(WrapperResult, ChosenModel)
