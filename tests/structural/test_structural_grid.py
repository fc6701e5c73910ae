"""Structural grid generation (Steiner et al. 2016, §4.1, §4.3)."""
import pytest

from lib.model import Building, Level, Opening, Projection, Room, Stair, Void
from lib.solvers.structural import analyze_building
from lib.solvers.structural.grid import (BEAM_REAL, KIND_FIXED_REAL, KIND_FIXED_WALL, Segment,
                                         base_interior_walls, node_segments)

from structural_helpers import one_level


def kinds_at(grid):
    return {(c.x, c.y): c.kind for c in grid.columns}


def test_noding_splits_crossings_and_keeps_the_wall():
    net = node_segments([Segment(0, 0, 4, 0, "real"), Segment(2, -1, 2, 1, "real"), Segment(1, 0, 3, 0, "wall")])
    pts = sorted(zip(net.xs, net.ys))
    assert (2.0, 0.0) in pts
    on_x_axis = sorted((min(net.xs[a], net.xs[b]), max(net.xs[a], net.xs[b]), k)
                       for a, b, k, _ in net.edges if net.ys[a] == net.ys[b] == 0)
    assert on_x_axis == [(0, 1, "real"), (1, 2, "wall"), (2, 3, "wall"), (3, 4, "real")]


def test_rectangle_of_walls_is_four_fixed_wall_columns():
    g = analyze_building(one_level((0, 0, 6, 4)))[0].grid
    assert kinds_at(g) == {(0, 0): KIND_FIXED_WALL, (6, 0): KIND_FIXED_WALL, (6, 4): KIND_FIXED_WALL,
                           (0, 4): KIND_FIXED_WALL}
    assert [s.rect for s in g.slabs] == [(0, 0, 6, 4)]


@pytest.mark.parametrize("projection", [(0, 6, 4, 10), (6, 0, 9, 4), (2, -3, 6, 0)])
def test_l_shaped_floor_gives_only_rectangular_slabs(projection):
    """§4.3: slabs are split by beams from reflex corners until every one is a rectangle."""
    b = one_level((0, 0, 8, 6), projections=(Projection("P", projection),))
    g = analyze_building(b)[0].grid
    assert not g.diagnostics
    area = sum(s.area_m2 for s in g.slabs)
    assert area == pytest.approx(b.levels[0].envelope().area)
    for s in g.slabs:
        x0, y0, x1, y1 = s.rect
        assert x1 > x0 and y1 > y0
    splits = [bm for bm in g.beams if bm.origin == "split"]
    assert len(splits) == 1 and splits[0].kind == BEAM_REAL


def test_u_shape_and_dangling_wall_are_split():
    """A free wall end (inner angle 360°) also gets a beam to the next wall."""
    b = one_level((0, 0, 10, 6), rooms=(Room("R", (0, 0, 4, 6)), Room("S", (4, 0, 7, 3))))
    g = analyze_building(b)[0].grid
    assert not g.diagnostics
    assert sum(s.area_m2 for s in g.slabs) == pytest.approx(60.0)


def test_only_walls_on_every_floor_carry_loads():
    """The base grid keeps interior walls present on all floors (§4.3)."""
    lv0 = Level("L0", 3.0, (0, 0, 10, 6), rooms=(Room("A", (0, 0, 5, 6)), Room("B", (5, 0, 10, 3))))
    lv1 = Level("L1", 3.0, (0, 0, 10, 6), rooms=(Room("C", (0, 0, 5, 6)), Room("D", (5, 3, 10, 6))))
    walls = base_interior_walls(Building(levels=(lv0, lv1)))
    lines = {(s.x0, s.y0, s.x1, s.y1) for s in walls}
    assert (5.0, 0.0, 5.0, 6.0) in lines          # x = 5 on both floors
    # B's north wall (y = 3, x 5..10) is D's south wall: also on both floors
    assert (5.0, 3.0, 10.0, 3.0) in lines
    lv1b = Level("L1", 3.0, (0, 0, 10, 6), rooms=(Room("C", (0, 0, 4, 6)),))

    def inside(s):
        return 0 < s.x0 < 10 and 0 < s.x1 < 10 if s.x0 == s.x1 else 0 < s.y0 < 6
    # C's wall at x = 4 is on one floor only: a partition, not part of the base grid
    assert [s for s in base_interior_walls(Building(levels=(lv0, lv1b))) if inside(s)] == []


def test_opening_becomes_lintel_between_fixed_jambs():
    b = one_level((0, 0, 8, 5), openings=(Opening("W", "window", "boundary", "south", 2.0, 1.5, 1.2, 0.9),))
    g = analyze_building(b)[0].grid
    lintel = [bm for bm in g.beams if bm.origin == "lintel"]
    assert [(bm.kind, bm.x0, bm.x1, bm.y0) for bm in lintel] == [(BEAM_REAL, 2.0, 3.5, 0.0)]
    k = kinds_at(g)
    assert k[(2.0, 0.0)] == k[(3.5, 0.0)] == KIND_FIXED_WALL


def test_void_and_stair_of_the_floor_above():
    """Four fixed real columns under a void; two under the foot of a stair, tied to walls."""
    up = Level("L1", 3.0, (0, 0, 12, 8), voids=(Void("V", (4, 2, 6, 6)),),
               stairs=(Stair("S", (8, 1, 9.2, 7.2), "+y", 0.5),))
    b = Building(levels=(Level("L0", 3.0, (0, 0, 12, 8)), up, Level("L2", 3.0, (0, 0, 12, 8))))
    g = analyze_building(b)[0].grid
    k = kinds_at(g)
    for p in ((4, 2), (6, 2), (4, 6), (6, 6), (8, 1), (9.2, 1)):
        assert k[p] == KIND_FIXED_REAL, p
    void_slabs = [s for s in g.slabs if s.is_void]
    assert [s.rect for s in void_slabs] == [(4, 2, 6, 6)]
    # the void's corners are tied to the walls along its short (x) sides
    assert any(bm.origin == "void_link" and bm.y0 == bm.y1 == 2 and bm.x0 == 0 for bm in g.beams)
    assert not g.diagnostics


def test_columns_carried_down_keep_their_load():
    """A real column of the floor above stands on a fixed real column with that load as ω_I."""
    up = Level("L1", 3.0, (0, 0, 12, 12))
    b = Building(levels=(Level("L0", 3.0, (0, 0, 12, 12)), up))
    from lib.solvers.structural import optimize_building
    res = optimize_building(b, time_limit_s=30)
    top = next(lv for lv in res.levels if lv.index == 1)
    ground = next(lv for lv in res.levels if lv.index == 0)
    for c, w in zip(top.grid.columns, top.analysis.column_load_kN):
        if not c.is_wall:
            below = [d for d in ground.grid.columns if (d.x, d.y) == (c.x, c.y)]
            assert below and below[0].kind == KIND_FIXED_REAL and below[0].initial_load_kN == pytest.approx(w)


def _real_beams(g):
    return sorted((b.x0, b.y0, b.x1, b.y1) for b in g.beams if b.kind == "real" and b.origin != "lintel")


def test_a_split_that_would_end_in_a_window_takes_the_other_wall():
    """Room (0, 6)–(5, 10) in a 10 x 10 m plan: its corner (5, 6) is split by the shorter ray,
    east (5 m); with a window at (10, 5)–(10, 7) that ray would put a column in the window,
    so the split runs south (6 m) to the plain wall instead."""
    from lib.solvers.structural.grid import build_grid, columns_in_openings, grid_spec
    room = (Room("R", (0.0, 6.0, 5.0, 10.0)),)
    plain = build_grid(grid_spec(one_level((0, 0, 10, 10), rooms=room), 0))
    assert _real_beams(plain) == [(5.0, 6.0, 10.0, 6.0)]
    window = (Opening("W", "window", "boundary", "east", 5.0, 2.0, 1.2, 0.9),)
    g = build_grid(grid_spec(one_level((0, 0, 10, 10), rooms=room, openings=window), 0))
    assert _real_beams(g) == [(5.0, 0.0, 5.0, 6.0)]
    assert columns_in_openings(g) == 0 and not g.diagnostics

