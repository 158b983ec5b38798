"""A generated report in a real headless Chromium: renders offline, interacts, and escapes hostile names.

The study's data has a feature column named ``<script>alert(1)</script>``; the report must show
it as text (no dialog), render every plot, and its navigation, dropdown, sorting and CSV download
must work from a ``file://`` URL with the network cut (see ``conftest.py``).
"""

from __future__ import annotations

import csv
import io

import pandas as pd
import plotly.graph_objects as go
import pytest

from tests.conftest import make_toy_dataset
from tests.engine.toy_stages import REGISTRY
from workbench.data.dataset import Dataset
from workbench.engine.fingerprint import hash_frame
from workbench.report.build import render_study_report
from workbench.report.model import Figure, Section, Table, Text
from workbench.study import parse_study, run_study

pytestmark = [pytest.mark.browser, pytest.mark.slow]

XSS = "<script>alert(1)</script>"
SCORES = [0.5, 10.0, 2.0, 0.25, 1.125]


def hostile_dataset() -> Dataset:
    ds = make_toy_dataset()
    frame = ds.frame.rename(columns={"noise": XSS})
    return Dataset(frame=frame, features=("f1", "f2", XSS), target=ds.target, task=ds.task,
                   fingerprint=hash_frame(frame), source="toy table", classes=ds.classes, continuous=ds.continuous,
                   group=ds.group, time=ds.time, class_edges=ds.class_edges, simulated=True)


def first_section(result, rc):
    ds = rc.dataset
    table = pd.DataFrame({XSS: [f"row {i}" for i in range(len(SCORES))], "score": SCORES})
    fig = go.Figure([go.Scatter(y=ds.frame["f1"].head(50), name="f1"),
                     go.Scatter(y=ds.frame[XSS].head(50), name=XSS)])
    fig.update_layout(
        title=f"Features {XSS}",
        updatemenus=[{
            "buttons": [
                {"label": "both", "method": "restyle", "args": [{"visible": [True, True]}]},
                {"label": "f1 only", "method": "restyle", "args": [{"visible": [True, False]}]},
            ],
        }],
    )
    bars = go.Figure(go.Bar(x=list(ds.classes), y=ds.frame[ds.target].value_counts()[list(ds.classes)].tolist()))
    return Section("first", f"First {XSS}", (
        Table(f"Scores {XSS}", table, decimals=2, highlight_max=("score",)),
        Figure("Features over time", fig, caption=f"first 50 rows; the column {XSS}"),
        Figure("Class counts", bars),
        Text(f"sum of {XSS} is {result['sum']:.3f}", "note"),
    ))


def second_section(result, rc):
    return Section("second", "Second", (Text(f"value {result['value']:.3f}", "verdict"),), summary="ok")


@pytest.fixture
def report(tmp_path):
    ds = hostile_dataset()
    raw = {"name": "hostile", "seed": 0, "description": f"a study named with {XSS}",
           "data": {"source": "table", "path": "toy.csv", "target": "slip_class"},
           "splits": {"protocol": "repeated_kfold", "n_splits": 3, "n_repeats": 1},
           "executor": {"backend": "joblib", "n_jobs": 1},
           "stages": {"first": {"column": XSS}, "second": {}}}
    cfg = parse_study(raw, "hostile.yaml", REGISTRY)
    run_study(cfg, registry=REGISTRY, workdir=tmp_path / "wb", dataset=ds)
    return render_study_report(cfg, tmp_path / "reports", tmp_path / "wb",
                               sections={"first": first_section, "second": second_section}, strict=True)


def visible_traces(page, fig_id):
    return page.evaluate(
        "id => document.getElementById(id).data.map(t => t.visible === undefined ? true : t.visible)", fig_id
    )


def score_column(page, table_id):
    return page.evaluate(
        "id => Array.from(document.getElementById(id).tBodies[0].rows).map(r => Number(r.cells[1].dataset.value))",
        table_id,
    )


def test_report_in_chromium(browser, report, tmp_path):
    page = browser.context.new_page()
    errors, dialogs = [], []
    page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
    page.on("pageerror", lambda e: errors.append(str(e)))
    page.on("dialog", lambda d: (dialogs.append(d.message), d.dismiss()))

    page.goto(report.as_uri(), wait_until="load")
    load_ms = page.evaluate("performance.getEntriesByType('navigation')[0].loadEventEnd")
    print(f"report load (navigation start -> load event): {load_ms:.0f} ms")
    assert load_ms < 10_000  # generous: the 2 s target belongs to the benchmark

    # sections other than the overview start folded; "unfold all" opens every one
    assert page.evaluate("document.querySelectorAll('details.wb-fold:not([open])').length") == 2
    page.locator("button.wb-fold-all").click()
    assert page.evaluate("document.querySelectorAll('details.wb-fold:not([open])').length") == 0

    # every plot rendered
    n_plots = page.locator(".plotly-graph-div").count()
    assert n_plots == 2
    # predicates are functions, not bare expressions: Playwright evals a bare one, which the page's CSP forbids
    page.wait_for_function(
        "() => Array.from(document.querySelectorAll('.plotly-graph-div')).every(d => d.querySelector('svg.main-svg'))",
        timeout=10_000,
    )

    # the hostile column name is text, never markup
    text = page.evaluate("document.body.innerText")
    assert XSS in text
    assert page.evaluate("document.querySelectorAll('script:not([src])').length") == 1 + n_plots
    assert "SIMULATED DATA" in text

    # navigation: clicking a link brings its section up and marks the link active
    link = page.locator('.wb-nav a[href="#sec-first"]')
    link.click()
    page.wait_for_function(
        "() => { const t = document.getElementById('sec-first').getBoundingClientRect().top;"
        " return t >= 0 && t < 120; }", timeout=5_000)
    assert page.evaluate("location.hash") == "#sec-first"
    page.wait_for_function("() => document.querySelector('.wb-nav a.active').getAttribute('href') === '#sec-first'")
    assert page.evaluate("window.scrollY") > 0

    # a dropdown (updatemenus) changes the figure
    fig_id = "fig-first-features-over-time"
    assert visible_traces(page, fig_id) == [True, True]
    page.locator(f"#{fig_id} .updatemenu-header").click()
    page.locator(f"#{fig_id} .updatemenu-dropdown-button", has_text="f1 only").click()
    page.wait_for_function(f"() => document.getElementById('{fig_id}').data[1].visible === false", timeout=5_000)
    assert visible_traces(page, fig_id) == [True, False]
    assert page.locator(f"#{fig_id} .scatterlayer .trace").count() == 1

    # a header click sorts numerically (10 after 2), a second click reverses
    # by id: the answer summary and overview tables now come before the stage's own tables
    table_id = page.locator("table.wb-sortable[id^='tbl-first-scores']").first.get_attribute("id")
    assert table_id.startswith("tbl-first-scores")
    assert score_column(page, table_id) == SCORES
    score_th = page.locator(f"#{table_id} th", has_text="score")
    score_th.click()
    assert score_column(page, table_id) == sorted(SCORES)
    assert score_th.get_attribute("aria-sort") == "ascending"
    score_th.click()
    assert score_column(page, table_id) == sorted(SCORES, reverse=True)
    page.locator(f"#{table_id} th").first.click()  # text column: natural order, row 10 not before row 2
    assert page.evaluate(f"Array.from(document.getElementById('{table_id}').tBodies[0].rows)"
                         ".map(r => r.cells[0].textContent)") == [f"row {i}" for i in range(len(SCORES))]

    # CSV download: built in the page, full precision, hostile header intact
    with page.expect_download() as dl:
        page.locator(f'button.wb-csv[data-table="{table_id}"]').click()
    download = dl.value
    assert download.suggested_filename == "hostile-scores-script-alert-1-script.csv"
    rows = list(csv.reader(io.StringIO(open(download.path(), encoding="utf-8").read())))
    assert rows[0] == [XSS, "score"]
    assert sorted(float(r[1]) for r in rows[1:]) == sorted(SCORES)

    # figure export from the buttons under the plot
    with page.expect_download() as dl:
        page.locator(f'button.wb-img[data-figure="{fig_id}"][data-format="svg"]').click()
    assert dl.value.suggested_filename.endswith(".svg")

    shot = tmp_path / "report.png"
    page.screenshot(path=str(shot), full_page=True)
    assert shot.stat().st_size > 10_000

    assert dialogs == []
    assert errors == []
    assert browser.blocked == []  # nothing tried to reach the network


def test_index_page_links_the_report(browser, report, tmp_path):
    page = browser.context.new_page()
    errors = []
    page.on("pageerror", lambda e: errors.append(str(e)))
    page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
    page.goto((tmp_path / "reports" / "index.html").as_uri(), wait_until="load")
    page.locator("a", has_text="hostile").click()
    page.wait_for_load_state("load")
    assert page.url == report.as_uri()
    assert errors == [] and browser.blocked == []
