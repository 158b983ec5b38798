"""Test-row audit: on a dev/CV/test study no stage before the decision fits or scores on a test row.

Every model of every stage is built by ``build_model`` (the evaluation layer's one entry point);
the test wraps each built estimator's ``fit``/``predict``/``predict_proba`` and the filter
rankings, and maps the rows it is handed back to their row indices by value (every feature value
of the toy table is a distinct float). The moment the decision rule returns is logged too: test
rows may be read only after it, and only to score (never to fit).
"""

from __future__ import annotations

import sys

import numpy as np
import pytest

from tests.conftest import make_toy_context
from workbench.evaluation import models as models_module
from workbench.stages import REGISTRY
from workbench.stages import decision as decision_module
from workbench.stages import filter_selection as filter_module

CHAIN = {
    "filter_selection": {},
    "wrapper_selection": {"model": "j48"},
    "baselines": {"models": ["zero_r", "one_r", "naive_bayes", "j48"]},
    "tuning": {"sweep": {"model": "j48", "parameter": "min_samples_leaf", "values": [1, 5]},
               "search": {"j48": {"model": "j48", "n_trials": 2}}, "inner_folds": 2},
    "significance": {},
    "decision": {},
}


class Audit:
    """Log of (stage, kind, rows) for every fit and score, plus the decision marker."""

    def __init__(self, dataset):
        self.lookup: dict[float, int] = {}
        for col in dataset.features:
            for row, value in enumerate(dataset.frame[col].to_numpy(dtype=float)):
                self.lookup[float(value)] = row
        assert len(self.lookup) == dataset.n_rows * len(dataset.features), "feature values must be distinct"
        self.events: list[tuple[str, str, frozenset[int]]] = []
        self.stage = "?"

    def rows(self, X) -> frozenset[int]:
        first = np.asarray(X, dtype=float)[:, 0]
        return frozenset(self.lookup[float(v)] for v in first)  # KeyError = an unknown row: fail loudly

    def record(self, kind: str, X) -> None:
        self.events.append((self.stage, kind, self.rows(X)))


def _instrument(monkeypatch, audit: Audit) -> None:
    original = models_module.build_model

    def spy_build(*args, **kwargs):
        est = original(*args, **kwargs)
        for name, kind in (("fit", "fit"), ("predict", "score"), ("predict_proba", "score")):
            method = getattr(est, name, None)
            if method is None:
                continue

            def wrapped(X, *a, _m=method, _k=kind, _name=name, **kw):
                audit.record(_k, X)
                out = _m(X, *a, **kw)
                return est if _name == "fit" else out

            setattr(est, name, wrapped)
        return est

    for mod in list(sys.modules.values()):
        if getattr(mod, "__name__", "").startswith("workbench.") and getattr(mod, "build_model", None) is original:
            monkeypatch.setattr(mod, "build_model", spy_build)
    for name in ("pearson_ranking", "info_gain_ranking", "one_r_ranking", "mutual_info_ranking"):
        fn = getattr(filter_module, name)

        def ranking(X, *a, _fn=fn, **kw):
            audit.record("score", X)
            return _fn(X, *a, **kw)

        monkeypatch.setattr(filter_module, name, ranking)
    choose = decision_module.choose_model

    def marked(*a, **kw):
        out = choose(*a, **kw)
        audit.events.append(("decision", "decided", frozenset()))
        return out

    monkeypatch.setattr(decision_module, "choose_model", marked)


@pytest.mark.slow
def test_no_stage_before_the_decision_fits_or_scores_a_test_row(tmp_path, monkeypatch):
    ctx = make_toy_context(protocol="dev_cv_test", n_splits=3, n_repeats=1, workdir=tmp_path)
    test = frozenset(ctx.splits.test.tolist())
    assert test and ctx.splits.dev is not None
    audit = Audit(ctx.dataset)
    _instrument(monkeypatch, audit)
    results = {}
    for name, raw in CHAIN.items():
        spec = REGISTRY[name]
        audit.stage = name
        inputs = {d: results[d] for d in (*spec.required, *spec.optional) if d in results}
        results[name] = spec.fn(ctx, spec.Params.model_validate(raw), **inputs)

    marker = next(i for i, e in enumerate(audit.events) if e[1] == "decided")
    before, after = audit.events[:marker], audit.events[marker + 1:]
    stages_seen = {stage for stage, _, _ in before}
    assert {"filter_selection", "wrapper_selection", "baselines", "tuning"} <= stages_seen  # the audit saw them
    assert any(kind == "fit" for _, kind, _ in before) and any(kind == "score" for _, kind, _ in before)
    leaks = [(stage, kind, len(rows & test)) for stage, kind, rows in before if rows & test]
    assert not leaks, f"test rows touched before the decision: {leaks[:5]}"
    # After the choice: the test set is scored (so the audit can see test rows), never fitted on.
    assert any(kind == "score" and rows & test for _, kind, rows in after)
    assert not [e for e in after if e[1] == "fit" and e[2] & test]
    assert all(stage == "decision" for stage, _, _ in after)
    dec = results["decision"]
    assert dec.post_decision is not None and set(dec.test_rows.tolist()) == set(test)
