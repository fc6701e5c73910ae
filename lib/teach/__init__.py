"""Teaching: exercises checked against a student's document, submissions, the class gallery.

Pure like the solvers (no widgets, no printing): the app's exercise panel, Submit button,
Make-an-exercise form and gallery call these, and so does ``python -m lib.teach``.

Documents (in :mod:`lib.model`, read by ``lib.model.load_document``)
--------------------------------------------------------------------
``Exercise(id, tool, title, brief, start, goals, locked, hints)``
    ``tool`` is ``"structure" | "precast" | "masonry" | "irregular"``; ``start`` the tool's
    document (Building, Layout, Assembly, IrregularDocument); ``goals`` a read-only mapping;
    ``locked`` and ``hints`` tuples. ``Exercise.from_json(text)`` / ``.to_json()``.
``Submission(exercise, author, document, result, submitted)``
    ``result`` is the check's JSON, ``submitted`` an ISO time. ``from_json`` / ``to_json``.
``lib.model.exercise.GOALS[tool]`` and ``LOCKS[tool]`` list each tool's goals and lockable parts.

Checking
--------
``check(exercise, submission) -> CheckResult``
    ``submission``: the tool's document, a ``Project`` or a ``Submission``. A submission of
    another exercise or tool raises ``MismatchError`` (a ValueError with one sentence).
``CheckResult``: ``.passed``, ``.score`` (0–100; 100 exactly when passed), ``.criteria``
    (tuple of ``Criterion(name, passed, value, target, text)``: goals first, then locked parts),
    ``.failed`` (names), ``.criterion(name)``, ``.seconds``, ``.to_json()`` → ``{"exercise",
    "passed", "score", "criteria": [{"name", "passed", "value", "target", "text"}], "seconds"}``.
    Solver results are cached per document object: checking the same document again, e.g. at
    every render, costs microseconds.
``remember(document, result)``
    Hand over the solver result a tab already computed for this very document (the Structure
    tab's ``check_building``, the Masonry tab's ``analyze``, the Irregular tab's ``RasterResult``
    for an image without walls), so the check does not run it again.
``locked_violation(exercise, document) -> str | None``
    The sentence the canvas shows for an edit that changes a locked part, e.g. ``"The boundary
    is fixed in this exercise"``; None when every locked part is as in the start.
``changed_parts(exercise, document) -> tuple[str, ...]``: every locked part changed.

Exercises shipped and made
--------------------------
``shipped_exercises() -> list[(id, title, tool, path)]`` (``examples/exercises/``, by tool then
easy to hard); ``shipped(id) -> Exercise``; ``read_exercise(path)``; ``reference_solution(id)``.
``suggested_goals(tool, document) -> dict``: goals pre-filled from the document's current result.
``make_exercise(document, tool=None, *, id, title, brief, goals, locked=(), hints=()) -> Exercise``
    (raises ``lib.model.DocumentError`` naming the bad field).

Submissions and the class
-------------------------
``make_submission(exercise, document, author, now=None) -> Submission`` (result = the check's JSON).
``submission_filename(author, exercise_id) -> str``: ``"<author>__<exercise>.json"``, made safe.
``write_submission(submission, directory) -> Path``.
``class_dir() -> Path | None`` (``ARCHISTAT_CLASS_DIR``); ``current_user() -> str | None``
(``JUPYTERHUB_USER``); ``teachers()`` and ``is_teacher(user=None)`` (``ARCHISTAT_TEACHERS``: user
names separated by commas or spaces).
``load_class(class_dir) -> ClassWork``: every submission of the folder checked again;
``ClassWork.by_exercise() -> [(exercise id, [Entry, …] best first)]``; an ``Entry`` has
``author``, ``exercise_id``, ``passed``, ``score``, ``result`` (check JSON), ``submission``,
``exercise`` (None if not found), ``rechecked``, ``path``.
``drawing_svg(exercise, document) -> str`` and ``submission_svg(submission, exercise=None) -> str``:
the drawing the gallery shows (the tool's scene through ``lib.views.draw.to_svg``).
``gallery_html(class_dir, *, entries=None, compare=None, script=True) -> str``: one static page,
per exercise every submission's drawing, author, criteria and score, best first, two side by side
(``compare={exercise id: (author, author)}``, default the two best; ``script=False`` for an
ipywidgets HTML widget, which runs no script); ``grades_csv(class_dir, *, entries=None) -> str``
(``author,exercise,passed,score``). Submissions are checked again against the exercise when it
is found (the shipped ones, or exercise files in the class folder).

Command line
------------
``python -m lib.teach check EXERCISE.json SUBMISSION.json`` prints the check's JSON;
``python -m lib.teach list``; ``python -m lib.teach gallery CLASS_DIR -o gallery.html`` (and
``grades.csv`` beside it). Unreadable or mismatched input exits 2 with one line.

>>> from lib.teach import shipped, reference_solution, check
>>> check(shipped("S1"), reference_solution("S1")).passed
True
"""
from .authoring import make_exercise, suggested_goals
from .catalog import (EXERCISES_DIR, SOLUTIONS_DIR, read_exercise, reference_solution, shipped, shipped_exercises,
                      solution_path)
from .checks import (CheckResult, Criterion, MismatchError, changed_parts, check, clear_caches, locked_violation,
                     remember, submitted_document)
from .gallery import ClassWork, Entry, drawing_svg, gallery_html, grades_csv, load_class, submission_svg
from .submissions import (class_dir, current_user, is_teacher, make_submission, submission_filename, teachers,
                          write_submission)

__all__ = ["CheckResult", "ClassWork", "Criterion", "Entry", "drawing_svg", "is_teacher", "submission_svg", "teachers", "EXERCISES_DIR", "MismatchError", "SOLUTIONS_DIR", "changed_parts", "check",
           "class_dir", "clear_caches", "current_user", "gallery_html", "grades_csv", "load_class", "locked_violation",
           "make_exercise", "make_submission", "read_exercise", "reference_solution", "remember", "shipped", "shipped_exercises", "solution_path",
           "submission_filename", "submitted_document", "suggested_goals", "write_submission"]
