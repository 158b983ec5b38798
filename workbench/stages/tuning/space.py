"""Search spaces: the distributions a study may declare and the defaults per model family;
validation of a parameter name against the model's estimator.
"""

from __future__ import annotations

import json
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, model_validator

from workbench.config_errors import did_you_mean
from workbench.errors import ConfigError
from workbench.evaluation import (
    ModelSpec,
    build_model,
)

Choice = str | int | float | bool | None | list[int]


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, protected_namespaces=())


class Distribution(_Strict):
    """One search dimension: ``int``/``float`` in ``[low, high]`` (optionally ``log``), or ``categorical``.

    ``choices`` of a categorical may be lists of integers (e.g. ``hidden_layer_sizes: [[16], [32, 16]]``);
    they are given to the estimator as tuples.
    """

    type: Literal["int", "float", "categorical"]
    low: float | None = None
    high: float | None = None
    log: bool = False
    step: float | None = None
    choices: list[Choice] | None = None

    @model_validator(mode="after")
    def _consistent(self) -> Distribution:
        if self.type == "categorical":
            if not self.choices:
                raise ValueError("a categorical dimension needs a non-empty 'choices' list")
            if self.low is not None or self.high is not None or self.log or self.step is not None:
                raise ValueError("a categorical dimension takes only 'choices' (no low/high/log/step)")
            keys = [json.dumps(c) for c in self.choices]
            if len(set(keys)) != len(keys):
                raise ValueError(f"'choices' has duplicates: {self.choices!r}")
            return self
        if self.choices is not None:
            raise ValueError(f"an {self.type} dimension takes low/high, not 'choices'")
        if self.low is None or self.high is None:
            raise ValueError(f"an {self.type} dimension needs both 'low' and 'high'")
        if not self.low < self.high:
            raise ValueError(f"'low' must be below 'high', got low={self.low:g}, high={self.high:g}")
        if self.type == "int" and (self.low != int(self.low) or self.high != int(self.high)):
            raise ValueError(f"an int dimension needs integer bounds, got low={self.low:g}, high={self.high:g}")
        if self.log and self.low <= 0:
            raise ValueError(f"a log dimension needs low > 0, got low={self.low:g}")
        if self.log and self.step is not None:
            raise ValueError("'step' and 'log' cannot be combined (Optuna)")
        if self.step is not None and self.step <= 0:
            raise ValueError(f"'step' must be positive, got {self.step:g}")
        return self


def _d(type_: str, low=None, high=None, *, log=False, choices=None) -> Distribution:
    return Distribution(type=type_, low=low, high=high, log=log, choices=choices)


_TREE_SPACE = {
    "min_samples_leaf": _d("int", 1, 50, log=True),
    "max_depth": _d("int", 2, 30),
    "min_samples_split": _d("int", 2, 50, log=True),
    "criterion": _d("categorical", choices=["entropy", "gini"]),
}


#: Default search spaces, by zoo model name (parameters of the final estimator).
DEFAULT_SPACES: dict[str, dict[str, Distribution]] = {
    "j48": _TREE_SPACE,
    "decision_tree": _TREE_SPACE,
    "random_forest": {
        "n_estimators": _d("int", 50, 300, log=True),
        "max_depth": _d("int", 2, 30),
        "min_samples_leaf": _d("int", 1, 20, log=True),
        "max_features": _d("categorical", choices=["sqrt", "log2", None]),
    },
    "mlp": {
        "hidden_layer_sizes": _d("categorical", choices=[[4], [8], [16], [32], [16, 8]]),
        "alpha": _d("float", 1e-6, 1e-1, log=True),
        "learning_rate_init": _d("float", 1e-4, 1e-1, log=True),
        "activation": _d("categorical", choices=["logistic", "relu", "tanh"]),
    },
    "svm": {"C": _d("float", 1e-2, 1e3, log=True)},
    "svm_rbf": {"C": _d("float", 1e-2, 1e3, log=True), "gamma": _d("float", 1e-4, 1e1, log=True)},
    "gradient_boosting": {
        "learning_rate": _d("float", 0.01, 0.3, log=True),
        "max_iter": _d("int", 50, 300, log=True),
        "max_leaf_nodes": _d("int", 8, 64, log=True),
        "min_samples_leaf": _d("int", 5, 100, log=True),
        "l2_regularization": _d("float", 1e-6, 1.0, log=True),
    },
    "knn": {
        "n_neighbors": _d("int", 1, 50, log=True),
        "weights": _d("categorical", choices=["uniform", "distance"]),
        "p": _d("int", 1, 2),
    },
}


def _as_param(value: Any) -> Any:
    """A study-file value as the estimator takes it (lists become tuples, e.g. hidden_layer_sizes)."""
    return tuple(value) if isinstance(value, list) else value


def _final_params(spec: ModelSpec, n_features: int, n_classes: int) -> dict[str, Any]:
    from sklearn.pipeline import Pipeline

    est = build_model(ModelSpec(name=spec.name), n_features=n_features, n_classes=n_classes)
    target = est.steps[-1][1] if isinstance(est, Pipeline) else est
    return target.get_params(deep=False)


def _check_param(name: str, valid: dict[str, Any], key: str, model: str) -> None:
    if name not in valid:
        raise ConfigError(
            f"{key}: {name!r} is not a parameter of model {model!r}"
            + did_you_mean(name, list(valid))
            + f" Valid: {', '.join(sorted(valid))}"
        )


def _to_estimator_value(value: Any) -> Any:
    return tuple(value) if isinstance(value, list) else value


def _space_dict(space: dict[str, Distribution]) -> dict[str, dict[str, Any]]:
    return {k: v.model_dump(exclude_none=True) for k, v in space.items()}
