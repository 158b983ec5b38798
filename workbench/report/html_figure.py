"""One report figure as HTML: a plotly div whose drawing is deferred, with PNG/SVG buttons (plotly.js is the page's)."""

from __future__ import annotations

import json
from typing import Any

from workbench.report.markup import SCRIPT_OPEN, esc, guard_script
from workbench.report.model import Figure

MAX_FIGURE_PX = 1600
"""Tallest figure drawn; a taller one is capped and says so."""

PLOTLY_CONFIG: dict[str, Any] = {
    # The toolbar's camera button exports SVG (vector, for papers); the buttons under each figure
    # offer PNG and SVG explicitly.
    "toImageButtonOptions": {"format": "svg", "scale": 2},
    "displaylogo": False,
    "modeBarButtonsToAdd": ["togglespikelines", "hovercompare"],
    "showSendToCloud": False,
}


def render_figure(block: Figure, fig_id: str, filename: str) -> str:
    """One :class:`Figure` as a plotly div (plotly.js loaded once by the page, not inlined)."""
    # lazy: plotly (~0.5 s of imports) only where a figure is drawn, not for every importer of the page code
    import plotly.io as pio

    from workbench.report.figure_json import figure_dict

    fig = block.figure
    height = None
    try:
        height = fig.layout.height
    except AttributeError:
        pass
    caption_extra = ""
    if height and height > MAX_FIGURE_PX:
        caption_extra = f" (drawn {MAX_FIGURE_PX} px tall instead of {int(height)} px; zoom in to read it)"
        height = MAX_FIGURE_PX
        fig = fig.update_layout(height=height) if hasattr(fig, "update_layout") else fig
    fig = legend_outside(fig)
    div = pio.to_html(
        figure_dict(fig),
        full_html=False,
        include_plotlyjs=False,
        div_id=fig_id,
        config=PLOTLY_CONFIG,
        default_width="100%",
        default_height=f"{int(height)}px" if height else "460px",
        validate=False,  # a graph_objects figure was validated as it was built; a plain dict is checked below
    )
    buttons = "".join(
        f'<button type="button" class="wb-img" data-figure="{esc(fig_id)}" data-format="{fmt}" '
        f'data-filename="{esc(filename)}">{fmt.upper()}</button>'
        for fmt in ("png", "svg")
    )
    text = (block.caption or "") + caption_extra
    caption = f'<p class="wb-caption">{esc(text.strip())}</p>' if text.strip() else ""
    return (
        f'<div class="wb-block wb-figure"><h3>{esc(block.title)}</h3>'
        f'<div class="wb-tools">{buttons}</div><div class="wb-plot">{defer_plot(guard_script(div), fig_id)}</div>'
        f"{caption}</div>"
    )


def legend_outside(fig: Any) -> Any:
    """Keep a legend off the data: a figure with a right-hand second y axis gets its legend above the plot.

    Plotly's default legend sits just right of the plot area, where a second y axis (e.g. slip on
    the right of a time series) draws its ticks; a legend placed explicitly by the section is kept.
    """
    layout = getattr(fig, "layout", None)
    if layout is None or getattr(layout.legend, "x", None) is not None or getattr(layout.legend, "y", None) is not None:
        return fig
    right = any(getattr(getattr(layout, name, None), "side", None) == "right"
                for name in ("yaxis2", "yaxis3", "yaxis4"))
    if right:
        fig.update_layout(legend={"orientation": "h", "x": 0, "xanchor": "left", "y": 1.02, "yanchor": "bottom"})
    return fig


def defer_plot(markup: str, fig_id: str) -> str:
    """Queue the figure's ``Plotly.newPlot`` instead of running it while the page is parsed.

    ``report.js`` draws the figures in view at once and the rest one at a time after the page
    has loaded (and any figure as soon as it scrolls into view): a page with dozens of figures
    becomes usable in well under the time it takes to lay all of them out. The figure's own script
    body is kept unchanged inside a function.
    """
    start = SCRIPT_OPEN.search(markup)
    end = markup.lower().rfind("</script")
    if start is None or end < start.end():
        return markup
    body = markup[start.end() : end]
    queued = f"(window.WB_PLOTS = window.WB_PLOTS || []).push([{json.dumps(fig_id)}, function () {{{body}}}]);"
    return markup[: start.end()] + queued + markup[end:]
