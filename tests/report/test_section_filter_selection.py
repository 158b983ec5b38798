"""Filter-selection section: side-by-side rankings equal the result; one bar chart per method."""

from __future__ import annotations

from tests.conftest import make_toy_context
from workbench.report.model import Figure, ReportContext, Table, Text
from workbench.report.sections.filter_selection import info
from workbench.stages.filter_selection import STAGE


def test_section_numbers_and_figures(tmp_path):
    ctx = make_toy_context(workdir=tmp_path)
    res = STAGE(ctx)
    sec = info(res, ReportContext(config=ctx.config, dataset=ctx.dataset, splits=ctx.splits, manifest={}))
    side = next(b for b in sec.blocks if isinstance(b, Table) and "side by side" in b.title).frame
    for m in res.methods:
        assert side[f"{m} feature"].tolist() == res.rankings[m]["feature"].tolist()
        assert side[f"{m} score"].tolist() == res.rankings[m]["score"].tolist()
    figs = [b for b in sec.blocks if isinstance(b, Figure)]
    assert len(figs) == len(res.methods)
    pearson = figs[0].figure
    assert [t.name for t in pearson.data] == ["kept", "irrelevant"]
    assert list(pearson.data[1].x) == list(res.irrelevant) == ["noise"]
    per = next(b for b in sec.blocks if isinstance(b, Table) and "per feature" in b.title).frame.set_index("feature")
    assert per.loc["noise", "irrelevant"] == "yes" and per.loc["f1", "pearson_score"] == res.wide.loc["f1", "pearson_score"]
    verdict = next(b for b in sec.blocks if isinstance(b, Text) and b.kind == "verdict").text
    assert "noise" in verdict
