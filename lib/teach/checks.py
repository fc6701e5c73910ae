"""Checking a submission against an exercise: one criterion per goal and per locked part.

Every value comes from the tool's own solver, computed on the student's document as it is:

- structure: :func:`lib.solvers.structural.check_building` (the Structure tab's check) gives
  ``stable`` (every level feasible: each wall, beam, column and slab within its capacity,
  Steiner et al. 2016 eqs. 4–8) and ``rules`` (no violation of §3.2 left after the
  consistency check's automatic fixes); ``max_added_columns`` / ``max_added_beams`` count the
  real columns and beams stored on the levels (``Level.columns``, ``Level.beams``: what the
  student placed or a Stabilize accepted) that the start did not have at the same place.
- masonry: :func:`lib.solvers.masonry.analyze` gives ``stands`` (an equilibrium without
  tension or sliding exists, Whiting et al. 2012) and the weight of the non-support blocks
  for ``max_weight_kN``.
- precast: the Precast tab's casting of the layout as drawn
  (:func:`lib.solvers.precast.run_pipeline` without re-optimization, Liu et al. 2013 §6) gives
  the cut panels for ``max_cut_panels``, each room's area against its target scaled to the
  outline for ``max_area_error`` (the worst room, as a fraction), and the program's connections
  without a shared wall wide enough for a door for ``connections``. The casting uses the
  exercise's panel library and wall thickness, whatever the submission's program says, and
  keeps the outer walls in place when the outline is locked.
- irregular: the walls as drawn (the document's wall components) are polygonized into regions
  and the program's connection graph matched into them, as the first round of Hua 2016's
  Algorithm 1 does (:func:`lib.solvers.irregular.synthesize_vector` before it moves a wall:
  ``detect_regions``, graduated assignment and the exact search); of the maps found, the one
  with the smallest worst area error is kept. A document with an image and no walls is read by
  the tab's raster synthesis (segmentation with the tab's defaults, Hua 2016's annealing with
  seed 0, about 2-7 s; the tab hands over its own result with :func:`remember`): its first
  layout's topology error (measured on the room polygons) and area errors.
  ``max_topology_error`` counts the required connections whose rooms share less than a door
  width (eq. 1) and ``max_area_error`` is the worst room's |a(R) − A| / A. When no matching
  takes every connection, rooms go to the regions closest in area (one each) and the missing
  connections of that assignment are counted.

A locked part fails its criterion when it differs from the start's (:func:`locked_violation`
gives the sentence the canvas shows). ``passed`` is true exactly when every criterion passes,
and then the score is 100; otherwise the score is the share of goals met, at most 99, and 0 when a
locked part is changed.
"""
from __future__ import annotations

import math
import threading
import time
from collections import OrderedDict
from dataclasses import dataclass, replace
from typing import Any, Callable, Optional

from lib.model import (Assembly, Building, DocumentError, Exercise, IrregularDocument, Layout, Project,
                       Submission)
from lib.model.exercise import GOALS, LOCKS, TOOL_DOCUMENTS, TOOL_DOCUMENT_TYPES, tool_of

_EPS_M = 1e-6


class MismatchError(ValueError):
    """A submission that does not belong to the exercise (another exercise, another tool's document)."""


@dataclass(frozen=True)
class Criterion:
    """One goal or locked part: whether it passes, the measured value, the target, a plain sentence.

    ``value`` and ``target`` are JSON values: a number (count, kN, a fraction), a boolean, or
    for a locked part ``"as given"`` / ``"changed"`` against ``"as given"``; ``value`` is None
    when the submission could not be measured (``text`` says why).
    """

    name: str
    passed: bool
    value: Any
    target: Any
    text: str

    def to_json(self) -> dict:
        return {"name": self.name, "passed": bool(self.passed), "value": _json_value(self.value),
                "target": _json_value(self.target), "text": self.text}


def _json_value(v):
    if isinstance(v, float):
        return round(v, 6) if math.isfinite(v) else None
    return v


@dataclass(frozen=True)
class CheckResult:
    """The verdict on one submission.

    ``criteria`` lists the goals (in :data:`lib.model.exercise.GOALS` order) then the locked
    parts (in :data:`lib.model.exercise.LOCKS` order). ``seconds`` is the wall time of the check.
    """

    exercise: str
    criteria: tuple[Criterion, ...]
    seconds: float

    @property
    def passed(self) -> bool:
        return all(c.passed for c in self.criteria)

    locked: tuple[str, ...] = ()

    @property
    def score(self) -> int:
        """100 when every criterion passes; else the share of goals met in per cent (at most 99),
        and 0 when a locked part is changed (the task was to meet the goals within them)."""
        if self.passed:
            return 100
        goals = [c for c in self.criteria if c.name not in self.locked]
        if len(goals) < len(self.criteria) and not all(c.passed for c in self.criteria if c.name in self.locked):
            return 0
        return min(99, 100 * sum(c.passed for c in goals) // len(goals)) if goals else 0

    def criterion(self, name: str) -> Criterion:
        for c in self.criteria:
            if c.name == name:
                return c
        raise KeyError(name)

    @property
    def failed(self) -> tuple[str, ...]:
        """Names of the criteria that fail."""
        return tuple(c.name for c in self.criteria if not c.passed)

    def to_json(self) -> dict:
        """The command line's JSON: ``{"exercise", "passed", "score", "criteria", "seconds"}``."""
        return {"exercise": self.exercise, "passed": self.passed, "score": self.score,
                "criteria": [c.to_json() for c in self.criteria], "seconds": round(self.seconds, 6)}


# ---- caches ----------------------------------------------------------------------------------------
class _Cache:
    """A small LRU of solver results keyed by a document's identity.

    Documents are immutable, so the same object always gives the same answer: the widgets ask
    again at every render, the gallery checks and then draws the same submission. (A digest of
    the JSON would also find an equal document read again, but writing the JSON of a large
    assembly costs more than it would save on the small ones.)
    """

    def __init__(self, size: int = 64):
        self.size = size
        self._by_id: OrderedDict = OrderedDict()
        self._lock = threading.Lock()

    def get(self, doc, key: str, compute: Callable[[], Any]):
        ident = (id(doc), key)
        with self._lock:
            hit = self._by_id.get(ident)
            if hit is not None and hit[0] is doc:
                self._by_id.move_to_end(ident)
                return hit[1]
        value = compute()
        self.put(doc, key, value)
        return value

    def put(self, doc, key: str, value) -> None:
        with self._lock:
            self._by_id[(id(doc), key)] = (doc, value)
            self._by_id.move_to_end((id(doc), key))
            while len(self._by_id) > self.size:
                self._by_id.popitem(last=False)

    def clear(self):
        with self._lock:
            self._by_id.clear()


_results = _Cache()


def clear_caches() -> None:
    """Forget every cached solver result (the benchmarks measure a cold check with it)."""
    _results.clear()


def remember(document, result) -> None:
    """Give the check a solver result the caller already has for ``document``, so it is not computed twice.

    The Structure tab runs :func:`lib.solvers.structural.check_building` after every edit and
    the Masonry tab :func:`lib.solvers.masonry.analyze`; handing that result over makes the
    exercise panel's update cost the comparisons only (microseconds to a few milliseconds).

    Parameters
    ----------
    document : Building or Assembly
        The document the result was computed for (the very object).
    result : lib.solvers.structural.CheckResult or lib.solvers.masonry.AnalysisResult
        Its result. For a building it must be the check of the document with the default
        reference level (level 0) or of one whose levels share an outline.

    Raises
    ------
    TypeError
        A result that is not the tool's result for that kind of document.
    """
    from lib.solvers.irregular import RasterResult
    from lib.solvers.masonry import AnalysisResult
    from lib.solvers.structural import CheckResult as StructuralCheck
    if isinstance(document, Building) and isinstance(result, StructuralCheck):
        _results.put(document, "structure", result)
    elif isinstance(document, Assembly) and isinstance(result, AnalysisResult):
        _results.put(document, "masonry", result)
    elif isinstance(document, IrregularDocument) and isinstance(result, RasterResult) and document.components is None:
        _results.put(document, "irregular", _raster_outcome(document, (None, result)))
    else:
        raise TypeError(f"expected a Building with a structural CheckResult, an Assembly with an AnalysisResult or "
                        f"an IrregularDocument (image, no walls) with a RasterResult, got a "
                        f"{type(document).__name__} with a {type(result).__name__}")


def _a(noun: str) -> str:
    return f"{'an' if noun[:1].lower() in 'aeiou' else 'a'} {noun}"


# ---- the submission's document ---------------------------------------------------------------------
def submitted_document(exercise: Exercise, submission):
    """The tool's document in ``submission`` (the document itself, a Project or a Submission).

    Raises
    ------
    MismatchError
        A submission of another exercise, a project without this tool's part, or another
        tool's document, with a plain sentence.
    """
    tool = exercise.tool
    cls = TOOL_DOCUMENTS[tool]
    kind = TOOL_DOCUMENT_TYPES[tool]
    if isinstance(submission, Submission):
        if submission.exercise != exercise.id:
            raise MismatchError(f"this submission is for exercise {submission.exercise!r}, not {exercise.id!r}")
        submission = submission.document
    if isinstance(submission, Project):
        key = "layout" if tool == "precast" else {"structure": "building", "masonry": "assembly",
                                                  "irregular": "irregular"}[tool]
        part = getattr(submission, key)
        if part is None:
            raise MismatchError(f"the project holds no {kind} for this {tool} exercise")
        submission = part
    if not isinstance(submission, cls):
        from lib.model import document_type
        try:
            other = _a(f"{document_type(submission)} document")
        except ValueError:
            other = _a(type(submission).__name__)
        raise MismatchError(f"exercise {exercise.id!r} is a {tool} exercise and needs {_a(kind)} document, got {other}")
    return submission


# ---- locked parts ----------------------------------------------------------------------------------
def _r(v: float) -> float:
    return round(float(v), 6) + 0.0


def _rects(items) -> tuple:
    return tuple(sorted(tuple(_r(v) for v in el.rect) for el in items))


def _structure_part(b: Building, part: str) -> tuple:
    if part == "materials":
        return (b.materials.to_dict(), tuple(lv.C_col_kN for lv in b.levels))
    out = []
    for lv in b.levels:
        if part == "boundary":
            out.append((tuple(_r(v) for v in lv.boundary), _r(lv.height_m)))
        elif part == "rooms":
            out.append(tuple(sorted((tuple(_r(v) for v in r.rect), r.name) for r in lv.rooms)))
        elif part == "stairs":
            out.append(tuple(sorted((tuple(_r(v) for v in s.rect), s.direction, _r(s.landing_ratio))
                                    for s in lv.stairs)))
        elif part == "openings":
            out.append(tuple(sorted((o.kind, o.host, o.side, _r(o.offset_m), _r(o.width_m), _r(o.height_m),
                                     _r(o.sill_m)) for o in lv.openings)))
        else:
            out.append(_rects(getattr(lv, part)))
    return (len(b.levels), tuple(out))


def _support_shapes(a: Assembly) -> tuple:
    return tuple(sorted((b.id, tuple(tuple(_r(c) for c in v) for v in b.vertices)) for b in a.blocks if b.support))


def _free_blocks(a: Assembly) -> int:
    return sum(not b.support for b in a.blocks)


def _program_rooms(p) -> tuple:
    return (tuple(sorted((r.name, r.kind, r.storey, _r(r.area_m2)) for r in p.rooms)),
            tuple(sorted(tuple(sorted(pair)) for pair in p.adjacency)))


def _irregular_program(p) -> tuple:
    return (tuple(sorted((r.name, r.kind, _r(r.area_m2), r.width_m, r.depth_m) for r in p.rooms)),
            tuple(sorted(tuple(sorted(pair)) for pair in p.adjacency)), tuple(p.door_m))


def _precast_outline(lay: Layout) -> tuple:
    p = lay.program
    return (tuple(_r(v) for v in (p.outline_m or lay.outline_m)), p.storeys)


def _lock_key(tool: str, doc, part: str):
    if tool == "structure":
        return _structure_part(doc, part)
    if tool == "masonry":
        return _support_shapes(doc) if part == "supports" else _free_blocks(doc)
    if tool == "precast":
        return _precast_outline(doc) if part == "outline" else _program_rooms(doc.program)
    return _irregular_program(doc.program)


_start_keys: dict = {}   # id(start) -> (start, {part: key}); the start of an exercise never changes
_start_lock = threading.Lock()


def _start_key(exercise: Exercise, part: str):
    start = exercise.start
    with _start_lock:
        hit = _start_keys.get(id(start))
        if hit is None or hit[0] is not start:
            if len(_start_keys) > 64:
                _start_keys.clear()
            hit = _start_keys[id(start)] = (start, {})
        keys = hit[1]
    if part not in keys:
        keys[part] = _lock_key(exercise.tool, start, part)
    return keys[part]


LOCK_SENTENCES = {
    "boundary": "The boundary is fixed in this exercise",
    "projections": "The projections are fixed in this exercise",
    "rooms": "The rooms are fixed in this exercise",
    "stairs": "The stairs are fixed in this exercise",
    "voids": "The voids are fixed in this exercise",
    "openings": "The doors and windows are fixed in this exercise",
    "materials": "The materials are fixed in this exercise",
    "supports": "The supports are fixed in this exercise",
    "blocks": "The number of blocks is fixed in this exercise",
    "outline": "The outline is fixed in this exercise",
    "program": "The room program is fixed in this exercise",
}
_PRECAST_ROOMS = "The rooms and their connections are fixed in this exercise"


def _lock_sentence(tool: str, part: str) -> str:
    return _PRECAST_ROOMS if tool == "precast" and part == "rooms" else LOCK_SENTENCES[part]


def _outline_within(exercise: Exercise, doc: Layout) -> bool:
    """The layout's outline within the casting's largest wall move (0.3 m) of the start's drawn outline."""
    W, H = exercise.start.program.outline_m or exercise.start.outline_m
    w, h = doc.outline_m
    return abs(w - W) <= 0.3 + _EPS_M and abs(h - H) <= 0.3 + _EPS_M


def changed_parts(exercise: Exercise, document) -> tuple[str, ...]:
    """The locked parts of ``exercise`` that ``document`` (the tool's document) changes."""
    out = []
    for part in exercise.locked:
        same = _lock_key(exercise.tool, document, part) == _start_key(exercise, part)
        if same and exercise.tool == "precast" and part == "outline":
            same = _outline_within(exercise, document)
        if not same:
            out.append(part)
    return tuple(out)


def locked_violation(exercise: Exercise, document) -> Optional[str]:
    """The sentence the canvas shows when an edit changes a locked part, or None.

    Parameters
    ----------
    exercise : Exercise
    document : the tool's document after the edit (a Project or Submission is accepted too)

    Returns
    -------
    str or None
        e.g. ``"The boundary is fixed in this exercise"`` for the first locked part changed.

    Examples
    --------
    >>> from dataclasses import replace
    >>> from lib.teach import shipped, locked_violation
    >>> ex = shipped("S1")
    >>> lv = ex.start.levels[0]
    >>> moved = replace(ex.start, levels=(replace(lv, boundary=(0.0, 0.0, 20.0, 20.0)),))
    >>> locked_violation(ex, moved)
    'The boundary is fixed in this exercise'
    >>> locked_violation(ex, ex.start) is None
    True
    """
    doc = submitted_document(exercise, document)
    parts = changed_parts(exercise, doc)
    return _lock_sentence(exercise.tool, parts[0]) if parts else None


def _as_given(tool: str, part: str) -> str:
    """"The boundary is fixed in this exercise" → "The boundary is as given"."""
    return _lock_sentence(tool, part).replace(" fixed in this exercise", " as given")


def _lock_criteria(exercise: Exercise, doc) -> list[Criterion]:
    changed = set(changed_parts(exercise, doc))
    out = []
    for part in exercise.locked:
        if part in changed:
            out.append(Criterion(part, False, "changed", "as given",
                                 f"{_lock_sentence(exercise.tool, part)}: put it back as it was in the start"))
        else:
            out.append(Criterion(part, True, "as given", "as given", _as_given(exercise.tool, part)))
    return out


# ---- per tool --------------------------------------------------------------------------------------
def _g(v: float) -> str:
    return f"{v:.3g}" if abs(v) < 1000 else f"{v:,.0f}"


def _pct(v: float) -> str:
    return f"{100 * v:.1f} %"


def _count_goal(name, value, target, noun, fail_hint="") -> Criterion:
    """``noun`` is "column{s} added": ``{s}`` becomes "s" unless the value is 1."""
    ok = value <= target
    n = f"{value} {noun.replace('{s}', '' if value == 1 else 's')}"
    text = f"{n} (at most {target})" if ok else f"{n}: at most {target} allowed{fail_hint}"
    return Criterion(name, ok, value, target, text)


def _verdict_goal(name, value: bool, target: bool, yes: str, no: str) -> Criterion:
    ok = value == target
    return Criterion(name, ok, value, target, yes if value else no)


def _stored(levels, attr, key):
    return [(i, key(m)) for i, lv in enumerate(levels) for m in getattr(lv, attr)]


def _added(start: Building, doc: Building, attr: str, key) -> int:
    have = set(_stored(start.levels, attr, key))
    return sum(1 for k in _stored(doc.levels, attr, key) if k not in have)


def _col_key(c):
    return (round(c.x, 3), round(c.y, 3))


def _beam_key(b):
    a, c = (round(b.x0, 3), round(b.y0, 3)), (round(b.x1, 3), round(b.y1, 3))
    return tuple(sorted((a, c)))


def structure_check(building: Building):
    """The Structure tab's check of a building (cached): :func:`lib.solvers.structural.check_building`."""
    from lib.solvers.structural import check_building
    return _results.get(building, "structure", lambda: check_building(building))


def _structure_criteria(exercise: Exercise, doc: Building) -> list[Criterion]:
    goals = exercise.goals
    out = []
    if "stable" in goals or "rules" in goals:
        r = structure_check(doc)
    if "stable" in goals:
        bad = [lv for lv in r.levels if not lv.feasible]
        ids = [doc.levels[lv.index].id for lv in bad]
        reason = next((f"{doc.levels[lv.index].id}: {lv.reasons[0]}" for lv in bad if lv.reasons), "")
        no = (f"Not every element carries its load (level{'s' if len(ids) > 1 else ''} {', '.join(ids)})"
              + (f"; {reason}" if reason else ""))
        out.append(_verdict_goal("stable", not bad, goals["stable"],
                                 "Every wall, beam, column and slab carries its load", no))
    if "rules" in goals:
        v = r.violations
        no = f"{len(v)} rule{'s' if len(v) != 1 else ''} broken" + (f": {v[0].message}" if v else "")
        out.append(_verdict_goal("rules", not v, goals["rules"], "No rule is broken", no))
    if "max_added_columns" in goals:
        n = _added(exercise.start, doc, "columns", _col_key)
        out.append(_count_goal("max_added_columns", n, goals["max_added_columns"], "column{s} added",
                               " — remove some, or place fewer where they carry more"))
    if "max_added_beams" in goals:
        n = _added(exercise.start, doc, "beams", _beam_key)
        out.append(_count_goal("max_added_beams", n, goals["max_added_beams"], "beam{s} added"))
    return out


def masonry_analysis(assembly: Assembly):
    """The Masonry tab's analysis (cached): :func:`lib.solvers.masonry.analyze`, or the
    :class:`~lib.solvers.masonry.AssemblyError` when the model cannot be analysed."""
    from lib.solvers.masonry import AssemblyError, analyze

    def run():
        try:
            return analyze(assembly)
        except AssemblyError as exc:
            return exc
    return _results.get(assembly, "masonry", run)


def _masonry_criteria(exercise: Exercise, doc: Assembly) -> list[Criterion]:
    goals = exercise.goals
    r = masonry_analysis(doc)
    failed = isinstance(r, Exception)
    out = []
    if "stands" in goals:
        if failed:
            out.append(Criterion("stands", False, None, goals["stands"], f"The model cannot be analysed: {r}"))
        else:
            no = ("It falls: no set of compressive, non-sliding contact forces holds every block "
                  f"(least tension needed {_g(r.least_tension_kN)} kN)" if r.least_tension_kN is not None
                  else f"It falls: the analysis found no equilibrium ({r.feasibility_status})")
            out.append(_verdict_goal("stands", bool(r.feasible), goals["stands"],
                                     "It stands: compressive, non-sliding contact forces hold every block", no))
    if "max_weight_kN" in goals:
        target = goals["max_weight_kN"]
        if failed:
            out.append(Criterion("max_weight_kN", False, None, target, f"The model cannot be analysed: {r}"))
        else:
            w = float(sum(b.weight_kN for b in r.blocks if not b.support))
            ok = w <= target + 1e-9
            text = (f"The blocks weigh {w:.1f} kN (at most {target:g} kN)" if ok else
                    f"The blocks weigh {w:.1f} kN: at most {target:g} kN allowed")
            out.append(Criterion("max_weight_kN", ok, round(w, 3), target, text))
    return out


def precast_casting(exercise_start: Layout, layout: Layout, keep_outline: bool):
    """The Precast tab's casting of ``layout`` as drawn, with the exercise's panels (cached)."""
    from lib.solvers.precast import run_pipeline
    p = layout.program
    library = exercise_start.program
    if (p.panels_m, p.wall_thickness_m, p.door_m) != (library.panels_m, library.wall_thickness_m, library.door_m):
        layout = replace(layout, program=replace(p, panels_m=library.panels_m,
                                                 wall_thickness_m=library.wall_thickness_m, door_m=library.door_m))
    key = f"precast:{keep_outline}:{library.panels_m}:{library.wall_thickness_m}:{library.door_m}"
    return _results.get(layout, key, lambda: run_pipeline(layout, optimize=False, cast=True,
                                                          keep_outline=keep_outline))


def _precast_criteria(exercise: Exercise, doc: Layout) -> list[Criterion]:
    from lib.solvers.precast.layout import area_error_mean_and_worst, area_errors, missing_adjacencies
    goals = exercise.goals
    out = []
    try:
        r = precast_casting(exercise.start, doc, "outline" in exercise.locked)
        cast = r.layout
    except (ValueError, DocumentError) as exc:
        reason = f"The layout cannot be cast: {exc}"
        return [Criterion(g, False, None, goals[g], reason) for g in GOALS["precast"] if g in goals]
    if "max_cut_panels" in goals:
        n = r.casting.cuts_optimized if r.casting is not None else None
        out.append(_count_goal("max_cut_panels", n, goals["max_cut_panels"], "cut panel{s}",
                               " — walls whose lengths the panels fill exactly need none"))
    if "max_area_error" in goals:
        _, worst = area_error_mean_and_worst(area_errors(cast))
        target = goals["max_area_error"]
        ok = abs(worst.error) <= target + 1e-9
        text = (f"The worst room, {worst.name}, is {_pct(abs(worst.error))} off its share "
                f"({worst.area_m2:.1f} m² for {worst.scaled_target_m2:.1f} m²; at most {_pct(target)})")
        out.append(Criterion("max_area_error", ok, round(abs(worst.error), 4), target, text))
    if "connections" in goals:
        required = exercise.start.program.adjacency
        names = {rm.name for rm in cast.rooms}
        present = tuple(pair for pair in required if pair[0] in names and pair[1] in names)
        gone = [pair for pair in required if pair not in present]
        probe = replace(cast, program=replace(cast.program, adjacency=present))
        missing = gone + list(missing_adjacencies(probe))
        listed = ", ".join(f"{a}–{b}" for a, b in missing[:4]) + (" …" if len(missing) > 4 else "")
        no = (f"{len(missing)} connection{'s' if len(missing) != 1 else ''} missing: {listed} "
              f"(rooms that must connect need a shared wall wide enough for a door)")
        out.append(_verdict_goal("connections", not missing, goals["connections"],
                                 "Every required connection has a shared wall wide enough for a door", no))
    return out


@dataclass(frozen=True)
class IrregularOutcome:
    """The rooms the walls as drawn make: room name → region polygon (None when unplaced)."""

    polygons: dict
    topology_error: int
    missing: tuple[tuple[str, str], ...]
    area_errors: dict           # room name → |a(R) − A| / A (1.0 for a room with no region)
    regions: tuple
    matched: bool               # the program's graph matched into the regions (every connection met)
    message: str = ""
    raster: Any = None          # the RasterResult read, for a document with an image and no walls


def irregular_outcome(doc: IrregularDocument) -> IrregularOutcome:
    """The walls as drawn, read as rooms (module notes); cached."""
    return _results.get(doc, "irregular", lambda: _irregular_outcome(doc))


def _irregular_outcome(doc: IrregularDocument) -> IrregularOutcome:
    import numpy as np
    from scipy.optimize import linear_sum_assignment

    from lib.solvers.irregular import detect_regions, match_graphs, missing_connections
    from lib.solvers.irregular.matching import exact_monomorphism
    from lib.solvers.irregular.raster import program_graph
    from lib.solvers.irregular.vector import contact_matrix, match_deficit
    program = doc.program
    cs = doc.components
    names, edges = program_graph(program)
    if cs is None:
        if doc.image_png_base64:
            try:
                return _raster_outcome(doc, _synthesize_raster(doc))
            except ValueError as exc:   # an image the tab cannot read (ImageError), a graph no plan meets
                return IrregularOutcome({}, len(program.adjacency), tuple(program.adjacency),
                                        {n: 1.0 for n in names}, (), False, f"the image cannot be read: {exc}")
        return IrregularOutcome({}, len(program.adjacency), tuple(program.adjacency), {n: 1.0 for n in names}, (),
                                False, "the plan has no walls and no image: draw wall components for the rooms")
    # the first round of Algorithm 1 (synthesize_vector) without moving a wall and without the
    # template fit, which only ranks maps by shape: regions, their door-wide contacts, a match
    regions = tuple(detect_regions(cs))
    n, m = len(names), len(regions)
    areas_a = np.array([r.area_m2 for r in program.rooms])
    areas_r = np.array([p.area for p in regions])
    maps = []
    if m >= n and m:
        P = np.zeros((n, n))
        for i, j in edges:
            P[i, j] = P[j, i] = 1
        Q = (contact_matrix(regions) >= program.door_m[0]).astype(float) if m >= 2 else np.zeros((m, m))
        if match_deficit(P, Q) == 0:
            aff = 0.5 * np.exp(-np.abs(np.log(areas_r[None, :] / areas_a[:, None])))   # as synthesize_vector
            res = match_graphs(P, Q, affinity=aff, seed=0, restarts=4, time_limit_s=2.0)
            if res.valid:
                maps.append(tuple(res.mapping))
            if m <= 40:   # the exact search, regions of the closest area first
                alt, _ = exact_monomorphism(P, Q, time.perf_counter() + 0.2, order_key=aff)
                if alt is not None:
                    maps.append(tuple(alt))

    def errors(mapping):
        return np.abs(areas_r[list(mapping)] - areas_a) / areas_a

    if maps:
        best = min(maps, key=lambda mp: (float(errors(mp).max()), float(errors(mp).sum())))
        polys = {names[i]: regions[best[i]] for i in range(n)}
        matched = True
    else:
        polys = {}
        if m:   # one region each, closest in area, for the rooms that get one
            rows, cols = linear_sum_assignment(np.abs(np.log(areas_r[None, :] / areas_a[:, None])))
            polys = {names[i]: regions[j] for i, j in zip(rows, cols)}
        matched = False
    miss = missing_connections(polys, program)
    errs = {r.name: (abs(polys[r.name].area - r.area_m2) / r.area_m2 if r.name in polys else 1.0)
            for r in program.rooms}
    msg = "" if matched else (f"the walls make {m} region{'s' if m != 1 else ''} for {n} rooms" if m < n
                              else "no assignment of rooms to regions meets every connection")
    return IrregularOutcome(polys, len(miss), tuple((a, b) for a, b, _ in miss), errs, regions, matched, msg)


def _synthesize_raster(doc: IrregularDocument):
    """The Irregular tab's synthesis of an image, with its default regions and method, seed 0."""
    from lib.solvers.irregular import decode_image, segment_image, synthesize_raster
    from lib.views.irregular import IrregularView
    view = IrregularView()
    seg = segment_image(decode_image(doc.image_png()), regions=int(view.regions), program=doc.program,
                        method=view.method)
    return seg, synthesize_raster(seg, doc.program, seed=0, time_limit_s=20.0)


def _raster_outcome(doc: IrregularDocument, seg_and_result) -> IrregularOutcome:
    """The rooms of the best layout of a raster synthesis (Hua 2016 §2.2), as the tab shows first."""
    seg, res = seg_and_result
    program = doc.program
    names = [r.name for r in program.rooms]
    regions = tuple(r.polygon for r in getattr(seg, "regions", ())) if seg is not None else ()
    best = res.layouts[0] if res.layouts else None
    if best is None:
        return IrregularOutcome({}, len(program.adjacency), tuple(program.adjacency), {n: 1.0 for n in names},
                                regions, False, f"the synthesis found no layout ({res.status})", res)
    polys = {r.name: r.polygon for r in best.rooms}
    errs = {n: 1.0 for n in names}
    errs.update({r.name: abs(float(r.area_error)) for r in best.rooms})
    missing = tuple((a, b) for a, b, _ in best.missing)
    msg = "" if best.topology_error == 0 else "the image's regions cannot take every connection"
    return IrregularOutcome(polys, int(best.topology_error), missing, errs, regions, best.topology_error == 0, msg,
                            res)


def _irregular_criteria(exercise: Exercise, doc: IrregularDocument) -> list[Criterion]:
    goals = exercise.goals
    o = irregular_outcome(doc)
    out = []
    if "max_topology_error" in goals:
        target = goals["max_topology_error"]
        listed = ", ".join(f"{a}–{b}" for a, b in o.missing[:4]) + (" …" if len(o.missing) > 4 else "")
        ok = o.topology_error <= target
        text = (f"{o.topology_error} required connection{'s' if o.topology_error != 1 else ''} missing"
                + (f" ({listed})" if listed else "") + f"; at most {target}" + (f" — {o.message}" if o.message else ""))
        out.append(Criterion("max_topology_error", ok, o.topology_error, target, text))
    if "max_area_error" in goals:
        target = goals["max_area_error"]
        name, worst = max(o.area_errors.items(), key=lambda kv: kv[1])
        ok = worst <= target + 1e-9
        where = (f"{o.polygons[name].area:.1f} m² for {exercise_area(doc, name):g} m²" if name in o.polygons
                 else "no region of its own")
        out.append(Criterion("max_area_error", ok, round(worst, 4), target,
                             f"The worst room, {name}, is {_pct(worst)} off its area ({where}; at most {_pct(target)})"))
    return out


def exercise_area(doc: IrregularDocument, name: str) -> float:
    return doc.program.room(name).area_m2


_CRITERIA = {"structure": _structure_criteria, "masonry": _masonry_criteria, "precast": _precast_criteria,
             "irregular": _irregular_criteria}


def check(exercise: Exercise, submission) -> CheckResult:
    """Check a submission against an exercise.

    Parameters
    ----------
    exercise : Exercise
    submission : the tool's document, a Project holding it, or a Submission of this exercise

    Returns
    -------
    CheckResult
        One criterion per goal, then one per locked part; ``passed`` when all pass.

    Raises
    ------
    MismatchError
        The submission belongs to another exercise or tool (a ValueError with one sentence).

    Examples
    --------
    >>> from lib.teach import shipped, check
    >>> r = check(shipped("S1"), shipped("S1").start)
    >>> r.passed, r.criterion("stable").passed
    (False, False)
    """
    if not isinstance(exercise, Exercise):
        raise TypeError(f"expected an Exercise, got {type(exercise).__name__}")
    t0 = time.perf_counter()
    doc = submitted_document(exercise, submission)
    criteria = _CRITERIA[exercise.tool](exercise, doc) + _lock_criteria(exercise, doc)
    return CheckResult(exercise.id, tuple(criteria), time.perf_counter() - t0, tuple(exercise.locked))
