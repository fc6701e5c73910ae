"""The plan editor and the app shell driven through the canvas's own mouse messages."""
import datetime
import pathlib
import time

import pytest

from lib.model import Building
from lib.views.plan import PlanResult
from lib.widgets.app import App
from lib.widgets.page import FakeApp
from lib.widgets.plan_editor import PlanEditor

ROOT = pathlib.Path(__file__).resolve().parents[2]
NOW = datetime.datetime.now(datetime.timezone.utc)


def house() -> Building:
    return Building.from_json((ROOT / "examples/buildings/01_house_one_storey.json").read_text())


def said(ed) -> list[str]:
    """The editor's messages in order (not the shell's autosave notices)."""
    return [m for level, m in ed.app.messages if level != "changed"]


@pytest.fixture
def editor():
    return PlanEditor(FakeApp(), house())


def drag(ed, a_m, b_m, steps=4):
    """Press at a_m, move to b_m in steps (past the throttle interval), release."""
    t = ed.view.transform
    (ax, ay), (bx, by) = t.to_screen(*a_m), t.to_screen(*b_m)
    ed.view.simulate("mouse_down", ax, ay)
    for k in range(1, steps + 1):
        time.sleep(0.02)
        ed.view.simulate("mouse_move", ax + (bx - ax) * k / steps, ay + (by - ay) * k / steps)
    ed.view.simulate("mouse_up", bx, by)


def click(ed, p_m):
    x, y = ed.view.transform.to_screen(*p_m)
    ed.view.simulate("mouse_down", x, y)
    ed.view.simulate("mouse_up", x, y)


def test_draw_a_room_drag_it_resize_it_undo_redo(editor):
    ed = editor
    n0 = len(ed.building.levels[0].rooms)
    # delete the bath first to have free space for a new room
    click(ed, (10, 7))
    assert ed.selected == "R5"
    ed.delete_button.click()
    assert ed.building.find("R5") is None
    ed.tools.value = "room"
    drag(ed, (8.5, 5.5), (11.0, 8.5))
    rooms = ed.building.levels[0].rooms
    assert len(rooms) == n0  # one deleted, one drawn
    new = rooms[-1]
    assert new.rect == pytest.approx((8.5, 5.5, 11.0, 8.5), abs=0.051)
    assert ed.selected == new.id

    ed.tools.value = "select"
    drag(ed, (9.5, 7.0), (10.0, 7.0))  # move half a metre east
    moved = ed.building.find(new.id)[2].rect
    assert moved[0] - new.rect[0] == pytest.approx(0.5, abs=0.051)
    assert ed.prop_rect[0].number == pytest.approx(moved[0])  # properties show the new numbers

    x1 = moved[2]
    drag(ed, (x1, 7.0), (11.8, 7.0))  # grab the east side and stretch it
    resized = ed.building.find(new.id)[2].rect
    assert resized[2] == pytest.approx(11.8, abs=0.051) and resized[0] == moved[0]

    ed.undo_button.click()
    assert ed.building.find(new.id)[2].rect == moved
    ed.undo_button.click()
    assert ed.building.find(new.id)[2].rect == new.rect
    ed.redo_button.click()
    assert ed.building.find(new.id)[2].rect == moved


def test_invalid_drag_is_refused_and_the_plan_kept(editor):
    ed = editor
    before = ed.building
    drag(ed, (2, 7), (2, 30))  # drag a room far outside the boundary
    assert ed.building == before
    # plain words and where the room stays, never an internal path like levels[0].rooms[2].rect
    assert said(ed)[-1] == "Move R3: R3 would leave the boundary; it stays at x 0–4 m, y 5–9 m"
    assert not ed.history and ed.undo_button.disabled
    # the properties panel shows the room where it is, not where the refused drag left it
    assert ed.selected == "R3" and ed.state.preview is None
    assert [w.number for w in ed.prop_rect] == [0.0, 5.0, 4.0, 9.0]


def test_click_without_travel_only_selects(editor):
    ed = editor
    before = ed.building
    click(ed, (2, 2))
    assert ed.selected == "R1" and ed.building == before


def test_property_edit_is_one_undo_step(editor):
    ed = editor
    ed.select("R3")
    ed.prop_rect[2].number = 3.5
    assert ed.building.find("R3")[2].rect == (0.0, 5.0, 3.5, 9.0)
    ed.prop_rect[2].number = 30.0  # outside: refused, fields restored
    assert ed.building.find("R3")[2].rect == (0.0, 5.0, 3.5, 9.0)
    assert ed.prop_rect[2].number == 3.5
    ed.undo()
    assert ed.building.find("R3")[2].rect == (0.0, 5.0, 4.0, 9.0)


def test_add_door_by_clicking_a_wall(editor):
    ed = editor
    ed.tools.value = "door"
    click(ed, (5.0, 9.0))
    op = ed.building.find(ed.selected)[2]
    assert op.kind == "door" and op.side == "north" and op.host == "boundary"


class Counting(PlanEditor):
    """An editor whose analysis counts the rooms of level 0 and marks what is dragged."""

    def __init__(self, app, building):
        self.analysed, self.marks = [], []
        super().__init__(app, building)

    def analyze(self, building):
        self.analysed.append(building)
        return PlanResult(pending=tuple(r.id for r in building.levels[0].rooms))

    def drag_marks(self, building, ident):
        self.marks.append(ident)
        return {ident}


def test_the_analysis_runs_after_every_edit_and_undo_brings_back_its_result():
    ed = Counting(FakeApp(), house())
    assert len(ed.state.result.pending) == 5 and ed.analysed == [ed.building]
    ed.select("R5")
    ed.delete_selected()
    assert len(ed.state.result.pending) == 4 and len(ed.analysed) == 2
    ed.undo()              # the state before comes back whole, its analysis with it: nothing runs again
    assert len(ed.state.result.pending) == 5 and len(ed.analysed) == 2 and said(ed)[-1] == "Undid: Delete R5"
    ed.redo()
    assert len(ed.state.result.pending) == 4 and said(ed)[-1] == "Redid: Delete R5"


def test_drag_marks_elements_while_dragging():
    ed = Counting(FakeApp(), house())
    marks = ed.marks
    t = ed.view.transform
    (ax, ay) = t.to_screen(2, 7)
    ed.view.simulate("mouse_down", ax, ay)
    time.sleep(0.02)
    ed.view.simulate("mouse_move", ax + 30, ay)
    assert ed.red_ids == {"R3"} and marks == ["R3"]
    ed.view.simulate("mouse_up", ax + 30, ay)
    assert ed.red_ids == set()


def test_levels_add_switch_remove(editor):
    ed = editor
    ed.add_level_button.click()
    assert len(ed.building.levels) == 2 and ed.level_index == 1
    ed.tools.value = "room"
    drag(ed, (1, 1), (4, 4))
    assert len(ed.building.levels[1].rooms) == 1
    ed.level_picker.value = 0
    assert ed.level_index == 0
    ed.level_picker.value = 1
    ed.remove_level_button.click()
    assert len(ed.building.levels) == 1
    ed.undo()
    assert len(ed.building.levels) == 2


def test_client_ready_resets_the_canvas_manager_and_redraws(editor):
    ed = editor
    top = ed.view.layer("interaction")
    top._canvas_manager._current_canvas = top
    n = ed.view.redraw_count
    ed.view.simulate("client_ready", 0, 0)
    assert ed.view.redraw_count == n + 1
    assert top._canvas_manager._current_canvas is not None  # the redraw switched canvas afresh


def test_a_redraw_is_one_batch(editor):
    sent = []
    mgr = editor.view.layer("plan")._canvas_manager
    orig = mgr._send_custom
    mgr._send_custom = lambda cmd, buffers=[]: sent.append(cmd)
    try:
        editor.redraw()
    finally:
        mgr._send_custom = orig
    assert len(sent) == 1


# ---- the app shell --------------------------------------------------------------------------------
def test_app_opens_an_example_and_saves_valid_json():
    """Save writes the project: its building part reads back as the plan on screen."""
    from lib.model import Project, load_document
    app = App()
    assert app.editor.building.levels
    saved = load_document(app.project().to_json())
    assert isinstance(saved, Project) and saved.building == app.editor.building


def test_app_bad_json_gives_a_message_and_keeps_the_plan():
    app = App()
    before = app.editor.building
    for content in (b"{not json", b'{"schema": 1, "levels": [{"id": "L0", "height_m": NaN, "boundary": [0,0,1,1]}]}',
                    b"", b"\x89PNG\r\n\x1a\n"):
        app.upload.value = ({"name": "bad.json", "type": "application/json", "size": len(content),
                             "content": memoryview(content), "last_modified": NOW},)
        assert app.editor.building == before
        assert "Open failed" in app.status_text and "bad.json" in app.status_text
    assert app.upload.value == ()


def test_app_open_valid_upload_replaces_document():
    app = App()
    data = (ROOT / "examples/buildings/03_block_four_storey.json").read_bytes()
    app.upload.value = ({"name": "block.json", "type": "application/json", "size": len(data),
                         "content": memoryview(data), "last_modified": NOW},)
    assert len(app.editor.building.levels) == 4
    assert "Opened block.json" in app.status_text


def test_app_examples_new_and_export():
    app = App()
    opts = [v for _, v in app.examples.options]
    one = next(v for v in opts if "01_house" in v[1])
    app.examples.value = one
    assert len(app.editor.building.levels) == 1     # what the Examples menu then shows is the shell's
    app.export_button.click()
    assert "image/png;base64" in app.export_links.value and "image/svg+xml;base64" in app.export_links.value
    app.new_button.click()
    assert app.editor.building.levels[0].rooms == ()


def test_page_exports_are_real_images():
    app = App()
    page = app.pages[0]
    png = page.png()
    assert png[:8] == b"\x89PNG\r\n\x1a\n"
    import cv2, numpy as np
    img = cv2.imdecode(np.frombuffer(png, np.uint8), cv2.IMREAD_COLOR)
    assert img.shape[:2] == (app.editor.view.height_px, app.editor.view.width_px)
    assert (img < 128).any()  # walls drawn dark on white
    svg = page.svg()
    import xml.dom.minidom
    assert xml.dom.minidom.parseString(svg).documentElement.tagName == "svg"
    assert "Living" in svg


def test_columns_and_beams_are_placed_moved_edited_and_deleted(editor):
    ed = editor
    ed.tools.value = "column"
    click(ed, (3.02, 2.51))
    col = ed.building.find(ed.selected)[2]
    assert (col.x, col.y) == (3.0, 2.5)
    ed.tools.value = "beam"
    drag(ed, (0.0, 2.5), (7.0, 3.5))  # mostly east-west: the beam runs east-west
    beam = ed.building.find(ed.selected)[2]
    assert (beam.x0, beam.y0, beam.x1, beam.y1) == (0.0, 2.5, 7.0, 2.5)
    ed.tools.value = "select"
    drag(ed, (3.0, 2.5), (3.0, 3.5))  # the column is on the beam: the column is grabbed first
    assert ed.building.find(col.id)[2].y == pytest.approx(3.5)
    assert ed.building.find(beam.id)[2].y0 == 2.5
    ed.prop_rect[0].number = 4.0
    assert ed.building.find(col.id)[2].x == 4.0
    ed.delete_selected()
    assert ed.building.find(col.id) is None
    ed.select(beam.id)
    ed.prop_rect[2].number = 6.0
    assert ed.building.find(beam.id)[2].x1 == 6.0
    saved = Building.from_json(ed.building.to_json())
    assert saved.levels[0].beams == ed.building.levels[0].beams


def test_the_properties_fields_are_built_once_on_the_first_selection(editor):
    """Nothing selected: no field exists yet (the page opens with fewer widget models). Selecting
    builds them once; selecting again and redrawing reuses them (each redraw used to open two new
    rows of fields)."""
    from ipywidgets.widgets.widget import _instances as models
    assert not editor.built("prop_rect") and editor.props_box.children == (editor.prop_title,)
    editor.select("R1")
    assert editor.built("prop_rect")
    r1 = editor.building.find("R1")[2]
    assert [w.number for w in editor.prop_rect] == [round(v, 4) for v in r1.rect]
    assert editor.props_box.children[1] is editor.prop_name and editor.prop_name.value == r1.name
    opened = len(models)
    rows = editor.props_box.children
    for ident in ("R2", "R1", "R2", "R1"):
        editor.select(ident)
        editor.show()
    assert len(models) == opened and editor.props_box.children == rows
    editor.prop_rect[2].number = r1.rect[2] - 0.5          # a lazily built field still edits the plan
    assert editor.building.find("R1")[2].rect[2] == pytest.approx(r1.rect[2] - 0.5)
