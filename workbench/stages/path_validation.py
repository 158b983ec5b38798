"""Stage ``path_validation``: path-level checks of slip predictions (paper 002 sec. 4.2, Tables 4-5).

Three parts:

(a) **Published geometry** (Table 4): the planned end point of each sol must follow from its
    planning curvature and distance: the arc's chord ``2/|κ| sin(|κ| d / 2)`` equals the distance
    from the start to the planned point; the initial heading follows from the chord direction.
    Published deviations ``ΔX, ΔY, ΔL`` are recomputed from the published coordinates.
(b) **Inferred slip**: the constant (slip_x, slip_y) that moves each planned end point onto the
    actual one (:func:`workbench.geometry.arc_path.infer_constant_slip`).
(c) **Table 5 recomputed**: BP / GA-BP predicted end points vs the actual points; every published
    deviation that does not follow from the published coordinates is listed.
(d) **Simulated re-drives**: each sol's planned arc driven by the rover simulator; the study's
    models (``multi_output_regression`` final fits) predict slip step by step from the simulated
    sensors; the slip-corrected predicted path is compared with the simulated actual end point.

The published tables come with the dataset (``dataset.extra["zhurong"]``), so the stage does no I/O.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pandas as pd
from pydantic import Field

from workbench.data.rover_dataset import ZHURONG_DIR
from workbench.engine.stage import StageParams, stage
from workbench.errors import ConfigError
from workbench.geometry.arc_path import (
    chord_length,
    infer_constant_slip,
    initial_heading,
    planned_path,
    slip_corrected_path,
)
from workbench.stages.context import StageContext


class PathValidationParams(StageParams):
    """Parameters.

    Attributes
    ----------
    tolerance_m
        A recomputed figure differing from the published one by more than this is reported.
    path_points
        Points per drawn path.
    """

    tolerance_m: float = Field(2e-3, gt=0)
    path_points: int = Field(200, ge=10, le=5000)


@dataclass(frozen=True)
class PathValidationResult:
    geometry: pd.DataFrame
    """Per sol: chord, distance to the planned point, difference, inferred heading (deg)."""
    inferred_slip: pd.DataFrame
    """Per sol: slip_x, slip_y (%) that explain the actual end point."""
    table5: pd.DataFrame
    """Per sol and model: predicted point, recomputed ΔX, ΔY, ΔL and the published values."""
    mismatches: pd.DataFrame
    """Every published figure (Tables 4-5) that does not follow from the published coordinates."""
    paths: dict = field(repr=False, default_factory=dict)
    """sol -> {'planned': (n,2), 'constant_slip': (n,2), 'actual': (x, y), 'bp': (x,y), 'ga_bp': (x,y)}"""
    redrives: pd.DataFrame | None = None
    """Simulated re-drives: per sol and model, predicted end vs simulated actual end."""
    redrive_paths: dict = field(repr=False, default_factory=dict)
    notes: tuple[str, ...] = ()


def _mismatch(rows: list, sol, quantity, published, recomputed, tol):
    if not np.isfinite(published) or abs(published - recomputed) > tol:
        rows.append({"sol": sol, "quantity": quantity, "published": published, "recomputed": recomputed,
                     "difference": recomputed - published})


def _explain(mism: pd.DataFrame, recomputed: dict, tol: float) -> pd.DataFrame:
    """For each inconsistent published figure, the recomputed quantity of the same sol it equals (if any).

    Shows whether a published column is a mislabelled copy of another quantity rather than an error.
    """
    found = []
    for r in mism.itertuples():
        cands = [q for q, v in recomputed.get(r.sol, {}).items() if q != r.quantity and abs(v - r.published) <= tol]
        found.append(", ".join(cands))
    out = mism.copy()
    out["equals_recomputed"] = found
    return out


# The published tables reach the stage through the dataset, but the rover dataset's fingerprint
# hashes only the drive table: the tables' files are part of this stage's key instead.
@stage("path_validation", version=1, params=PathValidationParams,
       reads=(ZHURONG_DIR / "table4_planning.csv", ZHURONG_DIR / "table5_predicted.csv"))
def path_validation(ctx: StageContext, params: PathValidationParams, *, multi_output_regression=None) -> PathValidationResult:
    """Path-level validation on the five published Zhurong sols and on simulated re-drives."""
    zh = ctx.dataset.extra.get("zhurong")
    if not zh:
        raise ConfigError(
            "stage 'path_validation' needs the Zhurong tables that the 'simulated_rover' data source provides; "
            "use data.source: simulated_rover"
        )
    t4: pd.DataFrame = zh["table4"]
    t5: pd.DataFrame = zh["table5"]
    tol = params.tolerance_m
    geo, slips, mism, paths = [], [], [], {}
    for r in t4.itertuples():
        chord = chord_length(r.curvature_per_m, r.distance_m)
        dist = float(np.hypot(r.x_plan_m, r.y_plan_m))
        th0 = initial_heading(r.curvature_per_m, r.distance_m, r.x_plan_m, r.y_plan_m)
        geo.append({"sol": r.sol, "curvature_per_m": r.curvature_per_m, "distance_m": r.distance_m,
                    "chord_m": chord, "start_to_plan_m": dist, "difference_m": chord - dist,
                    "heading0_deg": float(np.rad2deg(th0)), "consistent": abs(chord - dist) <= 1e-3})
        dx, dy = r.x_actual_m - r.x_plan_m, r.y_actual_m - r.y_plan_m
        for q, pub, rec in (("ΔX (Table 4)", r.dx_m, dx), ("ΔY (Table 4)", r.dy_m, dy),
                            ("ΔL (Table 4)", r.dl_m, float(np.hypot(dx, dy)))):
            _mismatch(mism, r.sol, q, pub, rec, tol)
        sx, sy = infer_constant_slip(r.x_plan_m, r.y_plan_m, r.x_actual_m, r.y_actual_m)
        slips.append({"sol": r.sol, "slip_x_percent": 100 * sx, "slip_y_percent": 100 * sy,
                      "plan_deviation_m": float(np.hypot(dx, dy))})
        const = slip_corrected_path(r.curvature_per_m, r.distance_m, th0, np.full(params.path_points, sx),
                                    np.full(params.path_points, sy))
        paths[int(r.sol)] = {"planned": planned_path(r.curvature_per_m, r.distance_m, th0, params.path_points),
                             "constant_slip": const, "actual": (r.x_actual_m, r.y_actual_m)}

    t5rows = []
    recomputed: dict = {}
    for r in t5.itertuples():
        a = t4.loc[t4.sol == r.sol].iloc[0]
        for model, (px, py), (pdx, pdy, pdl) in (
            ("BP", (r.x_bp_m, r.y_bp_m), (r.dx_bp_m, r.dy_bp_m, r.dl_bp_m)),
            ("GA-BP", (r.x_gabp_m, r.y_gabp_m), (r.dx_gabp_m, r.dy_gabp_m, r.dl_gabp_m)),
        ):
            dx, dy = px - a.x_actual_m, py - a.y_actual_m
            dl = float(np.hypot(dx, dy))
            t5rows.append({"sol": r.sol, "model": model, "x_pred_m": px, "y_pred_m": py, "dx_m": dx, "dy_m": dy,
                           "dl_m": dl, "published_dx_m": pdx, "published_dy_m": pdy, "published_dl_m": pdl,
                           "closer_than_plan": dl < float(np.hypot(a.x_actual_m - a.x_plan_m, a.y_actual_m - a.y_plan_m))})
            for q, pub, rec in ((f"ΔX_{model} (Table 5)", pdx, dx), (f"ΔY_{model} (Table 5)", pdy, dy),
                                (f"ΔL_{model} (Table 5)", pdl, dl)):
                _mismatch(mism, r.sol, q, pub, rec, tol)
                recomputed.setdefault(r.sol, {})[q] = rec
            paths[int(r.sol)][model] = (px, py)

    redrives, redrive_paths, notes = None, {}, []
    if multi_output_regression is not None and zh.get("redrives"):
        mo = multi_output_regression
        k_x, k_y = mo.targets.index("slip_x"), mo.targets.index("slip_y")
        rows = []
        for rd in zh["redrives"]:
            X = rd["features"].loc[:, list(ctx.dataset.features)].to_numpy(float)
            th0 = rd["heading0"]
            entry = {"planned": planned_path(rd["curvature"], rd["distance"], th0, params.path_points),
                     "actual": rd["actual_path"], "models": {}}
            ax, ay = rd["actual_end"]
            px, py = entry["planned"][-1]
            rows.append({"sol": rd["sol"], "model": "plan (no slip)", "x_end_m": px, "y_end_m": py,
                         "dx_m": px - ax, "dy_m": py - ay, "dl_m": float(np.hypot(px - ax, py - ay))})
            for label, est in mo.final_models.items():
                pred = np.asarray(est.predict(X)).reshape(len(X), -1) / 100.0
                path = slip_corrected_path(rd["curvature"], rd["distance"], th0, pred[:, k_x], pred[:, k_y])
                ex, ey = path[-1]
                entry["models"][label] = path[:: max(1, len(path) // params.path_points)]
                rows.append({"sol": rd["sol"], "model": label, "x_end_m": ex, "y_end_m": ey,
                             "dx_m": ex - ax, "dy_m": ey - ay, "dl_m": float(np.hypot(ex - ax, ey - ay))})
            redrive_paths[rd["sol"]] = entry
        redrives = pd.DataFrame(rows)
    elif multi_output_regression is None:
        notes.append("multi_output_regression did not run: no simulated re-drive predictions")
    return PathValidationResult(
        geometry=pd.DataFrame(geo),
        inferred_slip=pd.DataFrame(slips),
        table5=pd.DataFrame(t5rows),
        mismatches=_explain(
            pd.DataFrame(mism, columns=["sol", "quantity", "published", "recomputed", "difference"]), recomputed, tol
        ),
        paths=paths,
        redrives=redrives,
        redrive_paths=redrive_paths,
        notes=tuple(notes),
    )


STAGE = path_validation
