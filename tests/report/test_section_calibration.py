"""Calibration section: the table carries the result's numbers; counts are shown as integers."""

from __future__ import annotations

import numpy as np
import pandas as pd

from workbench.report.html import format_value
from workbench.report.model import Table
from workbench.report.sections.calibration import info
from workbench.stages.calibration import CalibrationResult


def test_table_equals_result_and_counts_are_integers():
    table = pd.DataFrame({"quantity": ["n_samples", "pearson_torque_abs", "mae_all_pct"],
                          "paper": [13193.0, 0.49, np.nan], "simulator": [12576.0, 0.469444, 7.35923],
                          "source": ["a", "b", "c"], "note": ["", "", ""]})
    sec = info(CalibrationResult(table=table, n_rows=12576), None)
    (shown,) = [b for b in sec.blocks if isinstance(b, Table)]
    assert [format_value(v, shown.decimals) for v in shown.frame["paper"]] == ["13193", "0.490", ""]
    assert [format_value(v, shown.decimals) for v in shown.frame["simulator"]] == ["12576", "0.469", "7.359"]
    assert table["paper"].dtype == float  # the result itself is not modified
    assert "12576 rows" in sec.blocks[0].text
