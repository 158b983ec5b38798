"""The tuning stage: sweep = direct cross_validate calls, seeded Optuna, resumable studies, strict spaces."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import optuna
import pytest

from tests.conftest import make_toy_context
from workbench.errors import ConfigError
from workbench.evaluation import ModelSpec, cross_validate
from workbench.stages.tuning import STAGE, SearchFamily, TuningParams, run_search
from workbench.study import parse_study

SMALL_SPACE = {
    "min_samples_leaf": {"type": "int", "low": 1, "high": 20, "log": True},
    "criterion": {"type": "categorical", "choices": ["entropy", "gini"]},
}


def _ctx(tmp_path, name="db"):
    tmp_path.mkdir(parents=True, exist_ok=True)
    ctx = make_toy_context(workdir=tmp_path)
    # A fresh RDB per context: the storage URL comes from the study config.
    optuna_cfg = ctx.config.optuna.model_copy(update={"storage": f"sqlite:///{tmp_path / (name + '.sqlite3')}"})
    return replace(ctx, config=ctx.config.model_copy(update={"optuna": optuna_cfg}))


def test_sweep_curve_equals_direct_cross_validate_calls(tmp_path):
    ctx = _ctx(tmp_path)
    params = TuningParams.model_validate(
        {"sweep": {"model": "j48", "parameter": "min_samples_leaf", "values": [1, 2, 5]}, "search": {}})
    res = STAGE(ctx, params)
    curve = res.sweep.curve.set_index("value")
    for v in (1, 2, 5):
        direct = cross_validate(ModelSpec(name="j48", params={"min_samples_leaf": v}), ctx.dataset, ctx.splits,
                                seed=ctx.seed)
        for m in ("accuracy", "kappa"):
            assert curve.loc[v, f"{m}_mean"] == pytest.approx(np.mean(direct.metrics[m]), abs=1e-15)
            assert curve.loc[v, f"{m}_std"] == pytest.approx(np.std(direct.metrics[m], ddof=1), abs=1e-15)
    means = curve["accuracy_mean"]
    assert res.sweep.best_value == means.idxmax()
    # j48's default leaf size is 2 (Weka's -M 2), which the sweep contains: no extra evaluation.
    assert res.sweep.default_value == 2 and res.sweep.default_label == "j48[min_samples_leaf=2]"
    assert set(res.sweep.test) == {"accuracy", "kappa"}
    assert res.sweep.significant == res.sweep.test["accuracy"]["significant"]


def test_sweep_parameter_is_checked_against_the_estimator(tmp_path):
    ctx = _ctx(tmp_path)
    params = TuningParams.model_validate({"sweep": {"parameter": "min_sample_leaf", "values": [1, 2]}, "search": {}})
    with pytest.raises(ConfigError, match=r"stages\.tuning\.sweep\.parameter.*did you mean 'min_samples_leaf'"):
        STAGE(ctx, params)


def _trials(study_result):
    t = study_result.trials
    return [(int(r.number), r.state, None if np.isnan(r.value) else round(float(r.value), 12), r.params)
            for r in t.itertuples()]


def test_same_seed_gives_identical_trials(tmp_path):
    fam = SearchFamily(model="j48", space=SMALL_SPACE, n_trials=12)
    a = run_search(_ctx(tmp_path / "a"), "j48", fam, ("f1", "f2", "noise"), objective="accuracy", inner_folds=3,
                   pruning=True, evaluate_best=False)
    b = run_search(_ctx(tmp_path / "b"), "j48", fam, ("f1", "f2", "noise"), objective="accuracy", inner_folds=3,
                   pruning=True, evaluate_best=False)
    assert len(a.trials) == 12
    assert _trials(a) == _trials(b)
    assert a.best_params == b.best_params and a.best_value == b.best_value
    # Not trivially identical: the sampler explored more than one configuration.
    assert len({tuple(sorted(p.items())) for p in a.trials["params"]}) > 1


def test_interrupted_study_resumes_to_exactly_n_trials(tmp_path):
    ctx = _ctx(tmp_path)
    feats = ("f1", "f2", "noise")
    first = run_search(ctx, "j48", SearchFamily(model="j48", space=SMALL_SPACE, n_trials=5), feats,
                       objective="accuracy", inner_folds=3, pruning=True, evaluate_best=False)
    assert first.n_finished == 5 and first.n_resumed == 0
    second = run_search(ctx, "j48", SearchFamily(model="j48", space=SMALL_SPACE, n_trials=12), feats,
                        objective="accuracy", inner_folds=3, pruning=True, evaluate_best=False)
    assert second.study_name == first.study_name
    assert second.n_resumed == 5 and second.n_run_now == 7 and second.n_finished == 12
    study = optuna.load_study(study_name=second.study_name, storage=ctx.optuna_storage)
    finished = [t for t in study.trials if t.state in (optuna.trial.TrialState.COMPLETE,
                                                       optuna.trial.TrialState.PRUNED)]
    assert len(finished) == 12
    # The first five trials are the interrupted run's, untouched.
    assert _trials(second)[:5] == _trials(first)
    # Asking again for 12 runs nothing.
    third = run_search(ctx, "j48", SearchFamily(model="j48", space=SMALL_SPACE, n_trials=12), feats,
                       objective="accuracy", inner_folds=3, pruning=True, evaluate_best=False)
    assert third.n_run_now == 0 and third.n_finished == 12


def test_search_never_touches_the_untouched_test_rows(tmp_path, monkeypatch):
    ctx = make_toy_context(protocol="dev_cv_test", n_splits=3, n_repeats=1, workdir=tmp_path)
    seen = set()
    from workbench.stages.tuning import search as mod  # _inner_folds lives in the search module

    original = mod._inner_folds

    def spy(*args, **kw):
        folds = original(*args, **kw)
        for tr, te in folds:
            seen.update(tr.tolist()), seen.update(te.tolist())
        return folds

    monkeypatch.setattr(mod, "_inner_folds", spy)
    run_search(ctx, "j48", SearchFamily(model="j48", space=SMALL_SPACE, n_trials=2), ctx.dataset.features,
               objective="accuracy", inner_folds=3, pruning=False, evaluate_best=False)
    assert seen == set(ctx.splits.pool.tolist())
    assert not seen & set(ctx.splits.test.tolist())


def test_stage_result_has_tuned_model_on_the_shared_folds(tmp_path):
    ctx = _ctx(tmp_path)
    params = TuningParams.model_validate(
        {"sweep": None, "search": {"tree": {"model": "j48", "space": SMALL_SPACE, "n_trials": 6}}})
    res = STAGE(ctx, params)
    fam = res.families["tree"]
    assert fam.tuned_spec.label == "tree (tuned)"
    assert fam.tuned_spec.params == fam.best_params
    direct = cross_validate(fam.tuned_spec, ctx.dataset, ctx.splits, seed=ctx.seed)
    np.testing.assert_array_equal(fam.tuned_scores.metrics["accuracy"], direct.metrics["accuracy"])
    assert list(res.tuned_scores) == ["tree (tuned)"]
    assert list(fam.history.columns) == ["number", "value", "best_value"]
    assert (np.diff(fam.history["best_value"]) >= 0).all()


def test_selected_features_from_wrapper_selection(tmp_path):
    ctx = _ctx(tmp_path)

    class Wrapper:
        best = ("f1", "f2")

    params = TuningParams.model_validate({"sweep": {"values": [2]}, "search": {}})
    res = STAGE(ctx, params, wrapper_selection=Wrapper())
    assert res.features == ("f1", "f2") and res.features_from == "wrapper_selection"
    res = STAGE(ctx, params.model_copy(update={"use_selected_features": False}), wrapper_selection=Wrapper())
    assert res.features == ("f1", "f2", "noise")


REGISTRY = {"tuning": STAGE}
BASE = {"name": "t", "data": {"source": "table", "path": "x.csv", "target": "y"}}


@pytest.mark.parametrize(
    ("space", "pattern"),
    [
        ({"max_depth": {"type": "int", "low": 10, "high": 2}}, r"stages\.tuning\.search\.tree\.space\.max_depth.*'low' must be below"),
        ({"max_depth": {"type": "integer", "low": 1, "high": 2}}, r"stages\.tuning\.search\.tree\.space\.max_depth\.type"),
        ({"alpha": {"type": "float", "low": 0, "high": 1, "log": True}}, r"space\.alpha.*log dimension needs low > 0"),
        ({"criterion": {"type": "categorical"}}, r"space\.criterion.*non-empty 'choices'"),
        ({"max_depth": {"type": "int", "low": 1, "hihg": 5}}, r"unknown key 'stages\.tuning\.search\.tree\.space\.max_depth\.hihg'"),
    ],
)
def test_bad_space_gives_config_error_naming_the_key(space, pattern):
    raw = {**BASE, "stages": {"tuning": {"search": {"tree": {"model": "j48", "space": space}}}}}
    with pytest.raises(ConfigError, match=pattern):
        parse_study(raw, "t.yaml", REGISTRY)


def test_space_parameter_unknown_to_the_estimator(tmp_path):
    ctx = _ctx(tmp_path)
    params = TuningParams.model_validate(
        {"sweep": None, "search": {"tree": {"model": "j48", "space": {"max_dept": {"type": "int", "low": 2, "high": 5}}}}})
    with pytest.raises(ConfigError, match=r"stages\.tuning\.search\.tree\.space\.max_dept.*did you mean 'max_depth'"):
        STAGE(ctx, params)


def test_default_search_is_j48_with_100_trials_and_default_spaces_are_valid(tmp_path):
    params = TuningParams()
    assert list(params.search) == ["j48"] and params.search["j48"].n_trials == 100 and params.inner_folds == 3
    assert params.sweep.values == tuple(range(1, 11))
    from workbench.stages.tuning import DEFAULT_SPACES, _check_param, _final_params

    for model, space in DEFAULT_SPACES.items():
        valid = _final_params(ModelSpec(name=model), 3, 3)
        for name in space:
            _check_param(name, valid, f"DEFAULT_SPACES.{model}.{name}", model)
