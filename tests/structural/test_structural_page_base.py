"""The Structure tab on the page base: one state, one commit path, one render per change, undo
through the base's history, and every setting a person makes kept in the state, so that
``view_settings`` and the project bring them back on a new page (a reload)."""
import json
import time

import pytest

import lib.widgets.structural_page as SP
from lib.model import Building, Room
from lib.views.interaction import ViewTransform
from lib.widgets.app import App
from lib.widgets.page import FakeApp
from lib.widgets.plan_page import DEFAULT_EXAMPLE
from lib.widgets.structural_page import StructurePage


def house() -> Building:
    return Building.from_json(DEFAULT_EXAMPLE.read_text())


def counted(page) -> list:
    """Record every render of ``page`` (the states it was given), still rendering them."""
    renders = []
    draw = page.render

    def render(state):
        renders.append(state)
        draw(state)
    page.render = render
    return renders


def drag(view, a_m, b_m, steps=4):
    t = view.transform
    (ax, ay), (bx, by) = t.to_screen(*a_m), t.to_screen(*b_m)
    view.simulate("mouse_down", ax, ay)
    for k in range(1, steps + 1):
        time.sleep(0.02)
        view.simulate("mouse_move", ax + (bx - ax) * k / steps, ay + (by - ay) * k / steps)
    view.simulate("mouse_up", bx, by)


def test_an_edit_is_one_commit_and_one_render_and_undo_redo_walk_the_base_history():
    app = FakeApp()
    page = StructurePage(app, house())
    start = page.state
    renders = counted(page)
    b = page.building
    assert page.apply(b.with_element(0, "rooms", Room("NEW", (1.0, 1.0, 2.0, 2.0))), "Add room NEW")
    assert len(renders) == 1 and renders[0] is page.state            # one change, one render, of the new state
    assert page.history == [start] and page.future == []             # the base's list of past states
    assert page.state.label == "Add room NEW" and not page.undo_button.disabled
    edited = page.state
    page.undo()
    assert len(renders) == 2 and page.building is start.building     # the past state comes back whole
    assert page.future == [edited] and page.history == [] and page.redo_button.disabled is False
    assert app.page_messages(page)[-2:] == [("changed", "Structure"), ("info", "Undid: Add room NEW")]
    page.redo()
    assert len(renders) == 3 and page.building is edited.building and page.history[-1].building is start.building
    assert page.can_undo()


def test_a_view_change_is_no_undo_step_and_a_refused_edit_changes_nothing():
    app = FakeApp()
    page = StructurePage(app, house())
    renders = counted(page)
    page.colour_mode.value = "utilisation"
    assert len(renders) == 1 and page.state.view.colour == "utilisation" and page.history == []
    before = page.state
    b = page.building
    assert not page.apply(b.with_element(0, "rooms", Room("OUT", (30.0, 0.0, 34.0, 4.0))), "Add room OUT")
    assert page.building is before.building and page.history == [] and len(renders) == 2
    level, text = app.page_messages(page)[-1]
    assert level == "error" and "OUT" in text


def test_a_drag_renders_once_per_handled_move_and_commits_once_on_release():
    page = StructurePage(FakeApp(), Building.from_json(
        (DEFAULT_EXAMPLE.parent / "01_house_one_storey.json").read_text()))
    renders = counted(page)
    r3 = page.building.find("R3")[2].rect
    drag(page.view, (2, 7), (2.5, 7), steps=3)          # R3 half a metre east
    previews = [s for s in renders if s.preview is not None]
    assert len(previews) == len(renders) - 1 >= 1     # a preview per move, then the one commit
    assert renders[-1].preview is None and renders[-1] is page.state
    moved = (page.history[1:] + [page.state])[0]      # the move (the rules may adjust it in a step of their own)
    assert moved.label == "Move R3" and page.history[0].building.find("R3")[2].rect == r3
    assert moved.building.find("R3")[2].rect[0] == pytest.approx(r3[0] + 0.5, abs=0.051)


def _set_everything(page):
    """Every setting a person makes on the tab, through its widgets and the canvas."""
    page.colour_mode.value = "utilisation"
    page.show_grid.value = False
    page.level_picker.value = 1
    page.panel_picker.value = "stabilize"
    page.global_mode.value = True
    page.time_limit.value = "12.5"
    view = page.view
    view.simulate("mouse_move", 300, 200)
    view.layer("interaction")._handle_custom_msg({"event": "mouse_wheel", "x": 0, "y": -300}, [])   # zoom in
    return page.state.view


def test_the_options_are_in_the_state_and_the_run_reads_them_there(monkeypatch):
    """"All floors together" and the time limit were read back from their widgets; now the run
    takes them from the state, and a time limit that is no number is refused in words."""
    app = FakeApp()
    page = StructurePage(app, house())
    seen = []
    monkeypatch.setattr(SP, "optimize_building", lambda building, **kw: seen.append(kw) or None)
    page.global_mode.value = True
    page.time_limit.value = "12.5"
    assert page.state.view.all_floors is True and page.state.view.time_limit_s == 12.5
    page.time_limit.value = "abc"
    assert "Time limit (s) needs a number" in app.page_messages(page)[-1][1]
    assert page.state.view.time_limit_s == 12.5 and page.time_limit.value == "12.5"   # the field shows the state
    page.time_limit.value = "9999"
    assert "between 1 and 600" in app.page_messages(page)[-1][1] and page.time_limit.number == 12.5
    page.start_optimize()
    app.wait(30)
    assert seen and seen[0]["global_mode"] is True and seen[0]["time_limit_s"] == 12.5


def test_every_setting_survives_view_settings_on_a_new_page():
    page = StructurePage(FakeApp(), house())
    fitted = page.view.transform
    shown = _set_everything(page)
    assert shown.transform.scale_px_per_m > fitted.scale_px_per_m * 1.3
    settings = json.loads(json.dumps(page.view_settings()))         # what the browser keeps: plain JSON
    again = StructurePage(FakeApp(), house())
    assert again.state.view.transform == fitted                      # a new page is fitted …
    again.set_view_settings(settings)                                # … until its settings come back
    v = again.state.view
    for key in ("level", "colour", "show_grid", "panel", "all_floors", "time_limit_s"):
        assert getattr(v, key) == getattr(shown, key), key
    assert v.transform == pytest.approx(shown.transform)
    assert again.view.transform == v.transform and again.colour_mode.value == "utilisation"
    assert again.global_mode.value is True and again.time_limit.number == 12.5
    assert again.level_picker.value == 1 and again.show_grid.value is False
    assert again.history == []                                       # a view is no undo step


def test_the_3d_toggle_survives_view_settings():
    page = StructurePage(FakeApp(), house())
    page.three_d_button.value = True
    again = StructurePage(FakeApp(), house())
    again.set_view_settings(json.loads(json.dumps(page.view_settings())))
    assert again.state.view.three_d and again.three_d_button.value is True
    assert again.main_row.children[0] is again.view3d_box


def test_bad_view_settings_from_the_browser_are_skipped_one_by_one():
    page = StructurePage(FakeApp(), house())
    before = page.state.view
    page.set_view_settings({"level": 7, "colour": "rainbow", "show_grid": "no", "panel": "secret",
                            "time_limit_s": float("nan"), "all_floors": 1,
                            "zoom": {"scale_px_per_m": -3, "tx_px": 0, "ty_px": 0}})
    assert page.state.view == before
    page.set_view_settings({"zoom": {"scale_px_per_m": "x"}, "colour": "fe"})
    assert page.state.view.colour == "fe" and page.state.view.transform == before.transform


def test_the_settings_and_the_plan_come_back_through_the_project_and_the_browser_s_views():
    """A reload: the project file (the plan) and the views the browser kept open a new app."""
    app = App()
    page = app.page(0)
    b = page.building
    page.apply(b.with_element(0, "rooms", Room("MINE", (1.0, 1.0, 3.0, 3.0))), "Add room MINE")
    shown = _set_everything(page)
    text = app.project().to_json()
    views = json.dumps({p.title: p.view_settings() for p in app.pages if p.view_settings()})
    again = App()
    again.restore_text(text, views=views)
    p = again.page(0)
    assert p.building.find("MINE") is not None
    v = p.state.view
    for key in ("level", "colour", "show_grid", "panel", "all_floors", "time_limit_s"):
        assert getattr(v, key) == getattr(shown, key), key
    assert v.transform == pytest.approx(shown.transform) and p.view.transform == v.transform


def test_undo_keeps_the_zoom_and_an_undo_across_an_opening_fits_the_plan_it_brings_back():
    page = StructurePage(FakeApp(), house())
    page.view.zoom(2.0)
    zoomed = page.state.view.transform
    b = page.building
    page.apply(b.with_element(0, "rooms", Room("MINE", (1.0, 1.0, 3.0, 3.0))), "Add room MINE")
    page.undo()
    assert page.state.view.transform == zoomed                      # Undo brings back the plan, not the zoom
    one = Building.from_json((DEFAULT_EXAMPLE.parent / "01_house_one_storey.json").read_text())
    page.set_document(one)
    assert page.state.view.transform == page.fitted(page.building)  # a new plan is fitted
    page.undo()
    assert page.building is b and page.state.view.transform == page.fitted(b)
    assert page.state.view.transform != zoomed
    assert isinstance(page.state.view.transform, ViewTransform)
