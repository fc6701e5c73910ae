"""Openings on inner walls (beyond Steiner et al. 2016 §3.1, which has envelope openings only).

An opening on any wall of its level interrupts that wall's beam like an envelope opening: a
real beam (lintel) over the opening, fixed wall columns at its jambs (§4.3). A door in a
partition (a wall that is not on every level, so not load-bearing) changes no beam.
"""
import pytest

from lib.model import Building, Level, Opening, Room, load_document
from lib.solvers.structural import check_building, consistency_check
from lib.solvers.structural.analysis import analyze_building
from lib.solvers.structural.grid import BEAM_REAL, BEAM_WALL, KIND_FIXED_WALL

from structural_helpers import ROOT, one_level

DOOR = Opening("D", "door", "R", "east", 3.0, 1.0, 2.1)


def test_inner_door_cuts_the_wall_beam():
    """10 × 8 m, a room on the west half: the wall x = 5 gets a lintel over y 3–4 between
    two fixed wall columns, and wall beams on 0–3 and 4–8 only."""
    b = one_level((0, 0, 10, 8), rooms=(Room("R", (0, 0, 5, 8)),), openings=(DOOR,))
    g = analyze_building(b)[0].grid
    on_x5 = sorted((bm.kind, bm.origin, bm.y0, bm.y1) for bm in g.beams if bm.x0 == bm.x1 == 5.0)
    assert on_x5 == [(BEAM_REAL, "lintel", 3.0, 4.0), (BEAM_WALL, "interior", 0.0, 3.0),
                     (BEAM_WALL, "interior", 4.0, 8.0)]
    kinds = {(c.x, c.y): c.kind for c in g.columns}
    assert kinds[(5.0, 3.0)] == kinds[(5.0, 4.0)] == KIND_FIXED_WALL


def test_lintel_passes_its_load_to_the_jambs():
    """The lintel carries 1 m of the rectangular load area of both 5 × 8 m slabs beside it
    (q = a/2 = 2.5 m × 25 kN/m² per side, §4.4) and passes it to the jambs, half each."""
    b = one_level((0, 0, 10, 8), rooms=(Room("R", (0, 0, 5, 8)),), openings=(DOOR,))
    lv = analyze_building(b)[0]
    g, a = lv.grid, lv.analysis
    lintel = next(k for k, bm in enumerate(g.beams) if bm.origin == "lintel")
    assert a.beam_load_kN[lintel] == pytest.approx(2 * 2.5 * 1.0 * 25.0)     # kN
    jambs = [k for k, c in enumerate(g.columns) if (c.x, c.y) in ((5.0, 3.0), (5.0, 4.0))]
    assert [a.column_load_kN[k] for k in jambs] == [pytest.approx(62.5), pytest.approx(62.5)]
    assert lv.feasible
    assert sum(a.slab_load_kN) == pytest.approx(10 * 8 * 25.0)


def test_door_in_a_partition_changes_no_beam():
    """Room R is on the ground floor only: its east side is a partition, the door cuts nothing."""
    upper = Level("L1", 3.0, (0, 0, 10, 8))
    with_door = Building(levels=(Level("L0", 3.0, (0, 0, 10, 8), rooms=(Room("R", (0, 0, 5, 8)),),
                                       openings=(DOOR,)), upper))
    without = Building(levels=(Level("L0", 3.0, (0, 0, 10, 8), rooms=(Room("R", (0, 0, 5, 8)),)), upper))
    g1, g0 = analyze_building(with_door)[0].grid, analyze_building(without)[0].grid
    assert not any(bm.origin == "lintel" for bm in g1.beams)
    assert [(c.x, c.y, c.kind) for c in g1.columns] == [(c.x, c.y, c.kind) for c in g0.columns]


@pytest.mark.parametrize("program", ["01_apartment_14_rooms", "02_two_bedroom_flat", "03_two_storey_house",
                                     "04_office_floor"])
def test_precast_layout_sent_to_structure_passes_every_rule(program):
    """Precast → Structure (the tab's Send): the layout with its inner doors passes every rule.

    The precast optimization keeps rooms under 8 m and walls 0.8 m apart where it can (the
    rules of §3.2), and the top storey's stair room is the arrival of the flight below, not a
    stair of its own. (Program 05's 8.7 m living room comes from its partition's topology,
    which the optimization does not change.)"""
    from lib.solvers.precast.pipeline import generate_layout
    prog = load_document((ROOT / "examples" / "programs" / f"{program}.json").read_text())
    building = generate_layout(prog).building()
    inner = [op for lv in building.levels for op in lv.openings if op.host != "boundary"]
    assert inner                                                   # there are inner doors
    r = consistency_check(building)
    assert r.violations == ()
    check = check_building(building)
    lintels = sum(bm.origin == "lintel" for lv in check.levels for bm in lv.grid.beams)
    if len(building.levels) == 1:      # every wall carries the roof: every inner door has its lintel
        assert lintels >= len(inner)
    else:                              # a door in a partition (a wall not on the level above) needs none
        assert lintels >= 1



def test_a_door_placed_on_an_inner_wall_in_the_editor_cuts_its_wall_beam():
    """The editor's Door tool on the wall x = 5 (a room side, not the envelope) puts the door
    on the room and the grid gets its lintel: what was refused before."""
    from lib.views.plan_edits import add_opening_at
    b = one_level((0, 0, 10, 8), rooms=(Room("R", (0, 0, 5, 8)),))
    new, ident = add_opening_at(b, 0, "door", 5.0, 4.0, 0.2, 0.05)
    assert new.find(ident)[2].host == "R"
    g = analyze_building(new)[0].grid
    lintels = [(bm.x0, bm.y0, bm.x1, bm.y1) for bm in g.beams if bm.origin == "lintel"]
    assert lintels == [(5.0, 3.55, 5.0, 4.45)]
