"""The page in a real browser: Playwright driving Debian's chromium (never a downloaded
browser). Skips with the reason when playwright or /usr/bin/chromium is missing.

Set ``COPTERLAB_WEB_SCREENSHOTS=DIR`` to also save a screenshot of each page there (the
pictures in docs/img were made so)."""

import os
import shutil
from pathlib import Path

import pytest

sync_api = pytest.importorskip("playwright.sync_api",
                               reason="playwright (pip package) is not installed")

CHROMIUM = os.environ.get("COPTERLAB_CHROMIUM", "/usr/bin/chromium")
FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync"]
SHARED_URL = "/?catalog=thesis&rotors=4&battery=32&esc=1&motor=37&propeller=20"
CLI_BUILD = ("--rotors", "4", "--battery", "32", "--esc", "1", "--motor", "37", "--propeller",
             "20")
WAIT_MS = 120_000  # the first search or mission of a fresh tree compiles its kernels

pytestmark = pytest.mark.skipif(not (Path(CHROMIUM).exists() or shutil.which(CHROMIUM)),
                                reason=f"no chromium at {CHROMIUM} (apt-get install chromium)")


@pytest.fixture(scope="module")
def browser():
    with sync_api.sync_playwright() as p:
        b = p.chromium.launch(executable_path=CHROMIUM, args=FLAGS)
        yield b
        b.close()


@pytest.fixture
def page(browser, server):
    context = browser.new_context(viewport={"width": 1300, "height": 1000},
                                  base_url=server.url, accept_downloads=True)
    pg = context.new_page()
    errors = []
    pg.on("pageerror", lambda e: errors.append(str(e)))
    yield pg
    context.close()
    assert not errors, errors


def shot(pg, name):
    folder = os.environ.get("COPTERLAB_WEB_SCREENSHOTS")
    if folder:
        Path(folder).mkdir(parents=True, exist_ok=True)
        pg.screenshot(path=str(Path(folder) / f"web_{name}.png"), full_page=True)


def card_values(pg) -> dict:
    """The results card as the page shows it: metric → (raw value, shown text)."""
    cells = pg.locator("#card td.value[data-metric]")
    out = {}
    for i in range(cells.count()):
        c = cells.nth(i)
        raw = c.get_attribute("data-value")
        out[c.get_attribute("data-metric")] = (float(raw) if raw else None, c.inner_text())
    return out


def wait_for_build(pg, build: str):
    pg.wait_for_function(
        "b => document.querySelector('#card')?.dataset.build === b && "
        "document.querySelector('#verdict') !== null", arg=build, timeout=WAIT_MS)


def test_shared_url_card_equals_cli(page, cli_json):
    page.goto(SHARED_URL)
    wait_for_build(page, "4,32,1,37,20")
    cli = cli_json(*CLI_BUILD)
    values = card_values(page)
    shown = [k for k in values if k in cli["metrics"]]
    assert len(shown) >= 12
    for key in shown:
        assert values[key][0] == cli["metrics"][key], key  # the same float
    band = cli["metrics_band"]
    # the text: hover endurance with 2 decimals and its p10-p90 band
    row = page.locator("#card td.value[data-metric=hover_endurance_min]").locator("xpath=..")
    assert f"{cli['metrics']['hover_endurance_min']:.2f}" in row.inner_text()
    assert f"{band['hover_endurance_min'][0]:.2f}–{band['hover_endurance_min'][1]:.2f}" in \
        row.inner_text()
    assert page.locator("#verdict").inner_text() == "feasible"
    assert page.locator("#chart-payload polyline").count() == 1
    assert page.locator("#chart-bench polyline").count() == 2
    page.wait_for_selector("#chart-range polyline")
    shot(page, "calculator")


def test_change_motor_updates_card(page, server):
    page.goto(SHARED_URL)
    wait_for_build(page, "4,32,1,37,20")
    before = card_values(page)
    page.select_option("#pick-motor", "36")
    wait_for_build(page, "4,32,1,36,20")
    after = card_values(page)
    _, api = server.get("/api/evaluate?catalog=thesis&rotors=4&battery=32&esc=1&motor=36"
                        "&propeller=20")
    assert after["hover_endurance_min"][0] == api["metrics"]["hover_endurance_min"]
    assert after["hover_endurance_min"] != before["hover_endurance_min"]
    assert "motor=36" in page.url  # the state follows into the URL
    # the filter narrows the motor list, and the choice stays
    page.fill(".part[data-kind=motor] .filter", "1700 KV")
    assert page.locator("#pick-motor option").count() < 50


def test_search_progress_then_pareto_click_loads_the_set(page):
    page.goto("/?tab=search")
    page.fill("#s-rotors", "4")
    page.click("#s-run")
    page.wait_for_function("document.querySelector('#s-progress-text').dataset.state === "
                           "'done'", timeout=WAIT_MS)
    assert page.locator("#s-progress").evaluate("e => e.value") == 1
    assert "2,941,200 of 2,941,200" in page.inner_text("#s-progress-text")
    points = page.locator("#chart-pareto circle.point")
    assert points.count() > 3
    shot(page, "search")
    # the middle-most point that no other point covers (a real click lands on the topmost)
    page.locator("#chart-pareto").scroll_into_view_if_needed()
    index = page.evaluate("""() => {
        const pts = [...document.querySelectorAll('#chart-pareto circle.point')];
        const order = pts.map((_, i) => i)
            .sort((a, b) => Math.abs(a - pts.length / 2) - Math.abs(b - pts.length / 2));
        for (const i of order) {
            const r = pts[i].getBoundingClientRect();
            if (document.elementFromPoint(r.x + r.width / 2, r.y + r.height / 2) === pts[i])
                return i;
        }
        return -1;
    }""")
    assert index >= 0, "every Pareto point is covered by another"
    target = points.nth(index)
    n, ids = target.get_attribute("data-set").split(":")
    target.click()
    wait_for_build(page, ",".join([n, ids]))
    assert page.locator("#tab-calc").is_visible()
    assert page.input_value("#pick-battery") == ids.split(",")[0]
    with page.expect_download() as d:
        page.click("#tabs button[data-tab=search]")
        page.click("#s-csv")
    assert d.value.suggested_filename == "search.csv"


def test_cancel_button_stops_the_search(page, big_catalog):
    page.goto(f"/?catalog={big_catalog}&rotors=4&battery=1&esc=1&motor=1&propeller=1"
              "&tab=search")
    page.click("#s-run")
    page.wait_for_function("document.querySelector('#s-progress').value > 0",
                           timeout=WAIT_MS)
    page.click("#s-cancel")
    page.wait_for_function("document.querySelector('#s-progress-text').dataset.state === "
                           "'cancelled'", timeout=30_000)
    assert page.locator("#s-progress").evaluate("e => e.value") < 1
    assert page.is_enabled("#s-run")


def test_fly_mission_shows_plots(page):
    page.goto(SHARED_URL + "&tab=fly")
    wait_for_build(page, "4,32,1,37,20")
    page.fill("#f-distance", "800")
    page.fill("#f-vehicles", "40")
    page.click("#f-run")
    page.wait_for_selector("#mission-verdict", timeout=WAIT_MS)
    assert page.inner_text("#mission-verdict").startswith("completed")
    for chart in ("#chart-path", "#chart-alt", "#chart-volt", "#chart-soc"):
        assert page.locator(f"{chart} polyline").count() == 1
    assert "40 vehicles" in page.inner_text("#mc-summary")
    assert page.locator("#f-phases tr").count() > 3
    shot(page, "fly")


def test_bad_catalog_upload_names_row_and_column(page, bad_catalog, tmp_path):
    paths = []
    for name, content in bad_catalog:
        (tmp_path / name).write_bytes(content)
        paths.append(str(tmp_path / name))
    page.goto("/?tab=catalog")
    page.set_input_files("#u-files", paths)
    page.click("#u-send")
    page.wait_for_selector("#u-problems li")
    items = page.locator("#u-problems li").all_inner_texts()
    assert any(t.startswith("motors.csv, row id=3 (line 4), column kv_rpm_per_v:")
               for t in items), items
    assert any("batteries.csv, row id=2 (line 3), column capacity_mah" in t for t in items)
    assert "2 problems" in page.inner_text("#u-result")
    shot(page, "catalog")


def test_print_stylesheet_hides_the_controls(page):
    page.goto(SHARED_URL)
    wait_for_build(page, "4,32,1,37,20")
    page.emulate_media(media="print")
    assert not page.locator("#tabs").is_visible()
    assert page.locator("#card").is_visible()
    page.emulate_media(media="screen")
    assert page.locator("#tabs").is_visible()
