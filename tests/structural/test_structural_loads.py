"""Loads, capacities and feasibility (Steiner et al. 2016, §4.4–4.5, eqs. 4–10)."""
import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from lib.model import Materials
from lib.solvers.structural import analyze_building, beta_concentrated, side_load_pieces
from lib.solvers.structural.grid import BEAM_REAL, BEAM_WALL, GridSpec, Segment, build_grid
from lib.solvers.structural.loads import analyze_grid

from structural_helpers import one_level

C_CEIL = 25.0  # kN/m²


def rect_walls(x0, y0, x1, y1):
    return [Segment(x0, y0, x1, y0, BEAM_WALL, "exterior"), Segment(x1, y0, x1, y1, BEAM_WALL, "exterior"),
            Segment(x0, y1, x1, y1, BEAM_WALL, "exterior"), Segment(x0, y0, x0, y1, BEAM_WALL, "exterior")]


def spec_of(segments, forces=(), height=3.0, pins=()):
    return GridSpec(0, height, tuple(segments), tuple(pins), (), ((0.0, 0.0, 100.0, 100.0),), tuple(forces))


@pytest.mark.parametrize("a, b", [(4.0, 6.0), (5.0, 5.0), (3.0, 7.5)])
def test_slab_on_four_walls_triangles_and_trapezoids(a, b):
    """Short sides carry triangles a²/4, long sides trapezoids (b − a)a/2 + a²/4; all sums to a·b·C_ceil."""
    grid = build_grid(spec_of(rect_walls(0, 0, b, a)))
    assert len(grid.slabs) == 1
    result = analyze_grid(grid, Materials(C_ceil_kN_m2=C_CEIL))
    loads = {(bm.x0, bm.y0, bm.x1, bm.y1): w for bm, w in zip(grid.beams, result.beam_load_kN)}
    short = a * a / 4 * C_CEIL
    long = ((b - a) * a / 2 + a * a / 4) * C_CEIL
    assert loads[(0, 0, b, 0)] == pytest.approx(long, abs=1e-9)   # kN
    assert loads[(0, a, b, a)] == pytest.approx(long, abs=1e-9)
    assert loads[(0, 0, 0, a)] == pytest.approx(short, abs=1e-9)
    assert loads[(b, 0, b, a)] == pytest.approx(short, abs=1e-9)
    assert sum(result.beam_load_kN) == pytest.approx(a * b * C_CEIL, abs=1e-9)
    assert result.feasible


def test_force_positions_rectangle_centre_and_triangle_two_thirds():
    """§4.4: forces at the centre of the rectangle and 2/3 of the way along a whole triangle."""
    pieces = side_load_pieces(10.0, 4.0, 0.0, 10.0)
    (a1, s1), (a2, s2), (a3, s3) = pieces
    assert (a1, a2, a3) == pytest.approx((2.0, 12.0, 2.0))        # m²
    assert s1 == pytest.approx(2.0 / 3.0 * 2.0)                    # 2/3 of [0, a/2]
    assert s2 == pytest.approx(5.0)                                # centre of [a/2, l − a/2]
    assert s3 == pytest.approx(10.0 - 2.0 / 3.0 * 2.0)


@given(l=st.floats(1.0, 12.0), ratio=st.floats(0.1, 1.0), cut=st.floats(0.0, 1.0))
@settings(max_examples=60, deadline=None)
def test_split_side_pieces_add_up(l, ratio, cut):
    """A side split between two beams carries the same load and moment as the whole side."""
    a = l * ratio
    whole = side_load_pieces(l, a, 0.0, l)
    s = cut * l
    parts = side_load_pieces(l, a, 0.0, s) + side_load_pieces(l, a, s, l)
    assert sum(A for A, _ in parts) == pytest.approx(sum(A for A, _ in whole), rel=1e-9, abs=1e-12)
    assert sum(A * x for A, x in parts) == pytest.approx(sum(A * x for A, x in whole), rel=1e-9, abs=1e-9)
    assert sum(A for A, _ in whole) == pytest.approx(a * l / 2 - a * a / 4, rel=1e-9)


def test_real_beam_reactions_by_statics():
    """Eq. (5): a real beam passes its forces to its columns as a simply supported beam."""
    segs = rect_walls(0, 0, 8, 4) + [Segment(4, 0, 4, 4, BEAM_REAL, "split")]
    grid = build_grid(spec_of(segs), split=False)
    base = analyze_grid(grid, Materials(C_ceil_kN_m2=C_CEIL))
    # each 4 x 4 slab gives its side on the beam two triangles of 2 m² at 4/3 m and 8/3 m
    south = next(k for k, c in enumerate(grid.columns) if (c.x, c.y) == (4, 0))
    north = next(k for k, c in enumerate(grid.columns) if (c.x, c.y) == (4, 4))
    assert base.column_load_kN[south] == pytest.approx(2 * 2 * C_CEIL, abs=1e-9)
    assert base.column_load_kN[north] == pytest.approx(2 * 2 * C_CEIL, abs=1e-9)
    # a 90 kN point load 1 m from the south end: reactions 90·3/4 and 90·1/4
    loaded = build_grid(spec_of(segs, forces=[(4.0, 1.0, 4.0, 1.0, 90.0)]), split=False)
    r = analyze_grid(loaded, Materials(C_ceil_kN_m2=C_CEIL))
    assert r.column_load_kN[south] == pytest.approx(100.0 + 67.5, abs=1e-9)
    assert r.column_load_kN[north] == pytest.approx(100.0 + 22.5, abs=1e-9)


def test_column_carries_its_tributary_area():
    """N = tributary area × C_ceil: the centre column of a 12 x 12 floor split by stabilization."""
    from lib.solvers.structural import optimize_building
    b = one_level((0, 0, 12, 12))
    res = optimize_building(b, time_limit_s=30)
    lv = res.levels[0]
    stabilized = dict(lv.stages)["stabilized"]
    a = analyze_grid(stabilized, b.materials)
    centre = next(k for k, c in enumerate(stabilized.columns) if (c.x, c.y) == (6, 6))
    # 45° lines: four triangles of 6²/4 = 9 m² around the column
    assert a.column_load_kN[centre] == pytest.approx(4 * 9 * b.materials.C_ceil_kN_m2, abs=1e-9)


@given(a_l=st.floats(0.0, 20.0), h_c=st.floats(0.5, 4.0), A_b=st.floats(0.01, 0.2), ratio=st.floats(0.05, 1.0))
@settings(max_examples=200, deadline=None)
def test_beta_within_its_bounds(a_l, h_c, A_b, ratio):
    """Eq. (8): 1 ≤ β ≤ min(1.25 + a_l/(2 h_c), 1.5), and β is the formula where that allows."""
    A_cf = A_b / ratio
    beta = beta_concentrated(a_l, h_c, A_b, A_cf)
    upper = min(1.25 + a_l / (2 * h_c), 1.5)
    assert 1.0 - 1e-12 <= beta <= upper + 1e-12
    raw = (1 + 0.3 * a_l / h_c) * (1.5 - 1.1 * A_b / A_cf)
    if 1.0 <= raw <= upper:
        assert beta == pytest.approx(raw)


def test_wall_capacity_and_column_capacities():
    """Eq. (6) Ω = l·T·C_wall for walls; C_col for real columns; eq. (7) for wall columns."""
    mats = Materials(C_col_kN=3000.0, C_wall_kN_m2=12000.0, C_concentrate_kN_m2=8000.0, wall_thickness_m=0.3)
    segs = rect_walls(0, 0, 8, 4) + [Segment(4, 0, 4, 4, BEAM_REAL, "split")]
    grid = build_grid(spec_of(segs, height=2.8), split=False)
    r = analyze_grid(grid, mats)
    for bm, cap in zip(grid.beams, r.beam_capacity_kN):
        if bm.kind == BEAM_WALL:
            assert cap == pytest.approx(bm.length_m * 0.3 * 12000.0)
        else:
            assert cap is None
    k = next(k for k, c in enumerate(grid.columns) if (c.x, c.y) == (4, 0))
    h_c = 1.4
    A_b = 0.09
    A_cf = 2 * min(4 / 2, h_c * math.tan(math.radians(30))) * 0.3
    beta = beta_concentrated(4.0 - 0.15, h_c, A_b, A_cf)
    assert r.column_capacity_kN[k] == pytest.approx(beta * A_b * 8000.0)


def test_unstable_wall_column_marks_its_walls():
    """§4.5: the wall beams next to an overloaded wall column are infeasible too."""
    segs = rect_walls(0, 0, 8, 8) + [Segment(4, 0, 4, 8, BEAM_REAL, "split")]
    grid = build_grid(spec_of(segs), split=False)
    r = analyze_grid(grid, Materials(C_ceil_kN_m2=300.0, C_concentrate_kN_m2=1000.0))
    bad_cols = [grid.columns[k] for k, ok in enumerate(r.column_feasible) if not ok]
    assert {(c.x, c.y) for c in bad_cols} == {(4, 0), (4, 8)}
    for bm, ok in zip(grid.beams, r.beam_feasible):
        if bm.kind == BEAM_WALL:
            touches = {(bm.x0, bm.y0), (bm.x1, bm.y1)} & {(4, 0), (4, 8)}
            assert ok == (not touches)


def test_long_slab_and_long_real_beam_are_infeasible():
    """The 8 m span of §4.2: a slab whose short side is over 8 m cannot be carried."""
    r = analyze_building(one_level((0, 0, 12, 9)))[0]
    assert not all(r.analysis.slab_feasible)
    r = analyze_building(one_level((0, 0, 12, 8)))[0]
    assert r.feasible


def test_equilibrium_on_every_example_level(examples):
    """What is applied (slabs + loads from above) equals what walls and columns carry."""
    for name, b in examples.items():
        for lv in analyze_building(b):
            a, g = lv.analysis, lv.grid
            carried = sum(a.column_load_kN) + sum(w for bm, w in zip(g.beams, a.beam_load_kN) if bm.kind == BEAM_WALL)
            assert carried == pytest.approx(a.total_applied_kN, rel=1e-9), name


def test_loads_accumulate_down_the_floors(examples):
    """Every floor carries its own slab and all the floors above it."""
    levels = analyze_building(examples["14_building_D"])
    slab = [sum(lv.analysis.slab_load_kN) for lv in levels]
    for k, lv in enumerate(levels):
        assert lv.analysis.total_applied_kN == pytest.approx(sum(slab[k:]), rel=1e-9)
