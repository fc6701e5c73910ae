"""The Structure tab driven like a browser would: mouse messages to the canvas, button clicks."""
import time

import pytest

from lib.model import Building, Level, Room, Stair
from lib.widgets.page import FakeApp
from lib.widgets.plan_editor import PlanEditor
from lib.widgets.structural_page import StructurePage, utilisation_colour

from structural_helpers import EXAMPLES


def make(building):
    app = FakeApp()
    editor = PlanEditor(building, app.status, app.error)
    return app, editor, StructurePage(app, editor)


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
    assert page.mat_fields["C_col_kN"].value == 20000.0
    page.mat_fields["C_ceil_kN_m2"].value = 12.5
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
    page.accept_button.click()
    assert "accepted" in app.last and page.optimized is None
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
    editor.undo()                                                  # one undo step takes them out
    assert editor.building == before and not page.check.levels[0].feasible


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
    assert "stabilization waiting for Accept of the plan before this change was discarded" in app.last
    page.accept()
    assert editor.building.find("NEW") is not None and editor.building.levels[0].columns == ()


def test_switching_level_updates_the_summary(examples):
    app, editor, page = make(examples["14_building_D"])
    assert "Level 0" in page.summary.value
    editor.level_picker.value = 3
    assert "Level 3" in page.summary.value
    page.mat_fields["C_col_kN"].value = 1234.0
    assert all(lv.C_col_kN is None for lv in editor.building.levels)
    lv = page.check.levels[0]
    real = [k for k, c in enumerate(lv.grid.columns) if not c.is_wall]
    assert real and all(lv.analysis.column_capacity_kN[k] == 1234.0 for k in real)
