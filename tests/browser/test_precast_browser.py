"""The Precast tab in Chromium at 1280 × 800 (a projector, a laptop): the connection graph's buttons in
view, Keep the outline keeping the arrangement on screen, and an opened example undone in one step."""
import re
import time

import numpy as np
import pytest
from browser_helpers import canvas_layers, real_drag, wait_until

pytestmark = pytest.mark.browser
VIEWPORT = {"width": 1280, "height": 800}
WALL_RGB = (43, 47, 54)   # lib.views.precast.WALL


@pytest.fixture
def precast(browser, voila, app_page_class):
    ctx = browser.new_context(viewport=VIEWPORT, accept_downloads=True)
    page = ctx.new_page()
    app = app_page_class(page, voila.url).open()
    page.get_by_role("tab", name="Precast").click()
    wait_until(lambda: _rows(page), 60, "the room rows of the Precast tab")
    wait_until(lambda: "Cut panels" in _info(page), 60, "the first layout's casting line")
    yield app
    ctx.close()


def _rows(page):
    """(name, target m²) of every room row of the Precast tab, in order."""
    return page.evaluate("""() => {
        const rows = Array.from(document.querySelectorAll('.widget-hbox')).filter(r =>
            r.offsetParent !== null && r.querySelector('select') && r.querySelectorAll('input[type=number]').length == 2
            && r.querySelector('input[type=text]'));
        return rows.map(r => [r.querySelector('input[type=text]').value,
                              parseFloat(r.querySelectorAll('input[type=number]')[0].value)]);
    }""")


def _info(page):
    return page.evaluate("""() => Array.from(document.querySelectorAll('.widget-html')).filter(e =>
        e.offsetParent !== null && e.innerText.includes('Cut panels')).map(e => e.innerText).join('\\n')""")


def _cut_panels(page):
    m = re.search(r"→ (\d+) after moving walls", _info(page))
    return int(m.group(1)) if m else None


def _plan_layer(page):
    """The layout canvas's box on the page and its pixels (RGBA; ipycanvas draws the MultiCanvas's
    layers into its first canvas element), read as a PNG from the browser."""
    box = page.evaluate("""() => {
        const c = Array.from(document.querySelectorAll('canvas')).filter(c =>
            c.width == 760 && c.height == 480 && c.offsetParent !== null)[0];
        const r = c.getBoundingClientRect();
        return {x: r.x, y: r.y, w: c.width, h: c.height};
    }""")
    return box, canvas_layers(page, 760, 480)[:480, :, [2, 1, 0, 3]]


def test_graph_and_its_zoom_buttons_are_in_view_at_1280_by_800(precast):
    """Issue 20 #13: the connection graph's Zoom +, Zoom −, Fit and Pan sat below the fold (y = 794)."""
    page = precast.page
    buttons = page.locator(".archistat-graph-toolbar button")
    assert buttons.count() == 4
    for k in range(4):
        box = buttons.nth(k).bounding_box()
        assert box and box["y"] >= 0 and box["y"] + box["height"] <= VIEWPORT["height"], box
        assert box["x"] + box["width"] <= VIEWPORT["width"]
    graph = page.evaluate("""() => { const c = Array.from(document.querySelectorAll('canvas')).filter(c =>
        c.width == 350 && c.height == 270 && c.offsetParent !== null)[0]; const r = c.getBoundingClientRect();
        return {y: r.y, h: r.height}; }""")
    assert graph["y"] + graph["h"] <= VIEWPORT["height"]
    before = precast.inked_pixels()
    buttons.nth(0).click()          # Zoom + works where it now is: the graph is drawn again, larger
    wait_until(lambda: precast.inked_pixels() != before, 10, "the graph to redraw zoomed")


def test_keep_outline_keeps_the_dragged_wall_and_unticking_brings_the_layout_back(precast):
    """Issue 20 #6: ticking Keep the outline laid out a different plan, losing a dragged wall; its
    "costs N more cut panels" compared with that new plan. Now the targets the drag set stay, the
    cut panels are compared with the layout shown before ticking, and unticking shows it again."""
    page = precast.page
    box, px = _plan_layer(page)
    row = int(box["h"] * 0.35)
    dark = np.all(np.abs(px[row, :, :3].astype(int) - WALL_RGB) < 12, axis=1) & (px[row, :, 3] > 200)
    runs, start = [], None
    for x, d in enumerate(dark):
        if d and start is None:
            start = x
        elif not d and start is not None:
            runs.append((start + x - 1) / 2)
            start = None
    assert len(runs) >= 3, runs
    first = dict(_rows(page))
    a = (box["x"] + runs[1], box["y"] + row)
    real_drag(page, a, (a[0] + 14, a[1]), steps=10)     # about 0.25 m east at this zoom
    dragged = dict(wait_until(lambda: (r := _rows(page)) and dict(r) != first and r, 60, "the drag's targets"))
    wait_until(lambda: "Cut panels" in _info(page) and "outer walls moved" in _info(page), 60, "the dragged casting")
    shown = _cut_panels(page)
    shown_info = _info(page)
    page.get_by_text("Keep the outline", exact=True).click()
    info = wait_until(lambda: "outline kept at 10 × 7.5 m" in (t := _info(page)) and t, 60, "the kept outline")
    assert f"than the layout shown before ({shown})" in info, info
    kept = _cut_panels(page)
    if kept > shown:
        assert f"costs {kept - shown} more cut panel" in info
    assert dict(_rows(page)) == dragged            # the dragged wall's targets stay: the arrangement is kept
    assert "laid out again" not in precast.status()
    page.get_by_text("Keep the outline", exact=True).click()
    wait_until(lambda: "outer walls moved" in _info(page), 60, "the layout shown before")
    assert _cut_panels(page) == shown and _info(page) == shown_info
    assert dict(_rows(page)) == dragged


def test_an_opened_example_is_undone_in_one_step(precast):
    """Issue 20 #5: Examples replaced the program with no way back. After opening the 14-room
    apartment, one Ctrl+Z on the plan brings back the two-bedroom flat, rows and layout."""
    page = precast.page
    flat = _rows(page)
    flat_cuts = _cut_panels(page)
    page.locator(".widget-dropdown:has(label:text-is('Examples')) select").select_option(
        label="Precast: apartment 14 rooms")
    wait_until(lambda: len(_rows(page)) == 14, 60, "the 14 rooms of the example")
    wait_until(lambda: "Cut panels" in _info(page) and _cut_panels(page) != flat_cuts, 60, "the example's layout")
    undo = page.get_by_role("button", name="Undo")
    wait_until(lambda: undo.is_enabled(), 10, "Undo to be enabled")
    box, _ = _plan_layer(page)
    page.mouse.click(box["x"] + 5, box["y"] + 5)   # the plan takes focus, as a user's click gives it
    page.keyboard.press("Control+z")
    wait_until(lambda: _rows(page) == flat, 30, "the two-bedroom flat's rows back")
    wait_until(lambda: _cut_panels(page) == flat_cuts, 30, "the flat's layout back")
    time.sleep(1.0)                                 # and it stays: no late layout run replaces it
    assert _rows(page) == flat and _cut_panels(page) == flat_cuts
