"""Exploratory data analysis (Sarkar 2017, section IV.D): what the data looks like before any model.

Paper 001 looked at histograms of the four features on the development set and concluded that
the IMU features are exponential-like while the motor torque is Gaussian, so "a Gaussian based
learner wouldn't be able to effectively learn the representations", and that the classes are
imbalanced (mostly low slip), so accuracy must be read with Cohen's kappa. This stage records the
evidence for both claims on whatever table the study uses:

* histograms per feature on common bin edges, overall and per class (the report overlays them);
* class balance with an imbalance warning;
* summary statistics, missingness, Pearson correlations among features and each feature's
  Spearman correlation with the continuous slip;
* a distribution-shape check: normal, exponential, lognormal and gamma fitted by maximum
  likelihood (``scipy.stats.<family>.fit``), compared by AIC = 2k - 2 ln L and the
  Kolmogorov-Smirnov statistic;
* a per-run time-series view (features and slip against time), downsampled.

Support of the positive families (``fit_support``): ``"fix_loc"`` (default) fixes ``loc = 0`` for
exponential, lognormal and gamma, i.e. the families keep their textbook support ``[0, inf)``
(exponential) or ``(0, inf)`` (lognormal, gamma) -- the natural model of a variance or an absolute
torque. A family whose support excludes some of the values (a negative value for the exponential,
a value <= 0 for lognormal/gamma) is skipped and the reason recorded. ``"free_loc"`` lets the
maximum-likelihood fit estimate ``loc`` too (shifting the support to the data); the shift is then
a fitted parameter and counts in ``k``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
import pandas as pd
from pydantic import Field
from scipy import stats

from workbench.engine.stage import StageParams, stage
from workbench.errors import ConfigError
from workbench.stages.context import StageContext
from workbench.stats.distribution_fit import FAMILIES, fit_families  # noqa: F401 - re-exported (tests)


class EdaParams(StageParams):
    """Parameters of the ``eda`` stage."""

    rows: Literal["dev", "all"] = "dev"
    """Rows analysed: the protocol's development part (paper 001), or all rows. ``dev`` falls back
    to all rows when the protocol has no development part; the result records which was used."""
    bins: int = Field(40, ge=2, le=500)
    """Histogram bins per feature (common edges for every class)."""
    imbalance_ratio: float = Field(3.0, gt=1.0)
    """Warn when the majority/minority class count ratio exceeds this."""
    max_majority_share: float = Field(0.5, gt=0.0, le=1.0)
    """Warn when the majority class holds more than this share of the rows."""
    max_fit_rows: int = Field(20000, ge=50)
    """Distribution fits use a seeded random subsample of at most this many values per feature."""
    fit_support: Literal["fix_loc", "free_loc"] = "fix_loc"
    """Support of the exponential/lognormal/gamma fits (see the module docstring)."""
    max_points_per_run: int = Field(2000, ge=10)
    """Longest per-run time series kept (uniformly strided)."""
    max_runs: int = Field(100, ge=1)
    """Most runs kept for the time-series view (first by run id)."""


@dataclass(frozen=True)
class Histogram:
    """One feature's histogram on common bin ``edges`` (``len(edges) = n_bins + 1``).

    ``counts`` is overall; ``by_class`` has one row per class (dataset class order). Missing
    values are not counted: ``counts.sum()`` is the number of non-missing values.
    """

    feature: str
    edges: np.ndarray
    counts: np.ndarray
    by_class: np.ndarray | None


@dataclass(frozen=True)
class RunSeries:
    """One run's time series: ``t`` and each feature (and slip, when present), strided."""

    run: str
    t: np.ndarray
    values: dict[str, np.ndarray]
    n_original: int
    stride: int


@dataclass(frozen=True)
class EdaResult:
    """Everything the EDA section shows.

    Attributes
    ----------
    rows_used : {"dev", "all"}
        Which rows were analysed; ``rows_note`` says why (e.g. the fallback).
    class_balance : DataFrame or None
        ``class, count, proportion`` in class order (None for regression studies).
    imbalance_ratio, majority_share : float or None
        Majority/minority count ratio (inf when a class is empty) and majority share.
    imbalanced : bool
    warning : str
        The imbalance warning ("" when balanced).
    summary : DataFrame
        Per feature: count, mean, std, min, 25%, 50%, 75%, max, skew, kurtosis (pandas'
        bias-corrected sample skewness and excess kurtosis).
    missing : DataFrame
        Per column of the table: ``column, n_missing, fraction``.
    pearson : DataFrame
        Feature x feature Pearson correlation (pairwise complete rows).
    spearman_slip : Series or None
        Each feature's Spearman correlation with the continuous slip (when the data has it).
    fits : DataFrame
        One row per (feature, family): ``k, log_likelihood, aic, ks, params`` (text), ``shape, loc,
        scale`` (scipy's parametrisation; shape is lognormal ``s`` / gamma ``a``), ``loc_fixed, n,
        skipped`` (reason the family was not fitted, "" otherwise) and ``best``.
    best_family : dict
        Feature -> family with the lowest AIC among those fitted.
    n_best_normal : int
        How many features are best fitted by the normal family.
    verdict : str
        The evidence for paper 001's "Gaussian learners will struggle" conclusion.
    timeseries : tuple of RunSeries
        Empty when the data has no group/time columns.
    """

    rows_used: str
    rows_note: str
    n_rows: int
    features: tuple[str, ...]
    target: str
    task: str
    classes: tuple[str, ...] | None
    histograms: dict[str, Histogram]
    class_balance: pd.DataFrame | None
    imbalance_ratio: float | None
    majority_share: float | None
    imbalanced: bool
    warning: str
    summary: pd.DataFrame
    missing: pd.DataFrame
    pearson: pd.DataFrame
    spearman_slip: pd.Series | None
    continuous: str | None
    fits: pd.DataFrame
    best_family: dict[str, str]
    n_best_normal: int
    fit_rows: int
    fit_support: str
    verdict: str
    timeseries: tuple[RunSeries, ...]
    time_column: str | None
    group_column: str | None
    max_points_per_run: int


# --------------------------------------------------------------------------- pieces (public for tests)


def histograms(
    values: np.ndarray, codes: np.ndarray | None, n_classes: int, features: tuple[str, ...], bins: int
) -> dict[str, Histogram]:
    """Histogram of every column of ``values`` on edges common to all classes.

    Parameters
    ----------
    values : ndarray (n, p)
        Feature matrix, NaN = missing.
    codes : ndarray (n,) of int or None
        Class code per row (-1 = not a known class), or None.
    """
    out: dict[str, Histogram] = {}
    for j, name in enumerate(features):
        x = values[:, j]
        ok = np.isfinite(x)
        xs = x[ok]
        if xs.size == 0:
            edges = np.linspace(0.0, 1.0, bins + 1)
        else:
            lo, hi = float(xs.min()), float(xs.max())
            if lo == hi:  # constant feature: one visible bar instead of numpy's unit-width default
                lo, hi = lo - 0.5, hi + 0.5
            edges = np.linspace(lo, hi, bins + 1)
        counts = np.histogram(xs, bins=edges)[0]
        by_class = None
        if codes is not None:
            c = codes[ok]
            # One bincount over (class, bin) pairs instead of a histogram per class.
            b = np.clip(np.searchsorted(edges, xs, side="right") - 1, 0, bins - 1)
            keep = c >= 0
            flat = np.bincount(c[keep] * bins + b[keep], minlength=n_classes * bins)
            by_class = flat.reshape(n_classes, bins)
        out[name] = Histogram(name, edges, counts.astype(np.int64), by_class)
    return out


def class_balance(
    y: np.ndarray, classes: tuple[str, ...], imbalance_ratio: float, max_majority_share: float
) -> tuple[pd.DataFrame, float, float, bool, str]:
    """Counts and proportions per class, and the imbalance warning (ratio or majority share)."""
    lookup = {c: i for i, c in enumerate(classes)}
    codes = np.fromiter((lookup.get(v, -1) for v in y.tolist()), dtype=np.int64, count=len(y))
    counts = np.bincount(codes[codes >= 0], minlength=len(classes))
    n = int(counts.sum())
    prop = counts / n if n else np.zeros(len(classes))
    frame = pd.DataFrame({"class": list(classes), "count": counts, "proportion": prop})
    majority, minority = int(counts.max()), int(counts.min())
    ratio = float("inf") if minority == 0 else majority / minority
    share = majority / n if n else 0.0
    reasons = []
    if ratio > imbalance_ratio:
        reasons.append(f"majority/minority ratio {ratio:.2f} > {imbalance_ratio:g}")
    if share > max_majority_share:
        reasons.append(f"majority class share {share:.1%} > {max_majority_share:.0%}")
    warning = ""
    if reasons:
        big = classes[int(np.argmax(counts))]
        warning = (
            f"Class imbalance: {'; '.join(reasons)} (majority class '{big}'). Accuracy alone flatters a "
            "majority predictor: read it with Cohen's kappa and balanced accuracy (paper 001, IV.D)."
        )
    return frame, ratio, share, bool(reasons), warning


def _verdict(best: dict[str, str], n_fitted: dict[str, int]) -> tuple[int, str]:
    if not best:
        return 0, "No feature could be fitted by any family."
    n_normal = sum(1 for f in best.values() if f == "normal")
    others = sorted(f for f, fam in best.items() if fam != "normal")
    by_normal_only = [f for f, fam in best.items() if fam == "normal" and n_fitted.get(f, 0) == 1]
    text = (
        f"{n_normal} of {len(best)} features are best fitted (lowest AIC) by a normal distribution"
        + (f"; {len(others)} are best fitted by a skewed family ("
           + ", ".join(f"{f}: {best[f]}" for f in others) + ")" if others else "")
        + ". "
    )
    if others:
        text += (
            "Learners that assume normal likelihoods (e.g. naive Bayes) can struggle on skewed features (paper 001, "
            "IV.D, drew this conclusion from exponential-like IMU features); here that concern applies to "
            + ", ".join(others) + "."
        )
    else:
        text += ("The data gives no support to the concern that skewed features hurt Gaussian-based learners "
                 "(paper 001's concern).")
    if by_normal_only:
        text += (" Normal was the only family that could be fitted for " + ", ".join(sorted(by_normal_only))
                 + " (values outside the positive families' support).")
    return n_normal, text


def _time_series(frame: pd.DataFrame, rows: np.ndarray, group: str, time: str, columns: list[str],
                 max_points: int, max_runs: int) -> tuple[RunSeries, ...]:
    sub = frame.iloc[rows]
    g = sub[group].to_numpy()
    t = sub[time].to_numpy(dtype=float)
    vals = {c: sub[c].to_numpy(dtype=float) for c in columns}
    # One stable sort by (run, t) instead of a groupby loop over a DataFrame.
    run_ids, g_codes = np.unique(g, return_inverse=True)
    order = np.lexsort((t, g_codes))
    g_sorted = g_codes[order]
    starts = np.searchsorted(g_sorted, np.arange(len(run_ids)), side="left")
    ends = np.searchsorted(g_sorted, np.arange(len(run_ids)), side="right")
    out = []
    for r in range(min(len(run_ids), max_runs)):
        idx = order[starts[r]:ends[r]]
        n = len(idx)
        stride = max(1, int(np.ceil(n / max_points)))
        idx = idx[::stride]
        out.append(RunSeries(str(run_ids[r]), t[idx], {c: v[idx] for c, v in vals.items()}, n, stride))
    return tuple(out)


# --------------------------------------------------------------------------- the stage


@stage("eda", version=1, params=EdaParams)
def eda(ctx: StageContext, params: EdaParams) -> EdaResult:
    """Histograms, class balance, summary statistics, correlations, distribution fits, time series."""
    ds = ctx.dataset
    splits = ctx.splits
    if params.rows == "dev" and splits.dev is not None and len(splits.dev):
        rows, rows_used = np.asarray(splits.dev), "dev"
        note = f"Development rows of the '{splits.protocol}' protocol ({len(rows)} rows) (as in paper 001)."
    else:
        rows, rows_used = np.arange(ds.n_rows), "all"
        note = (f"All {ds.n_rows} rows" + (f" (the '{splits.protocol}' protocol has no development part)"
                                           if params.rows == "dev" else "") + ".")
    missing_feats = [f for f in ds.features if f not in ds.frame]
    if missing_feats:
        raise ConfigError(f"eda: feature column(s) {missing_feats} are not in the data table")
    frame = ds.frame.iloc[rows]
    X = frame.loc[:, list(ds.features)].to_numpy(dtype=np.float64)
    classification = ds.task == "classification" and ds.classes is not None
    classes = tuple(ds.classes) if classification else None

    codes = None
    balance = ratio = share = None
    imbalanced, warning = False, ""
    if classification:
        y = frame[ds.target].to_numpy()
        lookup = {c: i for i, c in enumerate(classes)}
        codes = np.fromiter((lookup.get(v, -1) for v in y.tolist()), dtype=np.int64, count=len(y))
        balance, ratio, share, imbalanced, warning = class_balance(
            y, classes, params.imbalance_ratio, params.max_majority_share
        )
    hists = histograms(X, codes, len(classes or ()), tuple(ds.features), params.bins)

    feat_frame = pd.DataFrame(X, columns=list(ds.features))
    summary = feat_frame.describe().T
    summary["skew"] = feat_frame.skew()
    summary["kurtosis"] = feat_frame.kurt()
    summary.index.name = "feature"
    n_miss = frame.isna().sum()
    missing = pd.DataFrame({"column": list(frame.columns), "n_missing": n_miss.to_numpy(),
                            "fraction": (n_miss / max(len(frame), 1)).to_numpy()})
    pearson = feat_frame.corr(method="pearson")
    spearman = None
    cont = ds.continuous if ds.continuous and ds.continuous in frame else None
    if cont is None and ds.task == "regression":
        cont = ds.target
    if cont is not None:
        s = frame[cont].to_numpy(dtype=float)
        spearman = pd.Series(
            {f: float(stats.spearmanr(X[:, j], s, nan_policy="omit").statistic) for j, f in enumerate(ds.features)},
            name=f"spearman_with_{cont}",
        )

    # Distribution fits on a seeded subsample (scipy's numerical MLE for gamma is the slow part).
    n = len(rows)
    fit_idx = np.arange(n)
    if n > params.max_fit_rows:
        fit_idx = np.sort(ctx.rng("eda", "fit_rows").choice(n, params.max_fit_rows, replace=False))
    fit_rows = []
    best: dict[str, str] = {}
    n_fitted: dict[str, int] = {}
    for j, f in enumerate(ds.features):
        fam_rows = fit_families(X[fit_idx, j], params.fit_support)
        fitted = [r for r in fam_rows if not r["skipped"]]
        n_fitted[f] = len(fitted)
        if fitted:
            best[f] = min(fitted, key=lambda r: r["aic"])["family"]
        for r in fam_rows:
            fit_rows.append({"feature": f, **r, "best": best.get(f) == r["family"] and not r["skipped"]})
    fits = pd.DataFrame(fit_rows)
    n_normal, verdict = _verdict(best, n_fitted)

    series: tuple[RunSeries, ...] = ()
    if ds.group and ds.time and ds.group in ds.frame and ds.time in ds.frame:
        cols = list(ds.features) + ([cont] if cont else [])
        series = _time_series(ds.frame, rows, ds.group, ds.time, cols, params.max_points_per_run, params.max_runs)

    return EdaResult(
        rows_used=rows_used, rows_note=note, n_rows=int(n), features=tuple(ds.features), target=ds.target,
        task=ds.task, classes=classes, histograms=hists, class_balance=balance, imbalance_ratio=ratio,
        majority_share=share, imbalanced=imbalanced, warning=warning, summary=summary, missing=missing,
        pearson=pearson, spearman_slip=spearman, continuous=cont, fits=fits, best_family=best,
        n_best_normal=n_normal, fit_rows=int(len(fit_idx)), fit_support=params.fit_support, verdict=verdict,
        timeseries=series, time_column=ds.time if series else None, group_column=ds.group if series else None,
        max_points_per_run=params.max_points_per_run,
    )


STAGE = eda
