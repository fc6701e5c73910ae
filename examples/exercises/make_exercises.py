"""Writes the shipped exercises and their reference solutions:
``.venv/bin/python examples/exercises/make_exercises.py`` (from the repository root).

Each exercise starts from an example of ``examples/`` (or a generator of the tool) that fails
its goals; ``solutions/<id>.json`` is a document that passes them, checked by
``tests/teach/test_shipped.py`` with the real solvers.
"""
from __future__ import annotations

import sys
from dataclasses import replace
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))

from lib.model import Beam, Column, load_document  # noqa: E402
from lib.teach import make_exercise  # noqa: E402

HERE = ROOT / "examples" / "exercises"
STRUCTURE_LOCKS = ["boundary", "projections", "rooms", "stairs", "voids", "openings", "materials"]


def example(path: str):
    return load_document((ROOT / "examples" / path).read_bytes())


def save(name: str, exercise, solution) -> None:
    (HERE / f"{name}.json").write_text(exercise.to_json() + "\n", encoding="utf-8")
    (HERE / "solutions" / f"{exercise.id}.json").write_text(solution.to_json() + "\n", encoding="utf-8")


def with_members(building, columns=(), beams=(), level=0):
    lv = building.levels[level]
    cols = tuple(Column(f"x{level}c{i + 1}", float(x), float(y)) for i, (x, y) in enumerate(columns))
    bms = tuple(Beam(f"x{level}b{i + 1}", *map(float, q)) for i, q in enumerate(beams))
    return building.with_level(level, replace(lv, columns=lv.columns + cols, beams=lv.beams + bms))


def structure():
    a = example("buildings/11_building_A.json")
    ex = make_exercise(
        a, id="S1", title="Hold up a wide slab",
        brief=("This hall is 18 m by 10 m with no inner walls, so its floor slab spans 10 m from wall to wall. "
               "A 25 cm masonry-building slab carries at most 8 m, so the plan fails. Add real columns "
               "(the Column tool) so that every slab, beam and column carries its load — with no more than two "
               "columns. Why it matters: a column in the right place halves a span, and a span is what "
               "decides a slab's thickness."),
        goals={"stable": True, "max_added_columns": 2}, locked=STRUCTURE_LOCKS,
        hints=["The slab fails because of its 10 m span: a line of support across the hall cuts it in two.",
               "A column brings its own beams to the nearest walls; a beam may span at most 8 m.",
               "Two columns on the line y = 5 m, 6 m apart, leave no span over 8 m."])
    save("S1_wide_slab", ex, with_members(a, columns=[(6, 5), (12, 5)]))

if __name__ == "__main__":
    structure()
