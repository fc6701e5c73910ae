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
    assert "Cuts" in page.info.value and "direct" in page.info.value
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
            assert page._shown_layout() is page.result.regeneration.layout
            assert page.svg().count("#d62828") == sum(p.is_cut for p in page.result.casting.pieces_direct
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


def _link_json(page):
    import base64
    import json
    import re
    m = re.search(r'href="data:application/json;base64,([^"]+)"', page.layout_link.value)
    assert m, page.layout_link.value
    return json.loads(base64.b64decode(m.group(1)))


def test_first_view_shows_the_default_layout_without_generate():
    app = FakeApp()
    p = PrecastPage(app)
    assert p.result is not None and not [m for m in app.messages if m[0] == "error"], app.messages
    assert p.result.layout.program == p.program
    assert "Cuts" in p.info.value and p.view.redraw_count > 0
    assert p.result.casting.panels and sum(p.result.casting.panels) > 0
    for mode in ("Casting", "3D"):
        p.mode.value = mode
        assert not [m for m in app.messages if m[0] == "error"], app.messages
    assert p.send_button.disabled is False


def test_downloaded_layout_json_reopens_the_same_layout(page, programs):
    page.set_document(programs["04_office_floor"])
    page.app.wait()
    saved = _link_json(page)
    assert saved["type"] == "precast-layout" and saved["program"]["name"] == page.program.name
    before = page.result.layout
    other = PrecastPage(FakeApp())
    assert other.program != page.program
    other.open_layout(page.layout_json())
    other.app.wait()
    assert other.program == page.program
    assert [r.parts for r in other.result.layout.rooms] == [r.parts for r in before.rooms]
    # The saved walls are already the optimized ones; casting them again runs the traverse from
    # there, which need not land on the same count (it did or missed by one, with the BLAS thread
    # count as the only difference). What holds: it never does worse than casting them directly,
    # and reopening is deterministic.
    again = other.result.casting
    assert again.cuts_optimized <= again.cuts_direct
    third = PrecastPage(FakeApp())
    third.open_layout(page.layout_json())
    third.app.wait()
    assert third.result.casting.cuts_optimized == again.cuts_optimized
    assert _link_json(other)["rooms"] == saved["rooms"]


def test_a_bad_layout_file_is_refused_and_the_layout_stays(page):
    before = page.result
    page.guarded("Open layout")(page._layout_uploaded)({"new": ({"name": "x.json", "content": b'{"rooms": []}'},)})
    page.app.wait()
    assert page.result is before
    assert page.app.messages[-1][0] == "error" and "Open layout failed" in page.app.last
    assert "program" in page.app.last


def test_impossible_connections_are_explained_on_the_page(page):
    from lib.model import ProgramRoom
    k33 = Program(rooms=tuple(ProgramRoom(n, 10.0) for n in "abcdef"),
                  adjacency=tuple((a, b) for a in "abc" for b in "def"), outline_m=(10.0, 6.0))
    page.set_document(k33)
    page.app.wait()
    assert len(page.result.missing_adjacencies) == 1
    assert "cannot all be met" in page.info.value
