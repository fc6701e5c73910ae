"""The Irregular tab driven like a user: buttons, uploads and the canvas's own mouse messages."""
import datetime
import time

import numpy as np
import pytest

from lib.model import Program
from lib.solvers.irregular.synthetic import png_bytes
from lib.views import irregular as V
from lib.widgets.irregular_page import EXAMPLES, IrregularPage
from lib.widgets.page import FakeApp

NOW = datetime.datetime.now(datetime.timezone.utc)


@pytest.fixture(scope="module")
def page():
    app = FakeApp()
    p = IrregularPage(app)
    p.app_ = app
    return p


def drag(view, a_m, b_m, steps=4):
    t = view.transform
    (ax, ay), (bx, by) = t.to_screen(*a_m), t.to_screen(*b_m)
    view.simulate("mouse_down", ax, ay)
    for k in range(1, steps + 1):
        time.sleep(0.02)  # past the move throttle
        view.simulate("mouse_move", ax + (bx - ax) * k / steps, ay + (by - ay) * k / steps)
    view.simulate("mouse_up", bx, by)


def test_starts_with_an_example_image_segmented(page):
    assert page.state.seg is not None and len(page.state.seg.regions) >= 7
    assert bytes(page.image_widget.value).startswith(b"\x89PNG")


def test_raster_synthesis_runs_in_the_background_and_fills_the_tables(page):
    page.mode_buttons.value = "raster"
    page.synthesize_button.click()
    page.app_.wait()
    res = page.state.raster
    assert res is not None and res.status == "ok"
    assert len(page.thumbs.children) == len(res.layouts) > 1  # several results side by side
    for r in res.best.rooms:
        assert r.name in page.table.value
        assert f"{round(100 * r.area_error):+d} %" in page.table.value  # desired against actual (Table 1)
        assert "-0 %" not in page.table.value                            # a rounded zero has no sign
    assert "Area error" in page.table.value
    page.result_buttons.value = 1
    assert page.state.view.result == 1
    assert "Sum" in page.table.value


def test_bad_upload_keeps_the_previous_image(page):
    before = page.state.seg
    page.upload.value = ({"name": "evil.png", "type": "image/png", "size": 5, "content": memoryview(b"hello"),
                           "last_modified": NOW},)
    assert page.state.seg is before
    assert page.app_.messages[-1][0] == "error" and "not a PNG or JPEG" in page.app_.messages[-1][1]
    assert page.upload.value == ()


def test_good_upload_is_segmented(page):
    img = np.full((60, 90, 3), 250, np.uint8)
    img[10:50, 10:44] = (200, 40, 40)
    img[10:50, 46:80] = (40, 40, 200)
    page.upload.value = ({"name": "two.png", "type": "image/png", "size": 1, "content": memoryview(png_bytes(img)),
                           "last_modified": NOW},)
    assert page.state.doc.image_name == "two.png" and len(page.state.seg.regions) == 2


def test_region_slider_resegments(page):
    page.load_image_file(EXAMPLES.parent / "images" / "01_grid.png")
    page.regions_slider.value = 6
    assert 1 <= len(page.state.seg.regions) <= 6
    page.regions_slider.value = 20
    assert len(page.state.seg.regions) == 15


def _rows(page):
    return {row.children[0].value: row.children for row in page.rooms_box.children}


def _graph_click(page, name):
    x, y = page.graph_layout()[name]
    page.graph_canvas._handle_custom_msg({"event": "mouse_down", "x": x, "y": y}, [])


def test_program_editor_adds_connects_and_refuses_duplicates(page):
    """The room rows edit the program in place; two clicks in the graph link two rooms."""
    page.set_document(Program.from_json((EXAMPLES / "02_program_II.json").read_text()))
    page.add_room.click()
    new = page.state.doc.program.rooms[-1].name
    _rows(page)[new][0].value = "Study"
    _rows(page)["Study"][1].value = 8.0
    assert page.state.doc.program.room("Study").area_m2 == 8.0
    _graph_click(page, "Study")
    _graph_click(page, "Living")
    assert ("Study", "Living") in page.state.doc.program.adjacency
    n = len(page.state.doc.program.rooms)
    _rows(page)["Study"][0].value = "Living"  # already taken
    assert len(page.state.doc.program.rooms) == n and "Study" in [r.name for r in page.state.doc.program.rooms]
    assert page.app_.messages[-1][0] == "error" and "already a room named" in page.app_.messages[-1][1]
    assert "Study" in _rows(page)  # the row shows the document's name again
    _rows(page)["Study"][4].click()
    assert "Study" not in [r.name for r in page.state.doc.program.rooms]
    assert all("Study" not in p for p in page.state.doc.program.adjacency)


def test_impossible_program_is_refused_before_synthesis(page):
    doc = Program.from_dict({"schema": 1, "rooms": [{"name": "A", "area_m2": 5}, {"name": "B", "area_m2": 5},
                                                    {"name": "C", "area_m2": 5}], "adjacency": [["A", "B"]]})
    page.set_document(doc)
    page.synthesize_button.click()
    assert page.app_.messages[-1][0] == "error" and "not connected" in page.app_.messages[-1][1]


def test_vector_palette_drag_rotate_delete(page):
    page.set_document(Program.from_json((EXAMPLES / "02_program_II.json").read_text()))
    page.mode_buttons.value = "vector"
    n_regions = len(page.state.regions)
    page.palette[0].click()  # + bar, centred, horizontal
    c = page.state.selected_component
    assert c.kind == "bar" and page.lengths.value == "4"
    assert len(page.state.regions) >= n_regions
    x0, y0 = c.x_m, c.y_m
    drag(page.view, (x0 + 1.0, y0), (x0 + 1.0, y0 - 1.0))
    moved = page.state.selected_component
    assert moved.y_m == pytest.approx(y0 - 1.0, abs=0.06) and moved.x_m == pytest.approx(x0, abs=0.06)
    page.rotate_left.click()
    assert page.state.selected_component.angle_deg == pytest.approx(15.0)
    page.lengths.value = "2.5"
    assert page.state.selected_component.lengths_m == (2.5,)
    page.lengths.value = "1, 2"
    assert page.app_.messages[-1][0] == "error" and "1 positive lengths" in page.app_.messages[-1][1]
    page.delete_button.click()
    assert page.state.selected_component is None
    assert len(page.state.doc.components.components) == 6


def test_vector_synthesis_shows_templates_and_m_over_a(page):
    page.mode_buttons.value = "vector"
    page.synthesize_button.click()
    page.app_.wait()
    res = page.state.vector
    assert res is not None and res.rooms
    assert "m/A" in page.table.value
    svg = page.svg()
    assert svg.count("stroke-dasharray") >= len(res.rooms)  # the template rectangles (Fig. 7f)


def test_nearest_component_hit_test():
    from lib.model import Component, ComponentSet
    cs = ComponentSet((0, 0, 10, 10), (Component("a", "bar", 5, 5, 0, (4,)), Component("b", "bar", 5, 8, 0, (4,))))
    assert V.hit_component(cs, 6.0, 5.1, 0.3) == "a"
    assert V.hit_component(cs, 6.0, 7.8, 0.3) == "b"
    assert V.hit_component(cs, 9.5, 5.0, 0.3) is None


def test_connection_graph_is_drawn_with_one_node_per_room(page):
    page.set_document(Program.from_json((EXAMPLES / "01_program_I.json").read_text()))
    pos = page.graph_layout()
    assert list(pos) == [r.name for r in page.state.doc.program.rooms]
    sent = []
    orig = page.graph_canvas._canvas_manager._send_custom
    page.graph_canvas._canvas_manager._send_custom = lambda *a, **k: sent.append(a)
    try:
        page.graph_canvas._handle_custom_msg({"event": "client_ready"}, [])   # a browser (re)connects
    finally:
        page.graph_canvas._canvas_manager._send_custom = orig
    assert sent  # one batch of draw commands went out


def test_edited_walls_are_part_of_the_saved_document(page):
    """The wall components are a document the header saves (no separate link on the tab)."""
    page.mode_buttons.value = "vector"
    page.palette[3].click()  # + cross
    parts = page.project_parts()
    assert set(parts) == {"irregular"}
    doc = parts["irregular"]
    assert doc.components == page.state.doc.components and doc.program == page.state.doc.program
    assert not hasattr(page, "save_components")


# ---- one state, one render: the findings of the app review --------------------------------------

def _upload(page, name, data):
    page.upload.value = ({"name": name, "type": "image/png", "size": len(data), "content": memoryview(data),
                          "last_modified": NOW},)


def _two_rooms_png():
    img = np.full((60, 90, 3), 250, np.uint8)
    img[10:50, 10:44] = (200, 40, 40)
    img[10:50, 46:80] = (40, 40, 200)
    return png_bytes(img)


def _shown_label(dropdown):
    return next(label for label, value in dropdown.options if value == dropdown.value)


@pytest.fixture
def fresh():
    app = FakeApp()
    p = IrregularPage(app)
    p.app_ = app
    return p


def test_image_dropdown_names_the_uploaded_image(fresh):
    """Finding 9: the image dropdown still said "blobs" after an upload."""
    blobs = next(v for label, v in fresh.image_examples.options if label == "blobs")
    fresh.image_examples.value = blobs
    assert _shown_label(fresh.image_examples) == "blobs"
    _upload(fresh, "my_sketch.png", _two_rooms_png())
    assert fresh.state.doc.image_name == "my_sketch.png"
    assert _shown_label(fresh.image_examples) == "my_sketch.png"


def test_a_broken_image_says_so_plainly_and_keeps_the_page(fresh):
    before = (fresh.state.seg, fresh.state.doc.image_name, fresh.image_examples.value, fresh.state.doc)
    _upload(fresh, "broken.png", b"\x89PNG\r\n\x1a\n" + b"\0" * 40)
    level, text = fresh.app_.messages[-1]
    assert level == "error" and "broken.png" in text and "previous image stays" in text
    assert "Traceback" not in text and "cv2" not in text
    assert (fresh.state.seg, fresh.state.doc.image_name, fresh.image_examples.value, fresh.state.doc) == before


def test_scale_from_the_image_width_is_shown_and_saved_in_the_program(fresh):
    w_px = fresh.state.image.shape[1]
    fresh.scale_width.value = 30.0
    assert fresh.state.doc.program.scale_m_per_px == pytest.approx(30.0 / w_px, rel=1e-12)
    assert fresh.scale_width.value == pytest.approx(30.0, abs=1e-3)
    assert f"{30.0 / w_px:.4g} m per pixel" in fresh.scale_label.value
    assert fresh.project_parts()["irregular"].program.scale_m_per_px == fresh.state.doc.program.scale_m_per_px
    h, w = fresh.state.seg.labels.shape   # the regions are in metres at the new scale
    assert w * fresh.state.seg.scale_m_per_px == pytest.approx(30.0, rel=1e-9)


def test_scale_from_two_clicks_on_a_known_length(fresh):
    s0 = fresh.state.doc.program.scale_m_per_px
    fresh.measure_button.value = True
    t = fresh.view.transform
    for x_m, y_m in ((1.0, 1.0), (4.0, 5.0)):   # 5 m apart at the current scale
        px, py = t.to_screen(x_m, y_m)
        fresh.view.simulate("mouse_down", px, py)
        fresh.view.simulate("mouse_up", px, py)
    assert len(fresh.state.view.measure) == 2 and not fresh.known_length.disabled
    fresh.known_length.value = 10.0
    assert fresh.state.doc.program.scale_m_per_px == pytest.approx(2 * s0, rel=1e-3)
    assert fresh.state.view.measure == () and fresh.measure_button.value is False


def test_the_document_holds_program_walls_and_image_and_reopens(fresh):
    """Finding 10: wall component sets were not a document the header knew."""
    _upload(fresh, "two.png", _two_rooms_png())
    fresh.mode_buttons.value = "vector"
    fresh.palette[0].click()
    doc = fresh.project_parts()["irregular"]
    assert doc.image_name == "two.png" and doc.image_png_base64
    assert fresh.document_types == ("program", "components", "irregular")
    other = IrregularPage(FakeApp())
    other.set_project_parts({"irregular": doc})
    assert other.state.doc.components == doc.components and other.state.doc.program == doc.program
    assert other.state.doc.image_name == "two.png" and len(other.state.seg.regions) == 2
    assert _shown_label(other.image_examples) == "two.png"
    other.set_document(fresh.state.doc.components)   # a component set alone replaces only the walls
    assert other.state.doc.components == fresh.state.doc.components and other.state.doc.image_name == "two.png"


def _key(view, key, ctrl=False, shift=False):
    view.layer("interaction")._handle_custom_msg(
        {"event": "key_down", "key": key, "shift_key": shift, "ctrl_key": ctrl, "meta_key": False}, [])


def test_delete_ctrl_z_and_escape_on_the_wall_editor(fresh):
    fresh.mode_buttons.value = "vector"
    n = len(fresh.state.doc.components.components)
    c = fresh.state.doc.components.components[0]
    (a, b), = c.segments()[:1]
    px, py = fresh.view.transform.to_screen((a[0] + b[0]) / 2, (a[1] + b[1]) / 2)
    fresh.view.simulate("mouse_down", px, py)
    fresh.view.simulate("mouse_up", px, py)
    assert fresh.state.view.selected == c.id
    _key(fresh.view, "Delete")
    assert len(fresh.state.doc.components.components) == n - 1
    _key(fresh.view, "z", ctrl=True)
    assert len(fresh.state.doc.components.components) == n
    fresh.view.simulate("mouse_down", px, py)
    fresh.view.simulate("mouse_up", px, py)
    _key(fresh.view, "Escape")
    assert fresh.state.view.selected is None and fresh.lengths.value == ""


def test_wheel_zooms_about_the_pointer(fresh):
    top = fresh.view.layer("interaction")
    top._handle_custom_msg({"event": "mouse_move", "x": 200.0, "y": 150.0}, [])
    world = fresh.view.transform.to_world(200.0, 150.0)
    s0 = fresh.view.transform.scale_px_per_m
    top._handle_custom_msg({"event": "mouse_wheel", "x": 0, "y": -120}, [])
    assert fresh.view.transform.scale_px_per_m > s0
    assert fresh.view.transform.to_world(200.0, 150.0) == pytest.approx(world, abs=1e-9)


def test_a_new_document_drops_the_running_synthesis(fresh):
    fresh.synthesize_button.click()
    fresh.set_document(Program.from_json((EXAMPLES / "01_program_I.json").read_text()))
    fresh.app_.wait()
    assert fresh.state.raster is None and fresh.table.value == ""


def test_a_stopped_synthesis_says_why(fresh):
    from dataclasses import replace
    from lib.solvers.irregular import RasterResult
    fresh.accept(replace(fresh.state, raster=RasterResult((), "time_limit", 10, 20.0, 0.5)), "time_limit",
                  "0 layout(s) in 20.0 s")
    assert "time limit" in fresh.app_.messages[-2][1] or "time limit" in fresh.app_.messages[-1][1]


def test_table_explains_its_abbreviations(page):
    """Finding 9: "m/A" and "G" were unexplained."""
    page.mode_buttons.value = "vector"
    page.synthesize_button.click()
    page.app_.wait()
    import html
    assert "m/A: the share of a room's template rectangle" in html.unescape(page.table.value)
    page.mode_buttons.value = "raster"
    page.synthesize_button.click()
    page.app_.wait()
    assert "g: how far a room" in html.unescape(page.table.value)
    assert all("shape error G =" in box.children[1].value and "sum of g" in box.children[1].value
               for box in page.thumbs.children)


def test_a_failed_synthesis_leaves_the_page_ready_again(fresh):
    fresh.set_document(Program.from_dict({"schema": 1, "rooms": [{"name": n, "area_m2": 5} for n in "ABCDEFGHIJ"],
                                          "adjacency": [[a, b] for a, b in zip("ABCDEFGHI", "BCDEFGHIJ")]}))
    fresh.regions_slider.value = 3
    fresh.synthesize_button.click()
    fresh.app_.wait()
    assert [m for m in fresh.app_.messages if m[0] == "error"], fresh.app_.messages
    assert fresh.state.busy == "" and not fresh.synthesize_button.disabled
    assert "Synthesizing" not in fresh.table.value


def test_exports_offer_the_shown_result_as_dxf(page):
    page.mode_buttons.value = "raster"
    if page.state.raster is None:
        page.synthesize_button.click()
        page.app_.wait()
    page.result_buttons.value = 1
    (label, filename, mime, make), = page.exports()
    assert filename.endswith(".dxf") and mime == "image/vnd.dxf"
    data = make().decode("utf-8", "replace")
    shown = page.state.raster.layouts[1]
    assert all(r.name in data for r in shown.rooms)


def test_a_hand_drawn_sketch_in_the_tab_gives_its_rooms_and_doors():
    """The sketch journey in the tab: the sketch program (its scale and door width), then the
    sketch image. The tab passes the program to segmentation, so door gaps close and each of
    the five drawn rooms is one region; the message says how many doors were read."""
    app = FakeApp()
    p = IrregularPage(app)
    p.set_document(Program.from_json((EXAMPLES.parent / "irregular" / "07_program_sketch.json").read_text()))
    p.load_image_file(EXAMPLES.parent / "images" / "05_sketch.png")
    assert len(p.state.seg.regions) == 5
    assert len(p.state.seg.doors) >= 4
    said = [m for level, m in app.messages if level == "info"]
    assert "5 regions and" in said[-1] and "door" in said[-1]
    p.method.value = "sketch"
    said = [m for level, m in app.messages if level == "info"]
    assert len(p.state.seg.regions) == 5 and "hand-drawn plan" in said[-1]


def test_undo_and_redo_are_buttons(fresh):
    """The tab had no Undo or Redo in view (only Ctrl+Z and Ctrl+Y on the canvas): buttons now,
    each enabled exactly while it has a step to take."""
    from lib.views import irregular as IV
    before = fresh.state.doc
    assert fresh.undo_button.disabled and fresh.redo_button.disabled
    fresh.set_document(IV.new_document(before))
    after = fresh.state.doc
    assert after is not before and not fresh.undo_button.disabled
    fresh.undo_button.click()
    assert fresh.state.doc is before and not fresh.redo_button.disabled
    fresh.redo_button.click()
    assert fresh.state.doc is after and fresh.redo_button.disabled
