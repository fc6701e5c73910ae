"""Initial layout by binary partition (§4), walls, connections and the Building export."""
import pytest

from lib.model import Building, DocumentError, Program, ProgramRoom
from lib.solvers.precast import initial_layout, layout_to_building, missing_adjacencies, wall_segments
from lib.solvers.precast.layout import Grid, cells_to_rects
from lib.model.layout import Layout, NO_ROOM, PlacedRoom
from lib.solvers.precast.partition import _split_groups


def _prog(rooms, adj=(), outline=(10.0, 8.0), storeys=1, **kw):
    return Program(rooms=tuple(ProgramRoom(n, a, k, s) for n, k, a, s in rooms), adjacency=tuple(adj),
                   outline_m=outline, storeys=storeys, **kw)


def tiles(layout, storey):
    g = Grid.of(layout, storey)
    return not g.overlap and bool((g.labels != NO_ROOM).all())


def test_two_rooms_split_in_proportion_across_the_longer_side():
    p = _prog([("living", "living", 24.0, 0), ("bed", "bedroom", 12.0, 0)], [("living", "bed")], (6.0, 6.0))
    lay = initial_layout(p, trials=1)
    assert lay.room("living").rect == (0.0, 0.0, 4.0, 6.0)
    assert lay.room("bed").rect == (4.0, 0.0, 6.0, 6.0)
    # 9 x 4 region: the cut is vertical (across the longer side), areas 2:1
    p = _prog([("a", "room", 24.0, 0), ("b", "room", 12.0, 0)], [("a", "b")], (9.0, 4.0))
    assert initial_layout(p, trials=1).room("a").rect == (0.0, 0.0, 6.0, 4.0)


def test_grouping_rules_of_section_4():
    """Hub 'living' (valence 4) and 'hall' (3) are the key rooms; 'dining' links to both and
    shares more neighbours with living; 'bath' links to neither key room but to 'bed' → follows it;
    'store' links to nothing in the group → the less important key room."""
    graph = {"living": {"dining", "kitchen", "hall", "entry"}, "hall": {"living", "dining", "bed"},
             "dining": {"living", "hall", "kitchen"}, "kitchen": {"living", "dining"}, "entry": {"living"},
             "bed": {"hall", "bath"}, "bath": {"bed"}, "store": set()}
    names = list(graph)
    rank = {n: i for i, n in enumerate(names)}.get
    g1, g2 = _split_groups(names, graph, rank)
    assert g1[0] == "living" and g2[0] == "hall"
    assert "dining" in g1 and "kitchen" in g1 and "entry" in g1
    assert "bed" in g2 and "bath" in g2 and "store" in g2


def test_tie_broken_by_kind_order():
    p = _prog([("b", "bedroom", 10.0, 0), ("l", "living", 10.0, 0), ("d", "dining", 10.0, 0)],
              [("b", "l"), ("l", "d"), ("d", "b")], (6.0, 5.0))
    from lib.solvers.precast.partition import _graph, _rank_key
    g = _graph(p, ["b", "l", "d"])
    rank = _rank_key(p, {n: len(g[n]) for n in g})
    assert sorted(["b", "l", "d"], key=rank) == ["l", "d", "b"]


def test_every_example_tiles_and_keeps_its_areas_in_proportion(programs):
    for name, p in programs.items():
        lay = initial_layout(p)
        W, H = lay.outline_m
        for s in range(p.storeys):
            assert tiles(lay, s), name
            assert sum(lay.rooms[i].area_m2 for i in lay.storey_rooms(s)) == pytest.approx(W * H, rel=1e-9)


def test_stairs_share_one_rectangle_on_every_storey(programs, generated):
    for name in ("03_two_storey_house", "05_three_storey_apartments"):
        for lay in (initial_layout(programs[name]), generated[name].layout):
            stairs = [r.rect for r in lay.rooms if r.kind == "stair"]
            assert len(stairs) == programs[name].storeys
            assert all(s == pytest.approx(stairs[0], abs=1e-9) for s in stairs), name


def test_swap_pass_never_adds_missing_connections(programs):
    from lib.solvers.precast.partition import _partition_once, swap_to_connect
    p = programs["01_apartment_14_rooms"]
    raw = _partition_once(p, *p.outline_m, None)[0]
    assert len(missing_adjacencies(swap_to_connect(raw, 0))) <= len(missing_adjacencies(raw))


def test_areas_that_do_not_fit_are_refused():
    p = _prog([("a", "room", 50.0, 0), ("b", "room", 40.0, 0)], [("a", "b")], (8.0, 10.0))
    with pytest.raises(DocumentError, match="need 90 m² but the outline 8 × 10 m holds 80 m²"):
        initial_layout(p)


def test_disconnected_graph_is_refused():
    p = _prog([("a", "room", 10.0, 0), ("b", "room", 10.0, 0), ("c", "room", 10.0, 0)], [("a", "b")])
    with pytest.raises(DocumentError, match="not connected: c"):
        initial_layout(p)


def test_unknown_room_in_adjacency_is_refused_by_the_document():
    text = ('{"schema": 1, "type": "program", "rooms": [{"name": "a", "area_m2": 9}], '
            '"adjacency": [["a", "ghost"]]}')
    with pytest.raises(DocumentError, match="ghost"):
        Program.from_json(text)


@pytest.mark.parametrize("area", ["0", "-3"])
def test_zero_or_negative_area_is_refused(area):
    text = '{"schema": 1, "type": "program", "rooms": [{"name": "a", "area_m2": %s}]}' % area
    with pytest.raises(DocumentError, match="area_m2"):
        Program.from_json(text)


def test_walls_of_two_rooms():
    """A 6 × 3 outline split at x = 3: four outer walls split at the junctions (6 segments
    on the outline: south and north halves, east and west) plus one inner wall."""
    p = _prog([("a", "room", 9.0, 0), ("b", "room", 9.0, 0)], [("a", "b")], (6.0, 3.0))
    lay = Layout(p, (6.0, 3.0), (PlacedRoom("a", "room", 0, ((0, 0, 3, 3),), 9.0),
                                 PlacedRoom("b", "room", 0, ((3, 0, 6, 3),), 9.0)))
    walls = wall_segments(lay, 0)
    assert len(walls) == 7
    inner = [w for w in walls if not w.is_exterior]
    assert len(inner) == 1 and (inner[0].x0, inner[0].y0, inner[0].x1, inner[0].y1) == (3, 0, 3, 3)
    assert sum(w.length_m for w in walls) == pytest.approx(2 * 6 + 2 * 3 + 3)
    assert missing_adjacencies(lay) == []


def test_connection_needs_room_for_a_door():
    """Rooms touching over 1.0 m cannot take a 0.9 m door between 0.2 m walls (needs 1.1 m)."""
    p = _prog([("a", "room", 9.0, 0), ("b", "room", 9.0, 0), ("c", "room", 9.0, 0)],
              [("a", "c"), ("a", "b"), ("b", "c")], (6.0, 3.0))
    lay = Layout(p, (6.0, 3.0), (PlacedRoom("a", "room", 0, ((0, 0, 3, 2),), 6.0),
                                 PlacedRoom("b", "room", 0, ((0, 2, 3, 3),), 3.0),
                                 PlacedRoom("c", "room", 0, ((3, 0, 6, 3),), 9.0)))
    assert missing_adjacencies(lay) == [("b", "c")]


def test_cells_to_rects_keeps_a_rectangle_whole_and_splits_an_l():
    import numpy as np
    xs, ys = np.array([0.0, 1, 2]), np.array([0.0, 1, 2])
    assert cells_to_rects(np.ones((2, 2), bool), xs, ys) == ((0.0, 0.0, 2.0, 2.0),)
    L = np.array([[True, True], [True, False]])
    parts = cells_to_rects(L, xs, ys)
    assert sum((p[2] - p[0]) * (p[3] - p[1]) for p in parts) == 3.0 and len(parts) == 2


def test_layout_to_building(generated):
    res = generated["03_two_storey_house"]
    b = layout_to_building(res.layout)
    assert isinstance(b, Building) and len(b.levels) == 2
    W, H = res.layout.outline_m
    assert b.levels[0].boundary == (0.0, 0.0, W, H)
    area = sum((r.rect[2] - r.rect[0]) * (r.rect[3] - r.rect[1]) for r in b.levels[1].rooms)
    assert area == pytest.approx(W * H, rel=1e-9)
    assert {r.name for r in b.levels[0].rooms} == {r.name for r in res.layout.rooms if r.storey == 0}
    # the stair rises from the ground floor; the top storey's stair room is where it arrives,
    # and the Structure rules put a void over the flight there
    # and the void its head-room needs is in the floor above, over the stair
    from lib.solvers.precast.layout import stair_in_room
    from lib.solvers.structural.rules import headroom_rect
    stair_room = next(r.rect for r in res.layout.rooms if r.kind == "stair" and r.storey == 0)
    (stair,) = b.levels[0].stairs
    assert (stair.rect, stair.direction) == stair_in_room(stair_room) and b.levels[1].stairs == ()
    sx0, sy0, sx1, sy1 = stair.rect
    rx0, ry0, rx1, ry1 = stair_room
    assert rx0 <= sx0 and ry0 <= sy0 and sx1 <= rx1 + 1e-9 and sy1 <= ry1 + 1e-9   # inside its room
    assert [v.rect for v in b.levels[1].voids] == [pytest.approx(headroom_rect(stair, b.levels[0].height_m))]
    assert Building.from_json(b.to_json()) == b
    with_openings = res.building()
    ops = with_openings.levels[0].openings
    assert any(o.kind == "window" for o in ops) and any(o.kind == "door" for o in ops)
    outer = [o for o in ops if o.host == "boundary"]
    inner = [o for o in ops if o.host != "boundary"]
    assert outer and inner
    doors = [op for op in res.casting.openings_optimized
             if op.storey == 0 and op.kind == "door" and len(op.rooms) == 2]
    assert len(inner) == len(doors)   # every inner door found a rectangle of one of its rooms
    # each inner door lies on the wall its two rooms share: its host is one of them
    names = {r.id: r.name for r in with_openings.levels[0].rooms}
    assert all(names[o.host] in {n for op in doors for n in op.rooms} for o in inner)


def test_layout_json_round_trip(generated):
    lay = generated["01_apartment_14_rooms"].layout
    import json
    again = Layout.from_dict(json.loads(json.dumps(lay.to_dict())))
    assert [r.parts for r in again.rooms] == [tuple(tuple(round(v, 6) for v in p) for p in r.parts) for r in lay.rooms]
    assert again.program == lay.program


def test_layout_json_with_overlap_is_refused(generated):
    d = generated["02_two_bedroom_flat"].layout.to_dict()
    d["rooms"][0]["parts"] = [[0, 0, 3, 3]]
    d["rooms"][1]["parts"] = [[1, 1, 4, 4]]
    with pytest.raises(DocumentError, match="tile the outline"):
        Layout.from_dict(d)


def test_rooms_around_the_stair_fill_small_pieces_first():
    from lib.solvers.precast.partition import _deal
    regions = [(0, 0, 8, 9), (8, 0, 11, 2), (8, 6, 11, 9)]     # 72, 6, 9 m²
    areas = {"living": 30.0, "bed": 14.0, "bath": 6.0, "study": 9.0, "hall": 10.0, "kitchen": 10.0}
    groups = _deal(regions, list(areas), areas, {n: set() for n in areas}, sorted(areas).index)
    assert groups[1] == ["bath"] and groups[2] == ["study"]
    assert sorted(groups[0]) == ["bed", "hall", "kitchen", "living"]


def test_layout_json_outside_the_outline_is_refused(generated):
    d = generated["02_two_bedroom_flat"].layout.to_dict()
    W = d["outline_m"][0]
    d["rooms"][0]["parts"] = [[0, 0, W + 1, 1]]
    with pytest.raises(DocumentError, match="leaves the"):
        Layout.from_dict(d)
