"""lib.views.precast: scene contents on a known layout, hit-test priority, program edits."""
import pytest

from lib.model import Program, ProgramRoom
from lib.solvers.precast import Layout, PlacedRoom, wall_segments
from lib.views import precast as V
from lib.views.draw import Poly, Text


@pytest.fixture
def program():
    return Program(rooms=(ProgramRoom("living", 24.0, "living"), ProgramRoom("bath", 6.0, "bath"),
                          ProgramRoom("bed", 18.0, "bedroom")),
                   adjacency=(("living", "bath"), ("living", "bed")), outline_m=(8.0, 6.0), name="t")


@pytest.fixture
def layout(program):
    """8 × 6 m: living 4 × 6 on the west, bath 4 × 1.5 south-east, bed 4 × 4.5 above it."""
    return Layout(program, (8.0, 6.0), (
        PlacedRoom("living", "living", 0, ((0.0, 0.0, 4.0, 6.0),), 24.0),
        PlacedRoom("bath", "bath", 0, ((4.0, 0.0, 8.0, 1.5),), 6.0),
        PlacedRoom("bed", "bedroom", 0, ((4.0, 1.5, 8.0, 6.0),), 18.0)))


def test_scene_draws_each_room_its_walls_and_labels(layout):
    prims = V.scene(layout, None, V.PrecastView(), scale_px_per_m=40.0)
    fills = [p for p in prims if isinstance(p, Poly) and p.fill]
    assert sorted(p.points for p in fills) == sorted(
        ((x0, y0), (x1, y0), (x1, y1), (x0, y1)) for r in layout.rooms for x0, y0, x1, y1 in r.parts)
    assert {p.fill for p in fills} == {V.room_colour("living"), V.room_colour("bath"), V.room_colour("bedroom")}
    walls = [p for p in prims if isinstance(p, Poly) and not p.closed]
    assert len(walls) == len(wall_segments(layout, 0))
    assert all(p.width_px == pytest.approx(max(2.0, layout.program.wall_thickness_m * 40.0)) for p in walls)
    texts = [t.text for t in prims if isinstance(t, Text)]
    assert texts == ["living", "24.0 m²", "bath", "6.0 m²", "bed", "18.0 m²"]   # area: exactly what is placed


def test_room_label_sits_at_the_centre_of_the_largest_part(layout):
    prims = V.room_prims(layout, 0, scale_px_per_m=40.0)
    name, area = [t for t in prims if isinstance(t, Text)][:2]
    assert name.at == pytest.approx((2.0, 3.0 + 7 / 40)) and area.at == pytest.approx((2.0, 3.0 - 7 / 40))


def test_overlay_shows_selection_and_the_dragged_wall_at_its_offset(layout):
    seg = V.hit_wall(layout, 0, 4.0, 3.0, 0.2)
    view = V.PrecastView(selected="bath", drag=(seg, 0.5))
    out = V.overlay(layout, view)
    assert out[0].stroke == V.SELECTED and out[0].points[0] == (4.0, 0.0)
    assert out[-1].points == ((seg.x0 + 0.5, seg.y0), (seg.x1 + 0.5, seg.y1)) and out[-1].stroke == V.DRAGGED
    assert V.overlay(layout, V.PrecastView(mode="Casting", selected="bath")) == []


def test_hit_prefers_the_wall_the_drag_tool_moves_then_the_smallest_room(layout):
    # on the wall between living and bed: the wall, not a room
    kind, seg = V.hit(layout, 0, 4.05, 3.0, 0.15, "drag")
    assert kind == "wall" and not seg.is_horizontal and seg.x0 == pytest.approx(4.0)
    # inside the bed, away from walls: the room
    assert V.hit(layout, 0, 6.0, 4.0, 0.15, "drag") == ("room", "bed")
    # the pick tool only picks rooms; on the shared edge x = 4 the smaller room wins
    assert V.hit(layout, 0, 4.0, 1.0, 0.15, "pick") == ("room", "bath")
    # outer walls are never dragged
    assert V.hit(layout, 0, 0.05, 3.0, 0.15, "drag") == ("room", "living")
    assert V.hit(layout, 0, 20.0, 20.0, 0.15, "drag") is None


def test_panel_prims_colour_cut_panels_red(program):
    from lib.solvers.precast import generate_layout
    res = generate_layout(program, time_limit_s=2.0)
    prims = V.panel_prims(res.casting, 0, optimized=False)
    cuts = sum(p.fill == V.PANEL_CUT for p in prims)
    assert cuts == sum(p.is_cut for p in res.casting.pieces_direct if p.storey == 0)
    casting_scene = V.scene(res.layout, res, V.PrecastView(mode="Casting", casting="Direct"))
    assert sum(isinstance(p, Poly) and p.fill == V.PANEL_CUT for p in casting_scene) == \
        sum(p.is_cut for p in res.casting.pieces_direct if p.storey == 0)


def test_steps_view_shows_the_stage_and_its_label(program):
    from lib.solvers.precast import generate_layout
    res = generate_layout(program, time_limit_s=2.0)
    n = V.step_count(res)
    assert V.shown_layout(res, V.PrecastView(mode="Steps", step=0)) == (res.start, V.STEP_BEFORE)
    lay, label = V.shown_layout(res, V.PrecastView(mode="Steps", step=n))
    assert lay is res.regeneration.steps[-1].layout and label == res.regeneration.steps[-1].label
    pending = res.start
    assert V.shown_layout(res, V.PrecastView(), pending)[0] is pending


def test_edits_return_new_programs_and_say_what_changed(program):
    p, what = V.edit_room(program, 0, "name", "lounge")
    assert p.rooms[0].name == "lounge" and ("lounge", "bath") in p.adjacency and "lounge" in what
    with pytest.raises(ValueError, match="already a room named"):
        V.edit_room(program, 0, "name", "bath")
    p, what = V.edit_room(program, 1, "area_m2", 7.5)
    assert p.rooms[1].area_m2 == 7.5 and "6 → 7.5 m²" in what
    p, what = V.toggle_connection(program, "bath", "bed")
    assert ("bath", "bed") in p.adjacency and what == "Connected bath and bed"
    p, what = V.toggle_connection(p, "bed", "bath")
    assert p.adjacency == program.adjacency and what == "Disconnected bed and bath"
    p, what = V.remove_room(program, "living")
    assert [r.name for r in p.rooms] == ["bath", "bed"] and p.adjacency == () and "2 connections" in what
    p, what = V.add_room(program)
    assert p.rooms[-1].name == "room1" and p.rooms[-1].area_m2 == 9.0
    with pytest.raises(ValueError, match="panel widths"):
        V.parse_panels("0.6, wide")


def test_fewer_storeys_moves_rooms_down_and_says_so():
    p = Program(rooms=(ProgramRoom("a", 20.0, "room", 0), ProgramRoom("b", 20.0, "room", 1)),
                adjacency=(("a", "b"),), outline_m=(5.0, 4.0), storeys=2)
    q, what = V.edit_settings(p, storeys=1)
    assert q.storeys == 1 and q.room("b").storey == 0 and "b moved to storey 0" in what


def test_program_follows_the_layout_targets_after_a_drag(program, layout):
    from lib.solvers.precast import apply_wall_move
    seg = V.hit_wall(layout, 0, 4.0, 3.0, 0.2)
    moved = apply_wall_move(layout, seg, 0.5)   # the living–bed wall spans y 1.5–6: living gains 0.5 × 4.5 m²
    p, notes = V.program_following_layout(program, moved)
    assert p.room("living").area_m2 == pytest.approx(26.25) and p.room("bed").area_m2 == pytest.approx(15.75)
    assert sum(r.area_m2 for r in p.rooms) == pytest.approx(sum(r.area_m2 for r in program.rooms))
    assert notes == ["living 24 → 26.25 m²", "bed 18 → 15.75 m²"]
    assert V.program_following_layout(program, layout) == (program, [])


def test_graph_scene_names_every_room_whole_and_marks_missing_links(program):
    pos = V.graph_positions(program)
    prims = V.graph_scene(program, pos, missing=[("living", "bed")], pick="bath")
    assert [t.text for t in prims if isinstance(t, Text)] == ["living", "bath", "bed"]
    links = [p for p in prims if isinstance(p, Poly) and not p.closed]
    assert [p.stroke == V.PANEL_CUT for p in links] == [False, True]
    assert V.graph_hit(program, pos, *pos["bath"], 0.5) == "bath"


def test_wall_position_text_is_plain(layout):
    seg = V.hit_wall(layout, 0, 4.0, 3.0, 0.2)
    assert V.wall_position_text(seg) == "x = 4.00 m (y 1.50–6.00 m)"
    assert "rooms[" not in V.wall_position_text(seg)


EDGE_RGB = (0x6b, 0x7a, 0x90)   # the colour of a connection in graph_scene


def _graph_png(program, width_px=400, height_px=290):
    import cv2
    import numpy as np
    from lib.views.interaction import ViewTransform
    from lib.views.draw import to_png
    t = ViewTransform.fit(V.GRAPH_BOX, width_px, height_px)
    pos = V.graph_positions(program)
    prims = V.graph_scene(program, pos, scale_px_per_unit=t.scale_px_per_m)
    img = cv2.imdecode(np.frombuffer(to_png(prims, t, width_px, height_px), np.uint8), cv2.IMREAD_COLOR)[:, :, ::-1]
    return t, pos, prims, img


@pytest.mark.parametrize("stem", ["01_apartment_14_rooms", "02_two_bedroom_flat", "05_three_storey_apartments"])
def test_graph_lines_never_cross_a_room_name(stem):
    """Issue 20 #13: the connection lines ran through the names under the discs ("hall", "kitchen").
    Rendered, no pixel of a connection's colour lies where a name is written."""
    import pathlib

    import numpy as np
    root = pathlib.Path(__file__).resolve().parents[2]
    program = Program.from_json((root / "examples" / "programs" / f"{stem}.json").read_text())
    t, pos, prims, img = _graph_png(program)
    edge = np.all(np.abs(img.astype(int) - EDGE_RGB) <= 12, axis=2)
    assert edge.sum() > 200                    # the lines are drawn
    for r in program.rooms:
        x, y = t.to_screen(pos[r.name][0], pos[r.name][1] - (V.node_radius_px(program, r.name) + 8)
                           / t.scale_px_per_m)
        half_w, half_h = V.LABEL_CHAR_PX * len(r.name) / 2, V.LABEL_SIZE_PX / 2
        x0, x1 = int(max(0, x - half_w)), int(min(img.shape[1], x + half_w))
        y0, y1 = int(max(0, y - half_h)), int(min(img.shape[0], y + half_h))
        assert not edge[y0:y1, x0:x1].any(), f"a connection line runs through the name {r.name!r}"


def test_graph_lines_stop_at_the_discs_and_lie_under_the_names(program):
    pos = {"living": (2.0, 4.0), "bath": (8.0, 4.0), "bed": (5.0, 1.0)}
    s = 36.0
    prims = V.graph_scene(program, pos, scale_px_per_unit=s)
    links = [p for p in prims if isinstance(p, Poly) and not p.closed]
    (a, b), = [p.points for p in links if p.points[0][1] == pytest.approx(4.0)]
    assert a[0] == pytest.approx(2.0 + V.node_radius_px(program, "living") / s)    # on the rim, not the centre
    assert b[0] == pytest.approx(8.0 - V.node_radius_px(program, "bath") / s)
    order = [type(p).__name__ + ("-plate" if isinstance(p, Poly) and p.closed else "") for p in prims]
    last_link = max(i for i, p in enumerate(prims) if isinstance(p, Poly) and not p.closed)
    first_plate = order.index("Poly-plate")
    first_text = order.index("Text")
    assert last_link < first_plate < first_text     # lines, then discs, then plates, then names
    plates = [p for p in prims if isinstance(p, Poly) and p.closed]
    assert len(plates) == len(program.rooms) and all(p.fill == "#ffffff" for p in plates)


def test_area_offsets_use_the_programs_targets_not_the_layouts():
    """Two rooms filling 10 x 5 m: targets 30 and 10 share the 50 m² as 37.5 and 12.5; after the
    first target becomes 40 they share it as 40 and 10, whatever the layout was made for."""
    from lib.model import PlacedRoom, Program, ProgramRoom
    from lib.solvers.precast import Layout
    from lib.views.precast import area_offsets, edit_room
    p = Program(rooms=(ProgramRoom("a", 30.0), ProgramRoom("b", 10.0)), outline_m=(10.0, 5.0))
    lay = Layout(p, (10.0, 5.0), (PlacedRoom("a", "room", 0, ((0, 0, 7, 5),), 30.0),
                                  PlacedRoom("b", "room", 0, ((7, 0, 10, 5),), 10.0)))
    got = area_offsets(p, lay)
    assert got["a"] == pytest.approx((37.5, 35 / 37.5 - 1)) and got["b"] == pytest.approx((12.5, 15 / 12.5 - 1))
    got = area_offsets(edit_room(p, 0, "area_m2", 40.0)[0], lay)
    assert got["a"] == pytest.approx((40.0, 35 / 40 - 1)) and got["b"] == pytest.approx((10.0, 0.5))
