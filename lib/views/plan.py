"""The Structure tab's state: what one plan tab holds and shows, and how to read a plan.

:class:`PlanState` is the one immutable state of a plan tab (the document, its analyses, the
view with every setting a person chose, the drag's preview and sketch, the message);
:class:`PlanView` and :class:`PlanResult` are its parts; :func:`shown_grid` is the structural
grid a state shows. The pure functions of the tab live beside it, by job:
:mod:`lib.views.plan_edits` (a click, a drag or a field becomes a new ``Building``, and the
words of a refusal or an adjustment), :mod:`lib.views.plan_scene` (the drawing primitives of
the level shown, the legend and what a hover or a click explains) and
:mod:`lib.views.plan_hit` (what lies under the pointer, with its stated priority). None of
them touches a widget.

Coordinates are metres with y up (north); line widths and text sizes are pixels.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Optional

from lib.model import Building
from lib.views.interaction import ViewTransform


# ---- reading a plan ----------------------------------------------------------------------------
def plan_items(building: Building, level_index: int) -> list[tuple[str, tuple]]:
    """(id, rect) of the level's rectangles in drawing order; the boundary is ``"boundary"``."""
    lv = building.levels[level_index]
    items = [("boundary", lv.boundary)]
    items += [(p.id, p.rect) for p in lv.projections]
    items += [(r.id, r.rect) for r in lv.rooms]
    items += [(v.id, v.rect) for v in lv.voids]
    items += [(s.id, s.rect) for s in lv.stairs]
    return items


def element_rect(building: Building, level_index: int, element_id: str):
    """The rectangle (m) of a level's element (the boundary included), or None if it has none."""
    lv = building.levels[level_index]
    if element_id == "boundary":
        return lv.boundary
    for _, el in lv.elements():
        if el.id == element_id and hasattr(el, "rect"):
            return el.rect
    return None


def kind_of(building: Building, element_id: str) -> str:
    """The collection an element is in (``"rooms"``, ``"stairs"``, …; ``"boundary"``), or ""."""
    if element_id == "boundary":
        return "boundary"
    found = building.find(element_id)
    return found[1] if found else ""


KIND_WORDS = {"rooms": "room", "stairs": "stair", "voids": "void", "projections": "projection",
              "openings": "opening", "columns": "column", "beams": "beam"}


def metres_text(v: float) -> str:
    """A length in metres as the messages write it: ``4.5``, ``0.125``.

    >>> metres_text(4.5), metres_text(0.125), metres_text(3.0)
    ('4.5', '0.125', '3')
    """
    return f"{v:.2f}".rstrip("0").rstrip(".") if abs(v - round(v, 2)) < 1e-9 else f"{v:.3f}"


def scene_bounds(building: Building, level_index: Optional[int] = None, margin_m: float = 1.0):
    """A box around every level's envelope (or one level's), with a margin."""
    levels = building.levels if level_index is None else [building.levels[level_index]]
    xs, ys = [], []
    for lv in levels:
        for r in (lv.boundary, *[p.rect for p in lv.projections]):
            xs += [r[0], r[2]]
            ys += [r[1], r[3]]
    return (min(xs) - margin_m, min(ys) - margin_m, max(xs) + margin_m, max(ys) + margin_m)


# ---- state: one immutable value per page -------------------------------------------------------
TOOLS = ("select", "boundary", "projection", "room", "stair", "void", "door", "window", "column", "beam")
COLOURINGS = ("kinds", "utilisation", "fe")
STAGES = ("initial", "stabilized", "merged", "laid out")


@dataclass(frozen=True)
class PlanView:
    """What is shown and how: the level, the selection, the tool, the colouring, the stage."""

    level: int = 0
    tool: str = "select"
    selected: Optional[str] = None
    hover: Optional[str] = None
    colour: str = "kinds"               # one of COLOURINGS
    show_grid: bool = True
    stage: str = "laid out"             # the optimization stage shown (Fig. 2)
    target: Optional[tuple[str, int]] = None   # grid ("column" | "beam", index) under the pointer
    red: frozenset = frozenset()        # marked during a drag (a stair turning too wide)
    flash: frozenset = frozenset()      # just adjusted by the consistency check
    note: str = ""                      # what the consistency check changed last, in words
    panel: str = "element"              # the side panel shown: element, rules, materials, stabilize, fe, load, masonry
    explained: Optional[str] = None     # grid id of the element whose load is explained (clicked)
    hover_side: Optional[str] = None    # the side of ``hover`` under the pointer (a wall)
    three_d: bool = False               # the 3D view of the whole building shown in the canvas's place
    send_choice: str = "all"            # what Send to Masonry and the tilting table take: a level id or "all"
    all_floors: bool = False            # Stabilize and optimize searches the floors jointly (§5, "global")
    time_limit_s: float = 60.0          # how long Stabilize and optimize may run (s)
    transform: Optional[ViewTransform] = None   # the canvas's zoom and pan; None: fitted to the plan


@dataclass(frozen=True)
class PlanResult:
    """The analyses of one document: the check after every edit (§3.3, §4), a stabilization
    waiting for Accept (§5), a finite-element check and the tilting table."""

    check: Any = None                   # CheckResult of lib.solvers.structural
    optimized: Any = None               # OptimizeResult, shown until Accept or Discard
    fe: Any = None                      # FECheckResult of lib.solvers.structural.fe
    lateral: Any = None                 # LateralResult of lib.views.plan_lateral (the tilting table)
    pending: tuple[str, ...] = ()       # ids the check would adjust but that were not adjusted (after Undo)


@dataclass(frozen=True)
class PlanState:
    """Everything a Structure (or plan) tab shows.

    ``building`` is the document; ``result`` its analyses; ``view`` how it is shown (with the
    settings a person chose: colouring, 3D, zoom and pan, the optimization's options);
    ``preview`` the document shown while a drag is held; ``sketch`` what is being drawn, as
    ``("rubber", rect_m)`` or ``("line", (a_m, b_m))``; ``message`` the tab's last message as
    ``(level, text)``; ``label`` the words of the step that made this state (Undo says
    "Undid: <label>"); ``opened`` counts the documents opened (Open, New, Examples, Restore), so
    an Undo that crosses an opening fits the view to the plan it brings back.
    """

    building: Building
    result: PlanResult = field(default_factory=PlanResult)
    view: PlanView = field(default_factory=PlanView)
    preview: Optional[Building] = None
    sketch: Optional[tuple] = None
    message: tuple[str, str] = ("info", "")
    label: str = ""
    opened: int = 0

    @property
    def shown(self) -> Building:
        return self.preview if self.preview is not None else self.building


def level_result(result: Optional[PlanResult], level: int):
    """The LevelResult of ``level``: of the stabilization waiting for Accept, else of the check."""
    if result is None:
        return None
    source = result.optimized if result.optimized is not None else result.check
    if source is None:
        return None
    return next((lv for lv in source.levels if lv.index == level), None)


def shown_grid(result: Optional[PlanResult], view: PlanView):
    """(grid, analysis) drawn for the level and the stage shown, or (None, None)."""
    lv = level_result(result, view.level)
    if lv is None:
        return None, None
    if result.optimized is not None and view.stage != "laid out":
        grid = dict(lv.stages).get(view.stage)
        if grid is not None:
            from lib.solvers.structural.analysis import level_c_col
            from lib.solvers.structural.loads import analyze_grid
            b = result.optimized.building
            return grid, analyze_grid(grid, b.materials, level_c_col(b, lv.index))
    return lv.grid, lv.analysis


