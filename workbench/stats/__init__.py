"""Paired significance tests, multiple-comparison correction, comparison tables and scores.

Pure functions of numbers: no I/O, no randomness. Bad input raises
:class:`workbench.errors.UserError` naming the parameter.
"""

from workbench.stats.bayesian_ttest import (
    BayesianTTestResult,
    bayesian_correlated_ttest,
    probability_not_worse,
)
from workbench.stats.comparison_matrix import (
    WinTieLoss,
    baseline_marks,
    compact_letter_display,
    rank_models,
    win_tie_loss,
    win_tie_loss_from_pairs,
)
from workbench.stats.corrected_ttest import TTestResult, corrected_ttest
from workbench.stats.five_by_two_cv import FiveByTwoResult, five_by_two_f_test, five_by_two_t_test
from workbench.stats.gaussian import gaussian_class_probabilities
from workbench.stats.mcnemar import McNemarResult, mcnemar_from_counts, mcnemar_test
from workbench.stats.metrics import (
    HIGHER_IS_BETTER,
    classification_scores,
    confusion_matrix,
    kappa_from_confusion,
    regression_scores,
    scores_from_confusion,
)
from workbench.stats.multiple_comparisons import adjust_pvalues, all_pairs
from workbench.stats.significance_rule import is_significant

__all__ = [
    "HIGHER_IS_BETTER",
    "FiveByTwoResult",
    "McNemarResult",
    "TTestResult",
    "WinTieLoss",
    "adjust_pvalues",
    "all_pairs",
    "baseline_marks",
    "BayesianTTestResult",
    "bayesian_correlated_ttest",
    "probability_not_worse",
    "classification_scores",
    "compact_letter_display",
    "confusion_matrix",
    "corrected_ttest",
    "five_by_two_f_test",
    "five_by_two_t_test",
    "gaussian_class_probabilities",
    "is_significant",
    "kappa_from_confusion",
    "mcnemar_from_counts",
    "mcnemar_test",
    "rank_models",
    "regression_scores",
    "scores_from_confusion",
    "win_tie_loss",
    "win_tie_loss_from_pairs",
]
