"""Report sections: one module per stage with ``info(result, rc) -> Section``, registered in :data:`SECTIONS`.

The link from a stage to its section is an explicit table of objects, not a module-name lookup:
:data:`SECTIONS` maps the section key a stage declares (``@stage(..., section=)``, read here from
the stage object itself, ``STAGE.section``) to the section's ``info`` function, imported by name.
Renaming a stage or section module breaks this import (loudly) instead of dropping a section
from the report; a test checks that every built-in stage has its section here and that each
section's ``result`` annotation is the stage's result type.

``header.py`` is the exception: ``info(manifest, rc)`` renders the overview from the run manifest.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from types import MappingProxyType
from typing import Any

import workbench.stages.baselines as baselines_stage
import workbench.stages.calibration as calibration_stage
import workbench.stages.decision as decision_stage
import workbench.stages.eda as eda_stage
import workbench.stages.error_analysis as error_analysis_stage
import workbench.stages.filter_selection as filter_selection_stage
import workbench.stages.multi_output_regression as multi_output_regression_stage
import workbench.stages.nested_estimate as nested_estimate_stage
import workbench.stages.path_validation as path_validation_stage
import workbench.stages.protocol_comparison as protocol_comparison_stage
import workbench.stages.regression_vs_classification as regression_vs_classification_stage
import workbench.stages.significance as significance_stage
import workbench.stages.tuning as tuning_stage
import workbench.stages.wrapper_selection as wrapper_selection_stage
from workbench.engine.stage import StageSpec
from workbench.report.sections import (
    baselines,
    calibration,
    decision,
    eda,
    error_analysis,
    filter_selection,
    multi_output_regression,
    nested_estimate,
    path_validation,
    protocol_comparison,
    regression_vs_classification,
    significance,
    tuning,
    wrapper_selection,
)

SectionFn = Callable[..., Any]

#: Each built-in stage (the object) and the section function that renders its result.
STAGE_SECTIONS: tuple[tuple[StageSpec, SectionFn], ...] = (
    (baselines_stage.STAGE, baselines.info),
    (calibration_stage.STAGE, calibration.info),
    (decision_stage.STAGE, decision.info),
    (eda_stage.STAGE, eda.info),
    (error_analysis_stage.STAGE, error_analysis.info),
    (filter_selection_stage.STAGE, filter_selection.info),
    (multi_output_regression_stage.STAGE, multi_output_regression.info),
    (nested_estimate_stage.STAGE, nested_estimate.info),
    (path_validation_stage.STAGE, path_validation.info),
    (protocol_comparison_stage.STAGE, protocol_comparison.info),
    (regression_vs_classification_stage.STAGE, regression_vs_classification.info),
    (significance_stage.STAGE, significance.info),
    (tuning_stage.STAGE, tuning.info),
    (wrapper_selection_stage.STAGE, wrapper_selection.info),
)

#: Section key a stage declares (``StageSpec.section``) -> the section function.
SECTIONS: Mapping[str, SectionFn] = MappingProxyType({spec.section: fn for spec, fn in STAGE_SECTIONS})


def find_section(section: str) -> SectionFn | None:
    """The section function registered for section key ``section`` (a stage's ``StageSpec.section``), or None.

    None for a stage of another registry (a test's toy stages) that has no built-in section.
    """
    return SECTIONS.get(section)
