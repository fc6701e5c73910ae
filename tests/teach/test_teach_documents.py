"""Exercise and Submission documents: strict JSON, read by ``load_document``, errors that name
the field (as every other document of lib.model)."""
import json

import pytest

from lib.model import DocumentError, Exercise, Submission, document_type, load_document
from lib.teach import make_submission, reference_solution, shipped


def exercise_dict(**changes):
    d = shipped("S1").to_dict()
    d.update(changes)
    return d


def test_exercise_round_trips_and_loads_by_type():
    ex = shipped("M2")
    again = load_document(ex.to_json())
    assert isinstance(again, Exercise) and again == ex
    assert document_type(again) == "exercise"
    assert Exercise.from_json(ex.to_json()).to_json() == ex.to_json()


def test_submission_round_trips_and_loads_by_type():
    import datetime
    ex = shipped("S1")
    s = make_submission(ex, reference_solution("S1"), "ada", datetime.datetime(2026, 12, 18, 20, 15))
    again = load_document(s.to_json())
    assert isinstance(again, Submission) and again == s and document_type(again) == "submission"
    assert again.result["passed"] is True and again.submitted == "2026-12-18T20:15:00+00:00"
    assert again.tool == "structure"


def test_goals_are_read_only_and_locks_keep_the_documented_order():
    ex = Exercise.from_dict(exercise_dict(locked=["materials", "boundary"]))
    assert ex.locked == ("boundary", "materials")
    with pytest.raises(TypeError):
        ex.goals["stable"] = False


@pytest.mark.parametrize("changes, path, words", [
    ({"tool": "bridges"}, "tool", "expected one of structure, masonry, precast, irregular"),
    ({"goals": {"stands": True}}, "goals.stands", "structure exercises have no goal 'stands'"),
    ({"goals": {}}, "goals", "at least one goal"),
    ({"goals": {"max_added_columns": 1.5}}, "goals.max_added_columns", "whole number"),
    ({"goals": {"stable": "yes"}}, "goals.stable", "true or false"),
    ({"locked": ["supports"]}, "locked[0]", "cannot lock 'supports'"),
    ({"locked": ["rooms", "rooms"]}, "locked[1]", "locked twice"),
    ({"id": ""}, "id", "non-empty id"),
    ({"hints": "one"}, "hints", "expected a list"),
])
def test_bad_exercises_name_the_field(changes, path, words):
    with pytest.raises(DocumentError) as err:
        load_document(json.dumps(exercise_dict(**changes)))
    assert err.value.path == path and words in err.value.message


def test_a_start_of_another_tool_is_refused():
    d = exercise_dict(start=shipped("M1").start.to_dict())
    with pytest.raises(DocumentError, match="starts from a building document, got an assembly document"):
        load_document(json.dumps(d))


def test_an_error_inside_the_start_names_its_path():
    d = exercise_dict()
    d["start"]["levels"][0]["height_m"] = -3
    with pytest.raises(DocumentError) as err:
        load_document(json.dumps(d))
    assert err.value.path == "start.levels[0].height_m"


def test_bad_submissions_name_the_field():
    import datetime
    s = make_submission(shipped("S1"), shipped("S1").start, "ada", datetime.datetime(2026, 12, 18)).to_dict()
    for key, value, path in [("submitted", "yesterday", "submitted"), ("result", {"passed": True}, "result.score"),
                             ("document", {"type": "program", "rooms": []}, "document.type"),
                             ("author", 7, "author")]:
        bad = dict(s, **{key: value})
        with pytest.raises(DocumentError) as err:
            load_document(json.dumps(bad))
        assert err.value.path == path, (key, err.value)
    bad = json.loads(json.dumps(s))
    bad["result"]["score"] = 140
    with pytest.raises(DocumentError, match="score from 0 to 100"):
        load_document(json.dumps(bad))


def test_exercises_and_submissions_can_be_dictionary_keys():
    import datetime
    ex = shipped("S1")
    assert hash(ex) == hash(load_document(ex.to_json()))
    s = make_submission(ex, ex.start, "ada", datetime.datetime(2026, 12, 18))
    assert {ex: 1, s: 2}[load_document(s.to_json())] == 2
