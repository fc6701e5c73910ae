"""The app as a user meets it: Voila, headless Chromium, real mouse and real downloads."""
import asyncio
import json
import pathlib
import time
import urllib.error
import urllib.request

import pytest

from lib.views.interaction import ViewTransform
from lib.model import Building, Project
from lib.views.plan import scene_bounds
from browser_helpers import canvas_ink, real_drag

pytestmark = pytest.mark.browser
ROOT = pathlib.Path(__file__).resolve().parents[2]
DEFAULT = ROOT / "examples/buildings/02_house_two_storey.json"


def world_to_page(app_page, x_m, y_m):
    """Where a world point of the default example is on the page (the editor fits it on load)."""
    b = Building.from_json(DEFAULT.read_text())
    box = app_page.plan_canvas_box()
    t = ViewTransform.fit(scene_bounds(b), box["width"], box["height"])
    x, y = t.to_screen(x_m, y_m)
    return box["x"] + x, box["y"] + y, t




def test_page_renders_with_no_external_request(app_page):
    app_page.open()
    assert app_page.inked_pixels() > 500
    box = app_page.plan_canvas_box()
    assert (round(box["width"]), round(box["height"])) == (760, 520)  # a px size: the canvas does not stretch
    outside = [u for u in app_page.requests if not u.startswith(app_page.url) and not u.startswith(("data:", "blob:"))
               and not u.startswith(app_page.url.replace("http", "ws"))]
    assert outside == []
    assert app_page.page.locator("text=Traceback").count() == 0


def test_real_drag_moves_a_room_and_undo_restores_it(app_page):
    app_page.open()
    page = app_page.page
    x, y, t = world_to_page(app_page, 3.0, 2.25)  # centre of the Living room G1 (0, 0, 6, 4.5)
    dx = 1.0 * t.scale_px_per_m
    real_drag(page, (x, y), (x + dx, y))
    field = app_page.field("x0 (m)")
    field.wait_for(timeout=10_000)
    deadline = time.monotonic() + 10
    while time.monotonic() < deadline and field.input_value() != "1":
        time.sleep(0.05)
    assert field.input_value() == "1"
    assert app_page.field("x1 (m)").input_value() == "7"
    # the Structure tab's consistency check may adjust other elements as its own undo step
    # right after the move; undo goes back through it to the move itself
    for _ in range(3):
        page.get_by_role("button", name="Undo").click()
        try:
            app_page.wait_status("Undid: Move G1", timeout_s=5)
            break
        except AssertionError:
            continue
    app_page.wait_status("Undid: Move G1", timeout_s=1)
    deadline = time.monotonic() + 10
    while time.monotonic() < deadline and app_page.field("x0 (m)").input_value() != "0":
        time.sleep(0.05)
    assert app_page.field("x0 (m)").input_value() == "0"


def test_save_downloads_valid_json_that_loads(app_page):
    app_page.open()
    with app_page.page.expect_download() as info:
        app_page.page.locator("#archistat-save").click()
    path = info.value.path()
    project = Project.from_json(pathlib.Path(path).read_bytes())   # Save keeps every tab's work
    assert project.building == Building.from_json(DEFAULT.read_text())
    assert info.value.suggested_filename.endswith(".json")


def test_bad_json_gives_a_message_and_keeps_the_plan(app_page):
    app_page.open()
    page = app_page.page
    before = app_page.inked_pixels()
    with page.expect_file_chooser() as chooser:
        page.locator(".jupyter-widgets.widget-upload").first.click()
    chooser.value.set_files(files=[{"name": "broken.json", "mimeType": "application/json",
                                    "buffer": b'{"schema": 1, "levels": [NaN'}])
    text = app_page.wait_status("Open failed")
    assert "broken.json" in text and "Traceback" not in text
    levels = page.locator(".widget-dropdown:has(label:text-is('Level')) option")
    assert levels.count() == 2  # still the two-storey house
    assert app_page.inked_pixels() == pytest.approx(before, rel=0.05)


def test_reload_draws_the_canvas_again(app_page):
    app_page.open()
    app_page.page.reload()
    app_page.wait_drawn()


def test_closing_the_page_frees_its_kernel(browser, voila, app_page_class):
    ctx = browser.new_context()
    page = ctx.new_page()
    app_page_class(page, voila.url).open()
    kernel_id = page.evaluate("() => JSON.parse(document.getElementById('jupyter-config-data').textContent).kernelId")
    assert voila.kernel_pids(kernel_id), "the page's kernel is not a process of this server"
    page.close(run_before_unload=True)
    deadline = time.monotonic() + 20
    while time.monotonic() < deadline and voila.kernel_pids(kernel_id):
        time.sleep(0.2)
    ctx.close()
    assert not voila.kernel_pids(kernel_id), f"kernel {kernel_id} still running after the page closed"


def test_execute_request_over_the_kernel_websocket_does_not_run(app_page, voila, tmp_path):
    app_page.open()
    kernel_id = app_page.page.evaluate(
        "() => JSON.parse(document.getElementById('jupyter-config-data').textContent).kernelId")
    marker = tmp_path / "executed"
    from tornado.websocket import websocket_connect

    def message(msg_id, msg_type, content):
        return json.dumps({"header": {"msg_id": msg_id, "username": "t", "session": "s1", "msg_type": msg_type,
                                      "version": "5.3", "date": "2026-01-01T00:00:00Z"},
                           "parent_header": {}, "metadata": {}, "channel": "shell", "buffers": [], "content": content})

    replies = []

    async def attempt():
        ws = await websocket_connect(f"ws://127.0.0.1:{voila.port}/api/kernels/{kernel_id}/channels")
        # control: the channel works, kernel_info_request is answered
        await ws.write_message(message("info1", "kernel_info_request", {}))
        await ws.write_message(message("exec1", "execute_request", {
            "code": f"open({str(marker)!r}, 'w').write('ran')", "silent": False, "store_history": False,
            "user_expressions": {}, "allow_stdin": False}))
        deadline = time.monotonic() + 5
        while time.monotonic() < deadline:
            try:
                raw = await asyncio.wait_for(ws.read_message(), timeout=0.5)
            except asyncio.TimeoutError:
                continue
            if isinstance(raw, str):
                replies.append(json.loads(raw).get("parent_header", {}).get("msg_id"))
        ws.close()

    import threading  # Playwright's sync API owns this thread's event loop
    worker = threading.Thread(target=asyncio.run, args=(attempt(),))
    worker.start()
    worker.join(30)
    assert "info1" in replies, "the websocket control request got no reply"
    assert "exec1" not in replies
    assert not marker.exists()
    # the page still works afterwards
    app_page.page.get_by_role("button", name="Zoom +").click()
    app_page.wait_drawn()


@pytest.mark.parametrize("path", ["voila/files/app.ipynb", "voila/files/lib/model/building.py",
                                  "voila/files/examples/buildings/01_house_one_storey.json", "voila/files/voila.json"])
def test_source_and_data_files_are_refused(voila, path):
    with pytest.raises(urllib.error.HTTPError) as info:
        urllib.request.urlopen(voila.url + path, timeout=10)
    assert info.value.code in (403, 404)


def test_images_are_served(voila):
    with urllib.request.urlopen(voila.url + "voila/files/docs/screenshot.png", timeout=10) as r:
        assert r.status == 200 and r.read(8) == b"\x89PNG\r\n\x1a\n"


def test_every_tab_draws_its_canvas(app_page):
    """Each tool's tab shows a drawn canvas when opened (its canvas was drawn after the browser connected)."""
    app_page.open()
    page = app_page.page
    tabs = page.locator(".lm-TabBar-tab")
    titles = tabs.all_inner_texts()
    assert titles[0] == "Structure" and {"Precast", "Masonry", "Irregular"} <= set(titles)
    for i, title in enumerate(titles):
        tabs.nth(i).click()
        deadline = time.monotonic() + 20
        inked = 0
        while time.monotonic() < deadline:
            inked = canvas_ink(page)
            if inked > 300:
                break
            time.sleep(0.2)
        assert inked > 300, f"the {title} tab's canvas is blank"
    assert "failed" not in app_page.status()


def test_a_page_that_never_connects_has_its_kernel_culled(chromium, voila_server_class):
    """Any GET starts a kernel; one whose page never connects is culled once idle (voila.json turns
    culling on; here with short timeouts so the test does not wait 15 minutes)."""
    import re
    server = voila_server_class(["--MappingKernelManager.cull_idle_timeout=3", "--MappingKernelManager.cull_interval=1"])
    try:
        with urllib.request.urlopen(server.url, timeout=60) as r:
            html = r.read().decode()
        kernel_id = re.search(r'"kernelId":\s*"([0-9a-f-]+)"', html).group(1)
        assert server.kernel_pids(kernel_id)
        deadline = time.monotonic() + 40
        while time.monotonic() < deadline and server.kernel_pids(kernel_id):
            time.sleep(0.5)
        assert not server.kernel_pids(kernel_id), "an idle kernel without a page was not culled"
    finally:
        server.stop()


@pytest.fixture(scope="module")
def forked_voila(chromium, voila_server_class_module):
    """`make run`'s default: kernels forked from the warm process that has built the app."""
    server = voila_server_class_module(extra_args=["--ServedKernelSpecManager.fork_kernels=True",
                                                   "--VoilaConfiguration.default_pool_size=2"])
    yield server
    server.stop()


@pytest.fixture(scope="module")
def voila_server_class_module():
    from tests.browser.conftest import VoilaServer
    return VoilaServer


def test_the_app_from_forked_kernels_opens_every_tab_and_restores_after_a_reload(browser, forked_voila,
                                                                                  app_page_class):
    """A page whose kernel was forked with the app already built (App.ready) behaves as one that
    built its own: drawn, every tab opens and draws, an example opened from the menu is offered
    back after a reload and restored; and a second page, whose app is another copy of the same
    prebuilt one (the same widget ids), is not changed by the first page's edit."""
    from browser_helpers import wait_until
    ctx = browser.new_context(viewport={"width": 1280, "height": 800})
    other_ctx = browser.new_context(viewport={"width": 1280, "height": 800})
    try:
        ap = app_page_class(ctx.new_page(), forked_voila.url).open(120)
        page = ap.page
        assert page.locator("text=Traceback").count() == 0
        assert ap.status().startswith("Showing the example")
        tabs = page.locator(".lm-TabBar-tab")
        titles = tabs.all_inner_texts()
        assert titles[0] == "Structure" and {"Precast", "Masonry", "Irregular"} <= set(titles)
        for i, title in enumerate(titles):
            tabs.nth(i).click()
            wait_until(lambda: canvas_ink(page) > 300, 60, f"the {title} tab drawn")
            assert "could not start" not in page.inner_text("body")
        tabs.nth(0).click()
        other = app_page_class(other_ctx.new_page(), forked_voila.url).open(120)
        levels = page.locator(".widget-dropdown:has(label:text-is('Level')) option")
        page.locator(".widget-dropdown:has(label:text-is('Examples')) select").select_option(
            label="Structure: house one storey")
        ap.wait_status("Opened example")
        wait_until(lambda: levels.count() == 1, 20, "the one-storey house")
        other_levels = other.page.locator(".widget-dropdown:has(label:text-is('Level')) option")
        assert other_levels.count() == 2 and other.status().startswith("Showing the example")
        wait_until(lambda: page.evaluate("""() => Object.entries(localStorage).some(([k, v]) =>
            k.endsWith(':project') && JSON.parse(v).edited)"""), 20, "the edited project in localStorage")
        page.reload()
        ap.wait_drawn(120)
        banner = page.locator(".archistat-banner")
        wait_until(lambda: "Restore the work of" in (banner.inner_text() if banner.count() else ""), 30, "the offer")
        assert levels.count() == 2          # the new page's kernel shows the default house until Restore
        page.locator(".archistat-restore").click()
        wait_until(lambda: levels.count() == 1, 20, "the restored one-storey house")
        ap.wait_status("kept in this browser")
        page.screenshot(path=str(ROOT / ".pytest_cache" / "forked-restored.png"))
    finally:
        ctx.close()
        other_ctx.close()
