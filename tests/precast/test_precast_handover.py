"""A layout sent to Structure: it passes every Structure rule, or the Precast tab says which room breaks which.

The known answers come from the Structure tool's own consistency check (Steiner et al. 2016,
§3.2), run on the building the layout becomes, without its adjustments.
"""
import pytest

from lib.model import Program, ProgramRoom
from lib.solvers.precast import Layout, PlacedRoom, layout_to_building
from lib.solvers.precast.handover import issues_summary, structure_issues
from lib.solvers.precast.layout import stair_in_room
from lib.solvers.structural.rules import consistency_check


def _two_storeys(stair_rect, other_rects):
    """Two storeys on a 8 × 7 m outline: the stair room and two rooms on each, the same on both."""
    rooms, placed = [], []
    for s in (0, 1):
        rooms.append(ProgramRoom(f"stair{s}", 9.0, "stair", s))
        placed.append(PlacedRoom(f"stair{s}", "stair", s, (stair_rect,), 9.0))
        for k, r in enumerate(other_rects):
            name = f"room{s}{k}"
            rooms.append(ProgramRoom(name, 20.0, "bedroom", s))
            placed.append(PlacedRoom(name, "bedroom", s, (r,), 20.0))
    program = Program(rooms=tuple(rooms), adjacency=(), outline_m=(8.0, 7.0), storeys=2, name="two storeys")
    return Layout(program, (8.0, 7.0), tuple(placed))


def test_a_stair_room_long_enough_holds_a_stair_the_structure_rules_accept():
    """A 1.5 × 7 m stair room on a 3 m storey: the stair is 1.5 m wide and runs 7.0 m (the least run,
    4.8 + 1.5 = 6.3 m, would leave 0.7 m, under the rules' 0.8 m); the void over it is in the floor
    above. The Structure check finds nothing to change or report."""
    lay = _two_storeys((0.0, 0.0, 1.5, 7.0), [(1.5, 0.0, 8.0, 3.5), (1.5, 3.5, 8.0, 7.0)])
    b = layout_to_building(lay)
    (stair,) = b.levels[0].stairs
    assert stair.rect == pytest.approx((0.0, 0.0, 1.5, 7.0)) and stair.direction == "+y"
    assert b.levels[1].stairs == () and len(b.levels[1].voids) == 1
    result = consistency_check(b, fix=False)
    assert result.violations == () and result.adjusted == ()
    assert consistency_check(b).adjusted == ()
    assert structure_issues(b) == ()


def test_stair_in_room_keeps_its_distance_from_the_far_wall():
    """A 2.9 m wide, 8 m long stair room: a 1.5 m stair (1.4 m left beside it) of the least run,
    6.3 m (1.7 m left beyond it)."""
    assert stair_in_room((0.0, 0.0, 2.9, 8.0)) == ((0.0, 0.0, 1.5, 6.3), "+y")
    assert stair_in_room((0.0, 0.0, 8.0, 2.0)) == ((0.0, 0.0, 5.95, 1.15), "+x")   # 2.0 − 0.85 wide, 4.8 + 1.15 long


def test_a_short_stair_room_and_a_long_room_are_named_before_sending():
    """Program 05 sent a 2.9 × 3.0 m stair room, whose stair the rules lengthened and snapped back and
    forth, and 8.7 m rooms. Such rooms are named with the rule they break, in plain words."""
    lay = _two_storeys((0.0, 0.0, 3.0, 3.0), [(3.0, 0.0, 8.0, 7.0), (0.0, 3.0, 3.0, 7.0)])
    b = layout_to_building(lay)
    assert consistency_check(b, fix=False).violations       # the Structure check does object
    issues = structure_issues(b)
    assert [(i.room, i.rule) for i in issues] == [("stair0", "stair")]
    assert "stair0 is 3.00 × 3.00 m, too short for a straight stair" in issues[0].message
    assert "needs a run of 6.30 m for a 3 m storey" in issues[0].message
    long = _two_storeys((0.0, 0.0, 1.5, 7.0), [(1.5, 0.0, 8.0, 3.5), (1.5, 3.5, 8.0, 7.0)])
    long = Layout(long.program, (9.5, 7.0), tuple(
        PlacedRoom(r.name, r.kind, r.storey, tuple((p[0], p[1], 9.5, p[3]) if p[2] == 8.0 else p for p in r.parts),
                   r.target_m2) for r in long.rooms))
    issues = structure_issues(layout_to_building(long))
    assert {(i.room, i.rule) for i in issues} == {(f"room{s}{k}", "room_size") for s in (0, 1) for k in (0, 1)}
    assert all("8.00 m long; the Structure rules want every room shorter than 8 m" in i.message for i in issues)
    assert issues_summary(issues) == "room00, room01, room10, room11 longer than 8 m"


def test_every_shipped_program_passes_or_is_told_room_by_room(generated):
    """Over every shipped program: the building sent to Structure passes every rule (the check
    changes nothing and reports nothing), or every element the check objects to is a room the
    Precast tab names, and every room it names is one of the layout's."""
    for stem, res in generated.items():
        b = res.building()
        raw = consistency_check(b, fix=False)
        issues = structure_issues(b)
        names = {r.name for r in res.layout.rooms}
        if not raw.violations:
            assert issues == (), stem
            fixed = consistency_check(b)
            assert fixed.violations == () and fixed.adjusted == (), stem
            continue
        assert issues, stem
        assert {i.room for i in issues} <= names, stem
        element_room = {el.id: next(r.name for r in lv.rooms if r.rect[0] <= el.rect[0] + 1e-6 and
                                    r.rect[1] <= el.rect[1] + 1e-6 and r.rect[2] >= el.rect[2] - 1e-6 and
                                    r.rect[3] >= el.rect[3] - 1e-6)
                        for lv in b.levels for el in tuple(lv.rooms) + tuple(lv.stairs) + tuple(lv.voids)}
        assert {element_room[v.element] for v in raw.violations} == {i.room for i in issues}, stem


def test_program_05_passes_every_structure_rule(generated):
    """Issue 18 §5's Program 05 (three storeys on 11 × 9 m): sent to Structure its 8.7 m living room,
    8.4 m hall and 2.9 × 3.0 m stair room broke the rules. Its stair room now holds a straight stair
    (run ≥ 4.8 m + its width) on every storey, no room is 8 m long, and the Structure check neither
    reports nor changes anything. Of the shipped programs only the office floor (a 60 m² open office
    and a 24 m² corridor the search leaves over 8 m) is told about room by room."""
    from lib.solvers.structural.rules import required_run_m
    res = generated["05_three_storey_apartments"]
    b = res.building()
    checked = consistency_check(b, fix=False)
    assert checked.violations == () and checked.adjusted == ()
    for lv in b.levels[:-1]:
        (stair,) = lv.stairs
        assert stair.width_m <= 1.5 + 1e-9 and stair.run_m >= required_run_m(stair, lv.height_m) - 1e-6
    assert all(max(r.rect[2] - r.rect[0], r.rect[3] - r.rect[1]) < 8.0 for lv in b.levels for r in lv.rooms)
    told = {stem for stem, r in generated.items() if structure_issues(r.building())}
    assert told <= {"04_office_floor"}

