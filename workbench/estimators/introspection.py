"""What kind of fitted estimator this is: the last step of a pipeline, a Gaussian process.

Shared by the model file (its ``kind``), the fast single-row path and the ONNX export.
"""

from __future__ import annotations

from typing import Any

from sklearn.gaussian_process import GaussianProcessRegressor
from sklearn.pipeline import Pipeline


def final_step(estimator: Any) -> Any:
    """The last step of a Pipeline (recursively), else the estimator itself."""
    while isinstance(estimator, Pipeline):
        estimator = estimator.steps[-1][1]
    return estimator


def is_gp(estimator: Any) -> bool:
    """A Gaussian-process regressor (scikit-learn's or :class:`~workbench.estimators.gpr.FastGPRegressor`)."""
    return isinstance(estimator, GaussianProcessRegressor) or type(estimator).__name__ == "FastGPRegressor"
