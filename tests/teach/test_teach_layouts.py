"""Known verdicts of precast and irregular exercises, through the tools' own solvers.

Precast (Liu et al. 2013): P1 is the two-bedroom flat with the hall and the bath swapped; the
hall then no longer shares a door-wide wall with the living room. Irregular (Hua 2016): I1's
program is a 12 × 8 m flat whose four rooms the walls x = 6, y = 4 (x > 6) and x = 9 (y < 4) cut
exactly: Living 6 × 8 = 48, Bedroom 6 × 4 = 24, Hall and Bath 3 × 4 = 12 m² each.
"""
from dataclasses import replace

import pytest

from lib.model import Component, ComponentSet, IrregularDocument
from lib.teach import check, locked_violation, make_exercise, reference_solution, shipped, suggested_goals


def test_p1_start_misses_the_living_hall_connection():
    ex = shipped("P1")
    r = check(ex, ex.start)
    assert r.failed == ("connections",)
    assert "living–hall" in r.criterion("connections").text


def test_p1_swapping_back_passes():
    from lib.solvers.precast import apply_swap
    ex = shipped("P1")
    assert check(ex, apply_swap(ex.start, "hall", "bath")).passed


def test_p2_cuts_fall_with_a_panel_friendly_outline():
    ex = shipped("P2")
    start, sol = check(ex, ex.start), check(ex, reference_solution("P2"))
    assert start.failed == ("max_cut_panels",) and start.criterion("max_cut_panels").value > 13
    assert sol.criterion("max_cut_panels").value <= 13 and sol.passed


def test_precast_locks_outline_and_rooms():
    ex = shipped("P1")
    prog = ex.start.program
    bigger = replace(ex.start, program=replace(prog, outline_m=(prog.outline_m[0] + 1.0, prog.outline_m[1])))
    assert locked_violation(ex, bigger) == "The outline is fixed in this exercise"
    fewer = replace(ex.start, program=replace(prog, adjacency=prog.adjacency[1:]))
    assert locked_violation(ex, fewer) == "The rooms and their connections are fixed in this exercise"
    r = check(ex, fewer)
    assert "rooms" in r.failed and r.score == 0


def test_the_precast_panels_are_the_exercises():
    # a submission that brings its own 0.1 m panels still has its cuts counted with 0.6/0.9/1.2 m
    ex = shipped("P2")
    start = ex.start
    tiny = replace(start, program=replace(start.program, panels_m=(0.1,)))
    assert check(ex, tiny).criterion("max_cut_panels").value == check(ex, start).criterion("max_cut_panels").value


def bar(i, x0, y0, x1, y1):
    h = y0 == y1
    return Component(i, "bar", (x0 + x1) / 2, (y0 + y1) / 2, 0.0 if h else 90.0, (abs(x1 - x0) if h else abs(y1 - y0),))


def test_i1_areas_are_exact_when_the_walls_cut_the_program():
    ex = shipped("I1")
    r = check(ex, reference_solution("I1"))
    assert r.passed
    assert r.criterion("max_area_error").value == pytest.approx(0.0, abs=1e-9)
    assert r.criterion("max_topology_error").value == 0


def test_i1_a_misplaced_wall_gives_area_errors_by_hand():
    # the dividing wall at x = 10 instead of 9: Hall 4 × 4 = 16 m² for 12, Bath 2 × 4 = 8 for 12 (both 1/3 off)
    ex = shipped("I1")
    cs = ex.start.components
    doc = IrregularDocument(ex.start.program, ComponentSet(cs.boundary_m, cs.components + (bar("w3", 10, 0, 10, 4),)))
    r = check(ex, doc)
    assert r.criterion("max_topology_error").passed
    assert r.criterion("max_area_error").value == pytest.approx(1 / 3, abs=1e-4)
    assert r.failed == ("max_area_error",)


def test_i1_start_misses_a_room_and_its_connection():
    ex = shipped("I1")
    r = check(ex, ex.start)
    assert r.criterion("max_topology_error").value == 1
    assert "3 regions for 4 rooms" in r.criterion("max_topology_error").text


def test_irregular_program_lock():
    ex = shipped("I1")
    prog = ex.start.program
    changed = replace(ex.start, program=replace(prog, adjacency=prog.adjacency[:2]))
    assert locked_violation(ex, changed) == "The room program is fixed in this exercise"


def test_an_irregular_document_without_walls_says_so():
    ex = shipped("I1")
    r = check(ex, IrregularDocument(ex.start.program))
    assert not r.passed and "no walls" in r.criterion("max_topology_error").text


def test_suggested_goals_come_from_the_current_result():
    assert suggested_goals("structure", reference_solution("S3")) == {
        "stable": True, "rules": True, "max_added_columns": 4, "max_added_beams": 0}
    g = suggested_goals("masonry", reference_solution("M2"))
    assert g == {"stands": True, "max_weight_kN": 83.1}           # 83.08 kN rounded up
    g = suggested_goals("irregular", reference_solution("I1"))
    assert g == {"max_topology_error": 0, "max_area_error": 0.0}
    g = suggested_goals("precast", reference_solution("P2"))
    assert set(g) == {"max_cut_panels", "max_area_error", "connections"} and g["connections"] is True
    with pytest.raises(ValueError, match="needs the masonry tool's document"):
        suggested_goals("masonry", reference_solution("S1"))


def test_an_exercise_made_from_a_document_starts_from_it():
    doc = reference_solution("M2")
    ex = make_exercise(doc, id=" T ", title=" Arch ", brief="Make it lighter.", goals={"max_weight_kN": 80},
                       locked=["blocks"], hints=["", " thinner "])
    assert (ex.id, ex.title, ex.tool, ex.hints) == ("T", "Arch", "masonry", ("thinner",))
    assert ex.start == doc
    r = check(ex, doc)
    assert r.failed == ("max_weight_kN",)
    from lib.model import DocumentError
    with pytest.raises(DocumentError, match="masonry exercises have no goal 'stable'"):
        make_exercise(doc, id="T", title="", brief="", goals={"stable": True})


def test_an_image_without_walls_is_read_by_the_raster_synthesis():
    """The hand-drawn flat of examples/images/05_sketch.png: the tab's synthesis (seed 0) meets every
    connection; a result handed over by the tab is used as it is."""
    from pathlib import Path
    from lib.teach import drawing_svg, remember
    from lib.teach.checks import irregular_outcome
    from lib.views.irregular import with_image
    root = Path(__file__).resolve().parents[2]
    from lib.model import load_document
    program = load_document((root / "examples/irregular/07_program_sketch.json").read_bytes())
    doc = with_image(IrregularDocument(program), "sketch.png", (root / "examples/images/05_sketch.png").read_bytes())
    ex = make_exercise(doc, id="R1", title="", brief="", goals={"max_topology_error": 0, "max_area_error": 0.3},
                       locked=["program"])
    r = check(ex, doc)
    assert r.criterion("max_topology_error").value == 0 and r.passed
    raster = irregular_outcome(doc).raster
    assert raster is not None and raster.layouts[0].topology_error == 0
    worst = max(abs(rm.area_error) for rm in raster.layouts[0].rooms)
    assert r.criterion("max_area_error").value == pytest.approx(worst, abs=1e-4)
    again = replace(doc, image_name="again.png")           # a new document object: nothing cached
    remember(again, raster)
    assert check(ex, again).to_json()["criteria"] == r.to_json()["criteria"]
    assert drawing_svg(ex, doc).count("<polygon") >= len(program.rooms)
