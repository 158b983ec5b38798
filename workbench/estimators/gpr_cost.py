"""What a :class:`~workbench.estimators.gpr.FastGPRegressor` fit costs, and the exact-or-fast choice it drives.

Issue #22: a 1,937-row, 16-feature study took the exact path (below a 2,000-row threshold) with ARD
and ran for more than 27 minutes: rows alone do not say what exact GPR costs. The estimate here is
a documented model of the ``O(n^3)`` work: rows x dimensions (hyperparameters) x restarts x fits,
with per-unit constants fitted to timings on the 2-core development machine; the choice is made on
CPU seconds, so it is the same on every machine (results never depend on the core count).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

#: CPU seconds per unit of work, least-squares fits to single-thread timings on the 2-core development
#: machine (OpenBLAS, one thread, load ~15; ``tests/estimators/test_gpr.py`` checks the order of magnitude):
#: scikit-learn's log marginal likelihood with gradient, ``S3 n^3 + S2 n^2 p`` (Cholesky, ``K^-1`` by
#: ``cho_solve`` on the identity, and the ``n x n x p`` gradient tensor); the hand-written one of
#: :func:`workbench.estimators.gpr._se_white_objective`, ``H3 n^3 + H2 n^2``; the posterior factorisation ``P3 n^3 + P2 n^2 d``;
#: the predictive variance of ``t`` test rows ``V n^2 t`` (one triangular solve).
COST_CONSTANTS = {"S3": 1.15e-10, "S2": 2.9e-8, "H3": 9e-11, "H2": 2e-8, "P3": 4e-11, "P2": 3e-9, "V": 5e-11}


def optimiser_evaluations(n_hyperparameters: int) -> int:
    """Objective evaluations of one L-BFGS-B run: ``10 + 3 p`` (measured: 23-29 at p = 6, 58-70 at p = 18)."""
    return 10 + 3 * int(n_hyperparameters)


def estimate_fit_seconds(
    n: int,
    n_features: int,
    n_hyperparameters: int,
    *,
    fast: bool,
    restarts: int,
    subsample_size: int,
    hyperparameters: str = "local_blocks",
    block_size: int = 2500,
    n_test: int = 0,
    hand_gradient: bool = True,
) -> float:
    """Estimated CPU seconds of one :class:`~workbench.estimators.gpr.FastGPRegressor` fit (and a predictive variance on ``n_test`` rows).

    A model of the ``O(n^3)`` work, not a measurement: ``E = 10 + 3 p`` objective evaluations per
    optimiser run, ``1 + restarts`` runs, each evaluation costing (constants in :data:`COST_CONSTANTS`)

    - exact path: scikit-learn's ``S3 n^3 + S2 n^2 p`` on all ``n`` rows;
    - fast path: the start on ``m = subsample_size`` rows, ``H3 m^3 + H2 m^2`` with the
      hand-written gradient (``hand_gradient``, the default kernel family) else scikit-learn's;
      plus, for ``"local_blocks"``, one run over ``n / (0.75 B)`` blocks of ``0.75 B`` rows
      (k-d tree leaves hold ``B/2`` to ``B`` rows);

    then the posterior ``P3 n^3 + P2 n^2 d`` and the variance ``V n^2 n_test``. Good to a factor of
    ~2 (machine load, BLAS threads, the optimiser's actual number of evaluations).
    """
    c = COST_CONSTANTS
    p, runs, evals = n_hyperparameters, 1 + restarts, optimiser_evaluations(n_hyperparameters)

    def sklearn_eval(m):
        return c["S3"] * m**3 + c["S2"] * m**2 * p

    def hand_eval(m):
        return c["H3"] * m**3 + c["H2"] * m**2

    one = hand_eval if hand_gradient else sklearn_eval
    if not fast or subsample_size >= n:
        hyper = runs * evals * sklearn_eval(n)
    else:
        hyper = runs * evals * one(subsample_size)
        if hyperparameters == "local_blocks":
            b = min(n, 0.75 * block_size)
            hyper += evals * (n / b) * one(b)
    return float(hyper + c["P3"] * n**3 + c["P2"] * n**2 * n_features + c["V"] * n**2 * n_test)


def clock_text(seconds: float) -> str:
    """A rough duration: ``"40 s"``, ``"~12 min"``, ``"~2.5 h"``."""
    if seconds < 90:
        return f"{seconds:.0f} s"
    if seconds < 5400:
        return f"~{seconds / 60:.0f} min"
    return f"~{seconds / 3600:.1f} h"


@dataclass(frozen=True)
class PathChoice:
    """Exact or fast GPR for all fits of a study, chosen by estimated cost (:func:`choose_path`)."""

    path: Literal["exact", "fast"]
    n_fits: int
    exact_seconds: float
    """Estimated CPU seconds of all fits on the exact path."""
    fast_seconds: float
    budget_seconds: float
    forced: bool = False
    """True when the study named the path (``gpr_path: exact|fast``)."""

    def seconds(self) -> float:
        """Estimated CPU seconds of the chosen path."""
        return self.exact_seconds if self.path == "exact" else self.fast_seconds

    def describe(self, workers: int = 1) -> str:
        """One line for the report and the progress log, e.g. ``exact GPR: est. 40 s for 19 fits ...``."""
        w = max(1, int(workers))
        on = f" on {w} workers" if w > 1 else ""
        exact, fast = clock_text(self.exact_seconds / w), clock_text(self.fast_seconds / w)
        if self.path == "exact":
            why = "as the study asks" if self.forced else f"within the {clock_text(self.budget_seconds)} CPU budget"
            return f"exact GPR: est. {exact} for {self.n_fits} fits{on} ({why}; the fast path: est. {fast})"
        why = "as the study asks" if self.forced else (
            f"over the {clock_text(self.budget_seconds)} CPU budget (gpr_exact_budget)")
        return (f"fast GPR (subsample start, block composite likelihood, exact posterior): est. {fast} for "
                f"{self.n_fits} fits{on}; exact GPR would take {exact} ({why})")


def choose_path(fits: list[tuple[int, int, int, int]], *, restarts: int, subsample_size: int, hyperparameters: str,
                block_size: int, hand_gradient: bool, budget_seconds: float,
                path: Literal["auto", "exact", "fast"] = "auto") -> PathChoice:
    """Exact GPR when all ``fits`` cost at most ``budget_seconds`` CPU, else the fast path.

    ``fits`` holds one ``(n_train, n_test, n_features, n_hyperparameters)`` tuple per fit (``n_test``
    0 when no predictive variance is wanted).

    Costs from :func:`estimate_fit_seconds` (rows x dimensions x restarts x fits); CPU seconds, so the
    choice does not depend on the machine's core count. ``path="exact"``/``"fast"`` forces it.
    """
    def total(fast: bool) -> float:
        return sum(estimate_fit_seconds(n, d, p, fast=fast, restarts=restarts, subsample_size=subsample_size,
                                        hyperparameters=hyperparameters, block_size=block_size, n_test=t,
                                        hand_gradient=hand_gradient)
                   for n, t, d, p in fits)

    exact, fast = total(False), total(True)
    chosen = path if path != "auto" else ("exact" if exact <= budget_seconds else "fast")
    return PathChoice(chosen, len(fits), exact, fast, float(budget_seconds), forced=path != "auto")
