"""Known verdicts of a structure exercise (issue 16): S1, the 18 × 10 m hall of building A.

The hall's one slab spans 10 m, over the 8 m a 25 cm slab carries (Steiner et al. 2016 §4.2);
two real columns on y = 5 m cut it into spans of at most 6 m, so the plan holds. Every value
comes from ``lib.solvers.structural.check_building``.
"""
from dataclasses import replace

import pytest

from lib.model import Column, Materials, Project, Submission
from lib.teach import MismatchError, check, locked_violation, reference_solution, shipped


def with_columns(building, points):
    lv = building.levels[0]
    cols = tuple(Column(f"t{i}", float(x), float(y)) for i, (x, y) in enumerate(points))
    return building.with_level(0, replace(lv, columns=lv.columns + cols))


@pytest.fixture(scope="module")
def s1():
    return shipped("S1")


def test_the_bare_start_fails_on_stable(s1):
    r = check(s1, s1.start)
    assert not r.passed and r.failed == ("stable",)
    assert r.criterion("stable").value is False and r.criterion("stable").target is True
    assert "10 m" in r.criterion("stable").text          # the slab's span, from the solver's reason
    assert r.criterion("max_added_columns").value == 0
    assert r.score == 50                                 # one of two goals met, no lock broken


def test_two_real_columns_pass(s1):
    r = check(s1, with_columns(s1.start, [(6, 5), (12, 5)]))
    assert r.passed and r.score == 100 and r.failed == ()
    assert r.criterion("max_added_columns").value == 2


def test_the_reference_solution_passes(s1):
    assert check(s1, reference_solution("S1")).passed


def test_one_column_in_the_middle_is_not_enough(s1):
    # one column at x = 9 leaves two 9 m beams, over the 8 m a real beam spans
    r = check(s1, with_columns(s1.start, [(9, 5)]))
    assert r.failed == ("stable",)
    assert "8 m" in r.criterion("stable").text


def test_too_many_columns_fail_by_name(s1):
    r = check(s1, with_columns(s1.start, [(4.5, 5), (9, 5), (13.5, 5)]))
    assert r.criterion("stable").passed                  # the plan holds ...
    assert r.failed == ("max_added_columns",)            # ... with one column too many
    assert r.criterion("max_added_columns").value == 3
    assert "at most 2" in r.criterion("max_added_columns").text


def test_changed_locked_materials_fail_by_name_and_score_zero(s1):
    good = with_columns(s1.start, [(6, 5), (12, 5)])
    stronger = replace(good, materials=replace(good.materials, C_ceil_kN_m2=50.0, preset=None))
    r = check(s1, stronger)
    assert r.failed == ("materials",) and r.score == 0
    assert r.criterion("materials").value == "changed"
    assert locked_violation(s1, stronger) == "The materials are fixed in this exercise"


def test_columns_already_in_the_start_are_not_counted():
    ex = shipped("S1")
    start = with_columns(ex.start, [(6, 5)])
    ex2 = replace(ex, start=start)
    r = check(ex2, with_columns(start, [(12, 5)]))
    assert r.passed and r.criterion("max_added_columns").value == 1


def test_a_moved_boundary_is_refused_in_words(s1):
    lv = s1.start.levels[0]
    wider = s1.start.with_level(0, replace(lv, boundary=(0.0, 0.0, 18.5, 10.0)))
    assert locked_violation(s1, wider) == "The boundary is fixed in this exercise"
    assert "boundary" in check(s1, wider).failed
    assert locked_violation(s1, s1.start) is None
    assert locked_violation(s1, with_columns(s1.start, [(6, 5)])) is None   # columns are not locked


def test_project_and_submission_are_accepted(s1):
    sol = reference_solution("S1")
    assert check(s1, Project(building=sol)).passed
    sub = Submission("S1", "ada", sol, {"passed": True, "score": 100, "criteria": []}, "2026-12-18T20:00:00+00:00")
    assert check(s1, sub).passed


def test_mismatched_submissions_are_refused_in_one_sentence(s1):
    sol = reference_solution("S1")
    other = Submission("M1", "ada", sol, {"passed": True, "score": 100, "criteria": []}, "2026-12-18T20:00:00+00:00")
    with pytest.raises(MismatchError, match="for exercise 'M1', not 'S1'"):
        check(s1, other)
    with pytest.raises(MismatchError, match="holds no building"):
        check(s1, Project())
    from lib.solvers.masonry.generators import t_shape
    with pytest.raises(MismatchError, match="needs a building document, got an assembly document"):
        check(s1, t_shape())


def test_the_check_json_has_the_command_line_keys(s1):
    out = check(s1, s1.start).to_json()
    assert list(out) == ["exercise", "passed", "score", "criteria", "seconds"]
    assert out["exercise"] == "S1"
    assert [c["name"] for c in out["criteria"]][:2] == ["stable", "max_added_columns"]
    assert all(set(c) == {"name", "passed", "value", "target", "text"} for c in out["criteria"])


def test_a_result_handed_over_is_used_not_computed_again(s1):
    from lib.solvers.structural import check_building
    from lib.teach import remember
    start = replace(s1.start, name="handed over")       # a new object: nothing cached for it yet
    solved = check_building(reference_solution("S1"))
    remember(start, solved)                              # the wrong result, on purpose: it must be the one used
    assert check(s1, start).criterion("stable").passed
    with pytest.raises(TypeError, match="expected a Building with a structural CheckResult"):
        remember(start, "stable")
