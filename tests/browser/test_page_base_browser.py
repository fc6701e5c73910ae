"""Settings a page holds in its state come back after a reload, in Chromium at 1280 × 800: the
Precast canvas zoomed and panned, then the page reloaded and its work restored, shows the
same view (the zoom used to live in the canvas alone, so a reload fitted the layout again)."""
import pytest
from browser_helpers import canvas_layers, differs as _differs, settled, wait_until

pytestmark = pytest.mark.browser
VIEWPORT = {"width": 1280, "height": 800}


def _plan_layer(page):
    """The Precast layout canvas's layers (760 × 480 each, stacked)."""
    return canvas_layers(page, 760, 480)


def _settled(page):
    """The layout canvas once it stops changing (the layout's casting arrives in the background)."""
    return settled(lambda: _plan_layer(page), "the Precast canvas")


def _open_precast(page):
    page.get_by_role("tab", name="Precast").click()
    wait_until(lambda: _plan_layer(page) is not None, 60, "the Precast layout canvas")


def test_the_precast_zoom_and_pan_come_back_after_a_reload(browser, voila, app_page_class):
    ctx = browser.new_context(viewport=VIEWPORT, accept_downloads=True)
    try:
        page = ctx.new_page()
        app = app_page_class(page, voila.url).open()
        _open_precast(page)
        fitted = _settled(page)
        wall = app.field("Wall m")                 # an edit, so the work is offered back after the reload
        wall.fill("0.22")
        wall.press("Enter")
        app.wait_status("Press Generate", 30)
        box = page.evaluate("""() => { const c = Array.from(document.querySelectorAll('canvas')).filter(c =>
            c.width == 760 && c.height == 480 && c.offsetParent !== null).pop(); const r = c.getBoundingClientRect();
            return {x: r.x, y: r.y}; }""")
        page.mouse.move(box["x"] + 250, box["y"] + 180)   # the wheel zooms about the pointer
        page.mouse.wheel(0, -300)
        try:
            wait_until(lambda: _differs(_plan_layer(page), fitted) > 0.02, 60, "the layout to redraw zoomed")
        finally:
            page.screenshot(path=str(voila.log_path.with_name("page_base_zoomed.png")))
        zoomed = _settled(page)
        assert _differs(zoomed, fitted) > 0.05

        app.reload_and_restore()
        _open_precast(page)
        again = _settled(page)
        page.screenshot(path=str(voila.log_path.with_name("page_base_restored_zoom.png")))
        assert _differs(again, zoomed) < 0.005, _differs(again, zoomed)   # the same view, drawn again
        assert _differs(again, fitted) > 0.05
    finally:
        ctx.close()
