"""Report section of ``calibration``: paper vs simulator, computed by this run."""

from __future__ import annotations

from workbench.report.model import ReportContext, Section, Table, Text
from workbench.stages.calibration import CalibrationResult


def info(result: CalibrationResult, rc: ReportContext) -> Section:
    t = result.table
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
