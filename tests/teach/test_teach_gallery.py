"""The class gallery and grades (issue 16 §2): every submission checked again, best first, drawn
by the tools' scenes, user text escaped, grades as CSV; the command line's verbs and exit codes."""
import csv
import datetime
import io
import json
import re
import subprocess
import sys
from pathlib import Path

import pytest

from lib.model import Submission
from lib.teach import (gallery_html, grades_csv, load_class, make_submission, reference_solution, shipped,
                       submission_filename, write_submission)

ROOT = Path(__file__).resolve().parents[2]
T0 = datetime.datetime(2026, 12, 18, 20, 0, tzinfo=datetime.timezone.utc)


def submit(d, eid, doc, author, minutes=0):
    return write_submission(make_submission(shipped(eid), doc, author, T0 + datetime.timedelta(minutes=minutes)), d)


@pytest.fixture(scope="module")
def klass(tmp_path_factory):
    d = tmp_path_factory.mktemp("class")
    submit(d, "S1", shipped("S1").start, "bob", 1)
    submit(d, "S1", reference_solution("S1"), "ada", 2)
    submit(d, "S1", reference_solution("S1"), "cy", 0)           # passed too, and earlier than ada
    submit(d, "M2", reference_solution("M2"), "ada", 3)
    submit(d, "M2", shipped("M2").start, '<script>alert("x")</script>', 4)
    (d / "notes.json").write_text("{not json")
    return d


def test_grades_are_checked_again_and_sorted(klass):
    rows = list(csv.DictReader(io.StringIO(grades_csv(klass))))
    assert [(r["author"], r["exercise"], r["passed"], r["score"]) for r in rows] == [
        ('<script>alert("x")</script>', "M2", "false", "50"),
        ("ada", "M2", "true", "100"), ("ada", "S1", "true", "100"),
        ("bob", "S1", "false", "50"), ("cy", "S1", "true", "100")]


def test_a_forged_result_is_not_believed(tmp_path):
    s = make_submission(shipped("S1"), shipped("S1").start, "eve", T0)
    forged = Submission(s.exercise, s.author, s.document, {"passed": True, "score": 100, "criteria": []}, s.submitted)
    write_submission(forged, tmp_path)
    assert grades_csv(tmp_path).splitlines()[1] == "eve,S1,false,50"


def test_the_latest_submission_of_an_author_counts(tmp_path):
    submit(tmp_path, "S1", reference_solution("S1"), "ada", 0)
    later = make_submission(shipped("S1"), shipped("S1").start, "ada", T0 + datetime.timedelta(hours=1))
    (tmp_path / "ada-again.json").write_text(later.to_json())
    assert grades_csv(tmp_path).splitlines()[1:] == ["ada,S1,false,50"]


def test_csv_cells_are_not_formulas(tmp_path):
    submit(tmp_path, "S1", shipped("S1").start, "=HYPERLINK(1)", 0)
    assert grades_csv(tmp_path).splitlines()[1].startswith("'=HYPERLINK(1)")


def test_gallery_lists_best_first_with_drawings_and_escapes(klass):
    page = gallery_html(klass)
    s1 = page[page.index("S1 · Hold up a wide slab"):page.index("M2 · ")]
    ranking = re.findall(r'<tr><td>(\d+)</td><td><a href="#[^"]+">([^<]+)</a>', s1)
    assert ranking == [("1", "cy"), ("2", "ada"), ("3", "bob")]          # passed and earlier first
    assert s1.count('<article class="card') == 3 + 2                    # the cards, and the two compared
    assert "Side by side: cy and ada" in s1
    assert s1.count("<svg ") == 5
    assert "<script>alert" not in page and "&lt;script&gt;alert(&quot;x&quot;)&lt;/script&gt;" in page
    assert "notes.json" in page and "Files not read" in page
    assert "✗" in s1 and "✓" in s1


def test_any_two_submissions_side_by_side(klass):
    page = gallery_html(klass, compare={"S1": ("bob", "ada")}, script=False)
    assert "Side by side: ada and bob" in page
    assert "<script>" not in page


def test_an_unknown_exercise_keeps_its_stored_result(tmp_path):
    s = make_submission(shipped("S1"), shipped("S1").start, "ada", T0)
    other = Submission("X9", "ada", s.document, dict(s.result, exercise="X9"), s.submitted)
    write_submission(other, tmp_path)
    page = gallery_html(tmp_path)
    assert "not found" in page
    assert grades_csv(tmp_path).splitlines()[1] == "ada,X9,false,50"


def test_an_exercise_file_in_the_class_folder_is_used(tmp_path):
    from dataclasses import replace
    mine = replace(shipped("S1"), id="T1", title="My own wide slab")
    (tmp_path / "T1.json").write_text(mine.to_json())
    write_submission(make_submission(mine, reference_solution("S1"), "ada", T0), tmp_path)
    assert "My own wide slab" in gallery_html(tmp_path)
    assert grades_csv(tmp_path).splitlines()[1] == "ada,T1,true,100"


def test_submission_file_names_are_safe_and_distinct():
    assert submission_filename("ada", "S1") == "ada__S1.json"
    a, b = submission_filename("Zoë", "S1"), submission_filename("Zoé", "S1")
    assert a != b and re.fullmatch(r"[A-Za-z0-9._-]+", a)
    assert "/" not in submission_filename("../../etc/passwd", "S1")


def test_class_dir_and_user_come_from_the_environment(monkeypatch):
    from lib.teach import class_dir, current_user
    monkeypatch.delenv("ARCHISTAT_CLASS_DIR", raising=False)
    monkeypatch.delenv("JUPYTERHUB_USER", raising=False)
    assert class_dir() is None and current_user() is None
    monkeypatch.setenv("ARCHISTAT_CLASS_DIR", "/srv/class")
    monkeypatch.setenv("JUPYTERHUB_USER", "ada")
    assert str(class_dir()) == "/srv/class" and current_user() == "ada"


def test_a_blank_author_is_refused():
    with pytest.raises(ValueError, match="author"):
        make_submission(shipped("S1"), shipped("S1").start, "  ")


def run(*args):
    return subprocess.run([sys.executable, "-m", "lib.teach", *map(str, args)], cwd=ROOT, capture_output=True,
                          text=True, timeout=120)


def test_cli_check_prints_the_json_and_exits_0(tmp_path):
    ex = ROOT / "examples/exercises/S1_wide_slab.json"
    p = run("check", ex, ROOT / "examples/exercises/solutions/S1.json")
    assert p.returncode == 0, p.stderr
    out = json.loads(p.stdout)
    assert list(out) == ["exercise", "passed", "score", "criteria", "seconds"] and out["passed"] is True
    p = run("check", ex, ex)
    assert p.returncode == 2 and p.stderr.count("\n") == 1 and "building document, got an exercise" in p.stderr
    bad = tmp_path / "bad.json"
    bad.write_text("{")
    p = run("check", ex, bad)
    assert p.returncode == 2 and p.stderr.startswith("error: ") and p.stderr.count("\n") == 1
    p = run("check", ex, tmp_path / "missing.json")
    assert p.returncode == 2 and "cannot read" in p.stderr


def test_cli_check_of_a_failing_project_file_exits_0(tmp_path):
    from lib.model import Project
    proj = tmp_path / "project.json"
    proj.write_text(Project(building=shipped("S1").start).to_json())
    p = run("check", ROOT / "examples/exercises/S1_wide_slab.json", proj)
    assert p.returncode == 0 and json.loads(p.stdout)["passed"] is False


def test_cli_list_and_gallery(klass, tmp_path):
    p = run("list")
    assert p.returncode == 0 and len(p.stdout.splitlines()) >= 12 and p.stdout.startswith("S1\tstructure\t")
    out = tmp_path / "out" / "gallery.html"
    p = run("gallery", klass, "-o", out)
    assert p.returncode == 0, p.stderr
    assert out.is_file() and (tmp_path / "out" / "grades.csv").read_text().startswith("author,exercise,passed,score\n")
    p = run("gallery", tmp_path / "nowhere", "-o", out)
    assert p.returncode == 2 and "is not a folder" in p.stderr


def test_teachers_come_from_the_environment(monkeypatch):
    from lib.teach import is_teacher, teachers
    monkeypatch.setenv("ARCHISTAT_TEACHERS", "ann, ben  cy")
    monkeypatch.setenv("JUPYTERHUB_USER", "ben")
    assert teachers() == {"ann", "ben", "cy"} and is_teacher() and not is_teacher("ada")
    monkeypatch.setenv("ARCHISTAT_TEACHERS", "")
    assert not is_teacher()


@pytest.mark.parametrize("eid", ["S1", "M2", "P1", "I1"])
def test_every_tool_draws_a_submission_as_svg(eid):
    from lib.teach import submission_svg
    s = make_submission(shipped(eid), reference_solution(eid), "ada", T0)
    svg = submission_svg(s)
    assert svg.startswith('<svg role="img" ') and svg.rstrip().endswith("</svg>")
    assert svg.count("<polygon") + svg.count("<polyline") >= 4      # walls, blocks or rooms were drawn


def test_a_check_that_breaks_keeps_the_stored_result_and_says_so(tmp_path, monkeypatch):
    import lib.teach.gallery as g
    submit(tmp_path, "S1", reference_solution("S1"), "ada", 0)

    def broken(exercise, submission):
        raise RuntimeError("solver failed")
    monkeypatch.setattr(g, "check", broken)
    page = gallery_html(tmp_path)
    assert "could not be checked again (RuntimeError: solver failed)" in page
    assert grades_csv(tmp_path).splitlines()[1] == "ada,S1,true,100"
