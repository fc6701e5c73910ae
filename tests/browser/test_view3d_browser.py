"""The WebGL 3D view (lib/widgets/view3d.py) in Chromium through Voila, at 1280 × 800.

Voila serves tests/browser/data/view3d.ipynb (the view alone, with buttons that call its
methods) on 127.0.0.1. What a user does and what the page shows: the 576-block torus drawn by
WebGL; an orbit drag redraws it in the browser without one websocket message; a click on a block
reaches Python and selects it; colours change without the geometry being sent again; the house
draws; a PNG comes from the browser's canvas; no request leaves 127.0.0.1.
"""
from __future__ import annotations

import io
import time

import numpy as np
import pytest

from tests.browser.browser_helpers import wait_until
from tests.browser.conftest import ROOT, VoilaServer

pytestmark = pytest.mark.browser
NOTEBOOK = "tests/browser/data/view3d.ipynb"
SHOTS = ROOT / ".pytest_cache" / "view3d"


@pytest.fixture(scope="module")
def view3d_server(chromium):
    server = VoilaServer(notebook=NOTEBOOK)
    yield server
    server.stop()


class ViewPage:
    """The notebook's page with its requests and websocket frames recorded."""

    def __init__(self, browser, url):
        self.ctx = browser.new_context(viewport={"width": 1280, "height": 800})
        self.page = self.ctx.new_page()
        self.requests: list[str] = []
        self.sent: list[float] = []
        self.received: list[tuple[float, int]] = []
        self.page.on("request", lambda r: self.requests.append(r.url))

        def on_ws(ws):
            ws.on("framesent", lambda f: self.sent.append(time.monotonic()))
            ws.on("framereceived", lambda f: self.received.append((time.monotonic(), len(f))))
        self.page.on("websocket", on_ws)
        self.page.goto(url)
        self.page.wait_for_selector(".archistat-view3d-canvas", timeout=120000)
        # the view's own browser code ran (it marks the canvas and counts itself)
        self.page.wait_for_function("window.__archistatView3D >= 1", timeout=60000)
        self.wait_status("torus:")
        self.wait_drawn()
        time.sleep(1.0)

    def canvas_box(self):
        return self.page.locator(".archistat-view3d-canvas").bounding_box()

    def pixels(self) -> np.ndarray:
        from PIL import Image
        b = self.canvas_box()
        png = self.page.screenshot(clip={"x": b["x"], "y": b["y"], "width": b["width"], "height": b["height"]})
        return np.asarray(Image.open(io.BytesIO(png)).convert("RGB")).astype(int)

    def changed_from(self, before: np.ndarray) -> int:
        """Pixels of the canvas that differ from ``before`` by more than a little."""
        return int((np.abs(self.pixels() - before).sum(axis=2) > 30).sum())

    def inked(self) -> int:
        """Pixels that differ from the background (0xfbfcfe) by more than a little."""
        return int((np.abs(self.pixels() - np.array([0xfb, 0xfc, 0xfe])).sum(axis=2) > 30).sum())

    def wait_drawn(self, timeout_s: float = 60.0) -> None:
        wait_until(lambda: self.inked() > 5000, timeout_s, "the WebGL canvas drawn")

    def status(self) -> str:
        return self.page.locator(".view3d-status").inner_text()

    def wait_status(self, needle: str, timeout_s: float = 60.0) -> str:
        try:
            return wait_until(lambda: (lambda text: text if needle in text else None)(self.status()), timeout_s,
                              f"the status saying {needle!r}")
        except AssertionError:
            raise AssertionError(f"the status never said {needle!r}; it says {self.status()!r}") from None

    def shot(self, name: str) -> None:
        SHOTS.mkdir(parents=True, exist_ok=True)
        self.page.screenshot(path=str(SHOTS / f"{name}.png"))

    def close(self) -> None:
        self.ctx.close()


@pytest.fixture
def view_page(browser, view3d_server):
    vp = ViewPage(browser, view3d_server.url)
    yield vp
    vp.close()


def drag(page, x0, y0, seconds=2.0, step_px=4):
    """A left-button drag that lasts ``seconds``, moving ``step_px`` a step; returns the moves made."""
    page.mouse.move(x0, y0)
    page.mouse.down()
    t0, k = time.monotonic(), 0
    while time.monotonic() - t0 < seconds:
        k += 1
        page.mouse.move(x0 + (k * step_px) % 240, y0 + ((k * step_px) // 240) % 60)
        time.sleep(0.016)
    return k


def test_an_orbit_drag_is_drawn_in_the_browser_without_a_websocket_message(view_page):
    vp = view_page
    before = vp.pixels()
    b = vp.canvas_box()
    time.sleep(1.0)
    n0 = len(vp.sent)
    drag(vp.page, b["x"] + b["width"] * 0.3, b["y"] + b["height"] * 0.5, seconds=2.0)
    during = len(vp.sent) - n0
    vp.page.mouse.up()
    time.sleep(1.5)
    after_release = len(vp.sent) - n0
    after = vp.pixels()
    vp.shot("orbit")
    assert during == 0, f"the page sent {during} websocket messages while orbiting"
    # once released, the camera goes to the kernel once (and nothing else)
    assert after_release <= 1
    changed = int((np.abs(after - before).sum(axis=2) > 30).sum())
    assert changed > 5000, f"only {changed} pixels changed: the orbit did not redraw the torus"
    foreign = [u for u in vp.requests if not u.startswith(("http://127.0.0.1", "ws://127.0.0.1", "blob:", "data:"))]
    assert foreign == []


def test_zoom_and_pan_are_drawn_in_the_browser_too(view_page):
    vp = view_page
    b = vp.canvas_box()
    x, y = b["x"] + b["width"] * 0.5, b["y"] + b["height"] * 0.5
    before = vp.pixels()
    vp.page.mouse.move(x, y)
    n0 = len(vp.sent)
    for _ in range(6):                       # wheel toward the model: zoom in
        vp.page.mouse.wheel(0, -120)
        time.sleep(0.05)
    during_zoom = len(vp.sent) - n0
    time.sleep(1.5)
    zoomed = vp.pixels()
    after_zoom = len(vp.sent) - n0
    # a right-button drag pans
    n1 = len(vp.sent)
    vp.page.mouse.down(button="right")
    for k in range(30):
        vp.page.mouse.move(x + 4 * k, y + 2 * k)
        time.sleep(0.016)
    during_pan = len(vp.sent) - n1
    vp.page.mouse.up(button="right")
    time.sleep(1.5)
    panned = vp.pixels()
    vp.shot("zoomed-panned")
    assert during_zoom == 0 and during_pan == 0
    assert after_zoom <= 1                   # the camera, 0.4 s after the last wheel step
    assert int((np.abs(zoomed - before).sum(axis=2) > 30).sum()) > 5000
    assert int((np.abs(panned - zoomed).sum(axis=2) > 30).sum()) > 5000


def test_a_click_on_a_block_reaches_python_and_selects_it(view_page):
    vp = view_page
    b = vp.canvas_box()
    before = vp.pixels()
    # the torus's front, below the centre of the view (the camera looks at it from the south-west)
    for fx, fy in ((0.5, 0.62), (0.45, 0.6), (0.55, 0.6), (0.5, 0.55), (0.4, 0.58)):
        vp.page.mouse.click(b["x"] + b["width"] * fx, b["y"] + b["height"] * fy)
        try:
            text = vp.wait_status("picked block t", timeout_s=8)
            break
        except AssertionError:
            continue
    else:
        raise AssertionError(f"no click selected a voussoir; the status says {vp.status()!r}")
    assert "geometry sent 1" in text                 # the selection sent colours and an outline only
    wait_until(lambda: vp.changed_from(before) > 20, 20, "the selected block highlighted")
    vp.shot("picked")


def test_colours_change_without_sending_the_geometry_again(view_page):
    vp = view_page
    before = vp.pixels()
    k0 = len(vp.received)
    vp.page.locator(".view3d-colour").click()
    text = vp.wait_status("recoloured")
    assert "geometry sent 1" in text
    wait_until(lambda: vp.changed_from(before) > 5000, 20, "the torus redrawn in its new colours")
    frames = [n for _, n in vp.received[k0:]]
    n_vertices = 4616                     # the torus's mesh: 577 blocks of 8 vertices
    # one colour (4 bytes) a vertex arrives; the vertices alone (12 bytes each) never do
    assert max(frames) >= 4 * n_vertices
    assert max(frames) < 12 * n_vertices
    vp.shot("recoloured")


def test_the_house_draws_and_its_png_comes_from_the_browser(view_page):
    vp = view_page
    before = vp.pixels()
    vp.page.locator(".view3d-house").click()
    vp.wait_status("house:")
    wait_until(lambda: vp.changed_from(before) > 5000, 20, "the house drawn in place of the torus")
    vp.shot("house")
    vp.page.locator(".view3d-png").click()
    text = vp.wait_status("png ")
    b = vp.canvas_box()
    assert f"{round(b['width'])}x{round(b['height'])}" in text


def test_the_arch_shows_its_joints_and_resultants_through_the_blocks(view_page):
    """The interfaces lie inside the arch: drawn over the blocks (as the 2D view paints them last),
    their green shows, and the black resultant arrows of the thrust line with them."""
    vp = view_page
    vp.page.locator(".view3d-arch").click()
    vp.wait_status("arch: 13 interfaces, stands")

    def greenish():
        px = vp.pixels()
        # the joints' green, shaded by the light (0.55 to 1.05 of the colour) and blended at 0.5 over sand
        return [px] if ((px[:, :, 1] > px[:, :, 0] + 25) & (px[:, :, 1] > px[:, :, 2] + 25)).sum() > 400 else None
    px = wait_until(greenish, 20, "over 400 green pixels (the joints drawn over the blocks)")[0]
    dark = (px.sum(axis=2) < 120)
    assert dark.sum() > 50, "no resultant arrows drawn"
    vp.shot("arch")
