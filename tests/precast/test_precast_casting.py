"""Casting (§6): face layers, direct and optimized cut counts."""
import pytest

from lib.model import Program, ProgramRoom
from lib.solvers.precast import cast_layout
from lib.solvers.precast.layout import Grid
from lib.model.layout import Layout, NO_ROOM, PlacedRoom


def _one_room(W, H, panels=(0.4, 0.6), kind="storage", t=0.2):
    prog = Program(rooms=(ProgramRoom("s", W * H, kind),), outline_m=(W, H), panels_m=panels, wall_thickness_m=t)
    return Layout(prog, (W, H), (PlacedRoom("s", kind, 0, ((0, 0, W, H),), W * H),))


def _lengths(pieces):
    return sorted(p.end_mm - p.start_mm for p in pieces)


def test_single_room_layers():
    """A 3 × 2 m room with 0.2 m walls: outer faces 3.2, 3.2, 2.2, 2.2 m; inner 2.8, 2.8, 1.8, 1.8 m."""
    res = cast_layout(_one_room(3.0, 2.0), optimize=False)
    assert _lengths(res.pieces_direct) == [1800, 1800, 2200, 2200, 2800, 2800, 3200, 3200]
    # panels 0.4 / 0.6 fill every even number of decimetres ≥ 0.4 m: no cut
    assert res.cuts_direct == 0


def test_two_rooms_t_junction_layers():
    """6 × 3 m split at x = 3: the south and north outer faces run through (6.2 m), the inner
    faces stop at the partition (2.8 m each), the partition has two 2.8 m faces."""
    prog = Program(rooms=(ProgramRoom("a", 9.0, "storage"), ProgramRoom("b", 9.0, "storage")),
                   adjacency=(), outline_m=(6.0, 3.0), panels_m=(0.6,))
    lay = Layout(prog, (6.0, 3.0), (PlacedRoom("a", "storage", 0, ((0, 0, 3, 3),), 9.0),
                                    PlacedRoom("b", "storage", 0, ((3, 0, 6, 3),), 9.0)))
    res = cast_layout(lay, optimize=False)
    assert _lengths(res.pieces_direct) == sorted([6200, 6200, 3200, 3200] + [2800] * 4 + [2800] * 4)


def test_traverse_removes_the_cuts_of_a_single_room():
    """3.1 × 2 m: the south and north walls have 3.3 m outer and 2.9 m inner faces, odd
    decimetres that 0.4 / 0.6 m panels cannot fill: 4 cuts. Moving the east wall by 0.1 m fixes all."""
    res = cast_layout(_one_room(3.1, 2.0))
    assert res.cuts_direct == 4
    assert res.cuts_optimized == 0
    assert res.max_shift_m == pytest.approx(0.1)
    assert res.layout.outline_m[0] in (pytest.approx(3.0), pytest.approx(3.2))


def test_keep_outline_keeps_the_cuts_of_a_fixed_outline():
    res = cast_layout(_one_room(3.1, 2.0), keep_outline=True)
    assert res.layout.outline_m == (3.1, 2.0)
    assert res.cuts_optimized == 4


def test_window_splits_both_faces():
    """A bedroom gets a 1.2 m window on its longest outer wall; the pieces beside it are
    filled separately and the window takes special panels above and below on both faces."""
    res = cast_layout(_one_room(4.0, 3.0, panels=(0.2,), kind="bedroom"), optimize=False)
    assert len(res.openings_direct) == 1 and res.openings_direct[0].kind == "window"
    assert res.special_panels == 4
    total = sum(p.end_mm - p.start_mm for p in res.pieces_direct)
    assert total == 2 * (4200 + 3200 + 3800 + 2800) - 2 * 1200


def test_casting_never_raises_the_cut_count(generated):
    for name, res in generated.items():
        c = res.casting
        assert c.cuts_optimized <= c.cuts_direct, name
        assert c.cuts_optimized == sum(p.is_cut for p in c.pieces_optimized)


def test_optimized_casting_saves_most_cuts(generated):
    """The paper: 49 → 9, 56 → 20, 72 → 26 (64–82 % fewer). We ask for at least half here; the
    benchmark prints every example."""
    for name, res in generated.items():
        c = res.casting
        assert c.cuts_optimized <= 0.5 * c.cuts_direct, name


def test_cast_layout_still_tiles_and_stairs_stay_aligned(generated):
    for name, res in generated.items():
        lay = res.layout
        for s in range(lay.program.storeys):
            g = Grid.of(lay, s)
            assert not g.overlap and (g.labels != NO_ROOM).all(), name
        stairs = [r.rect for r in lay.rooms if r.kind == "stair"]
        assert all(st == pytest.approx(stairs[0], abs=1e-9) for st in stairs), name


def test_cast_coordinates_are_whole_millimetres(generated):
    for res in generated.values():
        for r in res.layout.rooms:
            for p in r.parts:
                assert all(abs(v * 1000 - round(v * 1000)) < 1e-6 for v in p)


def test_panels_wider_than_every_wall_are_refused():
    with pytest.raises(ValueError, match="wider than every wall"):
        cast_layout(_one_room(2.0, 2.0, panels=(3.0,)))


def test_floor_by_floor_shares_outline(generated):
    res = generated["05_three_storey_apartments"]
    W, H = res.layout.outline_m
    for s in range(3):
        g = Grid.of(res.layout, s)
        assert g.xs[-1] == pytest.approx(W) and g.ys[-1] == pytest.approx(H)


def test_wall_segment_types_of_fig_7():
    """6 × 3 m split at x = 3 (t = 0.2 m). The partition ends on the south and north walls,
    which run on both ways: two neighbours at each end, both faces 0.2 m shorter. The south-west
    half has the west wall at an outer corner (one neighbour; its south face runs 0.1 m past the
    centre line, its north face stops 0.1 m short) and at its east end the partition and the
    south-east half (two neighbours; the south face runs on, the north face stops)."""
    from lib.solvers.precast.casting import segment_types
    prog = Program(rooms=(ProgramRoom("a", 9.0, "storage"), ProgramRoom("b", 9.0, "storage")),
                   outline_m=(6.0, 3.0), panels_m=(0.6,))
    lay = Layout(prog, (6.0, 3.0), (PlacedRoom("a", "storage", 0, ((0, 0, 3, 3),), 9.0),
                                    PlacedRoom("b", "storage", 0, ((3, 0, 6, 3),), 9.0)))
    types = {(w.x0, w.y0, w.x1, w.y1): (n, d) for w, n, d in segment_types(lay, 0)}
    assert types[(3.0, 0.0, 3.0, 3.0)] == ((2, 2), (-200, -200))
    assert types[(0.0, 0.0, 3.0, 0.0)] == ((1, 2), (100, -200))
    assert types[(0.0, 0.0, 0.0, 3.0)] == ((1, 1), (200, -200))
    # a cross: four rooms around (3, 3) in a 6 × 6 outline: every inner half meets three walls there
    prog4 = Program(rooms=tuple(ProgramRoom(n, 9.0, "storage") for n in "abcd"), outline_m=(6.0, 6.0))
    quads = ((0, 0, 3, 3), (3, 0, 6, 3), (0, 3, 3, 6), (3, 3, 6, 6))
    lay4 = Layout(prog4, (6.0, 6.0), tuple(PlacedRoom(n, "storage", 0, (q,), 9.0) for n, q in zip("abcd", quads)))
    t4 = {(w.x0, w.y0, w.x1, w.y1): (n, d) for w, n, d in segment_types(lay4, 0)}
    assert t4[(3.0, 0.0, 3.0, 3.0)][0] == (2, 3)
