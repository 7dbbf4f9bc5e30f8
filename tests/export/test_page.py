"""The interactive plan page in a real headless Chromium (Debian's chromium, driven by
playwright): it loads without a console error and without network, the trace, the profile and
the cue table are there, and hovering links the profile, the map and the table."""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd
import pytest

from ebike_ocp.export.browser import chromium_page, unavailable_reason

REASON = unavailable_reason()
pytestmark = pytest.mark.skipif(REASON is not None, reason=f"no browser: {REASON}")


@pytest.fixture(scope="module")
def page(climb_plan_dir: Path):
    with chromium_page() as (pg, errors):
        requests: list[str] = []
        pg.on("request", lambda r: requests.append(r.url))
        pg.goto((climb_plan_dir / "plan.html").resolve().as_uri())
        pg.wait_for_load_state("load")
        yield pg, errors, requests


def data(pg) -> dict:
    return json.loads(pg.locator("#plan-data").text_content())


def test_page_loads_without_errors_or_network(page) -> None:
    _pg, errors, requests = page
    assert errors == []
    assert all(u.startswith(("file:", "data:", "about:")) for u in requests), requests


def test_trace_profile_and_table_are_drawn(page, climb_plan_dir: Path) -> None:
    pg, _, _ = page
    cues = pd.read_csv(climb_plan_dir / "cues.csv")
    trace = pg.locator("#map #trace")
    assert trace.count() == 1 and len(trace.get_attribute("d")) > 1000
    box = trace.bounding_box()
    assert box["width"] > 200 or box["height"] > 200  # drawn at a visible size
    assert pg.locator("#map path.sec").count() == len(cues)
    for line in ("elevation", "line-rider", "line-motor", "line-speed", "line-soc", "line-sof"):
        el = pg.locator(f"#profile #{line}")
        assert el.count() == 1 and el.bounding_box()["width"] > 500, line
    rows = pg.locator("#cues tbody tr")
    assert rows.count() == len(cues)
    assert rows.nth(0).locator("td.rider_w").text_content() == str(cues["rider_w"].iloc[0])


def test_hovering_the_profile_moves_the_map_marker(page) -> None:
    pg, errors, _ = page
    d = data(pg)
    box = pg.locator("#profile-hit").bounding_box()
    seen = set()
    for frac in (0.1, 0.5, 0.9):
        pg.mouse.move(box["x"] + frac * box["width"], box["y"] + 0.5 * box["height"])
        i = int(pg.locator("#readout").get_attribute("data-row"))
        seen.add(i)
        # the row under the cursor is the one at that fraction of the route
        assert d["km"][i] == pytest.approx(frac * d["km"][-1], abs=0.02 * d["km"][-1])
        marker = pg.locator("#map-marker")
        assert float(marker.get_attribute("cx")) == pytest.approx(d["map_x"][i], abs=0.05)
        assert float(marker.get_attribute("cy")) == pytest.approx(d["map_y"][i], abs=0.05)
        assert float(pg.locator("#cursor").get_attribute("x1")) == pytest.approx(d["x"][i])
        assert f"km {d['km'][i]:.1f}" in pg.locator("#readout").text_content()
    assert len(seen) == 3 and errors == []


def test_hovering_the_map_moves_the_profile_cursor(page) -> None:
    pg, errors, _ = page
    d = data(pg)
    i = len(d["km"]) * 2 // 3
    svg = pg.locator("#map")
    box = svg.bounding_box()
    # map user units -> screen (the viewBox fills the element: square, no letterboxing)
    scale = box["width"] / 460.0
    pg.mouse.move(box["x"] + d["map_x"][i] * scale, box["y"] + d["map_y"][i] * scale)
    j = int(pg.locator("#readout").get_attribute("data-row"))
    # the nearest row on the map: the same row, or one the road passes within a pixel of
    dist = ((d["map_x"][j] - d["map_x"][i]) ** 2 + (d["map_y"][j] - d["map_y"][i]) ** 2) ** 0.5
    assert dist <= 1.5
    assert float(pg.locator("#cursor").get_attribute("x1")) == pytest.approx(d["x"][j])
    assert errors == []


def test_hovering_a_cue_row_highlights_its_section(page) -> None:
    pg, _, _ = page
    rows = pg.locator("#cues tbody tr")
    last = rows.count()
    rows.nth(last - 1).hover()
    assert pg.locator(f'#map path.sec.hl[data-section="{last}"]').count() == 1
    assert pg.locator(f'#profile rect.band.hl[data-section="{last}"]').count() == 1
    assert pg.locator("#map path.sec.hl").count() == 1


def test_the_error_listener_catches_a_failing_script(page) -> None:
    """Negative check of the checker: a page whose script throws is caught (same browser)."""
    pg, _, _ = page
    context = pg.context.browser.new_context()
    other = context.new_page()
    errors: list[str] = []
    other.on("pageerror", lambda e: errors.append(str(e)))
    other.set_content("<html><body><script>undefinedFunction();</script></body></html>")
    context.close()
    assert errors and "undefinedFunction" in errors[0]


def test_printed_cue_sheet_fits_one_a4_page(page, tmp_path: Path) -> None:
    """40 sections (more than the century's 25) print on one A4 page from Chromium."""
    from ebike_ocp.export.cues import CueSheet

    from .test_cues import synthetic_plan

    plan = synthetic_plan([(2500, 0.05 if i % 2 else -0.05) for i in range(40)])
    sheet = CueSheet.from_plan(plan, start="07:30Z")  # no positions: an offset
    assert len(sheet.sections) == 40
    html = tmp_path / "cues.html"
    html.write_text(sheet.to_html(), encoding="utf-8")
    pg, _, _ = page
    context = pg.context.browser.new_context()
    other = context.new_page()
    other.goto(html.resolve().as_uri())
    pdf = other.pdf(format="A4")
    context.close()
    pages = pdf.count(b"/Type /Page") - pdf.count(b"/Type /Pages")
    assert pages == 1


def test_map_tiles_only_on_request_and_placed_on_the_route(page, climb_plan_dir: Path) -> None:
    """Ticking the box loads OpenStreetMap tiles (served here by a stub, no network): the
    tile holding the route's start, by the slippy-map formula, lies under the start marker."""
    import base64
    import math

    pg, errors, _ = page
    assert pg.locator("#tiles image").count() == 0
    png = base64.b64decode(
        "iVBORw0KGgoAAAANSUhEUgAAAAEAAAABCAYAAAAfFcSJAAAADUlEQVR42mP8/5+hHgAHggJ/"
        "PchI7wAAAABJRU5ErkJggg==")
    pg.route("https://tile.openstreetmap.org/**",
             lambda route: route.fulfill(status=200, content_type="image/png", body=png))
    pg.check("#show-tiles")
    images = pg.locator("#tiles image")
    assert 1 <= images.count() <= 16
    href = images.first.get_attribute("href")
    z = int(href.split("/")[-3])
    plan = pd.read_csv(climb_plan_dir / "track.csv")
    lat, lon = plan["lat_deg"].iloc[0], plan["lon_deg"].iloc[0]
    n = 2 ** z
    i = int((lon + 180.0) / 360.0 * n)
    j = int((1 - math.asinh(math.tan(math.radians(lat))) / math.pi) / 2 * n)
    tile = pg.locator(f'#tiles image[href="https://tile.openstreetmap.org/{z}/{i}/{j}.png"]')
    assert tile.count() == 1
    x, y = (float(tile.get_attribute(a)) for a in ("x", "y"))
    size = float(tile.get_attribute("width"))
    cx = float(pg.locator("#map-start").get_attribute("cx"))
    cy = float(pg.locator("#map-start").get_attribute("cy"))
    assert x <= cx <= x + size and y <= cy <= y + size
    pg.uncheck("#show-tiles")
    assert pg.locator("#tiles image").count() == 0
    assert errors == []
