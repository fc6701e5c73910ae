"""The Irregular tab on the page base: one commit and one render a change, Undo and Redo through the
base's history, and its settings (zoom, pan, mode, region count, method) kept across a reload."""
import json
import time

import pytest

from lib.model import load_document
from lib.solvers.irregular.synthetic import png_bytes
from lib.widgets.irregular_page import IMAGES, IrregularPage
from lib.widgets.page import FakeApp, Page


@pytest.fixture
def page():
    p = IrregularPage(FakeApp())
    p.renders = []
    inner = p.render

    def counted(state):
        p.renders.append(state)
        inner(state)
    p.render = counted   # the base's show() calls the page's render: count them
    return p


def _component_px(page, cid):
    c = next(c for c in page.state.doc.components.components if c.id == cid)
    (a, b), = c.segments()[:1]
    return page.view.transform.to_screen(0.3 * a[0] + 0.7 * b[0], 0.3 * a[1] + 0.7 * b[1]), c


def _drag(page, a_px, b_px, steps=5, release=True):
    page.view.simulate("mouse_down", *a_px)
    for k in range(1, steps + 1):
        time.sleep(0.02)   # past the canvas's move throttle
        page.view.simulate("mouse_move", a_px[0] + (b_px[0] - a_px[0]) * k / steps,
                           a_px[1] + (b_px[1] - a_px[1]) * k / steps)
    if release:
        page.view.simulate("mouse_up", *b_px)


def test_the_page_changes_only_through_the_base():
    """Commit, Undo and Redo are the base's: the tab declares which changes are undo steps."""
    for name in ("commit", "undo", "redo", "show", "bind", "guard", "start_job"):
        assert getattr(IrregularPage, name) is getattr(Page, name), name
    for name in ("_commit", "_rendering", "_on_widget", "_job", "HISTORY_LENGTH"):
        assert not hasattr(IrregularPage(FakeApp()), name), name


@pytest.mark.parametrize("action", ["add a component", "edit a room", "change the region count", "set the scale",
                                    "switch the mode", "refuse an arm length"])
def test_an_edit_renders_once(page, action):
    page.mode_buttons.value = "vector"
    page.palette[0].click()          # + bar, selected
    del page.renders[:]
    if action == "add a component":
        page.palette[1].click()
    elif action == "edit a room":
        page.rooms_box.children[0].children[1].value = 12.5
        assert page.state.doc.program.rooms[0].area_m2 == 12.5
    elif action == "change the region count":
        page.mode_buttons.value = "raster"
        del page.renders[:]
        page.regions_slider.value = 9
        assert page.state.view.regions == 9 and len(page.state.seg.regions) <= 9
    elif action == "set the scale":
        page.mode_buttons.value = "raster"
        del page.renders[:]
        page.scale_width.value = 30.0
    elif action == "switch the mode":
        page.mode_buttons.value = "raster"
    else:   # refused: the state stays and is drawn again, so the field shows the document's lengths
        page.lengths.value = "1, 2"
        assert page.lengths.value == "4" and page.app.messages[-1][0] == "error"
    assert len(page.renders) == 1, action
    assert page.renders[0] is page.state


def test_undo_and_redo_go_through_the_base_history(page):
    page.mode_buttons.value = "vector"
    start = page.state
    n = len(page.history)
    page.palette[3].click()          # + cross
    added = page.state
    assert len(page.history) == n + 1 and page.history[-1] is start and page.future == []
    page.rotate_left.click()
    assert len(page.history) == n + 2
    del page.renders[:]
    page.undo()
    assert page.state.doc == added.doc and page.future and len(page.renders) == 1
    page.undo()
    assert page.state.doc == start.doc and len(page.future) == 2
    page.redo()
    assert page.state.doc == added.doc
    assert page.app.messages[-2:] == [("info", "Redone"), ("changed", "Irregular")]   # said, then saved
    with pytest.raises(ValueError, match="nothing to redo"):
        page.redo()
        page.redo()


def test_selecting_and_zooming_are_no_undo_steps(page):
    page.mode_buttons.value = "vector"
    n = len(page.history)
    (px, py), c = _component_px(page, page.state.doc.components.components[0].id)
    page.view.simulate("mouse_down", px, py)
    page.view.simulate("mouse_up", px, py)
    assert page.state.view.selected == c.id
    page.view.zoom(1.5)
    page.regions_slider.value = 7
    assert len(page.history) == n


def test_a_drag_is_one_undo_step_and_escape_puts_the_component_back(page):
    page.mode_buttons.value = "vector"
    cid = page.state.doc.components.components[0].id
    (px, py), c = _component_px(page, cid)
    n = len(page.history)
    _drag(page, (px, py), (px + 60, py))
    moved = page.state.selected_component
    assert moved.id == cid and moved.x_m > c.x_m + 0.5
    assert len(page.history) == n + 1          # five moves, one step
    said = [m for level, m in page.app.messages if level == "info"]
    assert said[-1].startswith(f"Moved {cid} to") and page.app.messages[-1] == ("changed", "Irregular")
    page.undo()
    back = page.state.selected_component or next(k for k in page.state.doc.components.components if k.id == cid)
    assert (back.x_m, back.y_m) == (c.x_m, c.y_m)
    # Escape while dragging: the component goes back, and there is no step to undo
    (px, py), c = _component_px(page, cid)
    n = len(page.history)
    _drag(page, (px, py), (px + 60, py), release=False)
    assert page.state.before_drag is not None
    page.view.layer("interaction")._handle_custom_msg(
        {"event": "key_down", "key": "Escape", "shift_key": False, "ctrl_key": False, "meta_key": False}, [])
    again = next(k for k in page.state.doc.components.components if k.id == cid)
    assert (again.x_m, again.y_m) == (c.x_m, c.y_m) and len(page.history) == n
    assert "back where it was" in [m for level, m in page.app.messages if level == "info"][-1]
    page.view.simulate("mouse_up", px + 60, py)   # the release after Escape moves nothing
    assert len(page.history) == n


def test_the_canvas_draws_the_image_of_the_state(page):
    """Undo brings back the image of the step before; the canvas's image comes from the state."""
    page.load_image_file(IMAGES / "01_grid.png")
    grid = page.state.seg
    page.load_image_file(IMAGES / "02_blobs.png")
    assert bytes(page.image_widget.value) == png_bytes(page.state.seg.image)
    page.undo()
    assert page.state.seg is grid and page.state.doc.image_name == "01_grid.png"
    assert bytes(page.image_widget.value) == png_bytes(grid.image)
    drawn = []
    grid_layer = page.view.layer("grid")
    grid_layer.draw_image = lambda img, *a, **k: drawn.append(img)
    try:
        page.view.redraw()
        assert drawn == [page.image_widget]
        drawn.clear()
        page.mode_buttons.value = "vector"   # the walls alone: no image under them
        page.view.redraw()
        assert drawn == []
    finally:
        del grid_layer.draw_image


def _wheel(page, x_px, y_px, dy):
    top = page.view.layer("interaction")
    top._handle_custom_msg({"event": "mouse_move", "x": x_px, "y": y_px}, [])
    top._handle_custom_msg({"event": "mouse_wheel", "x": 0, "y": dy}, [])


def test_zoom_mode_and_segmentation_come_back_through_the_view_settings():
    """A reload: the document comes back through the project parts, then the view settings the
    shell kept in the browser (JSON), on a new page; the zoom and pan are the same."""
    app = FakeApp()
    a = IrregularPage(app)
    a.regions_slider.value = 12
    a.method.value = "graph"
    fitted = a.view.transform
    _wheel(a, 200.0, 150.0, -240)
    zoomed = a.view.transform
    assert zoomed.scale_px_per_m > 1.2 * fitted.scale_px_per_m
    a.view.simulate("key_down", 0, 0, key="ArrowLeft", shift_key=False, ctrl_key=False, meta_key=False)  # pans
    panned = a.view.transform
    assert panned.tx_px != zoomed.tx_px
    kept = json.loads(json.dumps(app.views[a.title]))        # what the browser keeps
    assert kept == a.view_settings() and kept["regions"] == 12 and kept["method"] == "graph"

    b = IrregularPage(FakeApp())
    assert b.view.transform == fitted
    b.set_project_parts({"irregular": load_document(a.document().to_json())})
    b.set_view_settings(kept)
    assert b.view.transform == panned
    assert (b.state.view.regions, b.state.view.method) == (12, "graph")
    assert len(b.state.seg.regions) == len(a.state.seg.regions)
    assert b.regions_slider.value == 12 and b.method.value == "graph"


def test_vector_zoom_and_mode_come_back():
    app = FakeApp()
    a = IrregularPage(app)
    a.mode_buttons.value = "vector"
    assert app.views[a.title]["mode"] == "vector"
    a.view.zoom(2.0)
    b = IrregularPage(FakeApp())
    b.set_project_parts({"irregular": load_document(a.document().to_json())})
    b.set_view_settings(json.loads(json.dumps(a.view_settings())))
    assert b.state.view.mode == "vector" and b.mode_buttons.value == "vector"
    assert b.view.transform == a.view.transform


@pytest.mark.parametrize("settings", [
    {"zoom": {"box_m": "all", "mode": "raster", "scale_px_per_m": 10, "tx_px": 0, "ty_px": 0}},
    {"zoom": {"box_m": [0, 0, 1, 1], "mode": "raster", "scale_px_per_m": -3, "tx_px": 0, "ty_px": 0}},
    {"zoom": {"box_m": [0, 0, 1, 1], "mode": "raster", "scale_px_per_m": 3, "tx_px": float("nan"), "ty_px": 0}},
    {"zoom": [1, 2, 3]},
    {"mode": "3D", "regions": 1000, "method": "magic"},
    {"regions": True},
])
def test_settings_from_the_browser_that_are_not_right_change_nothing(settings):
    p = IrregularPage(FakeApp())
    before = (p.view.transform, p.state.view, p.state.zoom)
    p.set_view_settings(settings)
    assert (p.view.transform, p.state.view, p.state.zoom) == before
