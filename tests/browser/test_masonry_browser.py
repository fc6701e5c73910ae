"""The Masonry tab in Chromium through Voila: examples switched during an analysis, info and plot, and
the blocks drawn by WebGL (orbit without messages, a click that selects, Escape, Tilt's gravity, PNG)."""
import time

import pytest

from browser_helpers import wait_until

pytestmark = pytest.mark.browser


def _masonry(app_page):
    app_page.open()
    page = app_page.page
    page.locator(".lm-TabBar-tab", has_text="Masonry").click()
    page.wait_for_selector(".archistat-masonry-info", timeout=30000)
    return page


def _example(page, label):
    page.locator(".widget-dropdown:has(label:text-is('Examples')) select").select_option(label=f"Masonry: {label}")


def _info(page):
    return page.locator(".archistat-masonry-info").inner_text()


def _wait_info(page, *needles, timeout_s=60.0):
    deadline = time.monotonic() + timeout_s
    text = ""
    while time.monotonic() < deadline:
        text = _info(page)
        if all(n in text for n in needles):
            return text
        time.sleep(0.05)
    raise AssertionError(f"the info panel never showed {needles!r}; it shows {text!r}")


def test_switching_examples_while_the_torus_analyses(app_page):
    """The torus's analysis is cancelled, the arch's starts at once, and the torus's result never shows."""
    page = _masonry(app_page)
    _example(page, "half torus 576")
    _wait_info(page, "576 blocks", "analysing")
    _example(page, "arch 12 voussoirs")
    text = _wait_info(page, "arch", timeout_s=5)
    assert "torus" not in text
    _wait_info(page, "arch", "infeasibility", timeout_s=30)
    time.sleep(3.0)                       # long enough for an uncancelled torus analysis to land
    text = _info(page)
    assert "arch" in text and "torus" not in text and "stands" in text
    assert "still running" not in app_page.status()


def test_info_panel_and_message_follow_the_new_model(app_page):
    page = _masonry(app_page)
    _example(page, "shell")
    _wait_info(page, "shell", "infeasibility")
    page.get_by_role("button", name="Optimize", exact=True).click()
    deadline = time.monotonic() + 90
    message = ""
    while time.monotonic() < deadline:
        message = page.locator(".archistat-masonry-message").inner_text()
        if "stopped after" in message or "stands after" in message:
            break
        time.sleep(0.2)
    assert "stopped after 2 of 10" in message and "1%" in message
    shown = page.locator(".archistat-masonry-y").inner_text()
    assert f"to {shown})" in message                 # "…(27 to 0.151)…", the info's y
    _example(page, "t shape")
    text = _wait_info(page, "T (Fig. 3)", timeout_s=10)
    assert "shell" not in text
    assert "weight before reshaping" not in _wait_info(page, "T (Fig. 3)", "infeasibility", timeout_s=30)


# -- at 1280 x 800, as a student sees it --------------------------------------------------------------
TILT_RGB = (0xd3, 0x54, 0x00)        # lib.views.masonry.TILT_COLOUR
VIEW = ".archistat-masonry-view3d .archistat-view3d-canvas"


def _heartbeat(frame) -> bool:
    """The app's connection check (lib/widgets/storage.py pings the kernel every 2 s) or the
    browser's word that it kept the work (after the camera came, the kept view changed), not input."""
    text = frame if isinstance(frame, str) else bytes(frame).decode("utf-8", "replace")
    return '"content":{"type":"ping"}' in text or '"content":{"type":"stored"' in text


class Small:
    """The app at 1280 × 800 on the Masonry tab, with the websocket frames the page sends counted
    (besides the connection's heartbeat)."""

    def __init__(self, browser, voila):
        self.ctx = browser.new_context(viewport={"width": 1280, "height": 800})
        self.page = self.ctx.new_page()
        self.sent: list[float] = []
        self.page.on("websocket", lambda ws: ws.on(
            "framesent", lambda f: None if _heartbeat(f) else self.sent.append(time.monotonic())))
        self.page.goto(voila.url)
        self.page.wait_for_selector("canvas", timeout=60000)
        self.page.locator(".lm-TabBar-tab", has_text="Masonry").click()
        self.page.wait_for_selector(".archistat-masonry-info", timeout=30000)
        # the WebGL view is drawn (k3d's module comes over the websocket when the tab is built)
        self.page.wait_for_selector(VIEW, timeout=120000)
        wait_until(lambda: self.inked() > 3000, 60, "the blocks drawn by WebGL")

    def box(self):
        return self.page.locator(VIEW).bounding_box()

    def pixels(self):
        """The WebGL canvas as drawn on screen (RGB, int)."""
        import io

        import numpy as np
        from PIL import Image
        b = self.box()
        png = self.page.screenshot(clip={"x": b["x"], "y": b["y"], "width": b["width"], "height": b["height"]})
        return np.asarray(Image.open(io.BytesIO(png)).convert("RGB")).astype(int)

    def inked(self) -> int:
        """Pixels that differ from the view's background (0xfbfcfe) by more than a little."""
        import numpy as np
        return int((np.abs(self.pixels() - np.array([0xfb, 0xfc, 0xfe])).sum(axis=2) > 30).sum())

    def green(self, px=None) -> int:
        """Pixels tinted by the joints' compression green (shaded, and blended at 0.5 over the sand)."""
        px = self.pixels() if px is None else px
        return int(((px[:, :, 1] > px[:, :, 0] + 25) & (px[:, :, 1] > px[:, :, 2] + 25)).sum())

    def close(self):
        self.ctx.close()


@pytest.fixture
def small(browser, voila):
    s = Small(browser, voila)
    yield s
    s.close()


def _shot(page, name):
    """Keep a screenshot when ARCHISTAT_SHOTS names a folder (to look at what the test saw)."""
    import os
    folder = os.environ.get("ARCHISTAT_SHOTS")
    if folder:
        page.screenshot(path=os.path.join(folder, name))


def _changed(a, b) -> int:
    import numpy as np
    return int((np.abs(a - b).sum(axis=2) > 30).sum())


def _make_arch(small):
    small.page.locator(".widget-dropdown:has(label:text-is('Make')) select").select_option(label="arch")
    _wait_info(small.page, "semicircular arch of 12 voussoirs", "stands", timeout_s=60)
    wait_until(lambda: small.green() > 200, 20, "the arch's joints drawn in green")
    time.sleep(0.5)
    # the T's arrows (−∇y at its vertices) gave way to the arch's resultants: another count of
    # arrows, which k3d's browser side refused as an update ("K3D Loader failed ...")
    assert small.page.get_by_text("Loader Error").count() == 0


def test_make_an_arch_thin_it_until_it_falls_read_a_joint_and_undo(small):
    """Issue 16 §3–4, issue 20 #5 and issue 17 §3 in Chromium at 1280 × 800: the Make panel makes
    the arch, drawn in 3D; a thinner t/R redraws it and makes it fall and names the joints at
    fault; a click on a voussoir in the WebGL view lists its joints; an example replaces it and
    Undo brings it back."""
    page = small.page
    _make_arch(small)
    thick = small.pixels()
    readout = page.locator(".widget-hslider:has(label:text-is('t/R')) .widget-readout")
    readout.click()
    page.keyboard.press("Control+A")
    page.keyboard.type("0.09")
    page.keyboard.press("Enter")
    text = _wait_info(page, "t/R = 0.09", "does not stand", "Needs tension at", timeout_s=60)
    assert "v5–v6" in text
    # the thinner arch is drawn in 3D: its pixels changed, and its joints in tension are blue
    thin = wait_until(lambda: (lambda px: [px] if _changed(px, thick) > 1500 else None)(small.pixels()), 20,
                      "the thinner arch drawn")[0]
    blue = ((thin[:, :, 2] > thin[:, :, 0] + 40) & (thin[:, :, 2] > thin[:, :, 1] + 10)).sum()
    assert blue > 100, f"only {blue} bluish pixels: the joints in tension are not drawn"
    _shot(page, "masonry-make-thin-arch.png")
    # what holds it back is in view without scrolling (the panel re-renders: read it when drawn)
    held = wait_until(lambda: page.locator(".archistat-masonry-held").first.bounding_box(), 10,
                      "the held-back line to be drawn")
    assert held["y"] + held["height"] < 800
    # a click on a voussoir lists its joints: try points over the arch until one hits a voussoir
    b = small.box()
    listed = ""
    for fy in (0.3, 0.35, 0.4, 0.25, 0.45, 0.5, 0.2):
        for fx in (0.5, 0.42, 0.58, 0.35, 0.65):
            page.mouse.click(b["x"] + b["width"] * fx, b["y"] + b["height"] * fy)
            time.sleep(0.3)
            listed = _info(page)
            if "2 joints" in listed:
                break
        if "2 joints" in listed:
            break
    assert "2 joints" in listed and "with v" in listed and "normal" in listed and "of μN" in listed
    assert "balance the weight" in listed
    assert page.locator(".archistat-masonry-joints").bounding_box()["y"] < 800
    _shot(page, "masonry-joints.png")
    _example(page, "t shape")
    _wait_info(page, "T (Fig. 3)", "infeasibility", timeout_s=60)
    page.get_by_role("button", name="Undo", exact=True).click()
    _wait_info(page, "t/R = 0.09", timeout_s=30)
    message = page.locator(".archistat-masonry-message").inner_text()
    assert "back to semicircular arch" in message


def test_an_orbit_is_drawn_by_the_browser_without_a_message_and_keeps_the_force_colours(small):
    """Issue 17 §3 and issue 20 #11: a 2-second drag turns the arch in the browser, the page
    sends no websocket message while the button is held, and the joints stay green."""
    page = small.page
    _make_arch(small)
    before = small.pixels()
    green0 = small.green(before)
    b = small.box()
    x0, y0 = b["x"] + b["width"] * 0.3, b["y"] + b["height"] * 0.5
    time.sleep(1.0)
    n0 = len(small.sent)
    page.mouse.move(x0, y0)
    page.mouse.down()
    t0, k = time.monotonic(), 0
    while time.monotonic() - t0 < 2.0:
        k += 1
        page.mouse.move(x0 + (k * 4) % 240, y0 + ((k * 4) // 240) % 60)
        time.sleep(0.016)
    held = small.pixels()                     # still pressed: the orbit's frame is on screen
    during = len(small.sent) - n0
    _shot(page, "masonry-orbit-held.png")
    page.mouse.up()
    time.sleep(1.5)
    after = small.pixels()
    assert during == 0, f"the page sent {during} websocket messages while orbiting"
    assert len(small.sent) - n0 <= 1          # the camera, once, after the release
    assert _changed(after, before) > 3000, "the orbit did not redraw the arch"
    assert small.green(held) > 0.3 * green0 and small.green(after) > 0.3 * green0, (green0, small.green(held))


def test_escape_on_the_view_clears_the_selection(small):
    """The keys came from the 2D canvas; now from the WebGL view's canvas, once it was clicked."""
    page = small.page
    _make_arch(small)
    b = small.box()
    for fy in (0.3, 0.35, 0.4, 0.25, 0.45, 0.5):
        page.mouse.click(b["x"] + b["width"] * 0.5, b["y"] + b["height"] * fy)
        time.sleep(0.3)
        if "archistat-masonry-joints" in page.locator(".archistat-masonry-info").inner_html():
            break
    assert "joints" in _info(page)
    page.keyboard.press("Escape")
    wait_until(lambda: page.locator(".archistat-masonry-joints").count() == 0, 10, "the selection cleared")


def test_tilt_shows_its_angle_mode_and_blocks(small):
    """Issue 17 §2 in Chromium at 1280 × 800: New, then Tilt toward 180°: the T's bar topples
    where its centre passes the stem's edge (33.7°), said in view and drawn: the gravity arrow
    and the bar's edges in orange in the 3D view."""
    import numpy as np
    page = small.page
    page.get_by_role("button", name="New", exact=True).click()
    _wait_info(page, "new model", "stands", timeout_s=60)
    time.sleep(1.0)

    def orange(px):
        return int((np.abs(px - np.array(TILT_RGB)).sum(axis=2) < 60).sum())

    assert orange(small.pixels()) < 20
    field = page.locator(".widget-inline-hbox:has(label:text-is('tilt toward °')) input")
    field.fill("180")
    field.press("Enter")
    page.get_by_role("button", name="Tilt", exact=True).click()
    text = wait_until(lambda: (lambda m: m if "leans" in m else "")(
        page.locator(".archistat-masonry-message").inner_text()), 60, "the tilt result")
    assert "new model leans 33.7° toward 180° (−x; 0.67 g) before bar topples" in text
    box = page.locator(".archistat-masonry-message").bounding_box()
    assert box["y"] + box["height"] < 800
    wait_until(lambda: orange(small.pixels()) > 150, 20, "the tilted gravity drawn in orange")
    _shot(page, "masonry-tilt.png")


def test_png_comes_from_the_webgl_view(small):
    """PNG asks the browser for the view as drawn; a download link of that picture follows."""
    import base64
    import io

    import numpy as np
    from PIL import Image
    page = small.page
    page.get_by_role("button", name="PNG", exact=True).click()
    link = page.locator("a.archistat-masonry-png")
    link.wait_for(timeout=20000)
    data = base64.b64decode(link.get_attribute("href").split(",", 1)[1])
    img = Image.open(io.BytesIO(data))
    b = small.box()
    assert img.size == (round(b["width"]), round(b["height"]))
    px = np.asarray(img.convert("RGB")).astype(int)
    assert (np.abs(px - np.array([0xfb, 0xfc, 0xfe])).sum(axis=2) > 30).sum() > 3000     # the model, not blank


def _orbit(small, seconds=1.0):
    """A left drag across the view for ``seconds``, then the camera sent on release."""
    page = small.page
    b = small.box()
    x0, y0 = b["x"] + b["width"] * 0.3, b["y"] + b["height"] * 0.5
    page.mouse.move(x0, y0)
    page.mouse.down()
    t0, k = time.monotonic(), 0
    while time.monotonic() - t0 < seconds:
        k += 1
        page.mouse.move(x0 + (k * 4) % 240, y0 + ((k * 4) // 240) % 60)
        time.sleep(0.016)
    page.mouse.up()


def test_the_settings_come_back_after_a_reload(small, voila, app_page_class):
    """Issue 19 in Chromium at 1280 × 800: the Make panel's arch, what a click sets, the forces
    box, the tilt azimuth and the orbited camera are in the tab's state and kept with the work,
    so a reload that restores the work shows them again (the azimuth, the boxes and the camera
    lived in the widgets alone: a reload fitted the model again)."""
    page = small.page
    _make_arch(small)
    fitted = small.pixels()
    _orbit(small)
    time.sleep(1.5)
    assert _changed(small.pixels(), fitted) > 3000, "the orbit did not turn the arch"
    page.get_by_role("button", name="volume", exact=True).click()
    page.get_by_role("checkbox", name="forces").uncheck()
    field = page.locator(".widget-inline-hbox:has(label:text-is('tilt toward °')) input")
    field.fill("135")
    field.press("Enter")
    wait_until(lambda: not page.get_by_role("checkbox", name="forces").is_checked(), 10, "forces unticked")
    time.sleep(1.5)                               # the browser writes its copy on the kernel's revision
    left = small.pixels()
    _shot(page, "masonry-settings-before-reload.png")

    page.reload()
    app = app_page_class(page, voila.url)
    app.wait_drawn(60)
    page.locator(".archistat-restore").click(timeout=30000)
    app.wait_status("kept in this browser", 60)
    page.locator(".lm-TabBar-tab", has_text="Masonry").click()
    _wait_info(page, "semicircular arch of 12 voussoirs", "stands", timeout_s=60)
    make = page.locator(".widget-dropdown:has(label:text-is('Make')) select")
    wait_until(lambda: make.evaluate("s => s.options[s.selectedIndex].text") == "arch", 20, "the Make panel's arch")
    field = page.locator(".widget-inline-hbox:has(label:text-is('tilt toward °')) input")
    wait_until(lambda: field.input_value() == "135", 20, "the tilt azimuth back")
    assert not page.get_by_role("checkbox", name="forces").is_checked()
    assert page.get_by_role("checkbox", name="gradient").is_checked()
    volume = page.get_by_role("button", name="volume", exact=True)
    assert "mod-active" in (volume.get_attribute("class") or "")
    # the arch as it was left: turned by the orbit, its joints hidden (not the fitted view)
    again = wait_until(lambda: (lambda px: [px] if _changed(px, left) < 0.01 * px.shape[0] * px.shape[1]
                                else None)(small.pixels()), 30, "the orbited view drawn again")[0]
    assert _changed(again, fitted) > 3000
    _shot(page, "masonry-settings-after-reload.png")
