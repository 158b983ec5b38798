"""Two toy stages for engine tests: ``first`` (sums a column) -> ``second`` (scales it)."""

from __future__ import annotations

import os
import time

from workbench.engine.stage import StageParams, stage


class FirstParams(StageParams):
    column: str = "f1"
    delay: float = 0.0


class SecondParams(StageParams):
    factor: float = 2.0
    delay: float = 0.0


@stage("first", version=1, params=FirstParams)
def first(ctx, params: FirstParams):
    """Sum one feature column."""
    time.sleep(params.delay)
    return {"sum": float(ctx.dataset.frame[params.column].sum()), "pid": os.getpid()}


@stage("second", version=1, params=SecondParams)
def second(ctx, params: SecondParams, *, first):
    """Scale the first stage's sum."""
    time.sleep(params.delay)
    return {"value": first["sum"] * params.factor}


class ThirdParams(StageParams):
    pass


@stage("third", version=1, params=ThirdParams)
def third(ctx, params: ThirdParams, *, second, first=None):
    """Depends on second (required) and first (optional)."""
    return {"value": second["value"] + (first["sum"] if first else 0)}


REGISTRY = {s.name: s for s in (first, second, third)}
