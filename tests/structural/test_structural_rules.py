"""Architectural and structural rules and the consistency check (Steiner et al. 2016, §3.2–3.3).

Every rule gets a plan that breaks it and one that passes.
"""
import pytest

from lib.model import Building, Level, Opening, Projection, Room, Stair, Void
from lib.solvers.structural import check_building, consistency_check
from lib.solvers.structural.rules import headroom_rect, required_run_m, stair_profile

from structural_helpers import EXAMPLES, one_level


def rules_of(result):
    return {v.rule for v in result.violations}


def test_plain_plan_passes_unchanged():
    b = one_level((0, 0, 10, 8), rooms=(Room("R1", (0, 0, 5, 8 - 0.05 * 20)),))
    r = consistency_check(b)
    assert r.building == b and r.adjusted == () and r.violations == ()


@pytest.mark.parametrize("boundary, expect", [((0, 0, 45, 20), (0, 0, 40, 20)), ((0, 0, 30, 5), (0, 0, 20, 5)),
                                              ((0, 0, 5, 25), (0, 0, 5, 20)), ((0, 0, 40, 10), (0, 0, 40, 10))])
def test_boundary_aspect_and_length(boundary, expect):
    """Aspect ratio at most 4, long edge at most 40 m."""
    r = consistency_check(one_level(boundary))
    assert r.building.levels[0].boundary == expect
    assert ("L0" in r.adjusted) == (boundary != expect)


def test_projection_across_two_edges_is_cut_back():
    b = one_level((0, 0, 10, 8), projections=(Projection("P", (8, 6, 11, 9.5)),))
    r = consistency_check(b)
    assert r.building.levels[0].projections[0].rect == (8, 8, 10, 9.5)     # north side only
    assert "P" in r.adjusted


def test_projection_detached_or_overlapping_boundary_is_attached():
    b = one_level((0, 0, 10, 8), projections=(Projection("P", (2, 8.5, 5, 10)), Projection("Q", (10, 2, 11.5, 4))))
    r = consistency_check(b)
    rects = {p.id: p.rect for p in r.building.levels[0].projections}
    assert rects == {"P": (2, 8, 5, 10), "Q": (10, 2, 11.5, 4)}
    ok = one_level((0, 0, 10, 8), projections=(Projection("P", (2, 8, 5, 10)),))
    assert consistency_check(ok).adjusted == ()


def test_projections_keep_apart_on_the_same_wall():
    """At least 0.2 m between projections on one wall, never overlapping."""
    b = one_level((0, 0, 20, 10), projections=(Projection("P", (2, 10, 6, 11)), Projection("Q", (5, 10, 9, 11))))
    r = consistency_check(b)
    rects = {p.id: p.rect for p in r.building.levels[0].projections}
    assert rects["Q"][0] == pytest.approx(6.2)
    ok = one_level((0, 0, 20, 10), projections=(Projection("P", (2, 10, 6, 11)), Projection("Q", (6.2, 10, 9, 11))))
    assert consistency_check(ok).adjusted == ()


def test_projection_area_below_fifteen_percent():
    b = one_level((0, 0, 10, 10), projections=(Projection("P", (0, 10, 10, 12)),))   # 20 of 120 m²
    r = consistency_check(b)
    pr = r.building.levels[0].projections[0]
    area = (pr.rect[2] - pr.rect[0]) * (pr.rect[3] - pr.rect[1])
    assert area / (100 + area) < 0.15
    assert pr.rect[1] == 10                                                         # still attached
    ok = one_level((0, 0, 10, 10), projections=(Projection("P", (0, 10, 10, 11.5)),))
    assert consistency_check(ok).adjusted == ()


def test_same_outline_on_every_level():
    lv0 = Level("L0", 3.0, (0, 0, 10, 8), projections=(Projection("P0", (2, 8, 5, 9)),))
    lv1 = Level("L1", 3.0, (0, 0, 11, 8))
    r = consistency_check(Building(levels=(lv0, lv1)))
    top = r.building.levels[1]
    assert top.boundary == (0, 0, 10, 8) and [p.rect for p in top.projections] == [(2, 8, 5, 9)]
    # the edited level can be the reference instead
    r = consistency_check(Building(levels=(lv0, lv1)), reference_level=1)
    assert r.building.levels[0].boundary == (0, 0, 11, 8) and r.building.levels[0].projections == ()


def test_room_long_side_under_eight_metres():
    b = one_level((0, 0, 20, 10), rooms=(Room("R", (0, 0, 9, 5)),))
    r = consistency_check(b)
    assert r.building.levels[0].rooms[0].rect == (0, 0, 7.95, 5)
    spanning = one_level((0, 0, 8, 10), rooms=(Room("R", (0, 0, 8, 5)),))
    r = consistency_check(spanning)
    assert "room_size" in rules_of(r)                      # no shortening helps: a sliver would remain
    assert consistency_check(one_level((0, 0, 20, 10), rooms=(Room("R", (0, 0, 7.9, 5)),))).adjusted == ()


def test_parallel_walls_more_than_point_eight_apart():
    b = one_level((0, 0, 20, 10), rooms=(Room("A", (0, 0, 5, 5)), Room("B", (5.5, 0, 10, 5))))
    r = consistency_check(b)
    rooms = {x.id: x.rect for x in r.building.levels[0].rooms}
    assert rooms["B"][0] == 5.0                             # snapped onto A's wall
    ok = one_level((0, 0, 20, 10), rooms=(Room("A", (0, 0, 5, 5)), Room("B", (5.9, 0, 10, 5))))
    assert consistency_check(ok).adjusted == ()


def two_storeys(stair, up_voids=(), height=3.0):
    lv0 = Level("L0", height, (0, 0, 12, 10), stairs=(stair,))
    lv1 = Level("L1", height, (0, 0, 12, 10), voids=up_voids)
    return Building(levels=(lv0, lv1))


def test_stair_width_at_most_one_and_a_half_metres():
    r = consistency_check(two_storeys(Stair("S", (2, 1, 4, 7.2), "+y", 0.5)))
    assert r.building.levels[0].stairs[0].width_m == pytest.approx(1.5)


def test_stair_panels_at_a_constant_slope():
    """Lowering the landing shortens the lower panel and lengthens the upper one."""
    s = Stair("S", (2, 1, 3.2, 8.0), "+y", 0.5)
    l1, landing, l2 = stair_profile(s, 3.0)
    assert l1 == pytest.approx(l2) == pytest.approx(1.5 / (0.175 / 0.28))
    low = Stair("S", (2, 1, 3.2, 8.0), "+y", 0.3)
    m1, _, m2 = stair_profile(low, 3.0)
    assert m1 < l1 < m2 and m1 + m2 == pytest.approx(l1 + l2)
    short = two_storeys(Stair("S", (2, 1, 3.2, 4.0), "+y", 0.5))
    r = consistency_check(short)
    st = r.building.levels[0].stairs[0]
    assert st.run_m >= required_run_m(st, 3.0) - 1e-9 and "S" in r.adjusted


def test_stair_that_cannot_fit_is_reported():
    b = Building(levels=(Level("L0", 3.0, (0, 0, 6, 4), stairs=(Stair("S", (1, 1, 2.2, 3), "+y", 0.5),)),
                         Level("L1", 3.0, (0, 0, 6, 4))))
    assert "stair_length" in rules_of(consistency_check(b))


def test_stair_panel_height_is_reported_not_fixed():
    b = two_storeys(Stair("S", (2, 1, 3.2, 8.2), "+y", 0.08))     # 0.24 m lower flight: 2 risers
    r = consistency_check(b)
    assert "stair_panel_height" in rules_of(r)
    assert r.building.levels[0].stairs[0].landing_ratio == 0.08
    assert "stair_panel_height" not in rules_of(consistency_check(two_storeys(Stair("S", (2, 1, 3.2, 8.2), "+y", 0.5))))


def test_void_above_a_stair_is_generated_from_head_room():
    st = Stair("S", (2, 1, 3.2, 8.2), "+y", 0.5)
    r = consistency_check(two_storeys(st))
    voids = r.building.levels[1].voids
    assert len(voids) == 1 and voids[0].id in r.adjusted
    need = headroom_rect(st, 3.0)
    assert voids[0].rect == need
    # the pitch line reaches 3 - 0.25 - 2 = 0.75 m after 0.75 / slope on the lower flight
    assert need[1] == pytest.approx(1 + 0.75 / (0.175 / 0.28))
    assert consistency_check(r.building).adjusted == ()


def test_void_too_small_is_reported():
    st = Stair("S", (2, 1, 3.2, 8.2), "+y", 0.5)
    r = consistency_check(two_storeys(st, up_voids=(Void("V", (2, 6, 3.2, 8.2)),)))
    assert "void_size" in rules_of(r)


def test_openings_lie_on_a_wall():
    """An opening on a room side inside the envelope lies on a wall; one on the seam between
    the boundary and a projection (no wall there) does not."""
    inner = one_level((0, 0, 10, 8), rooms=(Room("R", (0, 0, 5, 4)),),
                      openings=(Opening("D", "door", "R", "east", 1.0, 0.9, 2.1),))
    assert rules_of(consistency_check(inner)) == set()
    seam = one_level((0, 0, 10, 8), projections=(Projection("P", (3, 8, 7, 10)),),
                     openings=(Opening("D", "door", "P", "south", 1.0, 0.9, 2.1),))
    assert "opening_on_wall" in rules_of(consistency_check(seam))
    walled = one_level((0, 0, 10, 8), projections=(Projection("P", (3, 8, 7, 10)),),
                       rooms=(Room("R", (3, 5, 7, 8)),),
                       openings=(Opening("D", "door", "P", "south", 1.0, 0.9, 2.1),))
    assert "opening_on_wall" not in rules_of(consistency_check(walled))


def test_opening_slides_back_when_its_wall_shrinks():
    """A room shortened to 7.95 m keeps its door: the door slides back along the wall."""
    b = one_level((0, 0, 12, 9), rooms=(Room("R", (0, 0, 8.2, 4)),),
                  openings=(Opening("D", "door", "R", "north", 7.2, 0.9, 2.1),))
    r = consistency_check(b)
    op = r.building.levels[0].openings[0]
    assert (op.offset_m, op.width_m) == (pytest.approx(7.05), 0.9)
    assert r.violations == ()


def test_opening_trimmed_when_its_wall_shrinks():
    b = one_level((0, 0, 50, 10), openings=(Opening("W", "window", "boundary", "south", 39.0, 1.5, 1.2, 0.9),))
    r = consistency_check(b)                                 # 50 m boundary is cut to 40 m
    op = r.building.levels[0].openings[0]                    # the window slides back, whole
    assert (op.offset_m, op.width_m) == (pytest.approx(38.5), 1.5)
    wide = one_level((0, 0, 12, 9), rooms=(Room("R", (0, 0, 8.2, 4)),),
                     openings=(Opening("W", "window", "R", "north", 0.0, 8.1, 1.2, 0.9),))
    r = consistency_check(wide)                              # the room becomes 7.95 m long
    assert r.building.levels[0].openings[0].width_m == pytest.approx(7.95)
    assert r.building.validated() == r.building


def test_check_repeats_until_settled_and_is_idempotent():
    """A fix that breaks an earlier rule of its group (a snapped stair grows too wide) is repaired."""
    b = Building(levels=(Level("L0", 3.0, (0, 0, 12, 10), rooms=(Room("H", (2, 0, 4.0, 10)),),
                               stairs=(Stair("S", (2, 1, 3.4, 7.2), "+y", 0.5),)),
                         Level("L1", 3.0, (0, 0, 12, 10), rooms=(Room("H1", (2, 0, 4.0, 10)),))))
    r = consistency_check(b)
    st = r.building.levels[0].stairs[0]
    assert st.width_m <= 1.5 + 1e-9
    again = consistency_check(r.building)
    assert again.adjusted == () and again.building == r.building


def test_report_only_mode_changes_nothing():
    b = one_level((0, 0, 20, 10), rooms=(Room("R", (0, 0, 9, 5)),))
    r = consistency_check(b, fix=False)
    assert r.building == b and any(v.element == "R" for v in r.violations)


@pytest.mark.parametrize("path", EXAMPLES, ids=lambda p: p.stem)
def test_examples_pass_the_rules(path):
    b = Building.from_json(path.read_text())
    r = check_building(b)
    assert r.violations == () and r.adjusted == ()


def test_overlapping_rooms_and_stairs_are_reported():
    b = one_level((0, 0, 20, 10), rooms=(Room("A", (0, 0, 6, 6)), Room("B", (3, 3, 9, 9))))
    r = consistency_check(b)
    assert [(v.rule, v.element) for v in r.violations if v.rule == "room_overlap"] == [("room_overlap", "B")]
    b = Building(levels=(Level("L0", 3.0, (0, 0, 12, 10), stairs=(Stair("S", (2, 1, 3.2, 7.2), "+y", 0.5),
                                                                  Stair("T", (2.2, 1.5, 3.4, 7.7), "+y", 0.5))),
                         Level("L1", 3.0, (0, 0, 12, 10))))
    assert "stair_overlap" in rules_of(consistency_check(b))


def test_passing_plans_for_stair_and_outline_rules():
    """A stair 1.2 m wide with a long enough run, its void covering the head-room, equal outlines."""
    st = Stair("S", (2, 1, 3.2, 8.2), "+y", 0.5)
    need = headroom_rect(st, 3.0)
    b = two_storeys(st, up_voids=(Void("V", need),))
    r = consistency_check(b)
    assert r.adjusted == () and r.violations == ()
    assert st.run_m >= required_run_m(st, 3.0)
    lv0 = Level("L0", 3.0, (0, 0, 10, 8), projections=(Projection("P0", (2, 8, 5, 9)),))
    lv1 = Level("L1", 3.0, (0, 0, 10, 8), projections=(Projection("P1", (2, 8, 5, 9)),))
    assert consistency_check(Building(levels=(lv0, lv1))).adjusted == ()


def test_rooms_side_by_side_do_not_overlap():
    b = one_level((0, 0, 20, 10), rooms=(Room("A", (0, 0, 6, 6)), Room("B", (6, 0, 12, 6))))
    assert "room_overlap" not in rules_of(consistency_check(b))
