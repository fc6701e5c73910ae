"""Stabilization that succeeds or says why (Steiner et al. 2016, §5 "Stabilization").

Either every element of every level ends within its capacity, or nothing is added and the
result names the elements the paper's moves (columns in the slabs, beams to the walls) cannot
relieve, with the material value that would: eq. (6) solved for C_wall, §4.5 for C_col.

Known answers on a plan of 3 × 3 rooms of 5 m (C_ceil 25 kN/m², T_wall 0.25 m): a wall
between two 5 × 5 m slabs takes 2 × (a/2)·C_ceil/… = 2 × 31.25 = 62.5 kN/m from each ceiling
(the 45° split of §4.4: a 6.25 m² triangle of each slab over its 5 m side), against
T_wall · C_wall = 75 kN/m at C_wall 300 kN/m²: the top floor stands, the floor below carries
the walls above as well (125 kN/m) and no column in its slabs takes the load of the walls
above off it.
"""
import re

import pytest

from lib.model import Building, Level, Materials
from lib.solvers.structural import check_building, optimize_building

from structural_helpers import assert_nothing_added, one_level, rooms_building


@pytest.fixture(scope="module")
def three_storeys_on_weak_walls():
    """The issue's case, optimized once for the tests that read its answer: 3 × 3 rooms of 5 m,
    three storeys, C_wall 300 kN/m², C_col 3000 kN."""
    b = rooms_building(C_wall_kN_m2=300.0, C_col_kN=3000.0)
    return b, optimize_building(b, time_limit_s=60)


def test_weak_walls_on_three_storeys_add_nothing_and_say_what_would(three_storeys_on_weak_walls):
    """The issue's case: 3 × 3 rooms of 5 m, three storeys, C_wall 300 kN/m², C_col 3000 kN
    (it used to run into the 60 s limit with 182 real columns, still unstable)."""
    b, res = three_storeys_on_weak_walls
    assert [lv.feasible for lv in check_building(b).levels] == [False, False, True]
    assert_nothing_added(res, b)
    walls = [it for it in res.limits if it["element"] == "wall"]
    assert walls and {it["level"] for it in walls} == {1}
    # the walls of level 1 carry the 62.5 kN/m (inner) or 31.25 kN/m (outer) of the floor above
    # whatever is added below it
    assert {round(it["from_above_kN"] / it["length_m"], 6) for it in walls} <= {62.5, 31.25}
    assert any(round(it["from_above_kN"] / it["length_m"], 6) == 62.5 for it in walls)
    assert min(it["needed"] for it in walls) * 0.25 > 62.5
    assert "62.5 kN/m of it from the walls above" in res.reason
    assert "C_wall" in res.reason and "nothing was added" in res.reason and "level 1" in res.reason
    assert res.needed_checked and res.needed["C_wall_kN_m2"] > 300.0
    from lib.solvers.structural.optimize import with_needed_materials
    again = optimize_building(with_needed_materials(b, res.needed), time_limit_s=60)
    assert again.status == "stable" and all(lv.analysis.feasible for lv in again.levels)


def test_impossible_says_what_was_tried(three_storeys_on_weak_walls):
    """The same plan: the walls of level 1 carry more from the walls above than they bear, so
    nothing on level 1 helps; the answer says what was tried (bay grids as well as §5's rounds)."""
    b, res = three_storeys_on_weak_walls
    assert res.status == "unstable" and res.totals == {"real_columns": 0, "wall_columns": 0, "real_beams": 0}
    m = re.search(r"On level 1, .*no grid of up to (\d+) added columns carries it \(tried (\d+) bay grids "
                  r"and (\d+) rounds? of §5's stabilization\)", res.reason)
    assert m, res.reason
    assert int(m.group(1)) == 37 and int(m.group(2)) >= 20            # 225 m² / 6 m² per column


def test_impossible_materials_add_nothing():
    """1 kN/m² walls, 1 kN columns: no column can help; the answer names the walls."""
    b = rooms_building(n=2, storeys=2, C_wall_kN_m2=1.0, C_col_kN=1.0, C_concentrate_kN_m2=1.0)
    res = optimize_building(b, global_mode=True, time_limit_s=30)
    assert_nothing_added(res, b)
    assert res.per_floor_totals == {"real_columns": 0, "wall_columns": 0, "real_beams": 0}
    assert "walls" in res.reason and "C_wall ≥" in res.reason
    assert res.needed["C_wall_kN_m2"] >= 2 * 31.25 / 0.25          # the top floor's walls alone


def test_find_needed_false_answers_unstable_without_checking_what_would_work():
    """The four-room plan on 60 kN/m² walls (79 kN/m² is the least that works): unstable, the
    plan kept and its walls named as in the full answer; the material value is only the first
    estimate from the walls' loads, and the reason says it was not checked."""
    from test_structural_baygrids import four_rooms
    b = four_rooms(60.0)
    res = optimize_building(b, time_limit_s=60, find_needed=False)
    assert_nothing_added(res, b)
    assert not res.needed_checked and "even that was not checked" in res.reason and "(checked" not in res.reason
    assert {it["element"] for it in res.limits} == {"wall"}
    assert res.needed["C_wall_kN_m2"] > 60.0


def test_a_stable_result_says_what_it_added():
    b = one_level((0, 0, 12, 9))
    res = optimize_building(b)
    assert res.status == "stable" and res.totals["real_columns"] >= 1
    assert res.reason.startswith("Stable with every element within its capacity")


@pytest.mark.parametrize("global_mode", [False, True])
def test_counts_reported_are_counts_of_the_members_held(examples, global_mode):
    """Per level: ``members`` counts the result's grid; ``added`` the real columns stored in
    the optimized plan on that level (what the tab draws after Accept)."""
    b = examples["14_building_D"]
    # 120 s: the global search took over 60 s on two cores shared with a load of 20
    res = optimize_building(b, global_mode=global_mode, time_limit_s=120)
    assert res.status == "stable"
    for lv in res.levels:
        g = lv.grid
        assert lv.members == {"real_columns": sum(not c.is_wall for c in g.columns),
                              "carried_columns": sum(not c.is_wall and c.origin == "above" for c in g.columns),
                              "wall_columns": sum(c.is_wall for c in g.columns),
                              "real_beams": sum(bm.kind == "real" for bm in g.beams),
                              "wall_beams": sum(bm.kind == "wall" for bm in g.beams)}
        stored = len(res.optimized.levels[lv.index].columns) - len(res.building.levels[lv.index].columns)
        assert stored == lv.added["real_columns"]
        assert lv.to_dict()["members"] == lv.members
    assert res.totals["real_columns"] == sum(lv.added["real_columns"] for lv in res.levels)
    # the accepted plan, checked again, draws the same grids
    again = check_building(res.optimized)
    for lv, ck in zip(res.levels, again.levels):
        assert ck.members["real_columns"] == lv.members["real_columns"]


def test_a_new_plan_names_its_unstable_slab():
    """The New button's plan (12 × 9 m, no rooms) is one 12 × 9 m slab: its shorter side, 9 m,
    is over the 8 m a 25 cm slab spans (§4.2), so the check is right to call it unstable, and
    says so in words; the stabilization adds one column with its beams."""
    from lib.model import Level
    b = Building(levels=(Level(id="L0", height_m=3.0, boundary=(0.0, 0.0, 12.0, 9.0)),))
    r = check_building(b)
    assert [lv.feasible for lv in r.levels] == [False]
    assert r.levels[0].reasons == ("slab s0 (12 × 9 m) spans 9 m between its supports, more than the 8 m a 25 cm "
                                   "slab carries (§4.2)",)
    res = optimize_building(b)
    assert res.status == "stable" and res.totals["real_columns"] == 1


def test_weak_columns_name_the_column_capacity_per_level():
    """Two open 16 × 16 m floors with 100 kN columns: a 16 m slab needs columns (§4.2), and
    no grid of columns within the budget keeps each under 100 kN; the ground floor's also
    carry the ones above. The answer is C_col per level, the least that works (a grid of
    many columns needs far less than the 1600 kN of one centre column), checked."""
    b = Building(levels=tuple(Level(f"E{i}", 3.0, (0.0, 0.0, 16.0, 16.0)) for i in range(2)),
                 materials=Materials(C_col_kN=100.0))
    res = optimize_building(b, time_limit_s=60)
    assert_nothing_added(res, b)
    assert "C_col ≥" in res.reason and "column" in res.reason
    need = res.needed["C_col_kN"]
    assert set(need) == {0, 1} and need[0] >= need[1] > 100.0
    assert res.needed_checked
    from lib.solvers.structural.optimize import with_needed_materials
    again = optimize_building(with_needed_materials(b, res.needed), time_limit_s=60)
    assert again.status == "stable"
