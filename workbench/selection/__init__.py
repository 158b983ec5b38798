"""Filter feature-selection statistics (Weka-compatible where Weka has the method)."""

from workbench.selection.info_gain import info_gain, info_gain_ranking
from workbench.selection.mdl import discretise_with_cuts, mdl_cut_points
from workbench.selection.mutual_info import mutual_info_ranking
from workbench.selection.one_r_ranking import one_r_ranking, one_r_scores
from workbench.selection.pearson import pearson_merits, pearson_ranking
from workbench.selection.ranking import rank_features

__all__ = [
    "discretise_with_cuts",
    "info_gain",
    "info_gain_ranking",
    "mdl_cut_points",
    "mutual_info_ranking",
    "one_r_ranking",
    "one_r_scores",
    "pearson_merits",
    "pearson_ranking",
    "rank_features",
]
