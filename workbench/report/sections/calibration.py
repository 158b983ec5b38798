"""Report section of ``calibration``: paper vs simulator, computed by this run."""

from __future__ import annotations

import pandas as pd

from workbench.report.model import ReportContext, Section, Table, Text
from workbench.stages.calibration import CalibrationResult


def info(result: CalibrationResult, rc: ReportContext) -> Section:
    t = result.table.copy()
    # Counts (n_samples) are shown as integers, not as 13193.000.
    counts = t["quantity"].astype(str).str.startswith("n_")
    for col in ("paper", "simulator"):
        values = [int(v) if c and pd.notna(v) else v for v, c in zip(t[col].astype(object), counts, strict=True)]
        t[col] = pd.Series(values, index=t.index, dtype=object)
    return Section(
        "calibration",
        "Simulator calibration",
        (
            Text("The built-in data is simulated. This table compares it with what papers 000/001 report about the "
                 "real MIT testbed data; the simulator column is computed by this run on "
                 f"{result.n_rows} rows, the paper column is quoted (source per row).", "warning"),
            Table("Paper vs simulator", t, "Accuracies from a 70/30 stratified hold-out with the workbench's own "
                  "one_r / j48 / mlp; MAE from the zoo's SVR.", decimals=3),
        ),
    )
