"""Stabilization never calls a solvable plan impossible (regular bay grids beside §5's rounds).

Known upper bounds are hand designs, built here as documents and passed by the project's own
``check`` first (C_ceil 25 kN/m², T_wall 0.25 m):

- 7.5 × 6 m, one storey, C_wall 60 and 80 kN/m² (walls bear 15 and 20 kN/m, the 45° split
  puts up to 22.5 kN/m on them): four real columns at (2.5, 2), (5, 2), (2.5, 4), (5, 4) with
  real beams along x = 2.5, 5 and y = 2, 4;
- 12 × 9 m at C_wall 80: a 4 × 3-bay grid, six columns and five beams.

The optimizer's result must be stable, add at most two real columns more than the hand
design, and pass ``check`` again once saved as JSON and read back. On the weak-walls example
the material hint is the least value on the two-figure scale that works: stable there and
not one step below.
"""

import pytest

from lib.model import Beam, Building, Column, Level, Materials
from lib.solvers.structural import check_building, optimize_building
from lib.solvers.structural.grid import build_grid, grid_spec
from lib.solvers.structural.loads import analyze_grid
from lib.solvers.structural.optimize import _ladder, with_needed_materials
from lib.solvers.structural.stabilize import bay_grid_segments, search_bay_grids

from structural_helpers import ROOT, assert_nothing_added, consistency_check_passes


def storey(w, h, C_wall, columns=(), beams=()) -> Building:
    return Building(levels=(Level("L0", 3.0, (0.0, 0.0, w, h), columns=tuple(columns), beams=tuple(beams)),),
                    materials=Materials(C_wall_kN_m2=C_wall, C_ceil_kN_m2=25.0, wall_thickness_m=0.25))


def hand_design(w, h, C_wall, xs, ys) -> Building:
    """Real columns where the lines x = xs and y = ys cross, real beams along the lines."""
    cols = [Column(f"C{i}", x, y) for i, (x, y) in enumerate((x, y) for x in xs for y in ys)]
    beams = [Beam(f"BX{i}", x, 0.0, x, h) for i, x in enumerate(xs)]
    beams += [Beam(f"BY{i}", 0.0, y, w, y) for i, y in enumerate(ys)]
    return storey(w, h, C_wall, cols, beams)


CASES = [  # (w, h, C_wall, hand design's lines x, lines y)
    (7.5, 6.0, 60.0, (2.5, 5.0), (2.0, 4.0)),
    (7.5, 6.0, 80.0, (2.5, 5.0), (2.0, 4.0)),
    (12.0, 9.0, 80.0, (3.0, 6.0, 9.0), (3.0, 6.0)),
]


def saved_and_checked(b: Building):
    again = Building.from_json(b.to_json())
    return check_building(again)


@pytest.mark.parametrize("w,h,C_wall,xs,ys", CASES)
def test_the_hand_designs_pass_check(w, h, C_wall, xs, ys):
    """The upper bounds are real: the plain plan fails, the hand design passes ``check``."""
    assert not check_building(storey(w, h, C_wall)).feasible
    hand = hand_design(w, h, C_wall, xs, ys)
    r = saved_and_checked(hand)
    assert r.feasible and not r.violations
    (lv,) = r.levels
    assert lv.members["real_columns"] == len(xs) * len(ys)


@pytest.mark.parametrize("w,h,C_wall,xs,ys", CASES)
def test_optimize_stabilizes_with_no_more_than_two_columns_over_the_hand_design(w, h, C_wall, xs, ys):
    res = optimize_building(storey(w, h, C_wall), time_limit_s=120)
    assert res.status == "stable" and res.feasible, res.reason
    assert res.totals["real_columns"] <= len(xs) * len(ys) + 2
    r = saved_and_checked(res.optimized)                       # saved, read back, checked
    assert r.feasible
    (lv,) = r.levels
    assert lv.members["real_columns"] == res.levels[0].members["real_columns"]


def test_a_bay_grid_at_thirds_is_the_hand_design():
    """3 × 3 bays of the 7.5 × 6 m storey put columns where the hand design has them, and
    that grid is stable at C_wall 60."""
    b = storey(7.5, 6.0, 60.0)
    spec = grid_spec(b, 0)
    initial = build_grid(spec)
    segs = bay_grid_segments(spec, initial, 3, 3, range(len(initial.slabs)), local=False)
    grid = build_grid(spec, segs)
    assert sorted((c.x, c.y) for c in grid.columns if not c.is_wall) == [(2.5, 2.0), (2.5, 4.0), (5.0, 2.0),
                                                                          (5.0, 4.0)]
    assert analyze_grid(grid, b.materials).feasible
    found = search_bay_grids(spec, initial, b.materials, max_added_columns=7)
    assert found.results and all(r.analysis.feasible for r in found.results)
    assert found.tried >= 10


@pytest.fixture(scope="module")
def weak_walls_example():
    """examples/buildings/15_weak_walls.json and its optimization, run once for the tests that
    read its answer."""
    b = Building.from_json((ROOT / "examples" / "buildings" / "15_weak_walls.json").read_text())
    return b, optimize_building(b, time_limit_s=300)


def test_weak_walls_example_says_what_would_work(weak_walls_example):
    """examples/buildings/15_weak_walls.json (with doors between the rooms) keeps its plan and
    names a C_wall that was checked to work."""
    b, res = weak_walls_example
    assert consistency_check_passes(b)
    assert_nothing_added(res, b)
    assert res.needed_checked and res.needed["C_wall_kN_m2"] > b.materials.C_wall_kN_m2


def test_the_weak_walls_hint_is_the_least_value_that_works(weak_walls_example):
    """examples/buildings/15_weak_walls.json: at 800 kN/m² the optimizer already stabilizes it,
    so the hint is below that; it is stable at the hint and not one step (two figures) below."""
    b, res = weak_walls_example
    assert optimize_building(with_needed_materials(b, {"C_wall_kN_m2": 800.0}), time_limit_s=120).status == "stable"
    assert res.status == "unstable" and res.needed_checked
    v = res.needed["C_wall_kN_m2"]
    assert b.materials.C_wall_kN_m2 < v <= 800.0
    assert f"C_wall ≥ {v:g} kN/m²" in res.reason and "(checked" in res.reason
    at = optimize_building(with_needed_materials(b, {"C_wall_kN_m2": v}), time_limit_s=120)
    assert at.status == "stable"
    assert saved_and_checked(at.optimized).feasible
    lower = _ladder(b.materials.C_wall_kN_m2, v)
    step_below = lower[-2] if len(lower) > 1 else b.materials.C_wall_kN_m2
    # whether it stands is all that is asked of the step below: no search for what would
    below = optimize_building(with_needed_materials(b, {"C_wall_kN_m2": step_below}), time_limit_s=120,
                              find_needed=False)
    assert below.status == "unstable"
    assert f"{step_below:g} kN/m² it does not" in res.reason


def test_ladder_is_two_significant_figures():
    assert _ladder(60.0, 90.0) == [61.0, 62.0, 63.0, 64.0, 65.0, 66.0, 67.0, 68.0, 69.0, 70.0, 71.0, 72.0, 73.0,
                                   74.0, 75.0, 76.0, 77.0, 78.0, 79.0, 80.0, 81.0, 82.0, 83.0, 84.0, 85.0, 86.0,
                                   87.0, 88.0, 89.0, 90.0]
    assert _ladder(990.0, 1100.0) == [1000.0, 1100.0]


def four_rooms(C_wall) -> Building:
    """A 12.1 × 9.35 m plan of four rooms (a new user's first plan), one storey."""
    from lib.model import Room
    w, h, x, y = 12.1, 9.35, 6.05, 4.675
    rooms = (Room("R1", (0, 0, x, y)), Room("R2", (x, 0, w, y)), Room("R3", (0, y, x, h)), Room("R4", (x, y, w, h)))
    return Building(levels=(Level("L0", 3.0, (0.0, 0.0, w, h), rooms=rooms),),
                    materials=Materials(C_wall_kN_m2=C_wall))


def test_four_rooms_on_weak_walls_are_stabilized_or_given_the_least_wall():
    """At C_wall 100 kN/m² the rounds found nothing (and the hint said 150); bay grids of
    beams carry it. At 60 the hint is the least value that works, and checked."""
    res = optimize_building(four_rooms(100.0), time_limit_s=60)
    assert res.status == "stable" and saved_and_checked(res.optimized).feasible
    res = optimize_building(four_rooms(60.0), time_limit_s=120)
    assert res.status == "unstable" and res.needed_checked
    v = res.needed["C_wall_kN_m2"]
    assert 60.0 < v < 100.0
    assert optimize_building(four_rooms(v), time_limit_s=60).status == "stable"
    assert optimize_building(four_rooms(_ladder(60.0, v)[-2]), time_limit_s=60, find_needed=False).status == "unstable"
