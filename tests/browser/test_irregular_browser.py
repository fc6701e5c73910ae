"""The Irregular tab in Chromium at 1280 x 800, as someone with a sketch meets it (issue 20 #8, #13)."""
import re
import time

import numpy as np
import pytest
from browser_helpers import wait_until

pytestmark = pytest.mark.browser

DOOR_RGB = (29, 122, 58)      # lib.views.irregular.DOOR
SKETCH_SCALE_M_PER_PX = 0.025  # examples/irregular/07_program_sketch.json
# The door gaps drawn in examples/images/05_sketch.png (527 x 393 px), centres in image pixels
# (column, row), measured on the drawing: Living-Hall, Kitchen-Hall, Kitchen-Bedroom, Bath-Hall.
SKETCH_GAPS_PX = [(141, 224), (284, 224), (345, 87), (345, 277)]
SKETCH_LABEL_PX = (96, 153, 155, 172)   # the word LIVING written on the drawing: c0, r0, c1, r1
SKETCH_SIZE_PX = (527, 393)


@pytest.fixture
def small_page(browser, voila, app_page_class):
    ctx = browser.new_context(viewport={"width": 1280, "height": 800})
    page = ctx.new_page()
    yield app_page_class(page, voila.url)
    ctx.close()


def _open_sketch(app):
    page = app.page
    app.open()
    page.get_by_role("tab", name="Irregular").click()
    wait_until(lambda: page.locator("select:visible").count() >= 2, what="the Irregular tab")
    examples = page.locator("select", has=page.locator("option", has_text="Irregular: program sketch")).first
    examples.select_option(label="Irregular: program sketch")
    app.wait_status("Opened", 30)
    images = page.locator("select", has=page.locator("option", has_text="Example image…")).first
    images.select_option(label="sketch")
    app.wait_status("05_sketch.png", 30)


def _plan_shot(app):
    """What the user sees of the Irregular canvas (every layer), as RGB, and its box."""
    import cv2
    boxes = app.page.evaluate("""() => Array.from(document.querySelectorAll('canvas')).filter(c =>
        c.offsetParent !== null && c.width == 640 && c.height == 440).map(c => {
            const r = c.getBoundingClientRect(); return [r.x, r.y, r.width, r.height]; })""")
    assert boxes, "no 640 x 440 canvas in view"
    x, y, w, h = boxes[0]
    png = app.page.screenshot(clip={"x": x, "y": y, "width": w, "height": h})
    bgr = cv2.imdecode(np.frombuffer(png, np.uint8), cv2.IMREAD_COLOR)
    return bgr[:, :, ::-1].astype(int), (x, y, w, h)


def _to_canvas_px(col, row):
    """Image pixel → canvas pixel, as the tab fits the whole image into its 640 x 440 canvas."""
    from lib.views.interaction import ViewTransform
    w, h = SKETCH_SIZE_PX
    s = SKETCH_SCALE_M_PER_PX
    t = ViewTransform.fit((0.0, 0.0, w * s, h * s), 640, 440)
    return t.to_screen((col + 0.5) * s, (h - row - 0.5) * s)


def test_the_result_draws_a_door_for_every_required_connection_and_hides_the_sketch_label(small_page):
    """Issue 20 #8: the result drew the sketch's door gaps over as solid walls (only the table said
    "missing connections: 0"), and the sketch's own label showed through under the room label."""
    from scipy import ndimage
    app = small_page
    _open_sketch(app)
    shot, _ = _plan_shot(app)
    c0, r0 = _to_canvas_px(SKETCH_LABEL_PX[0], SKETCH_LABEL_PX[1])
    c1, r1 = _to_canvas_px(SKETCH_LABEL_PX[2], SKETCH_LABEL_PX[3])
    label_box = (slice(int(r0), int(r1)), slice(int(c0), int(c1)))

    def ink_in_label(img):
        return int((img[label_box].max(axis=2) < 110).sum())
    before = ink_in_label(shot)
    assert before > 60, before          # the word is there on the drawing before synthesis

    app.page.get_by_role("button", name="Synthesize").click()
    app.wait_status("layout(s)", 60)
    assert "missing connections: 0" in app.page.inner_text("body")
    shot, _ = wait_until(lambda: (s := _plan_shot(app)) and (np.abs(s[0] - DOOR_RGB).max(axis=2) < 40).sum() > 50
                         and s, what="doors drawn on the plan")
    door = np.abs(shot - DOOR_RGB).max(axis=2) < 40
    lab, n = ndimage.label(ndimage.binary_dilation(door, iterations=2))
    centres = [np.array(ndimage.center_of_mass(lab == k))[::-1] for k in range(1, n + 1)
               if (lab == k).sum() > 30]
    # a door (leaf and arc, in its own colour) at each gap the sketch draws between two rooms
    for col, row in SKETCH_GAPS_PX:
        gx, gy = _to_canvas_px(col, row)
        assert min(np.hypot(cx - gx, cy - gy) for cx, cy in centres) < 40, ((gx, gy), centres)
    assert len(centres) == len(SKETCH_GAPS_PX)
    # the drawing's own label no longer shows inside the room (the room label is elsewhere)
    after = ink_in_label(shot)
    assert after < 0.15 * before, (before, after)
    assert "Doors (green leaf and arc)" in app.page.inner_text("body")


def test_clearing_an_optional_template_width_leaves_it_empty(small_page):
    """Issue 20 #13: clearing an "(optional)" width or depth silently restored the old number."""
    app = small_page
    app.open()
    page = app.page
    page.get_by_role("tab", name="Irregular").click()

    def width_field():
        rows = page.locator(".widget-hbox:visible", has=page.locator("button", has_text="✕"))
        return rows.first.locator("input[type=text]").nth(1)
    field = wait_until(lambda: width_field().count() and width_field(), what="the room rows")
    field.fill("3.5")
    field.press("Enter")
    app.wait_status("template width 3.5 m")
    field.fill("")
    field.press("Enter")
    app.wait_status("no template width (not set)")
    time.sleep(0.5)
    assert width_field().input_value() == ""
    assert re.search(r"no template width", app.status())


def _canvas_shot(app):
    return _plan_shot(app)[0]


def _differs(a, b) -> float:
    """The fraction of pixels of two shots of the canvas that differ (by more than 16 in a channel)."""
    return float(np.mean(np.abs(a - b).max(axis=2) > 16))


def _settled_shot(app, timeout_s=60.0):
    """The canvas once two shots half a second apart agree (a redraw may still be on its way)."""
    deadline = time.monotonic() + timeout_s
    last = None
    while time.monotonic() < deadline:
        now = _canvas_shot(app)
        if last is not None and _differs(now, last) == 0 and (now < 200).any():
            return now
        last = now
        time.sleep(0.5)
    raise AssertionError("the Irregular canvas never settled")


def _open_irregular(app):
    app.page.get_by_role("tab", name="Irregular").click()
    wait_until(lambda: app.page.evaluate("""() => Array.from(document.querySelectorAll('canvas')).some(c =>
        c.offsetParent !== null && c.width == 640 && c.height == 440)"""), 60, "the Irregular canvas")


def test_the_irregular_zoom_and_settings_come_back_after_a_reload(browser, voila, app_page_class):
    """The image zoomed by the wheel, the region count set, then the page reloaded and its work
    restored: the canvas shows the same view (the zoom used to live in the canvas alone, so a
    reload fitted the image again) and the slider the same count."""
    ctx = browser.new_context(viewport={"width": 1280, "height": 800}, accept_downloads=True)
    try:
        app = app_page_class(ctx.new_page(), voila.url).open()
        page = app.page
        _open_irregular(app)
        width = app.field("Image width m")       # an edit, so the work is offered back after the reload
        width.fill("30")
        width.press("Enter")
        app.wait_status("Scale set from the image width 30 m", 30)
        readout = page.locator(".widget-hslider:has(label:text-is('Regions')) .widget-readout").first
        readout.click()                         # the readout takes a typed value
        page.keyboard.press("Control+A")
        page.keyboard.type("12")
        page.keyboard.press("Enter")
        app.wait_status("found by statistical region merging", 30)
        fitted = _settled_shot(app)
        _, (x, y, w, h) = _plan_shot(app)
        page.mouse.move(x + 250, y + 180)       # the wheel zooms about the pointer
        page.mouse.wheel(0, -300)
        wait_until(lambda: _differs(_canvas_shot(app), fitted) > 0.02, 60, "the canvas to redraw zoomed")
        zoomed = _settled_shot(app)
        page.screenshot(path=str(voila.log_path.with_name("irregular_zoomed.png")))
        assert _differs(zoomed, fitted) > 0.05

        app.reload_and_restore()
        _open_irregular(app)
        again = _settled_shot(app)
        page.screenshot(path=str(voila.log_path.with_name("irregular_restored_zoom.png")))
        assert _differs(again, zoomed) < 0.005, _differs(again, zoomed)   # the same view, drawn again
        assert _differs(again, fitted) > 0.05
        readout = page.locator(".widget-hslider:has(label:text-is('Regions')) .widget-readout").first
        assert readout.inner_text().strip() == "12"
    finally:
        ctx.close()
