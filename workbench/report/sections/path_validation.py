"""Report section of ``path_validation``: the five Zhurong sols and the simulated re-drives."""

from __future__ import annotations

import plotly.graph_objects as go

from workbench.report.model import Figure, ReportContext, Section, Table, Text
from workbench.stages.path_validation import PathValidationResult


def sol_figure(result: PathValidationResult, sol: int) -> go.Figure:
    """Planned path, the constant-slip path that explains the actual end point, published predictions."""
    p = result.paths[sol]
    fig = go.Figure()
    # +X north is drawn upwards and +Y east to the right, as a map
    fig.add_scatter(x=p["planned"][:, 1], y=p["planned"][:, 0], mode="lines", name="planned")
    fig.add_scatter(x=p["constant_slip"][:, 1], y=p["constant_slip"][:, 0], mode="lines", name="constant-slip fit",
                    line={"dash": "dot"})
    fig.add_scatter(x=[p["actual"][1]], y=[p["actual"][0]], mode="markers", name="actual end",
                    marker={"size": 11, "symbol": "star"})
    for model in ("BP", "GA-BP"):
        if model in p:
            fig.add_scatter(x=[p[model][1]], y=[p[model][0]], mode="markers", name=f"{model} (published)",
                            marker={"size": 9})
    fig.update_layout(xaxis_title="Y east (m)", yaxis_title="X north (m)", margin={"t": 30},
                      yaxis={"scaleanchor": "x", "scaleratio": 1})
    return fig


def redrive_figure(result: PathValidationResult, sol: int) -> go.Figure:
    """A simulated re-drive: plan, simulated actual path, the models' slip-corrected predicted paths."""
    r = result.redrive_paths[sol]
    fig = go.Figure()
    fig.add_scatter(x=r["planned"][:, 1], y=r["planned"][:, 0], mode="lines", name="planned")
    fig.add_scatter(x=r["actual"][:, 1], y=r["actual"][:, 0], mode="lines", name="simulated actual")
    for label, path in r["models"].items():
        fig.add_scatter(x=path[:, 1], y=path[:, 0], mode="lines", name=f"{label} predicted", line={"dash": "dash"})
    fig.update_layout(xaxis_title="Y east (m)", yaxis_title="X north (m)", margin={"t": 30},
                      yaxis={"scaleanchor": "x", "scaleratio": 1})
    return fig


def info(result: PathValidationResult, rc: ReportContext) -> Section:
    consistent = bool(result.geometry["consistent"].all())
    blocks = [
        Text("Published on-orbit data (paper 002 Tables 4-5; real Zhurong drives, not simulated). Frame: start at "
             "(0, 0), +X north, +Y east; positive curvature = right turn."),
        Table("Planned end points follow from curvature and distance", result.geometry,
              "Chord 2/|κ|·sin(|κ|d/2) vs distance from the start to the published planned point; initial heading "
              "from the chord direction.", decimals=4),
        Text("All five planned points agree with their curvature and distance to 1 mm." if consistent else
             "Some planned points do not follow from their curvature and distance (see the table).",
             "verdict" if consistent else "warning"),
        Table("Constant slip that explains each sol's actual end point", result.inferred_slip, decimals=3),
        Table("Table 5 recomputed from the published coordinates", result.table5, decimals=4),
    ]
    if len(result.mismatches):
        blocks.append(Table("Published figures that do not follow from the published coordinates",
                            result.mismatches, decimals=4))
        blocks.append(Text(f"{len(result.mismatches)} published deviation figure(s) differ from the ones their own "
                           "coordinates give (tolerance 2 mm).", "warning"))
    for sol in result.paths:
        blocks.append(Figure(f"Sol {sol}: planned, constant-slip fit, actual and published predictions",
                             sol_figure(result, sol)))
    if result.redrives is not None:
        blocks.append(Text("Simulated re-drives (simulated data): each sol's planned arc driven by the rover "
                           "simulator; the study's models predict slip from the simulated sensors step by step."))
        blocks.append(Table("Re-drive end points vs the simulated actual end point", result.redrives, decimals=4))
        for sol in result.redrive_paths:
            blocks.append(Figure(f"Sol {sol} re-drive (simulated)", redrive_figure(result, sol)))
    for note in result.notes:
        blocks.append(Text(note))
    # No summary: the study's one-line verdict is the regression result (multi_output_regression).
    return Section("path_validation", "Path-level validation", tuple(blocks))
