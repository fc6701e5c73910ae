"""The exercises shipped in ``examples/exercises/`` and their reference solutions."""
from __future__ import annotations

from functools import lru_cache
from pathlib import Path

from lib.model import DocumentError, Exercise, load_document

EXERCISES_DIR = Path(__file__).resolve().parents[2] / "examples" / "exercises"
SOLUTIONS_DIR = EXERCISES_DIR / "solutions"
TOOL_ORDER = ("structure", "masonry", "precast", "irregular")

@lru_cache(maxsize=64)
def _read(path: str, mtime_ns: int) -> Exercise:
    return Exercise.from_json(Path(path).read_bytes())

def read_exercise(path) -> Exercise:
    """The exercise in a file (cached while the file is unchanged); raises DocumentError or OSError."""
    p = Path(path)
    return _read(str(p), p.stat().st_mtime_ns)

def shipped_exercises(directory=None) -> list[tuple[str, str, str, Path]]:
    """``(id, title, tool, path)`` of every exercise in ``examples/exercises/`` (or ``directory``).

    Sorted by tool (structure, masonry, precast, irregular) then by file name, which the shipped
    files number from easy to hard. A file that is not an exercise is skipped.

    Examples
    --------
    >>> [row[0] for row in shipped_exercises()][:3]
    ['S1', 'S2', 'S3']
    """
    d = Path(directory) if directory is not None else EXERCISES_DIR
    rows = []
    for path in sorted(d.glob("*.json")):
        try:
            ex = read_exercise(path)
        except (DocumentError, OSError):
            continue
        rows.append((ex.id, ex.title, ex.tool, path))
    rows.sort(key=lambda r: (TOOL_ORDER.index(r[2]), r[3].name))
    return rows

def shipped(exercise_id: str) -> Exercise:
    """The shipped exercise with this id; ``KeyError`` names the ids there are."""
    for ident, _title, _tool, path in shipped_exercises():
        if ident == exercise_id:
            return read_exercise(path)
    raise KeyError(f"no shipped exercise {exercise_id!r} (there are "
                   f"{', '.join(r[0] for r in shipped_exercises())})")

def solution_path(exercise_id: str) -> Path:
    """Where the reference solution of a shipped exercise is: ``solutions/<id>.json``."""
    return SOLUTIONS_DIR / f"{exercise_id}.json"

def reference_solution(exercise_id: str):
    """The reference solution (the tool's document) of a shipped exercise."""
    return load_document(solution_path(exercise_id).read_bytes())
