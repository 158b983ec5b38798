"""Wrapper-selection section: the subset table equals the result; dot plot with error bars; verdicts."""

from __future__ import annotations

import pandas as pd

from tests.conftest import make_toy_context
from workbench.report.model import Figure, ReportContext, Table, Text
from workbench.report.sections.wrapper_selection import info
from workbench.stages.wrapper_selection import STAGE, WrapperSelectionParams


def test_section_numbers_and_figure(tmp_path):
    ds_ctx = make_toy_context(workdir=tmp_path)
    frame = ds_ctx.dataset.frame.rename(columns={"f1": "torque"})
    from workbench.data.dataset import Dataset
    from workbench.engine.fingerprint import hash_frame

    ds = Dataset(frame=frame, features=("torque", "f2", "noise"), target="slip_class", task="classification",
                 fingerprint=hash_frame(frame), source="toy", classes=ds_ctx.dataset.classes)
    ctx = make_toy_context(ds, workdir=tmp_path)
    res = STAGE(ctx, WrapperSelectionParams(use_filter=False))
    sec = info(res, ReportContext(config=ctx.config, dataset=ds, splits=ctx.splits, manifest={}))
    table = next(b for b in sec.blocks if isinstance(b, Table)).frame
    assert len(table) == 7
    pd.testing.assert_series_equal(table["accuracy_mean"], res.table["accuracy_mean"])
    assert table["kappa_mean"].tolist() == res.table["kappa_mean"].tolist()
    assert table.loc[res.table["is_best"], "marks"].iloc[0].startswith("best")
    assert "torque only" in table.loc[table["subset"] == "torque", "marks"].iloc[0]
    fig = next(b for b in sec.blocks if isinstance(b, Figure)).figure
    xs = [x for trace in fig.data for x in trace.x]
    assert sorted(xs) == sorted(res.table["accuracy_mean"].tolist())
    assert all(trace.error_x.array is not None for trace in fig.data)
    verdicts = [b.text for b in sec.blocks if isinstance(b, Text) and b.kind == "verdict"]
    assert " + ".join(res.best) in verdicts[0] and f"{res.table.loc[0, 'accuracy_mean']:.4f}" in verdicts[0]
    assert verdicts[1].startswith("Torque only (torque) vs all features")
