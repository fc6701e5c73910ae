"""The Masonry tab in Chromium through Voila: examples switched during an analysis, info and plot."""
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
def _small_page(browser, voila):
    ctx = browser.new_context(viewport={"width": 1280, "height": 800})
    page = ctx.new_page()
    page.goto(voila.url)
    page.wait_for_selector("canvas", timeout=60000)
    page.locator(".lm-TabBar-tab", has_text="Masonry").click()
    page.wait_for_selector(".archistat-masonry-info", timeout=30000)
    return ctx, page


def _shot(page, name):
    """Keep a screenshot when ARCHISTAT_SHOTS names a folder (to look at what the test saw)."""
    import os
    folder = os.environ.get("ARCHISTAT_SHOTS")
    if folder:
        page.screenshot(path=os.path.join(folder, name))


def _green_pixels(page):
    """Pixels of the Masonry canvas tinted by the compression colour (joints drawn in green)."""
    return page.evaluate("""() => {
        const c = [...document.querySelectorAll('canvas')].find(c => c.width === 720 && c.height === 480
                                                                   && c.offsetParent !== null);
        if (!c) return -1;
        const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
        let n = 0;
        for (let i = 0; i < d.length; i += 4) if (d[i+1] > d[i] + 40 && d[i+1] > d[i+2] + 40) n++;
        return n;
    }""")


def test_make_an_arch_thin_it_until_it_falls_read_a_joint_and_undo(browser, voila):
    """Issue 16 §3–4 and issue 20 #5 in Chromium at 1280 × 800: the Make panel makes the arch,
    a thinner t/R makes it fall and names the joints at fault, a click on the crown voussoir
    lists its joints, an example replaces it and Undo brings it back."""
    ctx, page = _small_page(browser, voila)
    try:
        page.locator(".widget-dropdown:has(label:text-is('Make')) select").select_option(label="arch")
        _wait_info(page, "semicircular arch of 12 voussoirs", "stands", timeout_s=60)
        readout = page.locator(".widget-hslider:has(label:text-is('t/R')) .widget-readout")
        readout.click()
        page.keyboard.press("Control+A")
        page.keyboard.type("0.09")
        page.keyboard.press("Enter")
        text = _wait_info(page, "t/R = 0.09", "does not stand", "Needs tension at", timeout_s=60)
        assert "v5–v6" in text
        _shot(page, "masonry-make-thin-arch.png")
        # what holds it back is in view without scrolling (the panel re-renders: read it when drawn)
        held = wait_until(lambda: page.locator(".archistat-masonry-held").first.bounding_box(), 10,
                          "the held-back line to be drawn")
        assert held["y"] + held["height"] < 800
        # a click on a voussoir lists its joints: scan down the canvas's middle until one is hit
        b = page.locator("canvas[width='720'][height='480']").first.bounding_box()
        listed = ""
        for y in range(40, 400, 12):
            page.mouse.click(b["x"] + 360, b["y"] + y)
            time.sleep(0.25)
            listed = _info(page)
            if "2 joints" in listed:
                break
        assert "2 joints" in listed and "with v" in listed and "normal" in listed and "of μN" in listed
        assert "balance the weight" in listed
        _shot(page, "masonry-joints.png")
        _example(page, "t shape")
        _wait_info(page, "T (Fig. 3)", "infeasibility", timeout_s=60)
        page.get_by_role("button", name="Undo", exact=True).click()
        _wait_info(page, "t/R = 0.09", timeout_s=30)
        message = page.locator(".archistat-masonry-message").inner_text()
        assert "back to semicircular arch" in message
    finally:
        ctx.close()


def test_orbit_keeps_the_force_colours(browser, voila):
    """Issue 20 #11: the joints' colours stay on screen while the model is orbited."""
    ctx, page = _small_page(browser, voila)
    try:
        page.locator(".widget-dropdown:has(label:text-is('Make')) select").select_option(label="arch")
        _wait_info(page, "semicircular arch", "stands", timeout_s=60)
        before = _green_pixels(page)
        assert before > 200
        canvas = page.locator("canvas[width='720'][height='480']").first
        b = canvas.bounding_box()
        x0, y0 = b["x"] + 360, b["y"] + 240
        page.mouse.move(x0, y0)
        page.mouse.down()
        seen = []
        for k in range(1, 16):
            page.mouse.move(x0 + 8 * k, y0 + 2 * k)
            time.sleep(0.08)
        time.sleep(0.6)                          # still pressed: the orbit frame is on screen
        seen.append(_green_pixels(page))
        _shot(page, "masonry-orbit-held.png")
        page.mouse.up()
        time.sleep(0.8)
        seen.append(_green_pixels(page))
        assert seen[0] > 0.3 * before and seen[1] > 0.3 * before, (before, seen)
    finally:
        ctx.close()


def test_tilt_shows_its_angle_mode_and_blocks(browser, voila):
    """Issue 17 §2 in Chromium at 1280 × 800: New, then Tilt toward 180°: the T's bar topples
    where its centre passes the stem's edge (33.7°), said in view and drawn."""
    ctx, page = _small_page(browser, voila)
    try:
        page.get_by_role("button", name="New", exact=True).click()
        _wait_info(page, "new model", "stands", timeout_s=60)
        field = page.locator(".widget-inline-hbox:has(label:text-is('tilt toward °')) input")
        field.fill("180")
        field.press("Enter")
        page.get_by_role("button", name="Tilt", exact=True).click()
        text = wait_until(lambda: (lambda m: m if "leans" in m else "")(
            page.locator(".archistat-masonry-message").inner_text()), 60, "the tilt result")
        assert "new model leans 33.7° toward 180° (0.67 g) before bar topples" in text
        box = page.locator(".archistat-masonry-message").bounding_box()
        assert box["y"] + box["height"] < 800
        _shot(page, "masonry-tilt.png")
    finally:
        ctx.close()
