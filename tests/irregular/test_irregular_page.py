"""The Irregular tab driven like a user: buttons, uploads and the canvas's own mouse messages."""
import datetime
import time

import numpy as np
import pytest

from lib.model import Program
from lib.solvers.irregular.synthetic import png_bytes
from lib.widgets.irregular_page import EXAMPLES, IrregularPage, nearest_component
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
    assert page.seg is not None and len(page.seg.regions) >= 7
    assert bytes(page.image_widget.value).startswith(b"\x89PNG")


def test_raster_synthesis_runs_in_the_background_and_fills_the_tables(page):
    page.mode_buttons.value = "raster"
    page.synthesize_button.click()
    page.app_.wait()
    res = page.raster_result
    assert res is not None and res.status == "ok"
    assert len(page.thumbs.children) == len(res.layouts) > 1  # several results side by side
    for r in res.best.rooms:
        assert r.name in page.table.value
        assert f"{100 * r.area_error:+.0f} %" in page.table.value  # desired against actual (Table 1)
    assert "Area error" in page.table.value
    page.result_buttons.value = 1
    assert page.result_index == 1
    assert "Sum" in page.table.value


def test_bad_upload_keeps_the_previous_image(page):
    before = page.seg
    page.upload.value = ({"name": "evil.png", "type": "image/png", "size": 5, "content": memoryview(b"hello"),
                           "last_modified": NOW},)
    assert page.seg is before
    assert page.app_.messages[-1][0] == "error" and "not a PNG or JPEG" in page.app_.messages[-1][1]
    assert page.upload.value == ()


def test_good_upload_is_segmented(page):
    img = np.full((60, 90, 3), 250, np.uint8)
    img[10:50, 10:44] = (200, 40, 40)
    img[10:50, 46:80] = (40, 40, 200)
    page.upload.value = ({"name": "two.png", "type": "image/png", "size": 1, "content": memoryview(png_bytes(img)),
                           "last_modified": NOW},)
    assert page.image_name == "two.png" and len(page.seg.regions) == 2


def test_region_slider_resegments(page):
    page.load_image_file(EXAMPLES.parent / "images" / "01_grid.png")
    page.regions_slider.value = 6
    assert 1 <= len(page.seg.regions) <= 6
    page.regions_slider.value = 20
    assert len(page.seg.regions) == 15


def test_program_editor_adds_connects_and_refuses_duplicates(page):
    page.set_document(Program.from_json((EXAMPLES / "02_program_II.json").read_text()))
    page.room_name.value = "Study"
    page.room_area.value = 8.0
    page.add_room.click()
    assert page.program.room("Study").area_m2 == 8.0
    page.link_a.value, page.link_b.value = "Study", "Living"
    page.connect.click()
    assert ("Study", "Living") in page.program.adjacency
    n = len(page.program.rooms)
    page.room_name.value = "Living"  # already taken
    page.add_room.click()
    assert len(page.program.rooms) == n
    assert page.app_.messages[-1][0] == "error" and "duplicate" in page.app_.messages[-1][1]
    page.room_select.value = "Study"
    page.remove_room.click()
    assert "Study" not in [r.name for r in page.program.rooms]
    assert all("Study" not in p for p in page.program.adjacency)


def test_impossible_program_is_refused_before_synthesis(page):
    doc = Program.from_dict({"schema": 1, "rooms": [{"name": "A", "area_m2": 5}, {"name": "B", "area_m2": 5},
                                                    {"name": "C", "area_m2": 5}], "adjacency": [["A", "B"]]})
    page.set_document(doc)
    page.synthesize_button.click()
    assert page.app_.messages[-1][0] == "error" and "not connected" in page.app_.messages[-1][1]


def test_vector_palette_drag_rotate_delete(page):
    page.set_document(Program.from_json((EXAMPLES / "02_program_II.json").read_text()))
    page.mode_buttons.value = "vector"
    n_regions = len(page.regions)
    page.palette[0].click()  # + bar, centred, horizontal
    c = page._selected_component()
    assert c.kind == "bar" and page.lengths.value == "4"
    assert len(page.regions) >= n_regions
    x0, y0 = c.x_m, c.y_m
    drag(page.view, (x0 + 1.0, y0), (x0 + 1.0, y0 - 1.0))
    moved = page._selected_component()
    assert moved.y_m == pytest.approx(y0 - 1.0, abs=0.06) and moved.x_m == pytest.approx(x0, abs=0.06)
    page.rotate_left.click()
    assert page._selected_component().angle_deg == pytest.approx(15.0)
    page.lengths.value = "2.5"
    assert page._selected_component().lengths_m == (2.5,)
    page.lengths.value = "1, 2"
    assert page.app_.messages[-1][0] == "error" and "1 positive lengths" in page.app_.messages[-1][1]
    page.delete_button.click()
    assert page._selected_component() is None
    assert len(page.components.components) == 6


def test_vector_synthesis_shows_templates_and_m_over_a(page):
    page.mode_buttons.value = "vector"
    page.synthesize_button.click()
    page.app_.wait()
    res = page.vector_result
    assert res is not None and res.rooms
    assert "m/A" in page.table.value
    svg = page.svg()
    assert svg.count("stroke-dasharray") >= len(res.rooms)  # the template rectangles (Fig. 7f)


def test_nearest_component_hit_test():
    from lib.solvers.irregular import Component, ComponentSet
    cs = ComponentSet((0, 0, 10, 10), (Component("a", "bar", 5, 5, 0, (4,)), Component("b", "bar", 5, 8, 0, (4,))))
    assert nearest_component(cs, 6.0, 5.1, 0.3) == "a"
    assert nearest_component(cs, 6.0, 7.8, 0.3) == "b"
    assert nearest_component(cs, 9.5, 5.0, 0.3) is None


def test_connection_graph_is_drawn_with_one_node_per_room(page):
    page.set_document(Program.from_json((EXAMPLES / "01_program_I.json").read_text()))
    pos = page.graph_layout()
    assert list(pos) == [r.name for r in page.program.rooms]
    pts = np.array(list(pos.values()))
    assert np.allclose(np.hypot(pts[:, 0] - 180, pts[:, 1] - 100), 75)
    sent = []
    orig = page.graph_canvas._canvas_manager._send_custom
    page.graph_canvas._canvas_manager._send_custom = lambda *a, **k: sent.append(a)
    try:
        page._draw_graph()
    finally:
        page.graph_canvas._canvas_manager._send_custom = orig
    assert sent  # one batch of draw commands went out


def test_edited_walls_can_be_saved_and_reopened(page):
    import base64
    import re
    from lib.solvers.irregular import ComponentSet
    page.mode_buttons.value = "vector"
    page.palette[3].click()  # + cross
    m = re.search(r'href="data:application/json;base64,([^"]+)"', page.save_components.value)
    assert m
    saved = ComponentSet.from_json(base64.b64decode(m.group(1)))
    assert saved == page.components
