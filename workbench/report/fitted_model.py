"""The fitted-model panel: the chosen model's class, features and every parameter (from the decision result).

Built from the cached decision result only (its fitted ``estimator``, ``chosen`` label, ``features``):
the report fits nothing. When the features came from a wrapper search scored by another model,
the panel says so (the decision may pick a model the features were not selected with).
"""

from __future__ import annotations

from typing import Any

import pandas as pd

from workbench.engine.contracts import ChosenModel
from workbench.report.model import ReportContext, Section, Table, Text
from workbench.stages.wrapper_selection import WrapperResult

MAX_VALUE_CHARS = 120


def _value(v: Any) -> str:
    text = repr(v)
    return text if len(text) <= MAX_VALUE_CHARS else text[: MAX_VALUE_CHARS - 3] + "..."


def parameter_frame(estimator: Any) -> pd.DataFrame:
    """Every parameter of ``estimator`` (``get_params(deep=True)``), nested steps as ``step__name``.

    Values that are themselves estimators (pipeline steps) are shown by class name; their own
    parameters follow as ``step__param`` rows.
    """
    try:
        params = estimator.get_params(deep=True)
    except (AttributeError, TypeError):
        return pd.DataFrame(columns=["parameter", "value"])
    rows = []
    for name, v in sorted(params.items()):
        if name in ("steps", "memory", "verbose") and hasattr(estimator, "steps"):
            continue
        shown = type(v).__name__ if hasattr(v, "get_params") else _value(v)
        rows.append({"parameter": name, "value": shown})
    return pd.DataFrame(rows, columns=["parameter", "value"])


def _model_name(estimator: Any) -> str:
    steps = getattr(estimator, "steps", None)
    if steps:
        return " -> ".join(type(step).__name__ for _, step in steps)
    return type(estimator).__name__


def fitted_model_section(decision: ChosenModel | None, rc: ReportContext) -> Section | None:
    """The panel, or None when there is no decision result or it holds no fitted estimator."""
    if decision is None or decision.estimator is None:
        return None
    estimator = decision.estimator
    chosen = decision.chosen or _model_name(estimator)
    features = tuple(decision.features or ())
    blocks: list = [Text(f"Chosen model: {chosen} = {_model_name(estimator)}, fitted on "
                         f"{len(features)} feature(s): {', '.join(features)}.", "verdict")]
    wrapper: WrapperResult | None = (rc.results or {}).get("wrapper_selection")
    scorer = wrapper.model if wrapper is not None else None
    if wrapper is not None and scorer and str(scorer) not in str(chosen):
        blocks.append(Text(f"The features were selected by a wrapper search scored with {scorer}; the decision then "
                           f"chose {chosen}. The subset is the best for {scorer}, not necessarily for {chosen}.",
                           "warning"))
    blocks.append(Table("Every parameter of the fitted model", parameter_frame(estimator),
                        caption="scikit-learn get_params(deep=True) of the model the decision fitted; pipeline steps "
                                "prefix their parameters (model__C)."))
    return Section("fitted_model", "Chosen model", tuple(blocks), summary=f"{chosen}: {_model_name(estimator)}")
