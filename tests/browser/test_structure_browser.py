"""The Structure tab in Chromium at 1280×800 through Voila: what a teacher sees and does."""
import pathlib
import re
import time

import pytest

from lib.views.interaction import ViewTransform
from lib.model import Building
from lib.views.plan import scene_bounds
from browser_helpers import real_drag, wait_until

pytestmark = pytest.mark.browser
ROOT = pathlib.Path(__file__).resolve().parents[2]
DEFAULT = ROOT / "examples/buildings/02_house_two_storey.json"


@pytest.fixture
def structure(browser, voila, app_page_class):
    ctx = browser.new_context(viewport={"width": 1280, "height": 800})
    page = ctx.new_page()
    app = app_page_class(page, voila.url).open()
    yield app
    ctx.close()


def to_page(app, x_m, y_m, building=None):
    b = building or Building.from_json(DEFAULT.read_text())
    box = app.plan_canvas_box()
    t = ViewTransform.fit(scene_bounds(b), box["width"], box["height"])
    x, y = t.to_screen(x_m, y_m)
    return box["x"] + x, box["y"] + y




def wait_value(locator, value, timeout_s=10.0):
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline and locator.input_value() != value:
        time.sleep(0.05)
    return locator.input_value()


def show_panel(page, name: str) -> None:
    """Bring a panel of the side bar into view (its button; "Rules" may read "Rules (2)")."""
    button = page.get_by_role("button", name=re.compile(rf"^{re.escape(name)}( \(\d+\))?$"))
    if button.count():
        button.first.click()
        time.sleep(0.3)


def chosen(select) -> str:
    return select.evaluate("s => s.options[s.selectedIndex].text").replace("\xa0", " ")


def upload(app, path):
    with app.page.expect_file_chooser() as chooser:
        app.page.locator(".jupyter-widgets.widget-upload").first.click()
    chooser.value.set_files(str(path))


def test_materials_follow_open_and_examples(structure):
    app = structure
    page = app.page
    show_panel(page, "Materials")
    c_col = app.field("C_col kN")
    preset = page.locator(".widget-dropdown:has(label:text-is('Preset')) select")
    upload(app, ROOT / "examples/buildings/11_building_A.json")
    app.wait_status("Opened 11_building_A.json")
    assert wait_value(c_col, "20000") == "20000"
    assert chosen(preset) == "Building A (Table 2)"
    examples = page.locator(".widget-dropdown:has(label:text-is('Examples')) select")
    labels = [t.replace("\xa0", " ") for t in examples.evaluate("s => [...s.options].map(o => o.text)")]
    examples.select_option(index=next(i for i, t in enumerate(labels) if "building D" in t))
    app.wait_status("14_building_D")
    d = Building.from_json((ROOT / "examples/buildings/14_building_D.json").read_text())
    expected = f"{d.materials.C_col_kN:g}"
    assert wait_value(c_col, expected) == expected
    assert wait_value(app.field("C_wall kN/m²"), f"{d.materials.C_wall_kN_m2:g}") == f"{d.materials.C_wall_kN_m2:g}"
    assert chosen(preset) == "Building D (Table 2)"
    page.get_by_role("button", name="New", exact=True).click()
    app.wait_status("New")
    assert wait_value(c_col, "10000") == "10000"
    assert chosen(preset) == "Custom"


def test_a_refused_drag_shows_the_real_place_in_plain_words(structure):
    app = structure
    page = app.page
    x, y = to_page(app, 3.0, 2.25)                 # the Living room G1 (0, 0, 6, 4.5)
    real_drag(page, (x, y), (x, y - 400))          # far out of the boundary
    text = app.wait_status("would leave the boundary")
    assert "levels[" not in text and "it stays at x 0–6 m, y 0–4.5 m" in text
    top = page.locator(".archistat-status").bounding_box()
    assert top["y"] + top["height"] <= 800                              # in view at 1280×800
    assert wait_value(app.field("y0 (m)"), "0") == "0" and app.field("y1 (m)").input_value() == "4.5"


def test_keys_and_wheel_on_the_canvas(structure):
    app = structure
    page = app.page
    x, y = to_page(app, 3.0, 2.25)
    page.mouse.click(x, y)                         # selects G1 and gives the canvas the focus
    time.sleep(0.8)
    page.keyboard.press("Delete")
    app.wait_status("Delete G1")
    for key, said in (("Control+z", "Undid"), ("Control+Shift+Z", "Redid"), ("Control+z", "Undid"),
                      ("Control+y", "Redid"), ("Control+z", "Undid")):
        page.keyboard.press(key)
        app.wait_status(said)
    before = app.inked_pixels()
    page.mouse.move(*to_page(app, 0.0, 0.0))
    for _ in range(3):
        page.mouse.wheel(0, -120)
        time.sleep(0.3)
    deadline = time.monotonic() + 10
    while time.monotonic() < deadline and app.inked_pixels() == before:
        time.sleep(0.1)
    assert app.inked_pixels() != before            # the view zoomed (about the corner under the pointer)


CUT_LABELS = """() => {
    const out = [];
    const sel = '.widget-label, .widget-toggle-button, button, .widget-checkbox label, .lm-TabBar-tabLabel';
    for (const el of document.querySelectorAll(sel)) {
        if (!el.offsetParent || !el.textContent.trim()) continue;
        if (el.scrollWidth > el.clientWidth + 1) out.push(el.textContent.trim());
    }
    return out;
}"""


def test_no_label_of_the_structure_tab_is_cut(structure):
    """Every panel, with a window selected (its Height field) and the stages of a stabilization shown."""
    app = structure
    page = app.page
    cut = []
    page.mouse.click(*to_page(app, 3.0, 0.0))          # the window GW1 on the south wall
    time.sleep(1.0)
    cut += page.evaluate(CUT_LABELS)
    show_panel(page, "Stabilize")
    page.get_by_role("button", name="Stabilize and optimize").click()
    page.get_by_role("button", name="Accept", exact=True).wait_for(timeout=5000)
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and page.get_by_role("button", name="Accept", exact=True).is_disabled():
        time.sleep(0.2)
    for tab in ("Element", "Rules", "Materials", "Stabilize", "FE check", "Masonry"):
        show_panel(page, tab)
        cut += page.evaluate(CUT_LABELS)
    assert sorted(set(cut)) == []


# ---- issue 16 §3 and issue 20 (items 3–6, 13) in Chromium at 1280×800 ------------------------------------
WEAK = ROOT / "examples/buildings/15_weak_walls.json"

PIXEL_AT = """([x, y]) => {
    const out = [];
    for (const c of document.querySelectorAll('canvas')) {
        const r = c.getBoundingClientRect();
        if (x < r.left || x >= r.right || y < r.top || y >= r.bottom || !c.width) continue;
        const px = Math.floor((x - r.left) * c.width / r.width), py = Math.floor((y - r.top) * c.height / r.height);
        const d = c.getContext('2d').getImageData(px, py, 1, 1).data;
        if (d[3] > 0) out.push([d[0], d[1], d[2]]);
    }
    return out;
}"""


def open_example(app, words: str, file_stem: str) -> None:
    examples = app.page.locator(".widget-dropdown:has(label:text-is('Examples')) select")
    labels = [t.replace("\xa0", " ") for t in examples.evaluate("s => [...s.options].map(o => o.text)")]
    examples.select_option(index=next(i for i, t in enumerate(labels) if t == f"Structure: {words}"))
    app.wait_status(file_stem)
    time.sleep(1.0)


def test_selecting_a_red_wall_explains_its_load_and_the_parts_add_up(structure):
    app = structure
    page = app.page
    open_example(app, "weak walls", "15_weak_walls")
    weak = Building.from_json(WEAK.read_text())
    x, y = to_page(app, 0.0, 2.5, weak)            # the ground floor's west wall, 469 kN of 375
    reds = page.evaluate(PIXEL_AT, [x, y])
    assert any(r > 200 and g < 110 and b < 110 for r, g, b in reds), reds          # drawn red: unstable
    page.mouse.click(x, y)
    load = page.locator(".archistat-load-kN")
    load.wait_for(timeout=10000)
    parts = [float(t) for t in page.locator(".archistat-part-kN").all_inner_texts()]
    shown = float(load.inner_text())
    assert len(parts) == 2 and sum(parts) == pytest.approx(shown, abs=1e-9) and shown == pytest.approx(468.8)
    panel = page.locator(".widget-html:has(.archistat-load-kN)").inner_text()
    assert "eq. (6)" in panel and "unstable" in panel and "Path to the ground" in panel
    box = page.locator(".widget-html:has(.archistat-load-kN)").bounding_box()
    assert box["y"] + box["height"] <= 800                                        # all of it in view
    page.screenshot(path=str(ROOT / ".pytest_cache" / "structure-load.png"))


def test_a_door_on_an_inner_wall_is_placed(structure):
    app = structure
    page = app.page
    page.get_by_role("button", name="Door", exact=True).click()
    app.wait_status("Click a wall to add a door")
    page.mouse.click(*to_page(app, 6.0, 2.0))       # the wall between G1 and G3, inside the boundary
    text = app.wait_status("Add door")
    assert "place a door" not in text and "on a wall of the boundary" not in text
    show_panel(page, "Element")
    assert page.get_by_text(re.compile(r"Door D\w* on G[13], (east|west) side")).count() == 1


def test_the_wheel_over_a_focused_number_field_changes_nothing(structure):
    app = structure
    page = app.page
    page.mouse.click(*to_page(app, 3.0, 2.25))      # selects G1: its fields show x 0–6 m
    field = app.field("x1 (m)")
    assert wait_value(field, "6") == "6"
    field.click()
    before = app.status()
    for _ in range(3):
        page.mouse.wheel(0, -100)
        time.sleep(0.2)
    time.sleep(0.8)
    assert field.input_value() == "6" and app.status() == before      # no edit was made
    page.keyboard.press("Tab")                                          # leaving the field edits nothing either
    time.sleep(0.8)
    assert "Edit G1" not in app.status()


def test_an_opened_example_is_one_undo_step(structure):
    app = structure
    page = app.page
    page.mouse.click(*to_page(app, 3.0, 2.25))
    time.sleep(0.5)
    page.keyboard.press("Delete")
    app.wait_status("Delete G1")
    open_example(app, "building A", "11_building_A")
    undo = page.get_by_role("button", name="Undo", exact=True)
    assert undo.is_enabled()
    undo.click()
    app.wait_status("Undid")
    deadline = time.monotonic() + 10
    while time.monotonic() < deadline and not undo.is_enabled():
        time.sleep(0.1)
    levels = page.locator(".widget-dropdown:has(label:text-is('Level')) select")
    assert chosen(levels).startswith("0: L0")                          # the two-storey house is back …
    undo.click()                                                       # … and Undo goes on into its history
    app.wait_status("Undid: Delete G1")


def test_the_stage_table_agrees_with_the_header(structure):
    app = structure
    page = app.page
    open_example(app, "building C", "13_building_C")
    show_panel(page, "Stabilize")
    page.get_by_role("button", name="Stabilize and optimize").click()
    accept = page.get_by_role("button", name="Accept", exact=True)
    deadline = time.monotonic() + 90
    while time.monotonic() < deadline and accept.is_disabled():
        time.sleep(0.2)
    page.get_by_role("button", name="initial", exact=True).click()
    time.sleep(1.0)
    header = page.locator(".widget-html").filter(has_text=re.compile(r"^Level 0, stabilization")).first.inner_text()
    unstable = int(re.search(r"(\d+) elements? unstable", header).group(1))
    verdict = page.evaluate("""() => [...document.querySelectorAll('table tr')]
        .map(tr => [...tr.querySelectorAll('td')].map(td => td.textContent.trim()))
        .filter(cells => cells.length && cells[0] === '0').map(cells => cells[cells.length - 1])""")
    assert verdict == [f"{unstable} unstable"]           # it said "stable" beside the red walls


def test_the_panels_do_not_move_while_the_pointer_reads_the_plan(structure):
    """The hover readout (one line for an empty spot, three for a wall column's β) has a fixed
    height: the panel buttons stay where they are under the pointer's travel."""
    app = structure
    page = app.page
    open_example(app, "weak walls", "15_weak_walls")
    weak = Building.from_json(WEAK.read_text())
    element = page.get_by_role("button", name="Element", exact=True)
    tops = set()
    for x_m, y_m in ((7.0, 7.0), (5.0, 5.0), (0.0, 2.5), (2.5, 2.5), (10.0, 12.5), (7.5, 7.5)):
        page.mouse.move(*to_page(app, x_m, y_m, weak))
        time.sleep(0.6)
        tops.add(round(element.bounding_box()["y"]))
    assert len(tops) == 1, tops


def _canvas_pixels(page, selector):
    import io

    import numpy as np
    from PIL import Image
    b = page.locator(selector).bounding_box()
    png = page.screenshot(clip={"x": b["x"], "y": b["y"], "width": b["width"], "height": b["height"]})
    return np.asarray(Image.open(io.BytesIO(png)).convert("RGB")).astype(int)


def test_the_building_in_3d_draws_and_orbits_in_the_browser(structure):
    """Issue 17 §3: the 3D toggle puts a WebGL view of the whole house in the plan's place; an orbit
    drag redraws it in the browser; a click on it selects in the plan; 3D again brings the plan back."""
    import numpy as np
    app = structure
    page = app.page
    page.get_by_role("button", name="3D", exact=True).click()
    canvas = ".archistat-structure-3d .archistat-view3d-canvas"
    page.wait_for_selector(canvas, timeout=60000)
    background = np.array([0xfb, 0xfc, 0xfe])

    def inked():
        return int((np.abs(_canvas_pixels(page, canvas) - background).sum(axis=2) > 30).sum())

    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and inked() < 5000:
        time.sleep(0.2)
    assert inked() >= 5000, "the WebGL canvas stayed blank"
    assert page.evaluate(f"""() => {{
        const c = document.querySelector('{canvas}');
        return !!(c.getContext('webgl2') || c.getContext('webgl'));
    }}""")
    box = page.locator(canvas).bounding_box()
    assert box["y"] + box["height"] <= 800 and box["x"] + box["width"] <= 1280     # in view at 1280×800
    page.screenshot(path=str(ROOT / ".pytest_cache" / "structure-3d-1280.png"))
    before = _canvas_pixels(page, canvas)
    real_drag(page, (box["x"] + box["width"] * 0.5, box["y"] + box["height"] * 0.5),
              (box["x"] + box["width"] * 0.75, box["y"] + box["height"] * 0.45), steps=20)
    time.sleep(0.5)
    changed = int((np.abs(_canvas_pixels(page, canvas) - before).sum(axis=2) > 30).sum())
    assert changed > 5000, f"only {changed} pixels changed: the orbit did not redraw the building"
    page.screenshot(path=str(ROOT / ".pytest_cache" / "structure-3d-orbited-1280.png"))
    # a click on the building selects in the plan (the message says what)
    for fx, fy in ((0.5, 0.5), (0.45, 0.55), (0.55, 0.45), (0.5, 0.6), (0.4, 0.5)):
        page.mouse.click(box["x"] + box["width"] * fx, box["y"] + box["height"] * fy)
        try:
            app.wait_status("in 3D", timeout_s=6)
            break
        except AssertionError:
            continue
    else:
        raise AssertionError(f"no click on the building selected anything; the status says {app.status()!r}")
    # PNG: the browser sends the canvas as drawn, and a download link follows
    page.get_by_role("button", name="PNG", exact=True).click()
    link = page.locator("a.archistat-3d-png")
    link.wait_for(timeout=20000)
    import base64
    import io
    from PIL import Image
    data = base64.b64decode(link.get_attribute("href").split("base64,", 1)[1])
    picture = np.asarray(Image.open(io.BytesIO(data)).convert("RGB")).astype(int)
    assert picture.shape[0] >= 400 and picture.shape[1] >= 600
    assert int((np.abs(picture - background).sum(axis=2) > 30).sum()) > 5000      # the building is on it
    page.get_by_role("button", name="3D", exact=True).click()
    page.locator(canvas).wait_for(state="hidden", timeout=10000)
    app.wait_drawn()


def _plan_layers(page):
    """The Structure plan canvas as it is drawn (760 × 520; a PNG from the browser, which comes
    over far faster than its pixels as a list), as BGRA pixels; None before it is there."""
    import base64
    import cv2
    import numpy as np
    urls = page.evaluate("""() => Array.from(document.querySelectorAll('canvas')).filter(c =>
        c.width == 760 && c.height == 520 && c.offsetParent !== null).map(c => c.toDataURL('image/png'))""")
    if not urls:
        return None
    layers = [cv2.imdecode(np.frombuffer(base64.b64decode(u.split(",", 1)[1]), np.uint8), cv2.IMREAD_UNCHANGED)
              for u in urls]
    return np.concatenate(layers, axis=0)


def _differs(a, b) -> float:
    import numpy as np
    return float(np.mean(np.any(a != b, axis=2)))


def _settled(page, timeout_s=60.0):
    """The plan canvas once it stops changing."""
    import numpy as np
    deadline = time.monotonic() + timeout_s
    last = None
    while time.monotonic() < deadline:
        now = _plan_layers(page)
        if now is not None and last is not None and np.any(now[..., 3]) and _differs(now, last) == 0:
            return now
        last = now
        time.sleep(0.5)
    raise AssertionError("the Structure canvas never settled")


def test_a_room_drawn_undone_and_redone_then_the_zoom_and_colouring_come_back_after_a_reload(
        browser, voila, app_page_class):
    """Draw a room, Undo, Redo, zoom with the wheel, colour by utilisation: after a reload and
    Restore the tab shows the same view (the zoom lived in the canvas alone, so a reload fitted
    the plan again), the same colouring and the room."""
    ctx = browser.new_context(viewport={"width": 1280, "height": 800}, accept_downloads=True)
    try:
        page = ctx.new_page()
        app = app_page_class(page, voila.url).open()
        fitted = _settled(page)
        page.get_by_role("button", name="Room", exact=True).click()
        real_drag(page, to_page(app, 7.5, 1.0), to_page(app, 9.5, 3.0))
        app.wait_status("Add room R1", 30)
        page.get_by_role("button", name="Undo", exact=True).click()
        app.wait_status("Undid", 30)
        page.get_by_role("button", name="Redo", exact=True).click()
        app.wait_status("Redid", 30)
        page.get_by_role("button", name="Utilisation ω/Ω", exact=True).click()
        time.sleep(0.5)
        coloured = _settled(page)
        page.mouse.move(*to_page(app, 2.0, 2.0))      # the wheel zooms about the pointer
        page.mouse.wheel(0, -300)
        wait_until(lambda: _differs(_plan_layers(page), coloured) > 0.02, 60, "the plan to redraw zoomed")
        # a click off the plan drops the selection (and the hover): neither is a setting a reload keeps
        page.get_by_role("button", name="Select", exact=True).click()
        box = app.plan_canvas_box()
        page.mouse.click(box["x"] + 5, box["y"] + 5)
        time.sleep(1.0)
        zoomed = _settled(page)
        page.screenshot(path=str(voila.log_path.with_name("structure_zoomed.png")))
        assert _differs(zoomed, fitted) > 0.05

        app.reload_and_restore()
        again = _settled(page)
        page.screenshot(path=str(voila.log_path.with_name("structure_restored_zoom.png")))
        assert _differs(again, zoomed) < 0.005, _differs(again, zoomed)     # the same view, drawn again
        active = page.locator(".widget-toggle-button.mod-active", has_text="Utilisation")
        assert active.count() == 1                    # the colouring came back with it
    finally:
        ctx.close()
