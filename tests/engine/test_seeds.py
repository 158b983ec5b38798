"""The seed service: one derivation, model seeds keyed on the spec hash (not the display label)."""

import zlib

import numpy as np

from tests.conftest import make_toy_context
from workbench.engine.seeds import FIT_SEED_BOUND, Seeds, derive_seed
from workbench.evaluation import cross_validate
from workbench.evaluation.cross_validation import fold_seed
from workbench.evaluation.models import ModelSpec


def test_derivation_by_hand():
    words = [7, zlib.crc32(b"eda"), 3]
    assert derive_seed(7, "eda", 3) == int(np.random.SeedSequence(words).generate_state(1)[0])
    ident = ModelSpec(name="j48").identity
    assert Seeds(7).model(ident, 2) == derive_seed(7, ident, 2) % FIT_SEED_BOUND == fold_seed(7, ident, 2)


def test_identity_ignores_the_label_but_not_the_params():
    a, b = ModelSpec(name="j48", label="tree A"), ModelSpec(name="j48", label="tree B")
    assert a.identity == b.identity == ModelSpec(name="j48").identity
    assert ModelSpec(name="j48", params={"min_samples_leaf": 5}).identity != a.identity


def test_renaming_a_label_changes_no_result():
    ctx = make_toy_context(n_splits=3, n_repeats=1)
    one = cross_validate(ModelSpec(name="random_forest", label="forest"), ctx.dataset, ctx.splits, seed=ctx.seed)
    two = cross_validate(ModelSpec(name="random_forest", label="renamed"), ctx.dataset, ctx.splits, seed=ctx.seed)
    assert np.array_equal(one.metrics["accuracy"], two.metrics["accuracy"])


def test_identity_of_a_stage_own_spec_ignores_its_label():
    from workbench.evaluation.models import model_identity
    from workbench.stages.regression_vs_classification import RegressorSpec

    a, b = RegressorSpec(kind="svr", label="one"), RegressorSpec(kind="svr", label="two")
    assert model_identity(a) == model_identity(b) != model_identity(RegressorSpec(kind="krr"))
