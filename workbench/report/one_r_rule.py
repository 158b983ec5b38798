"""The OneR rule shown compactly: adjacent buckets of one class merged, thresholds rounded.

OneR's Weka-style text (one ``\\t< b\\t-> class`` line per bucket, 16-digit break points) can run to
hundreds of lines on a continuous feature. The report shows the merged intervals as a table
(rounded to :data:`SIGNIFICANT` significant digits; the first rows, then "show all") and a one-line
summary; the exact rule text stays in the result and its CSV.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

import pandas as pd

SIGNIFICANT = 3
_LINE = re.compile(r"^\s*(?P<op><|>=)\s*(?P<b>\S+)\s*->\s*(?P<cls>.+?)\s*$")


@dataclass(frozen=True)
class Interval:
    low: float | None
    high: float | None
    cls: str


def parse_rule(text: str) -> tuple[str, list[Interval]]:
    """Feature name and the buckets of a OneR rule text (``[low, high) -> class``)."""
    lines = [ln for ln in text.splitlines() if ln.strip()]
    feature = lines[0].rstrip(":") if lines else ""
    out: list[Interval] = []
    low: float | None = None
    for ln in lines[1:]:
        m = _LINE.match(ln.replace("\t", " "))
        if not m:
            continue
        b = float(m["b"])
        if m["op"] == "<":
            out.append(Interval(low, b, m["cls"]))
            low = b
        else:
            out.append(Interval(b, None, m["cls"]))
    return feature, out


def merge(intervals: list[Interval]) -> list[Interval]:
    """Join neighbouring buckets that predict the same class."""
    merged: list[Interval] = []
    for iv in intervals:
        if merged and merged[-1].cls == iv.cls:
            merged[-1] = Interval(merged[-1].low, iv.high, iv.cls)
        else:
            merged.append(iv)
    return merged


def _round(v: float | None) -> str:
    return "" if v is None else f"{v:.{SIGNIFICANT}g}"


def rule_table(text: str) -> tuple[str, pd.DataFrame]:
    """A one-line description and the merged-interval table of a OneR rule text."""
    feature, buckets = parse_rule(text)
    merged = merge(buckets)
    frame = pd.DataFrame({
        "from (>=)": [_round(iv.low) for iv in merged],
        "to (<)": [_round(iv.high) for iv in merged],
        "class": [iv.cls for iv in merged],
    })
    if not merged:
        return f"OneR rule on {feature}", frame
    if len(merged) <= 4:
        parts = []
        for iv in merged:
            cond = (f"{feature} < {_round(iv.high)}" if iv.low is None else
                    f"{feature} >= {_round(iv.low)}" if iv.high is None else
                    f"{_round(iv.low)} <= {feature} < {_round(iv.high)}")
            parts.append(f"{cond} -> {iv.cls}")
        line = "; ".join(parts)
    else:
        line = (f"{len(merged)} intervals of {feature} (classes alternate; see the table)")
    return (f"OneR rule: {line} ({len(buckets)} buckets merged into {len(merged)} intervals, thresholds to "
            f"{SIGNIFICANT} significant digits)"), frame
