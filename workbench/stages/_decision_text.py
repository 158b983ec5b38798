"""Plain-text reasons of the decision rule: why this model, and why the ROPE and Holm rules disagree.

Pure string building over the candidates table of :func:`workbench.stages.decision.choose_model`
(indexed by model; columns ``mean``, ``diff_vs_best`` with ``diff_ci_low/high``, ``p_vs_best``,
``p_not_worse``, ``significantly_worse``, ``equivalent``).
"""

from __future__ import annotations

import pandas as pd

#: Metrics on a 0-1 scale whose differences read naturally as "points" (x 100).
POINT_METRICS = ("accuracy", "balanced_accuracy", "macro_f1")
#: Below this many paired results a non-significant test says little (the power warning).
LOW_POWER_N = 10


def fmt_diff(value: float, metric: str) -> str:
    """A difference in the metric's units: ``-4.2 points`` for accuracy-like metrics, else ``-0.042``."""
    if metric in POINT_METRICS:
        return f"{100 * value:+.1f} points"
    return f"{value:+.4g}"


def fmt_rope(rope: float, metric: str) -> str:
    """The ROPE half-width as read by a person: ``1 point`` of accuracy, else ``0.01``."""
    if metric in POINT_METRICS:
        pts = 100 * rope
        return f"{pts:g} point{'s' if pts != 1 else ''}"
    return f"{rope:g}"


def _diff(row: pd.Series, metric: str) -> str:
    return (f"{fmt_diff(row['diff_vs_best'], metric)} vs the best "
            f"(95 % CI {fmt_diff(row['diff_ci_low'], metric)} to {fmt_diff(row['diff_ci_high'], metric)})")


def reasoning_text(table: pd.DataFrame, chosen: str, best: str, rule: str, *, metric: str, rope: float,
                   min_probability: float, alpha: float, correction: str, n_folds: int) -> str:
    """Why ``chosen``: best and nothing simpler qualifies, or simpler and equivalent / not significantly worse."""
    b = table.loc[best]
    head = f"'{best}' has the best mean {metric} ({b['mean']:.4f}, {n_folds} paired folds)"
    def eligible(m: str) -> bool:
        return bool(table.loc[m, "equivalent"]) if rule == "rope" else not bool(table.loc[m, "significantly_worse"])

    also = [m for m in table.index if m != best and eligible(m)]
    if chosen == best:
        if rule == "rope":
            text = (f"{head}, and no simpler model is practically equivalent to it: none has a posterior "
                    f"probability >= {min_probability:g} of being at most {fmt_rope(rope, metric)} worse "
                    "(Bayesian correlated t-test).")
        else:
            text = (f"{head}, and every simpler model is significantly worse ({correction}-adjusted corrected "
                    f"t-test, p <= {alpha:g}).")
        if also:
            text += f" Also within reach but not simpler: {', '.join(also)}."
        return text
    c = table.loc[chosen]
    if rule == "rope":
        return (f"{head}, but '{chosen}' ({c['mean']:.4f}, {_diff(c, metric)}) is practically equivalent and "
                f"simpler: the posterior probability that it is at most {fmt_rope(rope, metric)} worse is "
                f"{c['p_not_worse']:.3f} >= {min_probability:g} (Bayesian correlated t-test), so '{chosen}' is "
                "chosen.")
    return (f"{head}, but '{chosen}' ({c['mean']:.4f}, {_diff(c, metric)}) is not significantly worse "
            f"({correction}-adjusted p = {c['p_vs_best']:.4g} > alpha = {alpha:g}, corrected resampled t-test) "
            f"and is simpler, so '{chosen}' is chosen (as paper 001 kept default J48 over its tuned variant).")


def disagreement_text(table: pd.DataFrame, rope_choice: str, holm_choice: str, best: str, rule: str, *,
                      metric: str, rope: float, min_probability: float, alpha: float, correction: str,
                      n_folds: int) -> str:
    """'The two rules agree', or which model each picks and why they part."""
    if rope != rope:  # NaN: the Holm rule decides and no ROPE is set for this metric
        return (f"No region of practical equivalence is set for {metric!r} (decision.rope.{metric}), so only the Holm "
                "rule was applied.")
    if rope_choice == holm_choice:
        return (f"The Holm rule (simplest model not significantly worse, p > {alpha:g}) chooses the same model, "
                f"'{rope_choice}'.")
    used, other = ("ROPE", "Holm") if rule == "rope" else ("Holm", "ROPE")
    parts = [f"The two rules disagree: the ROPE rule chooses '{rope_choice}', the Holm rule '{holm_choice}' "
             f"(the {used} rule decides; the {other} rule is shown for comparison)."]
    h = table.loc[holm_choice]
    if holm_choice != best and not bool(h["equivalent"]):
        power = (f"low power with {n_folds} folds" + (f" (fewer than {LOW_POWER_N} paired results)"
                                                      if n_folds < LOW_POWER_N else ""))
        parts.append(f"'{holm_choice}' is not significantly worse than '{best}' ({correction}-adjusted p = "
                     f"{h['p_vs_best']:.3g} > {alpha:g}), but probably worse: {_diff(h, metric)}; the posterior "
                     f"probability that it is at most {fmt_rope(rope, metric)} worse is only {h['p_not_worse']:.3f} "
                     f"(< {min_probability:g}). Not significant, but probably worse: {power}.")
    r = table.loc[rope_choice]
    if rope_choice != best and bool(r["significantly_worse"]):
        parts.append(f"'{rope_choice}' is significantly worse than '{best}' ({correction}-adjusted p = "
                     f"{r['p_vs_best']:.3g} <= {alpha:g}) but by less than the ROPE of ±{fmt_rope(rope, metric)} ({_diff(r, metric)}; "
                     f"P(at most {fmt_rope(rope, metric)} worse) = {r['p_not_worse']:.3f}): a real but practically "
                     "negligible difference.")
    return " ".join(parts)


def rule_text(rule: str, preference: tuple[str, ...], complexity: tuple[str, ...], *, metric: str, rope: float,
              min_probability: float, alpha: float, correction: str, n_folds: int) -> str:
    """The general rule in one paragraph."""
    if rule == "rope":
        head = (f"Among the best model by mean {metric} and every model whose posterior probability of being at most "
                f"{fmt_rope(rope, metric)} worse than it is >= {min_probability:g} (Bayesian correlated t-test for "
                "repeated CV, Corani & Benavoli 2015), choose the simplest")
    else:
        head = (f"Among the models not significantly worse than the best by mean {metric} ({correction}-adjusted "
                f"corrected resampled t-test against the best; significant when p <= {alpha:g}), choose the simplest")
    order = (": first by the 'preference' list" + (f" ({', '.join(preference)})" if preference else " (empty)")
             + ", then by zoo complexity " + " < ".join(complexity)
             + " (unlisted models last), then a default configuration before its tuned variant, then the better mean.")
    return head + order
