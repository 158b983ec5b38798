"""Compact display helpers: the OneR rule merged and rounded, numbers formatted by column kind."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from workbench.report import html as page
from workbench.report.model import Table
from workbench.report.numbers import column_kind, format_number, format_p
from workbench.report.one_r_rule import merge, parse_rule, rule_table


def test_one_r_rule_merges_neighbours_and_rounds_thresholds():
    text = ("torque:\n\t< 0.12345678901234\t-> low\n\t< 0.2\t-> low\n\t< 0.98765432109876\t-> high\n"
            "\t< 1.5\t-> low\n\t>= 1.5\t-> low\n(90/100 instances correct)\n")
    feature, buckets = parse_rule(text)
    assert feature == "torque" and len(buckets) == 5
    merged = merge(buckets)
    assert [(m.low, m.high, m.cls) for m in merged] == [(None, 0.2, "low"), (0.2, 0.98765432109876, "high"),
                                                          (0.98765432109876, None, "low")]
    line, frame = rule_table(text)
    assert "torque < 0.2 -> low" in line and "0.988 <= torque < 1.5" not in line
    assert "0.988" in line and "0.98765432109876" not in line
    assert frame["class"].tolist() == ["low", "high", "low"] and frame["to (<)"].tolist() == ["0.2", "0.988", ""]
    assert "5 buckets merged into 3 intervals" in line


def test_long_rule_becomes_a_table_summary():
    lines = "".join(f"\t< {i + 0.123456789}\t-> {'ab'[i % 2]}\n" for i in range(300))
    line, frame = rule_table("f:\n" + lines + "\t>= 300.5\t-> a\n(1/2 instances correct)\n")
    assert len(frame) == 301 and "301 intervals of f" in line


@pytest.mark.parametrize(("name", "values", "kind"), [
    ("count", [2515.0, 3.0], "int"), ("n", [1, 2], "int"), ("p", [0.5, 1e-100], "p"),
    ("p_adjusted", [0.01], "p"), ("mcnemar_p", [0.2], "p"), ("kappa_mean", [0.5, 0.25], "float"),
    ("model", ["a", "b"], "text"),
])
def test_column_kinds(name, values, kind):
    assert column_kind(name, pd.Series(values)) == kind


def test_numbers_by_kind():
    assert format_number(2515.0, "int", 4) == "2515"
    assert format_p(5e-100) == "< 0.0001" and format_p(0.00012) == "0.0001" and format_p(0.5) == "0.5000"
    assert format_number(123456.789, "float", 4) == "123,457"
    assert format_number(0.123456, "float", 4) == "0.1235"
    assert format_number(float("nan"), "float", 4) == ""


def test_table_caps_rows_and_says_how_many():
    frame = pd.DataFrame({"model": [f"m{i}" for i in range(50)], "count": np.arange(50, dtype=float),
                          "p": np.full(50, 1e-9)})
    html = page.render_table(Table("t", frame), "tbl-t", "t.csv")
    assert "show all (50 rows)" in html and "wb-capped" in html
    assert ">2515.0000<" not in html and 'data-value="3.0">3<' in html
    assert "&lt; 0.0001" in html  # p-values below 1e-4 are never shown as 1e-09
    assert html.count("<tr>") == 51  # every row is in the page (CSV, sorting); CSS shows the first 20


def test_wide_table_says_it_scrolls():
    frame = pd.DataFrame({f"c{i}": [1.5] for i in range(30)})
    assert "30 columns: scroll the table sideways" in page.render_table(Table("w", frame), "tbl-w", "w.csv")


def test_legend_moves_off_a_right_hand_axis_and_tall_figures_are_capped():
    import plotly.graph_objects as go

    from workbench.report.model import Figure

    fig = go.Figure([go.Scatter(y=[1, 2], name="a"), go.Scatter(y=[3, 4], name="slip", yaxis="y2")])
    fig.update_layout(yaxis2={"overlaying": "y", "side": "right"})
    page.legend_outside(fig)
    assert fig.layout.legend.orientation == "h" and fig.layout.legend.y == 1.02
    plain = go.Figure([go.Scatter(y=[1])])
    assert page.legend_outside(plain).layout.legend.orientation is None
    tall = go.Figure(go.Bar(x=[1], y=["a"]), layout={"height": 10_000})
    html = page.render_figure(Figure("t", tall), "fig-t", "t")
    assert f"{page.MAX_FIGURE_PX}px" in html and "instead of 10000 px" in html


def test_long_sections_fold_their_later_blocks():
    from workbench.report.model import Section, Text

    blocks = tuple(Table(f"t{i}", pd.DataFrame({"a": range(30)})) for i in range(12))
    html = page.render_section(Section("s", "S", (Text("lead", "verdict"), *blocks)), "sec-s", page._Ids(), "p")
    shown, rest = page.split_blocks((Text("lead", "verdict"), *blocks))
    assert 1 < len(shown) < 13 and len(shown) + len(rest) == 13
    assert f'<details class="wb-rest"><summary>{len(rest)} more tables, figures and notes: t{len(shown) - 1}' in html
