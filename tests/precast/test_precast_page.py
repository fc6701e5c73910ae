"""The Precast tab driven by simulated mouse messages and button clicks (no browser)."""
import pytest

from lib.model import Building, Program
from lib.solvers.precast import wall_segments
from lib.widgets.page import FakeApp
from lib.widgets.precast_page import EXAMPLES_DIR, PrecastPage


@pytest.fixture
def page():
    app = FakeApp()
    p = PrecastPage(app)
    p.generate()
    app.wait()
    assert p.result is not None, app.messages
    return p


def _px(page, x, y):
    return page.view.transform.to_screen(x, y)


def test_generate_shows_a_layout_and_cut_counts(page):
    assert not [m for m in page.app.messages if m[0] == "error"], page.app.messages
    assert "Cut panels" in page.info.value and "with the walls as drawn" in page.info.value
    assert page.result.casting.cuts_optimized <= page.result.casting.cuts_direct
    assert page.view.redraw_count > 0


def test_drag_a_wall_moves_it(page):
    from lib.solvers.precast import apply_wall_move
    lay = page.result.layout

    def admissible(w):
        try:
            apply_wall_move(lay, w, 0.5)
            return True
        except ValueError:
            return False

    w = max((w for w in wall_segments(lay, 0) if not w.is_exterior and admissible(w)), key=lambda w: w.length_m)
    mx, my = (w.x0 + w.x1) / 2, (w.y0 + w.y1) / 2
    dx, dy = (0, 0.5) if w.is_horizontal else (0.5, 0)
    gain = lay.rooms[w.left]
    page.view.simulate("mouse_down", *_px(page, mx, my))
    page.view.simulate("mouse_move", *_px(page, mx + dx / 2, my + dy / 2))
    import time
    time.sleep(0.05)
    page.view.simulate("mouse_move", *_px(page, mx + dx, my + dy))
    page.view.simulate("mouse_up", *_px(page, mx + dx, my + dy))
    page.app.wait()
    assert page.result.layout is not lay, page.app.messages
    new_target = page.result.layout.room(gain.name).target_m2
    assert new_target == pytest.approx(gain.target_m2 + 0.5 * w.length_m, abs=1e-6)
    assert page.history


def test_a_drag_too_far_is_refused_and_changes_nothing(page):
    lay = page.result.layout
    w = max((w for w in wall_segments(lay, 0) if not w.is_exterior), key=lambda w: w.length_m)
    mx, my = (w.x0 + w.x1) / 2, (w.y0 + w.y1) / 2
    with pytest.raises(ValueError):
        page.move_wall_at(0, mx, my, 40.0)
    assert page.result.layout is lay


def test_click_two_rooms_swaps_them(page):
    lay = page.result.layout
    a, b = lay.room("bedroom1"), lay.room("bedroom2")
    for r in (a, b):
        x0, y0, x1, y1 = r.rect
        page.view.simulate("mouse_down", *_px(page, (x0 + x1) / 2, (y0 + y1) / 2))
        page.view.simulate("mouse_up", *_px(page, (x0 + x1) / 2, (y0 + y1) / 2))
    page.app.wait()
    assert page.result.start.room("bedroom1").parts == b.parts
    assert page.result.layout.room("bedroom1").target_m2 == a.target_m2
    page.undo_button.click()
    assert page.result.layout is lay


def test_graph_click_toggles_a_connection(page):
    pos = page.graph_positions()
    before = set(map(frozenset, page.program.adjacency))
    for name in ("bath", "kitchen"):
        px, py = page.graph.transform.to_screen(*pos[name])
        page.graph.simulate("mouse_down", px, py)
        page.graph.simulate("mouse_up", px, py)
    after = set(map(frozenset, page.program.adjacency))
    assert after ^ before == {frozenset(("bath", "kitchen"))}


def test_each_action_is_one_change_and_one_render(page):
    """Picking a room, linking it, a wall move and an undo are one commit each, drawn once (the link
    was two: the pick dropped, then the edit)."""
    renders = []
    render = page.render
    page.render = lambda s: (renders.append(s), render(s))
    pos = page.graph_positions()
    for name in ("bath", "kitchen"):
        px, py = page.graph.transform.to_screen(*pos[name])
        page.graph.simulate("mouse_down", px, py)
        page.graph.simulate("mouse_up", px, py)
    assert len(renders) == 2 and renders[-1].view.graph_pick is None
    assert frozenset(("bath", "kitchen")) in set(map(frozenset, renders[-1].program.adjacency)) ^ set(
        map(frozenset, renders[0].program.adjacency))
    page.undo()
    assert len(renders) == 3
    lay = page.result.layout
    w = _admissible_inner_wall(lay, 0.3)
    page.move_wall(lay, w, 0.3)
    assert len(renders) == 4 and renders[-1].pending is not None and renders[-1].busy == "Move wall"
    page.app.wait()
    assert len(renders) == 5 and renders[-1].pending is None and renders[-1].busy == ""


def test_room_table_edits_the_program(page):
    row = page.rooms_box.children[0]
    row.children[2].value = 30.0
    assert page.program.rooms[0].area_m2 == 30.0
    page.add_room_button.click()
    assert len(page.program.rooms) == len(page.rooms_box.children)
    row = page.rooms_box.children[0]
    old = page.program.rooms[0].name
    row.children[0].value = "lounge"
    assert page.program.rooms[0].name == "lounge"
    assert all(old not in pair for pair in page.program.adjacency)


def test_bad_panel_text_is_refused_in_plain_words(page):
    page.panels.value = "0.6, wide"
    assert page.app.messages[-1][0] == "error" and "panel widths" in page.app.messages[-1][1]
    assert page.program.panels_m == (0.6, 0.9, 1.2)


def test_set_document_refuses_a_program_that_does_not_fit(page):
    bad = Program.from_json('{"schema": 1, "type": "program", "outline_m": [4, 4], "rooms": '
                            '[{"name": "a", "area_m2": 40}]}')
    from lib.model import DocumentError
    with pytest.raises(DocumentError):
        page.set_document(bad)
    assert page.program.rooms[0].name == "living"


def test_examples_open_and_send_to_structure(page):
    names = [n for n, _ in page.examples()]
    assert len(names) == 5
    path = EXAMPLES_DIR / "03_two_storey_house.json"
    page.set_document(Program.from_json(path.read_text()))
    page.app.wait()
    assert page.storey_buttons.options[-1][1] == 1
    page.storey_buttons.value = 1
    for mode in ("Casting", "3D", "Steps", "Layout"):
        page.mode.value = mode
        if mode == "Casting":
            page.which.value = "Direct"
            assert page.state.layout is page.result.regeneration.layout
            assert page.svg().count('fill="#d62828"') == sum(p.is_cut for p in page.result.casting.pieces_direct
                                                             if p.storey == 1)
            page.which.value = "Optimized"
        if mode == "Steps":
            labels = []
            for k in range(page.step.max + 1):
                page.step.value = k
                labels.append(page.step_label.value)
            assert labels[0] == "before the optimization" and labels[-1] == "overlaps merged"
    assert not [m for m in page.app.messages if m[0] == "error"], page.app.messages
    page.send_button.click()
    assert isinstance(page.app.sent[-1], Building) and len(page.app.sent[-1].levels) == 2
    assert page.svg().startswith("<svg")


def test_variations_side_by_side(page):
    page.variations_button.click()
    page.app.wait(120)
    assert len(page.variations_box.children) >= 2, page.app.messages
    page.variations_box.children[1].children[-1].click()
    assert page.result is page.variations[1]


def test_first_view_shows_the_default_layout_without_generate():
    app = FakeApp()
    p = PrecastPage(app)
    assert p.result is not None and not [m for m in app.messages if m[0] == "error"], app.messages
    assert p.result.layout.program == p.program
    assert "Cut panels" in p.info.value and p.view.redraw_count > 0
    assert p.result.casting.panels and sum(p.result.casting.panels) > 0
    for mode in ("Casting", "3D"):
        p.mode.value = mode
        assert not [m for m in app.messages if m[0] == "error"], app.messages
    assert p.send_button.disabled is False


def test_saved_layout_reopens_the_same_layout(page, programs):
    """The project's "layout" part (what the header's Save writes) shows the same rooms again."""
    page.set_document(programs["04_office_floor"])
    page.app.wait()
    parts = page.project_parts()
    assert set(parts) == {"program", "layout"}
    assert parts["program"] == page.program and parts["layout"] is page.result.layout
    before = page.result.layout
    other = PrecastPage(FakeApp())
    assert other.program != page.program
    other.set_project_parts(parts)
    other.app.wait()
    assert other.program == page.program
    assert [r.parts for r in other.result.layout.rooms] == [r.parts for r in before.rooms]
    # The saved walls are already the optimized ones; casting them again runs the traverse from
    # there, which need not land on the same count. What holds: it never does worse than casting
    # them directly, and reopening is deterministic.
    again = other.result.casting
    assert again.cuts_optimized <= again.cuts_direct
    third = PrecastPage(FakeApp())
    third.open_layout(page.layout_json())
    third.app.wait()
    assert third.result.casting.cuts_optimized == again.cuts_optimized


def test_a_bad_layout_is_refused_and_the_layout_stays(page):
    before = page.result
    with pytest.raises(Exception) as err:
        page.open_layout('{"rooms": []}')
    page.app.wait()
    assert page.result is before
    assert "program" in str(err.value)


def test_impossible_connections_are_explained_on_the_page(page):
    from lib.model import ProgramRoom
    k33 = Program(rooms=tuple(ProgramRoom(n, 10.0) for n in "abcdef"),
                  adjacency=tuple((a, b) for a in "abc" for b in "def"), outline_m=(10.0, 6.0))
    page.set_document(k33)
    page.app.wait()
    assert len(page.result.missing_adjacencies) == 1
    assert "cannot all be met" in page.info.value


# ---- one state, one render: the findings of the app review --------------------------------------

def _admissible_inner_wall(lay, offset=0.5):
    from lib.solvers.precast import apply_wall_move

    def ok(w):
        try:
            apply_wall_move(lay, w, offset)
            return True
        except ValueError:
            return False
    return max((w for w in wall_segments(lay, 0) if not w.is_exterior and ok(w)), key=lambda w: w.length_m)


def _drag_wall(page, w, offset):
    import time
    mx, my = (w.x0 + w.x1) / 2, (w.y0 + w.y1) / 2
    dx, dy = (0, offset) if w.is_horizontal else (offset, 0)
    page.view.simulate("mouse_down", *_px(page, mx, my))
    page.view.simulate("mouse_move", *_px(page, mx + dx / 2, my + dy / 2))
    time.sleep(0.05)
    page.view.simulate("mouse_move", *_px(page, mx + dx, my + dy))
    page.view.simulate("mouse_up", *_px(page, mx + dx, my + dy))


def _row(page, name):
    i = [r.name for r in page.program.rooms].index(name)
    return page.rooms_box.children[i].children


def _plan_label(page, name):
    """The area label the plan draws under a room's name (the Text right after it)."""
    from lib.views.draw import Text
    texts = [p for p in page.scene() if isinstance(p, Text)]
    k = next(k for k, t in enumerate(texts) if t.text == name)
    return texts[k + 1].text


def test_room_list_area_equals_the_plan_after_a_drag(page):
    """Finding 8: the room list said 20 m² where the plan's target said 22 after a drag."""
    lay = page.result.layout
    w = _admissible_inner_wall(lay)
    gain = lay.rooms[w.left]
    before = page.view.redraw_count
    _drag_wall(page, w, 0.5)
    # mouse-up alone redraws the moved walls (the optimization follows in the background)
    assert page.view.redraw_count > before
    assert page.state.pending is not None or page.state.result.layout is not lay
    page.app.wait()
    placed = page.result.layout.room(gain.name)
    name, kind, area, storey, in_plan, _ = _row(page, gain.name)
    assert area.value == pytest.approx(gain.target_m2 + 0.5 * w.length_m, abs=0.01)  # the target followed
    assert page.program.room(gain.name).area_m2 == pytest.approx(placed.target_m2, abs=0.01)
    assert f"{placed.area_m2:.1f} m²" in in_plan.value
    assert _plan_label(page, gain.name) == f"{placed.area_m2:.1f} m²"
    assert any("Moved the wall" in m and gain.name in m for _, m in page.app.messages)


def test_a_refused_drag_says_where_the_wall_stays(page):
    lay = page.result.layout
    w = max((w for w in wall_segments(lay, 0) if not w.is_exterior), key=lambda w: w.length_m)
    _drag_wall(page, w, 30.0)
    page.app.wait()
    assert page.result.layout is lay and page.state.pending is None
    level, text = [m for m in page.app.messages if m[0] != "changed"][-1]
    assert level == "error" and "the wall stays at" in text and " m" in text


def test_the_header_save_holds_the_layout_and_the_tab_has_no_link_of_its_own(page):
    """Finding 10: Save kept the Program but not the layout, which had its own download link."""
    import ipywidgets as W
    parts = page.project_parts()
    assert set(parts) == {"program", "layout"} and parts["layout"] is page.result.layout
    assert page.project_keys == ("program", "layout")
    assert "layout" in page.document_types

    def walk(w):
        yield w
        for c in getattr(w, "children", ()):
            yield from walk(c)
    htmls = [w.value for w in walk(page.widget) if isinstance(w, W.HTML)]
    assert not any("download=" in h for h in htmls)
    assert not any(isinstance(w, W.FileUpload) for w in walk(page.widget))


def test_exports_offer_the_panel_schedule_through_lib_exchange(page, monkeypatch):
    import lib.exchange
    calls = []
    monkeypatch.setattr(lib.exchange, "export", lambda doc, fmt, **kw: calls.append((doc, fmt, kw)) or b"x")
    entries = page.exports()
    (label, filename, mime, make), = [e for e in entries if e[2] == "text/csv"]
    assert filename.endswith(".csv") and "panel" in label.lower()
    assert make() == b"x"
    assert calls == [(page.result.layout, "csv", {"casting": page.result.casting})]   # the casting shown
    monkeypatch.undo()   # and the real writer gives a schedule of the panels shown
    csv = [e for e in page.exports() if e[2] == "text/csv"][0][3]().decode()
    assert csv.count("\n") > len(page.result.layout.rooms)


def test_keep_outline_keeps_the_outer_walls_and_shows_the_cuts(page):
    W0, H0 = page.program.outline_m
    page.keep_outline.value = True
    page.app.wait()
    assert page.state.keep_outline
    assert page.result.layout.outline_m == pytest.approx((W0, H0), abs=1e-9)
    assert f"outline kept at {W0:g} × {H0:g} m" in page.info.value
    assert page.result.casting.outline_cuts is not None and "cut panel" in page.info.value
    assert f"<b>{page.result.casting.cuts_optimized}</b>" in page.info.value
    page.generate()
    page.app.wait()
    assert page.result.layout.outline_m == pytest.approx((W0, H0), abs=1e-9)   # every later run too


def _arrangement(layout):
    """What a designer calls the arrangement: which rooms touch, and each room's rectangle as a
    share of the outline (so that putting the outer walls back on the drawn outline keeps it)."""
    from lib.solvers.precast.layout import connection_length_m
    W, H = layout.outline_m
    touching = {frozenset(layout.rooms[i].name for i in k) for s in range(layout.program.storeys)
                for k, L in connection_length_m(layout, s).items() if L > 0.05}
    shares = {r.name: (r.rect[0] / W, r.rect[1] / H, r.rect[2] / W, r.rect[3] / H) for r in layout.rooms}
    return touching, shares


def test_keep_outline_keeps_the_moved_wall_and_the_room_placement(page):
    """Issue 20 #6: after a drag (whose casting moved the outer walls), ticking Keep the outline laid
    the program out again, losing the moved wall and the room placement. Now the rooms keep their
    arrangement, only the outline goes back to the drawn one, the cut panels are compared with the
    layout shown before ticking, and unticking brings that layout back."""
    W0, H0 = page.program.outline_m
    lay = page.result.layout
    w = _admissible_inner_wall(lay, 0.3)
    gain = lay.rooms[w.left].name
    page.move_wall(lay, w, 0.3)
    page.app.wait()
    moved = page.result
    assert moved.layout.outline_m != pytest.approx((W0, H0), abs=1e-6)   # this casting moved the outer walls
    page.keep_outline.value = True
    page.app.wait()
    kept = page.result
    assert kept is not moved and kept.layout.outline_m == pytest.approx((W0, H0), abs=1e-9)
    touching, shares = _arrangement(moved.layout)
    touching_kept, shares_kept = _arrangement(kept.layout)
    assert touching_kept == touching                       # the same rooms side by side
    for name, share in shares.items():                     # each room where it was (the casting moves ≤ 0.3 m)
        assert shares_kept[name] == pytest.approx(share, abs=0.3 / min(W0, H0) + 0.02), name
    assert kept.layout.room(gain).target_m2 == pytest.approx(moved.layout.room(gain).target_m2)   # the move holds
    extra = kept.casting.cuts_optimized - moved.casting.cuts_optimized
    text = page.info.value
    assert f"outline kept at {W0:g} × {H0:g} m" in text
    assert f"than the layout shown before ({moved.casting.cuts_optimized})" in text
    if extra > 0:
        assert f"costs {extra} more cut panel" in text
    assert not any("laid out again" in m for _, m in page.app.messages)
    page.keep_outline.value = False
    page.app.wait()
    assert page.result is moved                            # unticking brings the arrangement back
    assert not page.keep_outline.value
    page.undo()                                            # Undo steps back through both
    assert page.result is kept and page.keep_outline.value
    page.undo()
    assert page.result is moved and not page.keep_outline.value


def test_opening_a_program_is_one_undoable_step(page):
    """Issue 20 #5: a program opened (Open, Examples, Send) replaced the plan, and its layout run was a
    second step, so one Undo gave an empty layout. One Undo (or Ctrl+Z) now brings back the previous
    program with its layout and casting; Redo the opened one."""
    before_program, before_result = page.program, page.result
    doc = Program.from_json((EXAMPLES_DIR / "01_apartment_14_rooms.json").read_text())
    page.set_document(doc)
    page.app.wait()
    opened = page.result
    assert page.program is doc and opened is not None and opened.layout.program == doc
    assert not page.undo_button.disabled
    _key(page.view, "z", ctrl=True)
    assert page.program is before_program and page.result is before_result
    page.redo()
    assert page.program is doc and page.result is opened
    page.undo_button.click()
    assert page.program is before_program and page.result is before_result


def test_opening_a_layout_is_one_undoable_step(page):
    from lib.solvers.precast import generate_layout
    before_program, before_result = page.program, page.result
    other = generate_layout(Program.from_json((EXAMPLES_DIR / "04_office_floor.json").read_text()), time_limit_s=20)
    page.set_document(other.layout)
    page.app.wait()
    assert page.result is not None and page.program == other.layout.program
    page.undo()
    assert page.program is before_program and page.result is before_result


def test_the_structure_rules_a_layout_breaks_are_said_before_sending(page):
    """Issue 18 §5: Program 05 sent to Structure broke the room-length rule (8.7 m living room, 8.4 m
    hall) and its 2.9 × 3.0 m stair room made the stair rules cycle, with no word here. Its layout
    now passes every Structure rule; the office floor, whose 60 m² open office and 24 m² corridor
    the layout leaves over 8 m long, is told room by room before sending."""
    import re

    from lib.solvers.precast.handover import structure_issues
    from lib.solvers.structural.rules import consistency_check
    assert "the layout passes every one" in page.info.value and page.send_button.button_style == ""
    assert consistency_check(page.result.building(), fix=False).violations == ()
    page.set_document(Program.from_json((EXAMPLES_DIR / "05_three_storey_apartments.json").read_text()))
    page.app.wait()
    checked = consistency_check(page.result.building(), fix=False)
    assert checked.violations == () and checked.adjusted == ()
    assert "the layout passes every one" in page.info.value
    page.send_button.click()
    assert page.app.sent[-1] == page.result.building()
    assert "it passes every Structure rule" in [m for _, m in page.app.messages if m.startswith("Layout sent")][-1]
    page.set_document(Program.from_json((EXAMPLES_DIR / "04_office_floor.json").read_text()))
    page.app.wait()
    issues = structure_issues(page.result.building())
    assert consistency_check(page.result.building(), fix=False).violations and issues
    text = re.sub("<[^>]+>", "", page.info.value)
    assert "Before sending to Structure" in text
    for i in issues:
        assert i.message in text and i.room in page.send_button.tooltip
    assert page.send_button.button_style == "warning"
    page.send_button.click()
    sent = [m for _, m in page.app.messages if m.startswith("Layout sent")][-1]
    assert f"breaks {len(issues)} of its rules" in sent
    assert all(i.room in sent for i in issues)


def test_graph_labels_are_whole_names(page):
    from lib.views.draw import Text
    names = {t.text for t in __import__("lib.views.precast", fromlist=["graph_scene"]).graph_scene(
        page.program, page.graph_positions()) if isinstance(t, Text)}
    assert names == {r.name for r in page.program.rooms}


def _key(view, key, ctrl=False, shift=False):
    view.layer("interaction")._handle_custom_msg(
        {"event": "key_down", "key": key, "shift_key": shift, "ctrl_key": ctrl, "meta_key": False}, [])


def test_ctrl_z_undoes_and_ctrl_y_redoes_a_swap(page):
    lay = page.result.layout
    page.swap("bedroom1", "bedroom2")
    page.app.wait()
    swapped = page.result
    assert swapped.layout is not lay
    _key(page.view, "z", ctrl=True)
    assert page.result.layout is lay
    _key(page.view, "y", ctrl=True)
    assert page.result is swapped


def test_escape_cancels_a_drag_and_nothing_moves(page):
    import time
    lay = page.result.layout
    w = _admissible_inner_wall(lay)
    mx, my = (w.x0 + w.x1) / 2, (w.y0 + w.y1) / 2
    dx, dy = (0, 0.5) if w.is_horizontal else (0.5, 0)
    page.view.simulate("mouse_down", *_px(page, mx, my))
    time.sleep(0.05)
    page.view.simulate("mouse_move", *_px(page, mx + dx, my + dy))
    assert page.state.view.drag is not None
    _key(page.view, "Escape")
    page.view.simulate("mouse_up", *_px(page, mx + dx, my + dy))
    page.app.wait()
    assert page.result.layout is lay and page.state.pending is None and page.state.view.drag is None


def test_wheel_zooms_about_the_pointer(page):
    top = page.view.layer("interaction")
    x, y = 300.0, 200.0
    top._handle_custom_msg({"event": "mouse_move", "x": x, "y": y}, [])
    world = page.view.transform.to_world(x, y)
    s0 = page.view.transform.scale_px_per_m
    top._handle_custom_msg({"event": "mouse_wheel", "x": 0, "y": -100}, [])
    assert page.view.transform.scale_px_per_m > s0
    assert page.view.transform.to_world(x, y) == pytest.approx(world, abs=1e-9)


def test_a_newer_document_drops_the_older_run(page, programs):
    """Finding 5 for Precast: a result is never shown for a document it was not computed for."""
    page.set_document(programs["01_apartment_14_rooms"])
    page.set_document(programs["04_office_floor"])
    page.app.wait(60)
    assert page.result.layout.program == programs["04_office_floor"]
    assert page.program == programs["04_office_floor"]


def test_a_run_that_stopped_early_says_why(page):
    from dataclasses import replace
    page.accept(replace(page.result, status="time_limit"), "Generate layout")
    said = [m for level, m in page.app.messages if level in ("info", "error")][-1]
    assert "stopped at its time limit" in said and "best layout so far" in said
    assert "stopped early" in page.info.value


def test_every_widget_follows_an_open(page, programs):
    """After Open every field shows the new document, none keeps the old one's value."""
    prog = programs["03_two_storey_house"]
    page.set_document(prog)
    page.app.wait()
    assert (page.outline_w.value, page.outline_h.value) == tuple(prog.outline_m)
    assert page.storeys.value == prog.storeys
    assert page.panels.value == ", ".join(f"{w:g}" for w in prog.panels_m)
    assert [row.children[0].value for row in page.rooms_box.children] == [r.name for r in prog.rooms]
    assert [row.children[2].value for row in page.rooms_box.children] == [r.area_m2 for r in prog.rooms]
    assert [v for _, v in page.storey_buttons.options] == list(range(prog.storeys))


# ---- the view transform is a setting in the state -----------------------------------------------
def test_zoom_and_pan_are_held_in_the_state_and_drawn_from_it(page):
    fitted = page.view.transform
    renders = page.view.redraw_count
    page.view.zoom(2.0, (380, 240))                    # the Zoom + button, the wheel and the keys come here
    (box, mode), t = page.state.zoom
    assert mode == "Layout" and box == page.state.fitted_to[0]
    assert t.scale_px_per_m == pytest.approx(2 * fitted.scale_px_per_m)
    assert page.view.transform == t and page.view.redraw_count == renders + 1   # one redraw per zoom
    page.view.simulate("mouse_move", 100, 100)
    page.view.pan_mode = True
    for kind, x in (("mouse_down", 100), ("mouse_move", 160), ("mouse_up", 160)):
        page.view.simulate(kind, x, 100)
    page.view.pan_mode = False
    assert page.state.zoom[1].tx_px == pytest.approx(t.tx_px + 60) and page.view.transform == page.state.zoom[1]
    assert page.app.views["Precast"]["zoom"]["tx_px"] == pytest.approx(t.tx_px + 60)


def test_an_edit_and_its_undo_keep_the_zoom_and_another_mode_fits_again(page):
    page.view.zoom(1.6)
    zoomed = page.view.transform
    page.add_room_button.click()
    page.undo()
    assert page.view.transform == zoomed
    page.mode.value = "3D"                             # another box: the view fits it, as before
    assert page.view.transform != zoomed
    page.mode.value = "Layout"                         # back: the zoom kept for the layout is there again
    assert page.view.transform == zoomed


def test_the_view_transform_is_restored_after_a_reload():
    """What the browser keeps (the project and the tabs' views) restores the same zoom and pan
    in a new app, as the Restore offer after a reload does."""
    from lib.widgets.app import App
    first = App()
    first.tabs.selected_index = 1
    precast = first.page(1)
    first.wait(60)
    precast.view.zoom(1.7, (200, 150))
    assert first.storage.views and not first.storage.edited   # a view alone is no edit to offer back
    precast.lambdas["area"].value = 2.0                      # an edit: the work is kept, and offered back
    zoomed = precast.view.transform
    precast.view.simulate("key_down", 0, 0, key="ArrowLeft", shift_key=False, ctrl_key=False, meta_key=False)
    want = precast.view.transform
    assert want.tx_px == pytest.approx(zoomed.tx_px + 40) and want == precast.state.zoom[1]   # pans by 40 px
    assert first.storage.edited and first.storage.program
    again = App()
    again.restore_text(first.storage.project_json(), "14:02", views=first.storage.views)
    again.wait(60)
    restored = again.page(1)
    assert restored.view.transform == want
    assert restored.state.zoom == precast.state.zoom
    assert restored.document() == precast.document()
    first.wait(60)


def test_work_that_outgrew_its_outline_is_restored_not_refused(page):
    """Add room is accepted while editing even past what the outline holds (the layout then
    says it cannot be made); a reload's Restore must bring that program back, not refuse it:
    the rooms need more than the 10 × 7.5 m outline holds, and the page says so."""
    from lib.solvers.precast.partition import check_program
    for _ in range(4):
        page.add_room_button.click()
    page.app.wait()
    program = page.program
    with pytest.raises(Exception, match="holds"):
        check_program(program)
    parts = page.project_parts()
    assert parts["program"] == program
    other_app = FakeApp()
    other = PrecastPage(other_app)
    other.app.wait()
    other.set_project_parts(parts)
    other.app.wait()
    assert other.program == program
    level, text = other.state.message
    assert level == "error" and "cannot be laid out yet" in text and "holds" in text
    alone = PrecastPage(FakeApp())
    alone.set_project_parts({"program": program, "layout": None})
    alone.app.wait()
    assert alone.program == program


# -- walked at 1280 x 800: a wall drag, its Undo, and the room table after a target edit ---------------

def _in_plan(page, name):
    """The room table's "In plan" cell of ``name``, as text (the HTML's tags dropped)."""
    import re
    i = [r.name for r in page.state.program.rooms].index(name)
    return re.sub(r"<[^>]+>", "", page.rooms_box.children[i].children[4].value)


def test_one_undo_takes_back_a_wall_move_with_the_targets_it_moved(page):
    """A drag is one step: Undo brought back the old layout beside the targets the drag had set
    (living 21.11 m² beside a layout made for 23, "+2%" beside it), and a second Undo was needed."""
    program, lay, steps = page.state.program, page.result.layout, len(page.history)
    w = _admissible_inner_wall(lay, 0.3)
    page.move_wall(lay, w, 0.3)
    page.app.wait()
    assert page.state.program != program and page.result.layout is not lay
    assert len(page.history) == steps + 1
    page.undo()
    assert page.state.program == program and page.result.layout is lay
    page.redo()
    assert page.state.program != program and page.result.layout is not lay and page.state.pending is None


def test_the_message_after_a_wall_move_says_which_targets_followed(page):
    """The targets a drag changes are said in the message left in view, not only in the one the
    optimization's result replaces a tenth of a second later."""
    lay = page.result.layout
    w = _admissible_inner_wall(lay, 0.3)
    page.move_wall(lay, w, 0.3)
    page.app.wait()
    last = page.app.page_messages(page)
    last = [m for lvl, m in last if lvl == "info"][-1]
    gain = lay.rooms[w.left].name
    assert last.startswith("Move wall: done") and f"{gain} " in last and "→" in last, last


def test_in_plan_column_speaks_of_the_edited_target(page):
    """Editing a target before Generate: the room's "In plan" offset is against the new target
    (it still said the offset from the old one, "+7%" beside 30 m² for a 24 m² room)."""
    room = page.state.program.rooms[0]
    placed = page.result.layout.room(room.name).area_m2
    W, H = page.result.layout.outline_m
    page._edit(__import__("lib.views.precast", fromlist=["edit_room"]).edit_room, 0, "area_m2", room.area_m2 + 6)
    p = page.state.program
    total = sum(r.area_m2 for r in p.rooms if r.storey == room.storey)
    scaled = (room.area_m2 + 6) * W * H / total
    expected = round(100 * (placed - scaled) / scaled)
    assert expected < 0
    assert _in_plan(page, room.name).endswith(f"{expected:+d}%"), _in_plan(page, room.name)


def test_redo_is_a_button_beside_undo(page):
    """Redo was Ctrl+Y on the plan alone: a button now, enabled exactly while there is a step undone."""
    lay = page.result.layout
    page.swap("bedroom1", "bedroom2")
    page.app.wait()
    swapped = page.result
    assert page.redo_button.disabled
    page.undo_button.click()
    assert page.result.layout is lay and not page.redo_button.disabled
    page.redo_button.click()
    assert page.result is swapped and page.redo_button.disabled


def test_the_panel_count_on_screen_is_the_schedules(page):
    """The info said "107 panels" for the flat whose panel schedule (the CSV download) lists 119
    stock panels: 107 full and 12 cut. It now gives the schedule's count and its two parts."""
    import csv
    import io
    import re

    schedule = [e for e in page.exports() if e[2] == "text/csv"][0][3]().decode()   # the download
    rows = list(csv.DictReader(io.StringIO(schedule)))
    stock = sum(int(r["count"]) for r in rows if r["record"] == "total" and r["layer"] == "stock panels")
    cut = sum(int(r["count"]) for r in rows if r["record"] == "cuts" and r["layer"] == "cut panels")
    text = re.sub(r"<[^>]+>", "", page.info.value)
    assert f"{stock} panels ({stock - cut} full, {cut} cut)" in text, text
