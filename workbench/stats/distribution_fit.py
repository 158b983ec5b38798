"""Which distribution family a feature looks like: maximum-likelihood fits compared by AIC and KS.

The distribution-shape check of the EDA stage (:mod:`workbench.stages.eda`; paper 001's reading
of its histograms): normal, exponential, lognormal and gamma fitted by maximum likelihood
(``scipy.stats.<family>.fit``), compared by AIC = 2k - 2 ln L (Akaike 1974) and the one-sample
Kolmogorov-Smirnov statistic. ``support="fix_loc"`` fixes ``loc = 0`` for the positive families
(their textbook support); ``"free_loc"`` fits ``loc`` too (then counted in ``k``).
"""

from __future__ import annotations

import numpy as np
from scipy import stats

#: Families compared by the distribution-shape check, in display order.
FAMILIES: tuple[str, ...] = ("normal", "exponential", "lognormal", "gamma")
_SCIPY = {"normal": stats.norm, "exponential": stats.expon, "lognormal": stats.lognorm, "gamma": stats.gamma}
#: Smallest value the positive families accept when loc is fixed at 0 (exponential includes 0).
_POSITIVE_STRICT = {"exponential": False, "lognormal": True, "gamma": True}


def fit_families(x: np.ndarray, support: str = "fix_loc") -> list[dict]:
    """Maximum-likelihood fits of :data:`FAMILIES` to the finite values ``x``.

    Returns one dict per family: ``family, k, log_likelihood, aic, ks, params, shape, loc, scale,
    loc_fixed, n, skipped``. ``k`` counts the fitted (free) parameters; AIC = 2k - 2 ln L (Akaike 1974); ``ks``
    is the one-sample Kolmogorov-Smirnov statistic against the fitted distribution (descriptive:
    its p-value would be invalid because the parameters were estimated from the same data).
    """
    x = np.asarray(x, float)
    x = x[np.isfinite(x)]
    rows = []
    for family in FAMILIES:
        row = {"family": family, "k": np.nan, "log_likelihood": np.nan, "aic": np.nan, "ks": np.nan,
               "params": "", "shape": np.nan, "loc": np.nan, "scale": np.nan, "loc_fixed": False,
               "n": int(x.size), "skipped": ""}
        dist = _SCIPY[family]
        if x.size < 3 or np.ptp(x) == 0:
            row["skipped"] = "fewer than 3 values or constant: nothing to fit"
            rows.append(row)
            continue
        fix = family != "normal" and support == "fix_loc"
        if fix:
            bad = np.any(x <= 0) if _POSITIVE_STRICT[family] else np.any(x < 0)
            if bad:
                row["skipped"] = (
                    f"support {'(0, inf)' if _POSITIVE_STRICT[family] else '[0, inf)'} with loc fixed at 0 "
                    f"excludes {'non-positive' if _POSITIVE_STRICT[family] else 'negative'} values "
                    f"(min {x.min():.4g})"
                )
                rows.append(row)
                continue
        try:
            with np.errstate(all="ignore"):
                params = dist.fit(x, floc=0.0) if fix else dist.fit(x)
                loglik = float(np.sum(dist.logpdf(x, *params)))
        except Exception as exc:  # noqa: BLE001 - scipy raises several types; the reason is shown
            row["skipped"] = f"fit failed: {exc}"
            rows.append(row)
            continue
        if not np.isfinite(loglik):
            row["skipped"] = "fit gave a non-finite log-likelihood (values outside the fitted support)"
            rows.append(row)
            continue
        k = len(params) - (1 if fix else 0)
        names = (dist.shapes.split(", ") if dist.shapes else []) + ["loc", "scale"]
        row.update(
            k=k,
            log_likelihood=loglik,
            aic=2 * k - 2 * loglik,
            ks=float(stats.kstest(x, dist.cdf, args=params).statistic),
            params=", ".join(f"{nm}={v:.4g}" for nm, v in zip(names, params, strict=True)),
            shape=float(params[0]) if len(params) == 3 else np.nan,
            loc=float(params[-2]),
            scale=float(params[-1]),
            loc_fixed=fix,
        )
        rows.append(row)
    return rows
