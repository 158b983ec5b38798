"""figure_dict: the same plotly.js JSON as Figure.to_dict(), without copying or changing the figure."""

from __future__ import annotations

import numpy as np
import plotly.graph_objects as go
from plotly.io.json import to_json_plotly

from workbench.report.figure_json import figure_dict


def _figure():
    x = np.linspace(0, 1, 50)
    fig = go.Figure()
    fig.add_scatter(x=x, y=np.arange(50), mode="lines", name="a", error_y={"array": np.full(50, 0.1)})
    fig.add_bar(x=["p", "q"], y=np.array([3, 4], dtype=np.int64), text=["1", "2"])
    fig.add_heatmap(z=np.arange(6, dtype=float).reshape(2, 3), colorscale="RdBu")
    fig.update_layout(
        xaxis={"range": np.array([0.0, 1.0])},  # a key plotly skips: left as an array
        updatemenus=[{"buttons": [{"label": "b", "method": "update",
                                   "args": [{"x": [x, x[::-1]], "y": [np.ones(50)]}, {"title": "t"}]}]}],
        shapes=[{"type": "line", "x0": 0, "x1": 1, "y0": 0, "y1": 0}],
        height=300,
    )
    return fig


def test_same_json_as_to_dict_and_the_figure_is_unchanged():
    fig = _figure()
    expected = to_json_plotly(fig.to_dict())
    mine = figure_dict(fig)
    assert to_json_plotly(mine) == expected
    assert to_json_plotly(fig.to_dict()) == expected  # nothing converted in place
    assert isinstance(fig.data[0].x, np.ndarray) and fig.layout.height == 300
    # typed arrays where plotly makes them (dict values), arrays in lists left as arrays
    assert set(mine["data"][0]["x"]) == {"dtype", "bdata"} and mine["data"][1]["y"]["dtype"] == "i1"
    args = mine["layout"]["updatemenus"][0]["buttons"][0]["args"][0]
    assert isinstance(args["x"][0], np.ndarray)
    assert "template" in mine["layout"]


def test_a_dict_is_validated_and_a_figure_with_frames_uses_plotly_s_conversion():
    d = figure_dict({"data": [{"type": "bar", "x": [1, 2], "y": [3, 4]}], "layout": {}})
    assert d["data"][0]["type"] == "bar"
    fig = go.Figure(go.Scatter(x=[1, 2], y=[1, 2]), frames=[go.Frame(data=[go.Scatter(x=[1, 2], y=[2, 1])])])
    assert to_json_plotly(figure_dict(fig)) == to_json_plotly(fig.to_dict())
