"""The shipped exercises (issue 16 §1): at least twelve, three per tool from easy to hard, each
with a student's brief and hints, a start that fails and a reference solution that passes —
by the real check, through the solvers."""
import pytest

from lib.model import Exercise, load_document
from lib.model.exercise import GOALS, LOCKS
from lib.teach import check, read_exercise, reference_solution, shipped_exercises, solution_path

ROWS = shipped_exercises()
IDS = [r[0] for r in ROWS]


def test_twelve_exercises_three_per_tool_in_order():
    assert len(ROWS) >= 12
    tools = [r[2] for r in ROWS]
    for tool in ("structure", "masonry", "precast", "irregular"):
        assert tools.count(tool) >= 3
    assert tools == sorted(tools, key=("structure", "masonry", "precast", "irregular").index)
    assert len(set(IDS)) == len(IDS)


@pytest.mark.parametrize("exercise_id", IDS)
def test_each_has_a_brief_hints_and_a_solution_file(exercise_id):
    ex = read_exercise(dict((r[0], r[3]) for r in ROWS)[exercise_id])
    assert isinstance(ex, Exercise) and ex.title
    assert len(ex.brief.split()) >= 30 and "matters" in ex.brief      # what to do and why it matters
    assert len(ex.hints) >= 2
    assert set(ex.goals) <= set(GOALS[ex.tool]) and set(ex.locked) <= set(LOCKS[ex.tool])
    assert solution_path(exercise_id).is_file()
    # the file reads back through load_document as the same exercise
    again = load_document(ex.to_json())
    assert again == ex


@pytest.mark.parametrize("exercise_id", IDS)
def test_the_start_fails_and_the_solution_passes(exercise_id):
    ex = read_exercise(dict((r[0], r[3]) for r in ROWS)[exercise_id])
    start = check(ex, ex.start)
    assert not start.passed and start.score < 100
    assert all(c.passed for c in start.criteria if c.name in ex.locked)   # the start keeps its own locks
    solved = check(ex, reference_solution(exercise_id))
    assert solved.passed and solved.score == 100, [c.text for c in solved.criteria if not c.passed]
