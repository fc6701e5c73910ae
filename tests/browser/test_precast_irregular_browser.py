"""The Precast and Irregular tabs as a user meets them: Voila, headless Chromium, real mouse and files."""
import re
import time

import numpy as np
import pytest
from browser_helpers import wait_until

pytestmark = pytest.mark.browser

WALL_RGB = (43, 47, 54)   # lib.views.precast.WALL


def _tab(app_page, name):
    app_page.page.get_by_role("tab", name=name).click()
    time.sleep(1.0)




def _targets(page):
    """The Target m² field of every room row of the Precast tab, in order."""
    return page.evaluate("""() => {
        const rows = Array.from(document.querySelectorAll('.widget-hbox')).filter(r =>
            r.offsetParent !== null && r.querySelector('select') && r.querySelectorAll('input[type=number]').length == 2
            && r.querySelector('input[type=text]'));
        return rows.map(r => [r.querySelector('input[type=text]').value,
                              parseFloat(r.querySelectorAll('input[type=number]')[0].value)]);
    }""")


def _plan_layer(page):
    """Bounding box and pixels (RGBA) of the Precast layout canvas."""
    data = page.evaluate("""() => {
        const cs = Array.from(document.querySelectorAll('canvas')).filter(c =>
            c.width == 760 && c.height == 480 && c.offsetParent !== null);
        const c = cs[0];   // ipycanvas draws the MultiCanvas's layers into one canvas element
        const r = c.getBoundingClientRect();
        return {x: r.x, y: r.y, w: c.width, h: c.height,
                px: Array.from(c.getContext('2d').getImageData(0, 0, c.width, c.height).data)};
    }""")
    px = np.array(data["px"], np.uint8).reshape(data["h"], data["w"], 4)
    return data, px


def test_precast_drag_moves_the_targets_with_the_wall(app_page):
    """Finding 8: after a drag the room list kept the old target (20 m²) where the plan said 22."""
    app_page.open()
    page = app_page.page
    _tab(app_page, "Precast")
    before = dict(wait_until(lambda: _targets(page), what="the room rows"))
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
    assert len(runs) >= 3, runs   # the outer walls and at least one inner wall on this line
    x0 = runs[1]
    a = (box["x"] + x0, box["y"] + row)
    page.mouse.move(*a)
    page.mouse.down()
    for k in range(1, 11):
        page.mouse.move(a[0] + 2.5 * k, a[1])   # east: the room west of the wall grows
        time.sleep(0.03)
    page.mouse.up()
    wait_until(lambda: "Move" in app_page.status() or "wall stays" in app_page.status(), what="a message")
    assert "wall stays" not in app_page.status(), app_page.status()
    after = dict(wait_until(lambda: (t := _targets(page)) and dict(t) != before and t, what="targets to change"))
    changed = {n for n in before if abs(before[n] - after[n]) > 1e-6}
    assert len(changed) >= 2, (before, after)
    assert sum(after.values()) == pytest.approx(sum(before.values()), abs=0.05)   # area moves, none is lost


def test_precast_keep_outline_is_in_view_and_says_what_it_kept(app_page):
    app_page.open()
    page = app_page.page
    _tab(app_page, "Precast")
    box = page.get_by_text("Keep the outline", exact=True).bounding_box()
    assert box and box["y"] + box["height"] <= 800   # in view at 1280×800 without scrolling
    assert page.locator("a[download$='_layout.json']").count() == 0   # the header saves the layout now
    page.get_by_text("Keep the outline", exact=True).click()
    info = wait_until(lambda: re.search(r"outline kept at 10 × 7\.5 m", page.inner_text("body")), 60,
                  "the info line naming the kept outline")
    assert info


def test_irregular_upload_names_the_image_and_a_broken_one_changes_nothing(app_page, tmp_path):
    from lib.solvers.irregular.synthetic import png_bytes
    app_page.open()
    page = app_page.page
    _tab(app_page, "Irregular")
    img = np.full((120, 180, 3), 245, np.uint8)
    img[10:110, 10:88] = (200, 60, 60)
    img[10:110, 92:170] = (60, 60, 200)
    good = tmp_path / "my_sketch.png"
    good.write_bytes(png_bytes(img))
    bad = tmp_path / "broken.png"
    bad.write_bytes(b"\x89PNG\r\n\x1a\n" + b"\0" * 64)

    def upload(path):
        with page.expect_file_chooser() as fc:
            page.get_by_role("button", name=re.compile("Upload image")).click()
        fc.value.set_files(str(path))

    def shown_image():
        return page.evaluate("""() => {
            const s = Array.from(document.querySelectorAll('select')).filter(e => e.offsetParent !== null &&
                Array.from(e.options).some(o => o.text.replace(/\u00a0/g, ' ') == 'Example image…'))[0];
            return s ? s.options[s.selectedIndex].text.replace(/\u00a0/g, ' ') : null; }""")

    upload(good)
    wait_until(lambda: shown_image() == "my_sketch.png", what="the dropdown naming the upload")
    app_page.wait_status("my_sketch.png")
    upload(bad)
    text = app_page.wait_status("previous image stays")
    assert "broken.png" in text and "Traceback" not in text
    assert shown_image() == "my_sketch.png"
    # the upload button reads "Upload image", without the upload counter "(0)" (or "(1)")
    shown = page.locator(".archistat-upload-image").first.evaluate(
        "el => [getComputedStyle(el).fontSize, getComputedStyle(el, '::after').content]")
    assert shown == ["0px", '"Upload image"']


def test_irregular_scale_by_image_width_is_shown(app_page):
    app_page.open()
    page = app_page.page
    _tab(app_page, "Irregular")
    field = app_page.field("Image width m")
    field.fill("30")
    field.press("Enter")
    wait_until(lambda: "the image is 30.0 ×" in page.inner_text("body"), what="the scale line")
    app_page.wait_status("Scale set from the image width 30 m")
