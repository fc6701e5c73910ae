"""The Structure tab driven like a browser would: mouse messages to the canvas, button clicks."""
import time

import pytest

from lib.model import Building, Level, Room, Stair
from lib.widgets.page import FakeApp
from lib.views import scene3d as s3
from lib.views.plan_scene import utilisation_colour
from lib.widgets.plan_page import DEFAULT_EXAMPLE
from lib.widgets.structural_page import StructurePage

from structural_helpers import EXAMPLES


def make(building):
    """The shell, the plan editor and the page: the Structure page is its own plan editor."""
    app = FakeApp()
    page = StructurePage(app, building)
    return app, page, page


def said(app) -> str:
    """The tab's last message (not the shell's autosave notice that follows an edit)."""
    return next((m for level, m in reversed(app.messages) if level != "changed"), "")


@pytest.fixture
def page_b():
    b = Building.from_json(next(p for p in EXAMPLES if p.stem == "12_building_B").read_text())
    return make(b)


def move(view, x_px, y_px):
    view.simulate("mouse_move", x_px, y_px)
    time.sleep(0.07)           # the canvas throttles hover moves to 15 per second
    view.simulate("mouse_move", x_px, y_px)


def test_page_shows_the_grid_and_its_state(page_b):
    app, editor, page = page_b
    assert page.title == "Structure" and page.widget is editor.widget
    assert page.check is not None and not page.check.levels[0].feasible
    assert "unstable" in page.summary.value
    assert page.rules_list.options == (("All rules hold", None),)
    grid, analysis = page.shown_grid()
    assert grid is page.check.levels[0].grid


def test_an_edit_the_rules_adjust_is_one_undo_step_and_flashes():
    b = Building(levels=(Level("L0", 3.0, (0, 0, 20, 10)),))
    app, editor, page = make(b)
    room = Room("R1", (0, 0, 9.0, 5.0))
    editor.apply(b.with_element(0, "rooms", room), "Add room R1")
    assert editor.building.levels[0].rooms[0].rect == (0, 0, 7.95, 5.0)     # long side under 8 m
    assert "R1" in editor.flash_ids
    editor.undo()                                  # Undo takes the adjustment back and it stays back …
    assert editor.building.levels[0].rooms[0].rect == (0, 0, 9.0, 5.0)
    assert any("not adjusted yet: R1" in label for label, _ in page.rules_list.options)
    editor.undo()                                  # … and a second Undo removes the room
    assert editor.building.levels[0].rooms == ()


def test_unfixable_violation_is_listed_and_selects_its_element():
    b = Building(levels=(Level("L0", 3.0, (0, 0, 8, 10), rooms=(Room("R", (0, 0, 8, 5)),)),))
    app, editor, page = make(b)
    options = dict((v, k) for k, v in page.rules_list.options)
    assert "R" in options and options["R"].startswith("room size: room R is 8 m long")
    page.rules_list.value = "R"
    assert editor.selected == "R"


def test_a_stair_dragged_wider_than_one_and_a_half_metres_turns_red():
    b = Building(levels=(Level("L0", 3.0, (0, 0, 12, 10), stairs=(Stair("S", (2, 1, 3.2, 7.5), "+y", 0.5),)),
                         Level("L1", 3.0, (0, 0, 12, 10))))
    app, editor, page = make(b)
    st = editor.building.levels[0].stairs[0]
    view = editor.view
    x, y = view.transform.to_screen(st.rect[2], (st.rect[1] + st.rect[3]) / 2)
    view.simulate("mouse_down", x, y)
    wider_x, _ = view.transform.to_screen(st.rect[0] + 2.0, 0)
    view.simulate("mouse_move", wider_x, y)
    time.sleep(0.03)
    view.simulate("mouse_move", wider_x + 1, y)
    assert editor.red_ids == {"S"}
    view.simulate("mouse_up", wider_x + 1, y)
    assert editor.red_ids == set()
    assert editor.building.levels[0].stairs[0].width_m <= 1.5 + 1e-9          # the check cut it back


def test_hover_shows_load_and_capacity(page_b):
    app, editor, page = page_b
    grid, a = page.shown_grid()
    k = next(i for i, c in enumerate(grid.columns) if not a.column_feasible[i])
    move(editor.view, *editor.view.transform.to_screen(grid.columns[k].x, grid.columns[k].y))
    assert page.info_target == ("column", k)
    assert f"{a.column_load_kN[k]:.0f} kN" in page.info.value and "unstable" in page.info.value


def test_materials_preset_and_free_values(page_b):
    """Each materials field is an edit of the document (there is no separate Apply any more, so
    the fields can never hold values the document does not)."""
    app, editor, page = page_b
    page.preset.value = "A"
    assert editor.building.materials.preset == "A" and editor.building.materials.C_col_kN == 20000.0
    assert page.mat_fields["C_col_kN"].number == 20000.0
    page.mat_fields["C_ceil_kN_m2"].number = 12.5
    assert editor.building.materials.C_ceil_kN_m2 == 12.5 and editor.building.materials.preset is None
    assert page.preset.value == "custom" and page.preset.label == "Custom"
    total = sum(page.check.levels[0].analysis.slab_load_kN)
    area = sum(s.area_m2 for s in page.check.levels[0].grid.slabs if not s.is_void)
    assert total == pytest.approx(12.5 * area)


def test_optimize_steps_through_the_stages_then_accept_or_discard(page_b):
    app, editor, page = page_b
    before = editor.building
    page.optimize_button.click()
    app.wait(120)
    assert page.optimized is not None and page.optimized.feasible
    assert not page.accept_button.disabled
    shown = {}
    for stage in ("initial", "stabilized", "merged", "laid out"):
        page.stage.value = stage
        shown[stage] = len(page.shown_grid()[0].columns)
    assert shown["stabilized"] > shown["initial"] and shown["merged"] < shown["stabilized"]
    assert "<td>18</td>" in page.metrics_table.value or "RC" in page.metrics_table.value
    page.discard_button.click()
    assert page.optimized is None and page.shown_grid()[0] is page.check.levels[0].grid
    assert editor.building is before                     # Discard changes nothing
    page.optimize_button.click()
    app.wait(120)
    result = page.optimized
    added = {k: sum(row["added"][k] for row in S.stage_rows(editor.state.result, "laid out"))
             for k in ("real_columns", "wall_columns", "real_beams")}
    page.accept_button.click()
    assert "accepted" in said(app) and page.optimized is None
    # every added element is counted, the wall columns too (it said "0 real columns and 2 real beams")
    assert f"{S.count_words(added)} added to the plan" in said(app)
    assert f"{added['wall_columns']} wall column" in said(app)
    # the added members are in the plan, the rest of it as it was (it needed no adjustment)
    lv = editor.building.levels[0]
    assert len(lv.columns) == result.totals["real_columns"] > 0 and len(lv.beams) >= result.totals["real_beams"]
    assert editor.building == result.optimized
    assert lv.rooms == before.levels[0].rooms and lv.openings == before.levels[0].openings
    # the check after the edit builds the accepted grid from them: stable, same columns
    grid, analysis = page.shown_grid()
    assert analysis.feasible and page.check.feasible
    assert sorted((c.x, c.y) for c in grid.columns) == sorted((c.x, c.y) for c in result.levels[0].grid.columns)
    saved = Building.from_json(page.document().to_json())          # what Save writes keeps them
    assert saved.levels[0].columns == lv.columns and saved.levels[0].beams == lv.beams
    assert said(app).endswith("(Undo takes them out)")
    editor.undo()                                                  # one undo step takes them out
    assert editor.building == before and not page.check.levels[0].feasible
    # what Undo and Redo say is what they did, not the hint given when it was accepted
    assert said(app).startswith("Undid: Optimized structure accepted: ") and "Undo takes" not in said(app)
    editor.redo()
    assert said(app).startswith("Redid: Optimized structure accepted: ") and "Undo takes" not in said(app)


def test_utilisation_scale():
    assert utilisation_colour(1.2) == "#e5484d"
    assert utilisation_colour(0.0) != utilisation_colour(1.0)


def test_export_shows_the_grid(page_b):
    app, editor, page = page_b
    svg = page.svg()
    assert svg.startswith("<svg") and "#e8821e" in svg and "circle" in svg
    assert page.png()[:8] == b"\x89PNG\r\n\x1a\n"


def test_accept_refuses_a_result_for_an_older_plan(page_b):
    app, editor, page = page_b
    page.optimize_button.click()
    app.wait(120)
    b = editor.building
    assert page.optimized is not None
    # an edit drops the result computed for the plan before it, and says so
    editor.apply(b.with_element(0, "rooms", Room("NEW", (12.0, 2.0, 16.0, 6.0))), "Add room NEW")
    assert page.optimized is None and page.accept_button.disabled
    assert "stabilization waiting for Accept of the plan before this change was discarded" in said(app)
    page.accept()
    assert editor.building.find("NEW") is not None and editor.building.levels[0].columns == ()


def test_switching_level_updates_the_summary(examples):
    app, editor, page = make(examples["14_building_D"])
    assert "Level 0" in page.summary.value
    editor.level_picker.value = 3
    assert "Level 3" in page.summary.value
    page.mat_fields["C_col_kN"].number = 1234.0
    assert all(lv.C_col_kN is None for lv in editor.building.levels)
    lv = page.check.levels[0]
    real = [k for k, c in enumerate(lv.grid.columns) if not c.is_wall]
    assert real and all(lv.analysis.column_capacity_kN[k] == 1234.0 for k in real)


# ---- the state is what every panel shows (issue 9) ----------------------------------------------
import sys
import types
import importlib.machinery

from lib.model import Beam, Materials
from lib.model.building import MATERIAL_PRESETS
from lib.views import draw, plan_edits as E, plan_scene as S


def drag(view, a_m, b_m, steps=4):
    """Press at a_m, move to b_m in steps (past the throttle interval), release: canvas messages."""
    t = view.transform
    (ax, ay), (bx, by) = t.to_screen(*a_m), t.to_screen(*b_m)
    view.simulate("mouse_down", ax, ay)
    for k in range(1, steps + 1):
        time.sleep(0.02)
        view.simulate("mouse_move", ax + (bx - ax) * k / steps, ay + (by - ay) * k / steps)
    view.simulate("mouse_up", bx, by)


def press(view, key, shift=False, ctrl=False, meta=False):
    view.layer("interaction")._handle_custom_msg({"event": "key_down", "key": key, "shift_key": shift,
                                                  "ctrl_key": ctrl, "meta_key": meta}, [])


def field_values(page):
    return {k: w.number for k, w in page.mat_fields.items()}


def test_materials_show_every_new_document_s_values(examples):
    """Open, Examples and Send to Structure all call set_document: the fields follow each time,
    and a field edited afterwards writes its own value with the new document's others."""
    app, editor, page = make(examples["14_building_D"])
    assert page.preset.value == "D" and page.mat_fields["C_col_kN"].number == MATERIAL_PRESETS["D"].C_col_kN
    page.set_document(examples["11_building_A"])
    a = examples["11_building_A"].materials
    assert field_values(page) == {k: getattr(a, k) for k in page.mat_fields}
    assert page.preset.label == ("Building A (Table 2)" if E.shown_preset(a) == "A" else "Custom")
    page.set_document(page.new_document())
    assert field_values(page) == {k: getattr(Materials(), k) for k in page.mat_fields}
    assert page.preset.label == "Custom"                                  # never blank
    page.mat_fields["C_wall_kN_m2"].number = 300.0
    m = editor.building.materials
    assert m.C_wall_kN_m2 == 300.0 and m.C_col_kN == Materials().C_col_kN   # nothing stale from D
    editor.undo()
    assert page.mat_fields["C_wall_kN_m2"].number == Materials().C_wall_kN_m2


def room_with_stair() -> Building:
    """A stair flush against the east wall of room R (both east sides at x = 6), as the rules leave it."""
    b = Building(levels=(Level("L0", 3.0, (0, 0, 12, 9), rooms=(Room("R", (0, 0, 6, 7)),),
                               stairs=(Stair("S", (4.8, 0.0, 6.0, 7.0), "+y"),)),
                         Level("L1", 3.0, (0, 0, 12, 9))))
    fixed = check_building(b).building
    assert check_building(fixed).adjusted == () and fixed.find("S")[2].rect == (4.8, 0.0, 6.0, 7.0)
    return fixed


def test_a_room_side_next_to_a_stair_resizes_the_room():
    app, editor, page = make(room_with_stair())
    drag(editor.view, (6.0, 3.0), (6.5, 3.0))
    resized = (editor.history[1:] + [editor.state])[0]      # the first step after the plan as opened
    assert resized.label == "Resize R" and said(app).startswith("Resize R")
    assert resized.building.find("R")[2].rect == (0, 0, 6.5, 7)
    assert resized.building.find("S")[2].rect == (4.8, 0.0, 6.0, 7.0)


def test_rooms_stay_draggable_once_beams_exist():
    b = Building(levels=(Level("L0", 3.0, (0, 0, 12, 9), rooms=(Room("R", (1, 1, 5, 6)),),
                               beams=(Beam("B1", 1.0, 3.0, 5.0, 3.0),)),))
    app, editor, page = make(b)
    drag(editor.view, (3.0, 3.0), (4.0, 3.0))                 # pressed on the beam, inside the room
    assert editor.building.find("R")[2].rect == (2, 1, 6, 6)
    assert editor.building.find("B1")[2] == Beam("B1", 1.0, 3.0, 5.0, 3.0)


def test_keys_on_the_canvas_delete_undo_redo_escape_nudge():
    app, editor, page = make(room_with_stair())
    view = editor.view
    editor.select("R")
    press(view, "Delete")
    assert editor.building.find("R") is None
    press(view, "z", ctrl=True)
    assert editor.building.find("R") is not None
    press(view, "Z", shift=True, ctrl=True)
    assert editor.building.find("R") is None
    press(view, "z", meta=True)
    press(view, "y", ctrl=True)
    assert editor.building.find("R") is None
    press(view, "z", ctrl=True)
    editor.select("S")
    press(view, "ArrowLeft")
    nudged = next(step.building for step in editor.history[1:] + [editor.state] if step.label == "Nudge S")
    assert nudged.find("S")[2].rect == pytest.approx((4.75, 0.0, 5.95, 7.0))   # one snap step (the rules may follow)
    press(view, "Backspace")
    assert editor.building.find("S") is None
    # Escape drops a half-drawn room: the mouse-up after it adds nothing
    editor.tools.value = "room"
    n = len(editor.building.levels[0].rooms)
    t = view.transform
    (ax, ay), (bx, by) = t.to_screen(7, 1), t.to_screen(10, 4)
    view.simulate("mouse_down", ax, ay)
    for k in (1, 2, 3):
        time.sleep(0.02)
        view.simulate("mouse_move", ax + (bx - ax) * k / 3, ay + (by - ay) * k / 3)
    press(view, "Escape")
    view.simulate("mouse_up", bx, by)
    assert len(editor.building.levels[0].rooms) == n and "Cancelled the room being drawn" in said(app)
    press(view, "Escape")                                     # a second Escape leaves the tool
    assert editor.tool == "select" and editor.tools.value == "select"


def test_the_wheel_zooms_about_the_pointer():
    app, editor, page = make(room_with_stair())
    view = editor.view
    px = view.transform.to_screen(6.0, 7.0)
    view.simulate("mouse_move", *px)
    s0 = view.transform.scale_px_per_m
    view.layer("interaction")._handle_custom_msg({"event": "mouse_wheel", "x": 0, "y": -100}, [])
    assert view.transform.scale_px_per_m > s0 * 1.1
    assert view.transform.to_world(*px) == pytest.approx((6.0, 7.0))          # the corner stays put


def test_a_drawn_stair_that_the_rules_resize_says_so_and_why():
    b = Building(levels=(Level("L0", 3.0, (0, 0, 12, 9)), Level("L1", 3.0, (0, 0, 12, 9))))
    app, editor, page = make(b)
    editor.tools.value = "stair"
    drag(editor.view, (2.0, 1.0), (3.9, 5.4))
    msg = said(app)
    assert msg.startswith("Add stair S1; consistency check (§3.3): S1 resized from 1.90 × 4.40 m to 1.50 × 6.30 m")
    assert "at most 1.5 m wide" in msg and "added void S1_void" in msg
    assert "S1 resized" in page.summary.value                 # and it stays in view after the message


def test_a_new_plan_is_stable():
    app, editor, page = make(room_with_stair())
    page.set_document(page.new_document())
    assert "stable" in page.summary.value and "unstable" not in page.summary.value


def test_export_draws_the_colouring_shown(page_b):
    app, editor, page = page_b
    kinds = page.svg()
    page.colour_mode.value = "utilisation"
    util = page.svg()
    grid, a = page.shown_grid()
    ok = next(i for i, f in enumerate(a.column_feasible) if f)
    colour = S.utilisation_colour(a.column_load_kN[ok] / a.column_capacity_kN[ok])
    assert f'fill="{colour}"' in util and f'r="4" fill="{S.GRID_WALL}"' not in util
    assert f'r="4" fill="{S.GRID_WALL}"' in kinds
    assert page.png() != (page.colour_mode.__setattr__("value", "kinds") or page.png())


def test_optimize_table_counts_what_is_drawn_and_explains_abbreviations(page_b):
    app, editor, page = page_b
    page.optimize_button.click()
    app.wait(120)
    for stage in ("initial", "laid out"):
        page.stage.value = stage
        grid, _ = page.shown_grid()
        real = sum(not c.is_wall for c in grid.columns)
        assert f"<tr><td>0</td><td>{real}</td>" in page.metrics_table.value
    assert "RC real columns" in page.metrics_table.value and "WC wall columns" in page.metrics_table.value
    # at stage "initial" the table says what the header says of the same grid (it said "stable")
    page.stage.value = "initial"
    _, a = page.shown_grid()
    assert not a.feasible and f"{a.n_infeasible()} elements unstable" in page.summary.value
    assert f"<td>{a.n_infeasible()} unstable</td>" in page.metrics_table.value
    assert "real columns" in " ".join(m for _, m in app.messages)


class FakeFE:
    def __init__(self, building):
        self.ratios = {c.id: 1.3 for c in check_building(building).levels[0].grid.columns}
        self.ratio_by_id = dict(self.ratios)

    def to_dict(self):
        return {"levels": [{"index": 0, "columns": [{"id": k, "ratio": r} for k, r in self.ratios.items()],
                            "beams": []}]}


from lib.solvers.structural import check_building  # noqa: E402


def test_fe_check_runs_in_the_background_and_colours_by_its_ratio(page_b, monkeypatch):
    app, editor, page = page_b
    calls = []

    def fe_check(building, progress=None, cancel=None):
        calls.append(building)
        progress(0.5, "level 0")
        return FakeFE(building)

    module = types.ModuleType("lib.solvers.structural.fe")
    module.fe_check = fe_check
    monkeypatch.setitem(sys.modules, "lib.solvers.structural.fe", module)
    page.fe_button.click()
    app.wait(30)
    assert calls == [editor.building]
    assert page.colour_mode.value == "fe" and "FE/tributary" in page.legend.value
    assert "1.30" in " ".join(m for _, m in app.messages)
    circles = [p for p in S.overlay_prims(editor.building, editor.state.result, editor.state.view)
               if isinstance(p, draw.Circle)]
    assert circles and {p.fill for p in circles} == {S.fe_colour(1.3)}
    page.select("boundary")                 # a view change keeps it …
    assert editor.state.result.fe is not None
    editor.apply(editor.building.with_element(0, "rooms", Room("NEW", (12.0, 2.0, 16.0, 6.0))), "Add room NEW")
    assert editor.state.result.fe is None and "FE check of the plan before this change was discarded" in said(app)


def test_fe_check_missing_says_so_plainly(page_b, monkeypatch):
    app, editor, page = page_b
    monkeypatch.setitem(sys.modules, "lib.solvers.structural.fe", None)
    before = editor.building
    page.fe_button.click()
    assert app.messages[-1][0] == "error" and "FE check is not part of this installation" in said(app)
    assert editor.building is before


def test_project_parts_and_exports(page_b, monkeypatch, examples):
    app, editor, page = page_b
    assert page.project_keys == ("building",) and page.project_parts() == {"building": editor.building}
    page.set_project_parts({})
    assert page.project_parts()["building"] is editor.building
    page.set_project_parts({"building": examples["11_building_A"]})
    assert editor.building.name == examples["11_building_A"].name
    rows = page.exports()                          # lib.exchange itself
    assert [(label, name.rsplit(".", 1)[1], mime) for label, name, mime, _ in rows] == [
        ("DXF (CAD)", "dxf", "image/vnd.dxf"), ("IFC (BIM)", "ifc", "application/x-step")]
    dxf, ifc = rows[0][3](), rows[1][3]()
    assert b"SECTION" in dxf[:200] and b"ENTITIES" in dxf
    assert ifc.startswith(b"ISO-10303-21") and b"IFCWALL" in ifc.upper()
    monkeypatch.setitem(sys.modules, "lib.exchange", None)     # not installed: no entries, no error
    assert page.exports() == []


def test_a_new_document_cancels_a_running_optimization_and_never_shows_its_result(page_b, examples, monkeypatch):
    import threading
    import lib.widgets.structural_page as SP
    app, editor, page = page_b
    started, stopped = threading.Event(), []

    def optimize_building(building, cancel=None, **kw):      # runs until told to stop (at most 30 s)
        started.set()
        deadline = time.monotonic() + 30
        while not cancel.is_set() and time.monotonic() < deadline:
            time.sleep(0.01)
        stopped.append(cancel.is_set())
        return None                    # never shown: the plan it ran for is gone

    monkeypatch.setattr(SP, "optimize_building", optimize_building)
    page.optimize_button.click()
    assert started.wait(10)
    page.set_document(examples["11_building_A"])
    app.wait(60)
    assert stopped == [True]                                      # the old plan's run was told to stop
    assert page.optimized is None and editor.building.name == examples["11_building_A"].name
    assert any("was discarded" in m for _, m in app.messages[-3:])


def test_stabilizing_weak_walls_adds_nothing_and_says_what_would_stand():
    """Weak walls on three storeys: the solver adds nothing and names the wall strength that
    would work; the tab shows that sentence and draws no added member."""
    app, editor, page = make(Building.from_json((EXAMPLES[0].parent / "15_weak_walls.json").read_text()))
    page.optimize_button.click()
    app.wait(180)
    result = page.optimized
    assert result is not None and result.status == "unstable" and result.reason
    said = [m for level, m in app.messages if level in ("info", "error")][-1]
    assert result.reason in said and "C_wall" in said
    assert result.reason in page.metrics_table.value.replace("&#x27;", "'") or "C_wall" in page.metrics_table.value
    assert all(v == 0 for v in result.totals.values() if isinstance(v, int))
    # nothing to write into the plan: Accept is not offered, Discard goes back
    assert page.accept_button.disabled and not page.discard_button.disabled
    assert "Accept writes them" not in said and "leaves the plan as it is" in said


def test_side_panels_are_built_when_first_shown_and_show_the_document(examples):
    """Only the Element panel exists at start; a panel shown later is built then, from the state:
    materials of a document opened before it was ever shown, the rules broken, no undo step."""
    app, editor, page = make(examples["14_building_D"])
    assert set(page.panels) == {"element"}
    assert not any(page.built(a) for a in ("preset", "rules_list", "optimize_button", "fe_button"))
    page.set_document(examples["11_building_A"])
    steps, opened = len(editor.history), editor.building       # opening is one undo step (and its adjustment)
    a = examples["11_building_A"].materials
    editor.update_view(panel="materials")
    assert page.built("preset") and page.panel_box.children == (page.panels["materials"],)
    assert field_values(page) == {k: getattr(a, k) for k in page.mat_fields}
    assert page.preset.value == (E.shown_preset(a) or "custom")
    assert len(editor.history) == steps and editor.building is opened      # building the panel edited nothing
    page.mat_fields["C_wall_kN_m2"].number = 333.0         # its fields edit the document
    assert editor.building.materials.C_wall_kN_m2 == 333.0
    editor.update_view(panel="rules")
    broken = check_building(editor.building).violations
    assert len(page.rules_list.options) == max(1, len(broken))
    editor.update_view(panel="stabilize")
    assert page.accept_button.disabled and page.stage.layout.display == "none"


# ---- why an element fails: its load explained (issue 16 §3) -----------------------------------------
import re  # noqa: E402

import ipywidgets as W  # noqa: E402

WEAK = next(p for p in (EXAMPLES[0].parent).glob("15_weak_walls.json"))


def click(view, x_m, y_m):
    x, y = view.transform.to_screen(x_m, y_m)
    view.simulate("mouse_down", x, y)
    view.simulate("mouse_up", x, y)


def test_clicking_a_red_wall_explains_its_load():
    """The weak-walls example's ground-floor west wall (x = 0, y 0–5) carries 469 kN of 375: its
    own slab's 6.25 m² triangle area (the 5 × 5 m room, 45° rule) and the wall above, whose own
    6.25 m² came down to it (§4.4's ω_I): 12.5 m² × 25 kN/m² = 312.5 kN."""
    app, editor, page = make(Building.from_json(WEAK.read_text()))
    grid, a = page.shown_grid()
    k = next(i for i, b in enumerate(grid.beams) if (b.x0, b.y0, b.x1, b.y1) == (0, 0, 0, 5))
    assert not a.beam_feasible[k]
    click(editor.view, 0.0, 2.5)
    v = editor.state.view
    assert v.explained == grid.beams[k].id and v.panel == "load" and page.panel_picker.value == "load"
    text = page.load_html.value
    parts = [float(x) for x in re.findall(r"class='archistat-part-kN'[^>]*>([-0-9.]+)<", text)]
    shown = float(re.search(r"class='archistat-load-kN'>([-0-9.]+)<", text).group(1))
    assert parts == [156.3, 312.5] and sum(parts) == pytest.approx(shown) == pytest.approx(468.8)
    assert abs(shown - a.beam_load_kN[k]) <= 0.05 + 1e-9
    assert "eq. (6)" in text and "Ω = l · T_wall · C_wall" in text and "unstable" in text
    assert "W1: wall" in text and "Path to the ground" in text and "→ ground" in text
    # on the plan: its slab area shaded with m² and kN, the wall above named on this level
    prims = S.overlay_prims(editor.building, editor.state.result, editor.state.view)
    shaded = [p for p in prims if isinstance(p, draw.Poly) and p.fill == S.EXPLAIN_SLAB]
    assert len(shaded) == 1 and {pt[0] for pt in shaded[0].points} == {0.0, 2.5}     # the triangle to x = 2.5
    labels = [p.text for p in prims if isinstance(p, draw.Text)]
    assert "6.25 m², 156.3 kN" in labels and any(t.startswith("from W1: wall b") for t in labels)
    assert "↓ the ground" in labels
    # an edit builds a new grid: the explanation goes with the old one
    editor.apply(E.set_material(editor.building, "C_wall_kN_m2", 500.0), "Set C_wall")
    assert editor.state.view.explained is None and "Click a column or beam" in page.load_html.value


def test_clicking_a_wall_column_explains_beta_in_words():
    b = Building(levels=(Level("L0", 3.0, (0.0, 0.0, 8.0, 5.0), beams=(Beam("B1", 4.0, 0.0, 4.0, 5.0),)),))
    app, editor, page = make(b)
    click(editor.view, 4.0, 0.0)
    exp = S.explanation(editor.state.result, editor.state.view)
    assert exp["kind"] == "wall_column" and [p["kind"] for p in exp["parts"]] == ["beam"]
    assert editor.selected == "B1" and editor.state.view.panel == "element"     # the stored beam was aimed at
    editor.update_view(panel="load")
    text = page.load_html.value
    assert "eq. (7–8)" in text and "β = (1 + 0.3 a_l/h_c)(1.5 − 1.1 A_b/A_cf)" in text
    assert "enhancement factor" in text
    # the hover readout says what β is, not only its value (it read "β = 1.25" unexplained)
    grid, _ = page.shown_grid()
    i = next(i for i, c in enumerate(grid.columns) if (c.x, c.y) == (4.0, 0.0))
    editor.update_view(target=("column", i))
    assert re.search(r"β = \d\.\d\d: the wall spreads the beam&#x27;s concentrated load, taking β × C_conc",
                     page.info.value)
    assert "β how much more than its plain strength" in __import__("lib.widgets.structural_page",
                                                                   fromlist=["x"]).ABBREVIATIONS


def test_dark_wall_lines_are_in_the_legend_and_a_partition_says_so_on_hover():
    """A room side that stands on one level only is a partition: no wall beam, no load (§4.3)."""
    b = Building(levels=(Level("L0", 3.0, (0, 0, 10, 8), rooms=(Room("R", (0, 0, 5, 8)),)),
                         Level("L1", 3.0, (0, 0, 10, 8))))
    app, editor, page = make(b)
    assert S.PLAN_WALL_WORDS in page.legend.value
    move(editor.view, *editor.view.transform.to_screen(5.0, 6.0))     # R's east side, far from any column
    assert editor.state.view.hover == "R" and editor.state.view.hover_side == "east"
    assert "a partition" in page.info.value and "east side of room R" in page.info.value
    move(editor.view, *editor.view.transform.to_screen(10.0, 6.5))     # the boundary: its wall beam is drawn
    assert editor.state.view.target is not None and "Wall beam" in page.info.value


def test_replacing_the_document_is_one_undoable_step(examples):
    app, editor, page = make(examples["11_building_A"])
    drawn = editor.building.with_element(0, "rooms", Room("MINE", (1.0, 1.0, 3.0, 3.0)))
    editor.apply(drawn, "Add room MINE")
    mine = editor.building
    page.set_document(examples["14_building_D"], "Opened 14_building_D.json")
    assert len(editor.building.levels) == 4 and not editor.undo_button.disabled
    editor.undo()             # one step, whatever the consistency check adjusted on opening
    assert editor.building == mine and "Undid: Opened 14_building_D.json" in said(app)
    assert editor.view.transform.to_screen(0, 0) is not None
    editor.undo()             # and on, through the plan's own history
    assert editor.building.find("MINE") is None
    editor.redo()
    editor.redo()
    assert len(editor.building.levels) == 4
    # a document the consistency check adjusts on opening (a 9 m room cut under 8 m): still one step
    shown = editor.building
    odd = Building(levels=(Level("L0", 3.0, (0, 0, 20, 10), rooms=(Room("R1", (0, 0, 9.0, 5.0)),)),))
    page.set_document(odd, "Opened odd.json")
    assert editor.building.levels[0].rooms[0].rect == (0, 0, 7.95, 5.0) and "R1" in said(app)
    editor.undo()
    assert editor.building is shown


def test_a_refusal_clears_the_last_adjustment_s_note():
    b = Building(levels=(Level("L0", 3.0, (0, 0, 20, 10)),))
    app, editor, page = make(b)
    editor.apply(b.with_element(0, "rooms", Room("R1", (0, 0, 9.0, 5.0))), "Add room R1")
    assert "Consistency check" in page.summary.value
    editor.apply(editor.building.with_element(0, "rooms", Room("R2", (30.0, 0.0, 34.0, 4.0))), "Add room R2")
    assert "R2" in said(app) and editor.building.find("R2") is None           # refused
    assert "Consistency check" not in page.summary.value and "resized" not in page.summary.value


def test_number_fields_are_text_inputs_the_wheel_cannot_step(page_b):
    """Chromium steps a focused <input type="number"> on the wheel (11 became 11.1); the fields
    are text inputs, read when committed, and a text that is no number is refused in words."""
    app, editor, page = page_b
    editor.select("boundary")
    fields = [*editor.prop_rect, editor.prop_height, editor.prop_offset, editor.prop_width, editor.prop_oheight,
              editor.prop_sill, editor.prop_landing, *page.mat_fields.values(), page.time_limit]
    assert all(f._view_name == "TextView" and not isinstance(f, (W.FloatText, W.BoundedFloatText)) for f in fields)
    before = editor.building
    editor.prop_rect[2].value = "abc"
    assert editor.building is before and "x1 (m) needs a number, not “abc”" in said(app)
    assert editor.prop_rect[2].number == before.levels[0].boundary[2]       # the field shows the plan again
    page.mat_fields["C_col_kN"].value = "0"
    assert "between 1 and 1e+06" in said(app) and editor.building.materials == before.materials


def test_a_window_clicked_stays_editable_and_its_lintel_is_explained(page_b):
    """A click on an opening selects it and keeps the Element panel (its fields); the lintel under
    it is the member explained when the Load panel is opened."""
    app, editor, page = page_b
    lv = editor.building.levels[0]
    op = next(o for o in lv.openings if o.host == "boundary")
    (ax, ay), (bx, by) = op.segment(lv.host_rect(op.host))
    click(editor.view, (ax + bx) / 2, (ay + by) / 2)
    v = editor.state.view
    assert editor.selected == op.id and v.panel == "element"
    grid, _ = page.shown_grid()
    assert next(b for b in grid.beams if b.id == v.explained).origin == "lintel"


def test_the_3d_view_is_built_on_first_use_and_shares_the_selection():
    """Issue 17 §3: the whole building in 3D in the canvas's place, coloured as the plan, its
    geometry sent once, a click in 3D selecting in the plan and the plan's selection tinted in 3D."""
    b = Building.from_json(DEFAULT_EXAMPLE.read_text())
    app, editor, page = make(b)
    assert not page.built("view3d")                # the first page carries no 3D view
    page.three_d_button.value = True
    assert editor.state.view.three_d and editor.main_row.children[0] is page.view3d_box
    view = page.view3d
    assert view.sent_geometry == 1
    levels = {p.level for p in view.mesh.parts}
    assert levels == set(range(len(b.levels)))     # every storey, stacked
    page.colour_mode.value = "utilisation"         # colours only: the geometry stays in the browser
    assert view.sent_geometry == 1 and view.sent_colours >= 1
    m = view.mesh
    k = next(i for i, p in enumerate(m.parts) if p.kind == "column" and p.grid is not None and p.level == 1)
    tri = next(t for t in range(m.n_triangles) if m.part_of_triangle(t) is m.parts[k])
    view.pick_triangle(tri)                        # a click in 3D …
    v = editor.state.view
    assert v.explained == m.parts[k].id and v.level == 1 and v.panel == "load"   # … explains it in the plan
    assert view.selected == (m.parts[k].id, 1, None)            # tinted in 3D, on its storey only
    assert len(s3.selected_parts(view.mesh, *view.selected)) == 1
    assert "archistat-load-kN" in page.load_html.value
    room = b.levels[0].rooms[0].id
    editor.select(room)                            # a selection in the plan is tinted in 3D
    assert view.selected == (room, 0, None) and view.sent_geometry == 1
    other = Building.from_json((DEFAULT_EXAMPLE.parent / "01_house_one_storey.json").read_text())
    editor.set_building(other, "Open the one-storey house")      # the 3D view follows the document
    assert editor.state.view.three_d and view.sent_geometry == 2
    assert {p.level for p in view.mesh.parts} == {0}
    page.three_d_button.value = False
    assert editor.main_row.children[0] is editor.view.widget


def test_the_3d_view_gives_a_png_when_the_browser_sends_it():
    import base64
    b = Building.from_json(DEFAULT_EXAMPLE.read_text())
    app, editor, page = make(b)
    page.three_d_button.value = True
    asked = []
    page.view3d.plot.fetch_screenshot = lambda only_canvas=False: asked.append(only_canvas)
    page.png_3d_link.value = "old"
    page.request_3d_png()
    assert asked == [True] and page.png_3d_link.value == ""
    png = page.png()                                # any real PNG, as the browser's canvas would send
    page.view3d.plot.screenshot = base64.b64encode(png).decode()      # the browser's answer
    link = page.png_3d_link.value
    assert "download='two_storey_house_3d.png'" in link
    assert base64.b64decode(link.split("base64,", 1)[1].split("'", 1)[0]) == png
    assert app.page_messages(page)[-1][1].startswith("PNG of the 3D view ready")
    page.request_3d_png()
    page.view3d.plot.screenshot = base64.b64encode(b"not a picture").decode()
    level, text = app.page_messages(page)[-1]
    assert level == "error" and "sent no PNG" in text and page.png_3d_link.value == ""
