"""What a deployed model reads and writes: its input/output schema.

The model file's record of how raw 100 Hz streams become the model's features is the data
layer's :class:`~workbench.data.recipe.FeatureRecipe` (read back by ``FeatureRecipe.from_dict``);
the schema (:class:`ModelSchema`) names the columns the model reads and the outputs it writes.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class ModelSchema:
    """What a deployed model reads and writes.

    Attributes
    ----------
    features : tuple of str
        Feature columns of a feature table, in the estimator's order.
    raw_columns : tuple of str or None
        Raw columns a raw run needs (None when the model was trained on a user's feature table
        without a recipe); the online estimator's array column order.
    n_window : int or None
        Samples before the first estimate of a run.
    outputs : tuple of str
        Columns :meth:`DeployedModel.predict_table` writes.
    """

    features: tuple[str, ...]
    raw_columns: tuple[str, ...] | None
    n_window: int | None
    outputs: tuple[str, ...]
