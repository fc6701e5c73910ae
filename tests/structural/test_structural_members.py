"""Columns and beams stored on a level (``Level.columns``, ``Level.beams``) in the grid (§4.3, §5)."""
import pytest

from lib.model import Beam, Building, Column, Level, Materials
from lib.solvers.structural import added_elements, check_building, optimize_building
from lib.solvers.structural.grid import KIND_FIXED_REAL, KIND_FIXED_WALL, KIND_VARIABLE_REAL, build_grid, grid_spec
from lib.solvers.structural.loads import analyze_grid

from structural_helpers import one_level

C = Materials().C_ceil_kN_m2


def _grid(b, k=0):
    return build_grid(grid_spec(b, k))


def _at(grid, x, y):
    (k,) = [k for k, c in enumerate(grid.columns) if abs(c.x - x) < 1e-9 and abs(c.y - y) < 1e-9]
    return k


def test_a_column_in_the_middle_of_a_square_slab_carries_its_quarter():
    """8 x 8 m slab, column at the centre: beams to the four walls, four 4 x 4 m slabs.

    Each beam is loaded by two 45° triangles of 4 m² (a square slab's side), symmetric about
    its middle, and passes half of its 8·C_ceil to the column: the column carries
    4 · 4 · C_ceil = 16 m² of slab, a quarter of the 64 m², as the tributary area says.
    """
    b = one_level((0, 0, 8, 8), columns=(Column("C1", 4.0, 4.0),))
    g = _grid(b)
    a = analyze_grid(g, b.materials)
    k = _at(g, 4, 4)
    assert g.columns[k].kind == KIND_FIXED_REAL
    assert sorted(s.rect for s in g.slabs) == [(0, 0, 4, 4), (0, 4, 4, 8), (4, 0, 8, 4), (4, 4, 8, 8)]
    assert a.column_load_kN[k] == pytest.approx(16 * C)
    walls = sum(w for bm, w in zip(g.beams, a.beam_load_kN) if bm.kind == "wall")
    # the beams' other ends stand on the walls' midpoints, 4·C_ceil each; nothing lost or counted twice
    assert [a.column_load_kN[_at(g, x, y)] for x, y in ((4, 0), (8, 4), (0, 4), (4, 8))] == pytest.approx([4 * C] * 4)
    assert walls + sum(a.column_load_kN) == pytest.approx(64 * C)
    # without the column the same plan is one slab on its walls
    assert len(_grid(one_level((0, 0, 8, 8))).columns) == 4


def test_a_stored_beam_between_walls_ends_on_fixed_wall_columns():
    """8 x 6 m, a beam at x = 4: two 4 x 6 m slabs; each puts a trapezoid of
    l·a/2 − a²/4 = 12 − 4 = 8 m² on it, and each end takes half of the 16·C_ceil."""
    b = one_level((0, 0, 8, 6), beams=(Beam("B1", 4.0, 0.0, 4.0, 6.0),))
    g = _grid(b)
    a = analyze_grid(g, b.materials)
    for y in (0, 6):
        k = _at(g, 4, y)
        assert g.columns[k].kind == KIND_FIXED_WALL
        assert a.column_load_kN[k] == pytest.approx(8 * C)
    assert sorted(s.rect for s in g.slabs) == [(0, 0, 4, 6), (4, 0, 8, 6)]


def test_stored_beams_are_split_where_they_cross():
    b = one_level((0, 0, 8, 6), beams=(Beam("B1", 0.0, 3.0, 8.0, 3.0), Beam("B2", 4.0, 0.0, 4.0, 6.0)))
    g = _grid(b)
    assert g.columns[_at(g, 4, 3)].kind == KIND_VARIABLE_REAL       # a crossing, not a stored column
    assert sum(bm.kind == "real" for bm in g.beams) == 4
    assert len(g.slabs) == 4


def test_a_column_upstairs_is_carried_down_with_its_load():
    lv0 = Level(id="L0", height_m=3.0, boundary=(0, 0, 8, 8))
    lv1 = Level(id="L1", height_m=3.0, boundary=(0, 0, 8, 8), columns=(Column("C1", 4.0, 4.0),))
    r = check_building(Building(levels=(lv0, lv1)))
    up, down = r.levels[1], r.levels[0]
    k_up, k_down = _at(up.grid, 4, 4), _at(down.grid, 4, 4)
    assert down.grid.columns[k_down].kind == KIND_FIXED_REAL
    assert down.grid.columns[k_down].initial_load_kN == pytest.approx(up.analysis.column_load_kN[k_up])
    assert down.analysis.column_load_kN[k_down] == pytest.approx(32 * C)    # its own quarter plus the one above


def test_a_diagonal_beam_is_named_and_left_out():
    b = one_level((0, 0, 8, 6), beams=(Beam("B7", 0.0, 0.0, 8.0, 6.0),))
    r = check_building(b)
    assert "B7" in " ".join(r.levels[0].grid.notes)
    assert r.levels[0].to_dict()["notes"] and len(r.levels[0].grid.slabs) == 1


def _roundtrip(result):
    """Check the optimized building after a trip through JSON; per level (added, re-checked added)."""
    saved = Building.from_json(result.optimized.to_json())
    check = check_building(saved)
    return saved, check, [(lv.added, added_elements(lv.stages[0][1], cl.grid))
                          for lv, cl in zip(result.levels, check.levels)]


def test_the_optimized_square_is_stored_and_checks_stable():
    b = one_level((0, 0, 12, 12))
    assert not check_building(b).feasible
    res = optimize_building(b)
    saved, check, pairs = _roundtrip(res)
    assert check.feasible and pairs[0][0] == pairs[0][1] == {"real_columns": 1, "wall_columns": 3, "real_beams": 2}
    lv = saved.levels[0]
    assert [(c.x, c.y) for c in lv.columns] == [(6.0, 6.0)] and len(lv.beams) == 2
    assert b.levels[0].columns == () and res.building.levels[0].columns == ()   # inputs untouched
    # optimizing the stored building again adds nothing
    again = optimize_building(saved)
    assert again.feasible and again.totals == {"real_columns": 0, "wall_columns": 0, "real_beams": 0}


def test_a_stored_column_stays_where_it_is_when_optimizing():
    b = one_level((0, 0, 12, 12), columns=(Column("C1", 4.0, 5.0),))
    res = optimize_building(b)
    assert res.feasible
    k = _at(res.levels[0].grid, 4, 5)
    assert res.levels[0].grid.columns[k].kind == KIND_FIXED_REAL


def test_a_beam_ending_in_the_slab_is_continued_to_the_walls_and_a_column_on_a_wall_is_a_wall_column():
    """§4.3: a column whose free angle exceeds 180° (a beam's free end) gets a beam to the next
    wall, so the stored beam's ends stay fixed real columns and the slabs stay rectangles."""
    b = one_level((0, 0, 8, 6), beams=(Beam("B1", 2.0, 3.0, 5.0, 3.0),), columns=(Column("C1", 3.0, 0.0),))
    g = _grid(b)
    assert not g.diagnostics
    assert g.columns[_at(g, 2, 3)].kind == g.columns[_at(g, 5, 3)].kind == KIND_FIXED_REAL
    assert g.columns[_at(g, 3, 0)].kind == KIND_FIXED_WALL
    assert sorted(s.rect for s in g.slabs) == [(0, 0, 8, 3), (0, 3, 8, 6)]


def test_the_global_layout_of_two_floors_is_stored_on_both_and_checks_back():
    """Two open 16 x 16 m floors (C_col 2000 kN): the global search puts columns on both floors;
    the upper floor's stored columns are carried down to the ground floor by the check."""
    b = Building(levels=tuple(Level(f"E{i}", 3.0, (0.0, 0.0, 16.0, 16.0)) for i in range(2)),
                 materials=Materials(C_col_kN=2000.0))
    res = optimize_building(b, global_mode=True)
    saved, check, pairs = _roundtrip(res)
    assert res.feasible and check.feasible
    assert all(a == b for a, b in pairs)
    assert len(saved.levels[1].columns) == res.levels[1].added["real_columns"] > 0


def test_members_outside_the_plan_are_named_and_left_out():
    """The model refuses them in a document; an edit of the outline can still leave them out."""
    from dataclasses import replace
    b = one_level((0, 0, 8, 6), columns=(Column("C1", 4.0, 3.0),), beams=(Beam("B1", 2.0, 0.0, 2.0, 6.0),))
    smaller = b.with_level(0, replace(b.levels[0], boundary=(0.0, 0.0, 3.0, 1.0)))
    g = check_building(smaller, fix=False).levels[0].grid
    assert {"C1", "B1"} <= {n.split()[1] for n in g.notes}
    assert len(g.columns) == 4 and len(g.slabs) == 1
    assert not _grid(b).notes
