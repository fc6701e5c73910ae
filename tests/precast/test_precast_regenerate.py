"""Regeneration (§5.3): any set of proxies becomes a layout that tiles the outline exactly."""
import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from lib.model import Program, ProgramRoom
from lib.solvers.precast.layout import Grid
from lib.model.layout import Layout, NO_ROOM, PlacedRoom
from lib.solvers.precast.regenerate import align_boundary, corner_count, regenerate

W, H = 10.0, 8.0


def _layout(rects, kinds=None):
    n = len(rects)
    kinds = kinds or ["room"] * n
    prog = Program(rooms=tuple(ProgramRoom(f"r{i}", 10.0, kinds[i]) for i in range(n)), outline_m=(W, H))
    return Layout(prog, (W, H), tuple(PlacedRoom(f"r{i}", kinds[i], 0, (tuple(map(float, r)),), 10.0)
                                      for i, r in enumerate(rects)))


def _grid_layout(nx, ny):
    xs, ys = np.linspace(0, W, nx + 1), np.linspace(0, H, ny + 1)
    return [(xs[i], ys[j], xs[i + 1], ys[j + 1]) for i in range(nx) for j in range(ny)]


@st.composite
def perturbed(draw):
    nx, ny = draw(st.integers(1, 4)), draw(st.integers(1, 3))
    base = _grid_layout(nx, ny)
    jitter = st.floats(-1.5, 1.5, allow_nan=False)
    out = []
    for r in base:
        x0, y0, x1, y1 = (r[0] + draw(jitter), r[1] + draw(jitter), r[2] + draw(jitter), r[3] + draw(jitter))
        x0, x1 = sorted((min(max(x0, 0), W), min(max(x1, 0), W)))
        y0, y1 = sorted((min(max(y0, 0), H), min(max(y1, 0), H)))
        if x1 - x0 < 0.4:
            x1 = min(W, x0 + 0.4)
            x0 = x1 - 0.4
        if y1 - y0 < 0.4:
            y1 = min(H, y0 + 0.4)
            y0 = y1 - 0.4
        out.append((x0, y0, x1, y1))
    return base, out


@settings(max_examples=120, deadline=None)
@given(perturbed())
def test_regeneration_tiles_the_outline_exactly(case):
    base, proxies = case
    before, after = _layout(base), _layout(proxies)
    res = regenerate(before, after)
    lay = res.layout
    g = Grid.of(lay, 0)
    assert not g.overlap
    assert (g.labels != NO_ROOM).all()
    assert sum(r.area_m2 for r in lay.rooms) == pytest.approx(W * H, rel=1e-9)
    assert all(r.parts for r in lay.rooms)
    if res.status == "ok":
        # every room is one 4-connected piece
        from scipy.ndimage import label
        for i in range(len(lay.rooms)):
            assert label(g.labels == i)[1] == 1


def test_untouched_tiling_comes_back_unchanged():
    base = _grid_layout(3, 2)
    res = regenerate(_layout(base), _layout(base))
    assert [r.rect for r in res.layout.rooms] == [pytest.approx(r) for r in base]
    assert res.gap_cells == 0 and res.overlap_cells == 0


def test_boundary_room_is_translated_back():
    before = _layout([(0, 0, 5, 8), (5, 0, 10, 8)])
    after = _layout([(0.5, 0.2, 5.0, 8.2), (5, 0, 10, 8)])
    aligned = align_boundary(before, after)
    # on the west side: translated (its 4.5 m width kept); spanning south to north: stretched
    assert aligned.rooms[0].rect == pytest.approx((0.0, 0.0, 4.5, 8.0))


def test_gap_goes_to_the_closest_room():
    """A 1 m gap x ∈ [2, 3] between a 2 m wide room (centre 1.5 m from the gap's centre along x)
    and a 7 m one (centre 4 m away): the narrow room takes the gap."""
    before = _layout([(0, 0, 3, 8), (3, 0, 10, 8)])
    after = _layout([(0, 0, 2, 8), (3, 0, 10, 8)])   # gap x in [2, 3]; room 0 kept on the west side
    res = regenerate(before, after)
    assert res.layout.rooms[0].rect == pytest.approx((0, 0, 3, 8))
    assert res.gap_cells == 1


def test_overlap_goes_to_the_room_nearer_its_target():
    """Both rooms cover x ∈ [4, 6] (16 m²). Room 0 (target 10 m²) would have 48 m² with the strip,
    room 1 (target 48 m²) exactly its target: room 1 keeps the strip."""
    before = _layout([(0, 0, 5, 8), (5, 0, 10, 8)])
    after = _layout([(0, 0, 6, 8), (4, 0, 10, 8)])
    after = after.with_rooms([after.rooms[0], PlacedRoom("r1", "room", 0, after.rooms[1].parts, 48.0)])
    res = regenerate(before, after)
    assert res.layout.rooms[1].rect == pytest.approx((4, 0, 10, 8))
    assert res.layout.rooms[0].rect == pytest.approx((0, 0, 4, 8))


def test_stair_keeps_its_rectangle():
    before = _layout([(0, 0, 5, 8), (5, 0, 10, 8)], ["room", "stair"])
    after = _layout([(0, 0, 6, 8), (5.5, 0, 10, 8)], ["room", "stair"])
    res = regenerate(before, after)
    assert res.layout.rooms[1].rect == pytest.approx((5.5, 0, 10, 8))


@pytest.mark.parametrize("mask, corners", [
    ([[1, 1], [1, 1]], 4),
    ([[1, 1], [1, 0]], 6),
    ([[1, 0], [0, 1]], 8),
    ([[1, 1, 1], [1, 0, 1], [1, 1, 1]], 8),
])
def test_corner_count(mask, corners):
    assert corner_count(np.array(mask, bool)) == corners
