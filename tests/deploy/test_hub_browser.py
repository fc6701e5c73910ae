"""JupyterHub as a class meets it: two students log in, each gets their own server and kernel and
a drawn plan in Chromium, and one student's edit never shows in the other's page."""
import pathlib
import time

import psutil

import pytest

pytestmark = pytest.mark.browser
ROOT = pathlib.Path(__file__).resolve().parents[2]
DEFAULT = ROOT / "examples/buildings/02_house_two_storey.json"
def room_centre(page, x_m, y_m):
    from lib.views.interaction import ViewTransform
    from lib.model import Building
    from lib.views.plan import scene_bounds
    b = Building.from_json(DEFAULT.read_text())
    box = page.locator("canvas").first.bounding_box()
    t = ViewTransform.fit(scene_bounds(b), box["width"], box["height"])
    x, y = t.to_screen(x_m, y_m)
    return box["x"] + x, box["y"] + y, t.scale_px_per_m


def field(page, label):
    return page.locator(f".widget-inline-hbox:has(label:text-is('{label}')) input").first


def wait_value(locator, value, timeout_s=15):
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        try:
            if locator.input_value() == value:
                return True
        except Exception:
            pass
        time.sleep(0.05)
    return False


def test_two_students_get_their_own_kernels_and_edits_stay_apart(hub_chromium, hub, tmp_path, playwright_session):
    # one Playwright for the whole session (tests/conftest.py)
    p = playwright_session
    exe, args = hub_chromium
    browser = p.chromium.launch(executable_path=exe, args=args)
    try:
        (ctx_a, a), (ctx_b, b) = hub.log_in(browser, "ada"), hub.log_in(browser, "ben")
        hub.open_app(a, "ada")
        hub.open_app(b, "ben")
        a.screenshot(path=str(tmp_path / "ada.png"))

        # jupyter_server_config.py: the user's server sends its JavaScript gzipped (lib/serving.py)
        scripts = [r for r in a.responses if "/user/ada/voila/" in r.url and r.url.split("?")[0].endswith(".js")
                   and r.status == 200]
        assert len(scripts) > 50, [r.url for r in scripts]
        plain = [r.url for r in scripts if r.headers.get("content-encoding") != "gzip"
                 and int(r.headers.get("content-length", "0")) >= 1024]
        assert not plain, plain

        servers = hub.user_servers()
        assert set(servers) == {"ada", "ben"}, servers
        kernels = {u: {c.pid for c in s.children(recursive=True) if "ipykernel" in " ".join(c.cmdline())}
                   for u, s in servers.items()}
        assert kernels["ada"] and kernels["ben"] and not kernels["ada"] & kernels["ben"], kernels
        # jupyter_server_config.py: the users' kernels start without the debugger (lib/serving.py)
        assert all("sys.modules['debugpy'] = None" in " ".join(psutil.Process(k).cmdline())
                   for ks in kernels.values() for k in ks)

        # Ada drags the Living room (G1, 0..6 m) one metre east
        x, y, px_per_m = room_centre(a, 3.0, 2.25)
        a.mouse.move(x, y)
        a.mouse.down()
        for k in range(1, 13):
            a.mouse.move(x + px_per_m * k / 12, y)
            time.sleep(0.03)
        a.mouse.up()
        assert wait_value(field(a, "x0 (m)"), "1"), "Ada's drag did not move the room"
        a.screenshot(path=str(tmp_path / "ada-moved.png"))

        # Ben selects the same room: it is where it was
        x, y, _ = room_centre(b, 3.0, 2.25)
        b.mouse.click(x, y)
        assert wait_value(field(b, "x0 (m)"), "0"), f"Ben sees x0 = {field(b, 'x0 (m)').input_value()!r}"
        assert field(b, "x1 (m)").input_value() == "6"
        assert a.locator("text=Traceback").count() == 0 and b.locator("text=Traceback").count() == 0
        ctx_a.close()
        ctx_b.close()
    finally:
        browser.close()
