"""Making an exercise from a document: goals pre-filled from its current result."""
from __future__ import annotations

import math
from typing import Mapping, Optional, Sequence

from lib.model import Exercise
from lib.model.exercise import GOALS, LOCKS, TOOLS, tool_of

from .checks import check, submitted_document


def _probe(tool: str, document, goals: Mapping) -> dict:
    """The measured value of each goal on ``document`` (no locks), by the same check students get."""
    ex = Exercise("probe", tool, "", "", document, goals=dict(goals))
    return {c.name: c.value for c in check(ex, document).criteria}


def suggested_goals(tool: str, document) -> dict:
    """Goals pre-filled from the document's current result, for the Make-an-exercise form.

    Verdicts are asked as they should be (``stable``, ``rules``, ``stands``, ``connections``:
    true); limits are today's values, so the form starts from "at least as good as this":
    structure ``max_added_columns`` / ``max_added_beams`` the columns and beams stored on the
    levels now (counted against an empty start), masonry ``max_weight_kN`` the blocks' weight
    rounded up to 0.1 kN, precast ``max_cut_panels`` the cut panels now and ``max_area_error``
    the worst room's error rounded up to 1 %, irregular ``max_topology_error`` the missing
    connections now and ``max_area_error`` likewise. A value the solver cannot give now is left out.

    Examples
    --------
    >>> from lib.teach import shipped, reference_solution
    >>> suggested_goals("structure", reference_solution("S1"))
    {'stable': True, 'rules': True, 'max_added_columns': 2, 'max_added_beams': 0}
    """
    if tool not in TOOLS:
        raise ValueError(f"expected one of {', '.join(TOOLS)}, got {tool!r}")
    if tool_of(document) != tool:
        raise ValueError(f"a {tool} exercise needs the {tool} tool's document, got a {type(document).__name__}")
    out: dict = {}
    if tool == "structure":
        out = {"stable": True, "rules": True,
               "max_added_columns": sum(len(lv.columns) for lv in document.levels),
               "max_added_beams": sum(len(lv.beams) for lv in document.levels)}
        return out
    if tool == "masonry":
        v = _probe(tool, document, {"max_weight_kN": 1e12})
        out = {"stands": True}
        if v.get("max_weight_kN") is not None:
            out["max_weight_kN"] = math.ceil(v["max_weight_kN"] * 10 - 1e-9) / 10
        return out
    if tool == "precast":
        v = _probe(tool, document, {"max_cut_panels": 10 ** 6, "max_area_error": 1e6, "connections": True})
        if v.get("max_cut_panels") is not None:
            out["max_cut_panels"] = int(v["max_cut_panels"])
        if v.get("max_area_error") is not None:
            out["max_area_error"] = math.ceil(v["max_area_error"] * 100 - 1e-9) / 100
        out["connections"] = True
        return out
    v = _probe(tool, document, {"max_topology_error": 10 ** 6, "max_area_error": 1e6})
    out["max_topology_error"] = int(v["max_topology_error"])
    if v.get("max_area_error") is not None:
        out["max_area_error"] = math.ceil(v["max_area_error"] * 100 - 1e-9) / 100
    return out


def make_exercise(document, tool: Optional[str] = None, *, id: str, title: str, brief: str,
                  goals: Mapping, locked: Sequence[str] = (), hints: Sequence[str] = ()) -> Exercise:
    """An exercise whose start is ``document``, validated as strictly as a file would be.

    Parameters
    ----------
    document : the tool's document (or a Project holding it)
    tool : str, optional
        ``"structure"``, ``"masonry"``, ``"precast"`` or ``"irregular"``; default: the document's.
    id, title, brief : str
    goals : mapping
        Goal name → target (:func:`suggested_goals` gives a start).
    locked : sequence of str
        Parts that must stay as in ``document``.
    hints : sequence of str
        Blank hints are dropped.

    Raises
    ------
    lib.model.DocumentError
        A goal or part the tool does not have, a wrong value, a blank id — naming the field.
    """
    if tool is None:
        tool = tool_of(document)
    if tool not in TOOLS:
        raise ValueError(f"expected one of {', '.join(TOOLS)}, got {tool!r}")
    probe = Exercise(str(id), tool, title, brief, document)
    start = submitted_document(probe, document)
    data = {"schema": 1, "type": "exercise", "id": str(id).strip(), "tool": tool, "title": title.strip(),
            "brief": brief.strip(), "start": start.to_dict(), "goals": dict(goals), "locked": list(locked),
            "hints": [h.strip() for h in hints if h and h.strip()]}
    return Exercise.from_dict(data)


__all__ = ["GOALS", "LOCKS", "make_exercise", "suggested_goals"]
