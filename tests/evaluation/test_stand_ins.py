"""The zoo's J48 stand-in is named for what it is wherever the baselines are shown."""

from tests.conftest import make_toy_context
from workbench.evaluation.models import ModelSpec, build_model, stand_in_note
from workbench.report.model import ReportContext, Text
from workbench.report.sections.baselines import info
from workbench.stages.baselines import STAGE, BaselinesParams


def test_note_names_the_stand_in_and_nothing_else():
    assert stand_in_note(["zero_r", "svm"]) == ""
    note = stand_in_note(["zero_r", ModelSpec(name="j48", params={"min_samples_leaf": 3})])
    assert note.startswith("'j48' is an entropy tree (J48 stand-in)") and "not Weka's J48" in note
    # the zoo key still builds the same estimator (study files keep working)
    assert build_model("j48", n_features=2).get_params()["min_samples_leaf"] == 2


def test_baselines_section_says_what_j48_is(tmp_path):
    ctx = make_toy_context(workdir=tmp_path, n_splits=2, n_repeats=1)
    result = STAGE(ctx, BaselinesParams(models=["zero_r", "j48"]))
    rc = ReportContext(config=ctx.config, dataset=ctx.dataset, splits=ctx.splits, manifest={},
                       results={"baselines": result})
    notes = [b.text for b in info(result, rc).blocks if isinstance(b, Text)]
    assert any("entropy tree (J48 stand-in)" in n for n in notes)
