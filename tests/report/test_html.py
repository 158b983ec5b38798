"""HTML assembly: escaping, script break-out, sortable/CSV markup, local plotly.js, no network URLs."""

from __future__ import annotations

import hashlib
from html.parser import HTMLParser
from pathlib import Path

import numpy as np
import pandas as pd
import plotly
import plotly.graph_objects as go
import pytest

from workbench.report import html as page
from workbench.report.model import Figure, Section, Table, Text

XSS = "<script>alert(1)</script>"
QUOTES = "\"'&"


class Tags(HTMLParser):
    """Every start tag with its attributes, and the text of each script element."""

    def __init__(self) -> None:
        super().__init__(convert_charrefs=True)
        self.tags: list[tuple[str, dict[str, str | None]]] = []
        self.scripts: list[str] = []
        self._in_script = False
        self.text: list[str] = []

    def handle_starttag(self, tag, attrs):
        self.tags.append((tag, dict(attrs)))
        if tag == "script":
            self._in_script = True
            self.scripts.append("")

    def handle_endtag(self, tag):
        if tag == "script":
            self._in_script = False

    def handle_data(self, data):
        if self._in_script:
            self.scripts[-1] += data
        else:
            self.text.append(data)


def parse(markup: str) -> Tags:
    p = Tags()
    p.feed(markup)
    p.close()
    return p


def hostile_section() -> Section:
    frame = pd.DataFrame({XSS: ["a", QUOTES, XSS], "score": [0.5, 0.912345678, np.nan], "n": [3, 1, 2]})
    fig = go.Figure(go.Scatter(x=[1, 2], y=[3, 4], name="</script><img src=x onerror=alert(2)>"))
    fig.update_layout(title=f"title {XSS}", xaxis_title="<!-- comment")
    return Section(
        id=XSS,
        title=f"Section {XSS} {QUOTES}",
        blocks=(
            Table(f"Table {XSS}", frame, caption=f"caption {XSS} {QUOTES}", decimals=3, highlight_max=("score",)),
            Figure(f"Figure {XSS}", fig, caption=f"fig caption {XSS}"),
            Text(f"verdict {XSS} {QUOTES}", kind="verdict"),
            Text("careful", kind="warning"),
        ),
    )


@pytest.fixture
def hostile_page() -> str:
    return page.render_page(
        [hostile_section()],
        title=f"Study {XSS} {QUOTES}",
        study=f"study{XSS}",
        simulated=True,
        footer=[f"manifest {XSS}"],
        notes=[f"note {XSS}"],
    )


def test_user_strings_are_escaped_everywhere(hostile_page):
    assert "<script>alert" not in hostile_page
    escaped = "&lt;script&gt;alert(1)&lt;/script&gt;"
    # title, nav, heading, table title, column header (text and data-name), cell, caption, text, footer
    assert hostile_page.count(escaped) >= 10
    assert "&quot;&#x27;&amp;" in hostile_page
    tags = parse(hostile_page)
    assert not any(tag == "img" for tag, _ in tags.tags)
    # the only script elements: plotly.js (src), the page's own JS, one per figure
    srcs = [a.get("src") for t, a in tags.tags if t == "script"]
    assert srcs == ["../plotly.min.js", None, None]
    # the text a reader sees contains the literal string
    assert XSS in "".join(tags.text)


def test_figure_json_cannot_end_its_script_element(hostile_page):
    tags = parse(hostile_page)
    figure_script = tags.scripts[-1]
    assert "Plotly.newPlot" in figure_script
    # the whole figure call sits in one script element (queued for report.js): nothing leaked
    assert figure_script.lstrip().startswith("(window.WB_PLOTS = window.WB_PLOTS || []).push(")
    assert figure_script.rstrip().endswith("}]);")
    assert "</" not in figure_script and "<!--" not in figure_script


def test_guard_script_neutralises_breakout_even_if_plotly_did_not(monkeypatch):
    # Simulate a plotly version whose JSON encoder does not escape '<' and '/'.
    import plotly.io as pio

    def naive_to_html(fig, **kw):
        return (f'<div id="{kw["div_id"]}" class="plotly-graph-div"></div><script type="text/javascript">'
                'Plotly.newPlot("x", [{"name": "</script><img src=x onerror=alert(1)><!--"}]);</script>')

    monkeypatch.setattr(pio, "to_html", naive_to_html)
    markup = page.render_figure(Figure("f", go.Figure()), "fig-x", "f")
    tags = parse(markup)
    assert not any(tag == "img" for tag, _ in tags.tags)
    assert len(tags.scripts) == 1 and "onerror=alert(1)" in tags.scripts[0]
    assert '"<\\/script><img src=x onerror=alert(1)><\\!--"' in tags.scripts[0]


def test_table_is_sortable_and_downloadable_with_full_precision():
    table = Table("Scores", pd.DataFrame({"model": ["b", "a"], "acc": [0.912345678, 0.5], "n": [10, 2]}),
                  decimals=2, highlight_max=("acc",))
    markup = page.render_table(table, "tbl-scores", "toy-scores.csv")
    tags = parse(markup)
    (tbl,) = [a for t, a in tags.tags if t == "table"]
    assert "wb-sortable" in tbl["class"] and tbl["id"] == "tbl-scores"
    ths = [a for t, a in tags.tags if t == "th"]
    assert [a["data-name"] for a in ths] == ["model", "acc", "n"] and all(a["aria-sort"] == "none" for a in ths)
    (button,) = [a for t, a in tags.tags if t == "button"]
    assert "wb-csv" in button["class"] and button["data-table"] == "tbl-scores"
    assert button["data-filename"] == "toy-scores.csv"
    tds = [a for t, a in tags.tags if t == "td"]
    # shown rounded to 2 decimals, sorted/exported at full precision
    assert tds[1]["data-value"] == "0.912345678" and "0.91" in markup and "0.912345678<" not in markup
    assert tds[1]["class"] == "num best" and tds[4]["class"] == "num"
    assert tds[2]["data-value"] == "10"
    assert "data-value" not in tds[0]  # text cells sort and export by their text


def test_meaningful_index_becomes_a_column():
    frame = pd.DataFrame({"acc": [0.9, 0.8]}, index=pd.Index(["svm", "j48"], name="model"))
    markup = page.render_table(Table("t", frame), "tbl-t", "t.csv")
    assert [a["data-name"] for t, a in parse(markup).tags if t == "th"] == ["model", "acc"]
    assert ">svm<" in markup


@pytest.mark.parametrize(
    ("value", "decimals", "shown"),
    [
        (0.123456, 4, "0.1235"),
        (2.0, 2, "2.00"),
        (7, 3, "7"),
        (np.int64(7), 3, "7"),
        (float("nan"), 3, ""),
        (None, 3, ""),
        (3e-7, 4, "3.00e-07"),  # not "0.0000": a tiny p-value is not zero
        (0.0, 4, "0.0000"),
        (True, 2, "yes"),
        ("low", 2, "low"),
        (float("inf"), 2, "inf"),
    ],
)
def test_format_value(value, decimals, shown):
    assert page.format_value(value, decimals) == shown


def test_text_kinds_become_css_classes():
    assert 'class="wb-text verdict"' in page.render_text(Text("x", "verdict"))
    assert 'class="wb-text warning"' in page.render_text(Text("x", "warning"))
    assert 'class="wb-text note"' in page.render_text(Text("x", "bogus"))  # type: ignore[arg-type]


def test_navigation_has_one_link_per_section_with_unique_anchors():
    sections = [Section("eda", "EDA", ()), Section("eda", "EDA again", ()), Section("a b!", "Odd", ())]
    markup = page.render_page(sections, title="t", study="s", simulated=False)
    tags = parse(markup)
    links = [a["href"] for t, a in tags.tags if t == "a" and a.get("href", "").startswith("#")]
    ids = [a["id"] for t, a in tags.tags if t == "section"]
    assert links == [f"#{i}" for i in ids] and len(set(ids)) == 3
    assert ids == ["sec-eda", "sec-eda-2", "sec-a-b"]
    assert "SIMULATED DATA" not in markup


def test_simulated_banner():
    markup = page.render_page([], title="t", study="s", simulated=True)
    assert 'class="wb-banner simulated"' in markup and "SIMULATED DATA" in markup


def test_no_remote_urls_in_any_src_or_href(hostile_page):
    index = page.render_index_page([page.IndexRow("s", "s/index.html", "fine")])
    for markup in (hostile_page, index):
        for _tag, attrs in parse(markup).tags:
            for key in ("src", "href"):
                url = (attrs.get(key) or "").lower()
                assert not url.startswith(("http:", "https:", "//")), url
        assert "cdn.plot.ly" not in markup and "https://cdn" not in markup and "http://cdn" not in markup
        (csp,) = [a["content"] for t, a in parse(markup).tags if t == "meta" and a.get("http-equiv")]
        assert "connect-src 'none'" in csp and "default-src 'none'" in csp  # no fetch/XHR either


def test_figure_config_exports_svg_and_png():
    markup = page.render_figure(Figure("f", go.Figure(go.Bar(y=[1]))), "fig-f", "study-f")
    assert '"toImageButtonOptions": {"format": "svg"' in markup and '"displaylogo": false' in markup
    fmts = [a["data-format"] for t, a in parse(markup).tags if t == "button"]
    assert fmts == ["png", "svg"]


def test_plotly_js_written_once_from_the_installed_package(tmp_path):
    js = page.write_plotly_js(tmp_path)
    assert js == tmp_path / "plotly.min.js"
    installed = Path(plotly.__file__).parent / "package_data" / "plotly.min.js"
    assert hashlib.sha256(js.read_bytes()).digest() == hashlib.sha256(installed.read_bytes()).digest()
    before = js.stat().st_mtime_ns
    page.write_plotly_js(tmp_path)
    assert js.stat().st_mtime_ns == before  # identical: not rewritten
    js.write_text("stale")
    page.write_plotly_js(tmp_path)
    assert js.stat().st_size == installed.stat().st_size  # a stale copy is replaced
    assert not list(tmp_path.glob(".*tmp*"))


def test_index_page_escapes_and_links():
    markup = page.render_index_page([page.IndexRow(f"s{XSS}", "s/index.html", f"verdict {XSS}", True, "now")])
    assert "<script>alert" not in markup and "verdict &lt;script&gt;" in markup
    assert [a["href"] for t, a in parse(markup).tags if t == "a"] == ["s/index.html"]


def test_slug_is_safe():
    assert page.slug("../../etc/passwd") == "etc-passwd"
    assert page.slug(XSS) == "script-alert-1-script"
    assert page.slug("") == "item"


def test_a_block_that_cannot_render_is_a_visible_error_not_a_crash():
    section = Section("s", "S", (Figure("broken", object()), Text("still here"), "not a block"))  # type: ignore[arg-type]
    markup = page.render_page([section], title="t", study="s", simulated=False)
    assert "Block &#x27;broken&#x27; could not be shown" in markup
    assert "unknown block type str" in markup and "still here" in markup


def test_figures_are_queued_for_progressive_drawing():
    markup = page.render_figure(Figure("f", go.Figure(go.Bar(y=[1, 2]))), "fig-q", "f")
    script = parse(markup).scripts[0]
    assert script.lstrip().startswith('(window.WB_PLOTS = window.WB_PLOTS || []).push(["fig-q", function () {')
    assert "Plotly.newPlot" in script and script.index("function ()") < script.index("Plotly.newPlot")
    assert page.defer_plot("<div>no script</div>", "x") == "<div>no script</div>"
