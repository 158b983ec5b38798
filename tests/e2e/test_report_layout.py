"""Report layout in a real Chromium, on reduced configurations of the four default studies.

With default settings (and with every section unfolded, the stricter case) no report section is
taller than 5,000 px, every table wider than its box scrolls sideways and says so, folded sections
open from the navigation, and a long table shows its first rows with "show all (N rows)". A
full-page screenshot per report is saved in the test's tmp dir (``<study>.png``).
"""

from __future__ import annotations

import copy
import os
from pathlib import Path

import pytest
import yaml

from tests.e2e.test_pipelines import STUDIES, reduce_study
from workbench.report.build import render_study_report
from workbench.study import parse_study, run_study

pytestmark = [pytest.mark.browser, pytest.mark.slow]

MAX_SECTION_PX = 5_000
BOREALTC = Path(os.environ.get("WORKBENCH_BOREALTC_DIR") or next(
    (p for p in (Path(__file__).resolve().parents[n] / "shared" / "data" / "borealtc" for n in (3, 4)) if p.is_dir()),
    Path("../shared/data/borealtc")))
"""The BorealTC logs: $WORKBENCH_BOREALTC_DIR, else ``shared/data/borealtc`` beside the checkout or its worktree folder."""


def reduce_borealtc(raw: dict) -> dict:
    """BorealTC on two terrains, sparse windows, few features, trials and folds (same stages and sections)."""
    raw = copy.deepcopy(raw)
    data = raw["data"]
    data["path"] = str(BOREALTC)
    data["classes"] = ["ASPHALT", "SNOW"]
    data["windows"] = {"length_s": 1.7, "stride_s": 1.0, "block_s": 5.0}
    data["features"] = ["mean", "std", "rms", "welch_bands"]
    data["published"] = str(Path(__file__).resolve().parents[2] / "data" / "borealtc" / "published.csv")
    raw["splits"]["n_splits"] = 3
    st = raw["stages"]
    st["baselines"]["models"] = ["zero_r", "one_r", "naive_bayes", "j48"]
    st["wrapper_selection"]["sffs_max_features"] = 3
    st["tuning"] = {"sweep": {"model": "j48", "parameter": "min_samples_leaf", "values": [1, 5]},
                    "search": {"j48": {"model": "j48", "n_trials": 3}}, "inner_folds": 2}
    st["protocol_comparison"]["n_splits"] = 3
    st["protocol_comparison"]["models"] = st["protocol_comparison"]["models"][:1]
    raw["executor"] = {"backend": "joblib", "n_jobs": 2}
    return raw


def _studies():
    for study in STUDIES:
        marks = []
        if "borealtc" in study.name and not BOREALTC.is_dir():
            marks.append(pytest.mark.skip(reason=f"BorealTC data not found at {BOREALTC}"))
        yield pytest.param(study, id=study.stem, marks=marks)


@pytest.mark.parametrize("study", list(_studies()))
def test_no_section_taller_than_5000_px_and_wide_tables_scroll(study, browser, tmp_path):
    raw = yaml.safe_load(study.read_text())
    raw = reduce_borealtc(raw) if "borealtc" in study.name else reduce_study(raw)
    if raw["data"]["source"] == "simulated_single_wheel":
        raw["data"]["runs"] = 8  # grouped dev / CV / test parts need enough runs for 3 grouped CV folds
    config = parse_study(raw, str(study))
    run_study(config, workdir=tmp_path / "wb")
    path = render_study_report(config, out_root=tmp_path / "reports", workdir=tmp_path / "wb", strict=True)

    page = browser.context.new_page()
    errors = []
    page.on("pageerror", lambda e: errors.append(str(e)))
    page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
    page.goto(path.as_uri(), wait_until="load")

    # default settings: the overview (and the summary and decision, when there are) open, the rest folded
    folded = page.evaluate("Array.from(document.querySelectorAll('details.wb-fold:not([open])'))"
                           ".map(d => d.parentElement.id)")
    assert "sec-overview" not in folded and "sec-decision" not in folded
    heights = page.evaluate("Object.fromEntries(Array.from(document.querySelectorAll('section.wb-section'))"
                            ".map(s => [s.id, s.getBoundingClientRect().height]))")
    assert max(heights.values()) <= MAX_SECTION_PX, heights

    # navigation opens a folded section
    if folded:
        page.locator(f'.wb-nav a[href="#{folded[0]}"]').click()
        page.wait_for_function(f"() => document.getElementById('{folded[0]}').querySelector('details').open")

    # every section unfolded, every figure drawn: still no section above the cap
    page.evaluate("document.querySelectorAll('details.wb-fold').forEach(d => { d.open = true; })")
    page.wait_for_function("() => Array.from(document.querySelectorAll('.plotly-graph-div'))"
                           ".filter(d => !d.closest('details:not([open])'))"  # a section's folded "more" part
                           ".every(d => d.querySelector('svg.main-svg'))", timeout=60_000)
    page.evaluate("window.wbFlagWide()")
    heights = page.evaluate("Object.fromEntries(Array.from(document.querySelectorAll('section.wb-section'))"
                            ".map(s => [s.id, Math.round(s.getBoundingClientRect().height)]))")
    print(study.stem, heights)
    tall = {k: v for k, v in heights.items() if v > MAX_SECTION_PX}
    assert not tall, tall

    # a table wider than its box scrolls sideways and says so; nothing is wider than the page unscrolled
    wide = page.evaluate("""() => Array.from(document.querySelectorAll('.wb-table-wrap'))
      .filter(w => !w.closest('details:not([open])')).map(w => ({
        id: w.querySelector('table').id, wide: w.scrollWidth > w.clientWidth + 1,
        scrolls: ['auto', 'scroll'].includes(getComputedStyle(w).overflowX),
        noted: !!(w.previousElementSibling && w.previousElementSibling.classList.contains('wb-scroll-note')) }))""")
    bad = [w["id"] for w in wide if w["wide"] and not (w["scrolls"] and w["noted"])]
    assert bad == [], bad
    assert page.evaluate("document.documentElement.scrollWidth <= window.innerWidth + 1")

    # a section's folded "N more" part draws its figures when opened
    rest = page.locator("details.wb-rest")
    if rest.count():
        rest.first.locator("summary").click()
        page.wait_for_function("() => Array.from(document.querySelector('details.wb-rest')"
                               ".querySelectorAll('.plotly-graph-div')).every(d => d.querySelector('svg.main-svg'))",
                               timeout=60_000)

    # long tables show 20 rows and a "show all (N rows)" button that shows every row
    more = page.locator("button.wb-more")
    if more.count():
        table_id = more.first.get_attribute("data-table")
        n = page.evaluate(f"document.getElementById('{table_id}').tBodies[0].rows.length")
        shown = f"Array.from(document.getElementById('{table_id}').tBodies[0].rows).filter(r => r.offsetHeight > 0).length"
        assert page.evaluate(shown) == 20 and more.first.inner_text() == f"show all ({n} rows)"
        more.first.click()
        assert page.evaluate(shown) == n

    shot = tmp_path / f"{study.stem}.png"
    page.screenshot(path=str(shot), full_page=True)
    assert shot.stat().st_size > 10_000
    assert errors == [] and browser.blocked == []
