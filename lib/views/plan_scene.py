"""What the Structure tab draws and says: the scene of the level shown, its legend, the words of a hover.

:func:`scene` ``(building, result, view)`` lists the drawing primitives of the level shown: the
plan (Steiner et al. 2016, §3.1 templates), the rules it breaks in red (§3.3), and the
structural grid of §4.1 coloured by kind, by utilisation ω/Ω (§4.5) or by the ratio of a
finite-element check's load to the tributary load. The canvas, the SVG and the PNG export all
draw this one list, so what is exported is what is seen. Beside it: the legend, the stage
table of a stabilization (Table 1), the hover readout and the explained load of one element
(§4.4–4.5).

Coordinates are metres with y up (north); line widths and text sizes are pixels.
"""
from __future__ import annotations

import math
from dataclasses import replace
from typing import Optional

from lib.model import Building
from lib.model.building import side_segment
from lib.views.draw import Circle, Poly, Prim, Text, rect_poly, segment
from lib.views.plan import (KIND_WORDS, PlanResult, PlanView, element_rect, kind_of, metres_text,
                            shown_grid)

# ---- the plan's primitives -------------------------------------------------------------------
ROOM_FILLS = ("#f6efe0", "#e6f0e6", "#e4ecf6", "#f3e6ee", "#eef0dc", "#e6eef0", "#f0e8dc", "#ece6f4")
WALL = "#2b2f3a"
DOOR = "#b5651d"
WINDOW = "#2f7fd0"
COLUMN = "#7b3fb5"  # real columns purple and real beams grey, as in Steiner et al. Fig. 3
BEAM = "#8a8f99"


def plan_scene(building: Building, level_index: int, wall_px: float = 3.0) -> list[Prim]:
    """The primitives of one level: envelope, rooms, stairs, voids, openings, labels."""
    lv = building.levels[level_index]
    out: list[Prim] = []
    for p in lv.projections:
        out.append(rect_poly(p.rect, fill="#ffffff", stroke=WALL, width_px=wall_px))
    out.append(rect_poly(lv.boundary, fill="#ffffff", stroke=WALL, width_px=wall_px))
    for p in lv.projections:  # hide the boundary line where a projection opens onto it
        out.append(rect_poly(p.rect, fill="#ffffff"))
    for i, room in enumerate(lv.rooms):
        out.append(rect_poly(room.rect, fill=ROOM_FILLS[i % len(ROOM_FILLS)], stroke=WALL, width_px=max(1.5, wall_px * 0.6)))
    for v in lv.voids:
        x0, y0, x1, y1 = v.rect
        out.append(rect_poly(v.rect, fill="#dfe3ee", stroke="#67708a", width_px=1.5, dash=True))
        out.append(segment((x0, y0), (x1, y1), "#8a93ab"))
        out.append(segment((x0, y1), (x1, y0), "#8a93ab"))
    for s in lv.stairs:
        out.extend(stair_prims(s))
    for op in lv.openings:
        host = lv.host_rect(op.host)
        if host is None:
            continue
        a, b = op.segment(host)
        out.append(segment(a, b, "#ffffff", wall_px + 2))
        out.append(segment(a, b, DOOR if op.kind == "door" else WINDOW, wall_px + 1))
    for bm in lv.beams:
        out.append(segment((bm.x0, bm.y0), (bm.x1, bm.y1), BEAM, 3.0))
    for c in lv.columns:
        out.append(Circle((c.x, c.y), 5.0, COLUMN, "#ffffff", 1.0))
    for room in lv.rooms:
        x0, y0, x1, y1 = room.rect
        label = room.name or room.id
        out.append(Text(((x0 + x1) / 2, (y0 + y1) / 2), label))
        out.append(Text(((x0 + x1) / 2, (y0 + y1) / 2 - 0.45), f"{(x1 - x0) * (y1 - y0):.1f} m²", "#667", 10))
    return out


def stair_prims(s) -> list[Prim]:
    """A stair: outline, tread lines of its two panels, the landing, an arrow up the run."""
    x0, y0, x1, y1 = s.rect
    out: list[Prim] = [rect_poly(s.rect, fill="#efe7d6", stroke="#7a6a4a", width_px=1.5)]
    along_x = s.direction in ("+x", "-x")
    run = (x1 - x0) if along_x else (y1 - y0)
    width = (y1 - y0) if along_x else (x1 - x0)
    landing = min(width, run * 0.3)
    flights = max(run - landing, 1e-6)
    first = flights * s.landing_ratio
    sign = 1 if s.direction in ("+x", "+y") else -1
    start = (x0 if sign > 0 else x1) if along_x else (y0 if sign > 0 else y1)

    def at(t):  # a position t metres up the run
        return start + sign * t

    treads = []
    n1 = max(2, int(round(first / 0.28)))
    n2 = max(2, int(round((flights - first) / 0.28)))
    for k in range(1, n1):
        treads.append(at(first * k / n1))
    for k in range(1, n2):
        treads.append(at(first + landing + (flights - first) * k / n2))
    for t in treads:
        out.append(segment((t, y0), (t, y1), "#9c8c6c") if along_x else segment((x0, t), (x1, t), "#9c8c6c"))
    l0, l1 = sorted((at(first), at(first + landing)))
    out.append(rect_poly((l0, y0, l1, y1) if along_x else (x0, l0, x1, l1), fill="#e2d6bc", stroke="#9c8c6c"))
    mid = (y0 + y1) / 2 if along_x else (x0 + x1) / 2
    a, b = at(run * 0.08), at(run * 0.92)
    tail, head = ((a, mid), (b, mid)) if along_x else ((mid, a), (mid, b))
    out.append(segment(tail, head, "#5a4a2a", 1.5))
    ang = math.atan2(head[1] - tail[1], head[0] - tail[0])
    h = min(width, run) * 0.18
    for da in (2.6, -2.6):
        out.append(segment(head, (head[0] + h * math.cos(ang + da), head[1] + h * math.sin(ang + da)), "#5a4a2a", 1.5))
    return out


# ---- the structural grid shown --------------------------------------------------------------
GRID_WALL = "#e8821e"
REAL_BEAM = "#8a8f98"
REAL_COL = "#8e44ad"
FAIL = "#e5484d"
SLAB = "#5b8def"
SELECT = "#1f6feb"



def beam_runs(beams) -> int:
    """Straight runs among axis-aligned beam segments: collinear segments that touch are one
    run, as a person counts the lines drawn (and as Table 1 counts real beams)."""
    lines: dict = {}
    for b in beams:
        if abs(b.y1 - b.y0) < 1e-9:
            key, lo, hi = ("h", round(b.y0, 6)), min(b.x0, b.x1), max(b.x0, b.x1)
        else:
            key, lo, hi = ("v", round(b.x0, 6)), min(b.y0, b.y1), max(b.y0, b.y1)
        lines.setdefault(key, []).append((lo, hi))
    n = 0
    for spans in lines.values():
        end = None
        for lo, hi in sorted(spans):
            if end is None or lo > end + 1e-6:
                n += 1
                end = hi
            else:
                end = max(end, hi)
    return n


def member_counts(grid) -> dict:
    """Real columns, wall columns and real beams (straight runs) of a grid: Table 1's counts.

    Examples
    --------
    >>> from lib.solvers.structural.grid import Beam as GridBeam, Grid
    >>> segs = (GridBeam("b0", "real", 0, 1, 0, 0, 2, 0), GridBeam("b1", "real", 1, 2, 2, 0, 5, 0),
    ...         GridBeam("b2", "real", 3, 4, 0, 3, 5, 3), GridBeam("b3", "wall", 0, 3, 0, 0, 0, 3))
    >>> member_counts(Grid(0, (), segs, (), 3.0))["real_beams"]
    2
    """
    return {"real_columns": sum(not c.is_wall for c in grid.columns),
            "wall_columns": sum(c.is_wall for c in grid.columns),
            "real_beams": beam_runs([b for b in grid.beams if b.kind != "wall"])}


def stage_rows(result: PlanResult, stage: str) -> list[dict]:
    """Per level (top first): the members drawn at ``stage``, what it adds to the initial grid, and
    whether that grid is stable (``unstable``: how many of its elements are not), all of the grids
    that are drawn, so the table, the header and the canvas cannot disagree."""
    rows = []
    opt = result.optimized
    if opt is None:
        return rows
    for lv in sorted(opt.levels, key=lambda lv: -lv.index):
        stages = dict(lv.stages)
        grid, a = shown_grid(result, PlanView(level=lv.index, stage=stage))
        drawn = member_counts(grid)
        first = member_counts(stages.get("initial", lv.grid))
        # stable or not as the grid of this stage is, the one drawn and counted in the header
        # (the final grid's verdict at every stage said "stable" beside red walls)
        rows.append({"level": lv.index, "drawn": drawn, "added": {k: drawn[k] - first[k] for k in drawn},
                     "feasible": a.feasible, "unstable": a.n_infeasible()})
    return rows


def count_words(added: dict) -> str:
    """Every kind of added element in words, as the stage table counts them.

    Examples
    --------
    >>> count_words({"real_columns": 0, "wall_columns": 6, "real_beams": 1})
    '0 real columns, 6 wall columns and 1 real beam'
    """
    words = (("real_columns", "real column"), ("wall_columns", "wall column"), ("real_beams", "real beam"))
    parts = [f"{added.get(k, 0)} {w}{'' if added.get(k, 0) == 1 else 's'}" for k, w in words]
    return f"{', '.join(parts[:-1])} and {parts[-1]}"


def utilisation_colour(u: float) -> str:
    """Green (0) → yellow (0.5) → orange (1) for ω/Ω; over 1 is red (§4.5, eq. 10–17).

    Examples
    --------
    >>> utilisation_colour(0.0), utilisation_colour(1.0), utilisation_colour(1.2)
    ('#3caa3c', '#ff783c', '#e5484d')
    """
    if u > 1.0 + 1e-9:
        return FAIL
    u = max(0.0, min(1.0, u))
    if u < 0.5:
        r, g = int(60 + 390 * u), 170
    else:   # orange at 1, so that red means "over capacity" only
        r, g = 255, int(200 - 80 * (u - 0.5) * 2)
    return f"#{min(r, 255):02x}{max(g, 0):02x}3c"


FE_STOPS = ((0.5, (49, 110, 200)), (1.0, (120, 180, 90)), (1.25, (240, 170, 40)), (1.6, (215, 50, 50)))


def fe_colour(ratio: float) -> str:
    """Blue (FE load half the tributary one) → green (equal) → orange (1.25) → red (1.6 and more).

    The tributary split of §4.4 treats slabs as simply supported; continuity puts about 1.25 ×
    on the middle support of two spans, so orange already says "carries more than §4.4 says".
    """
    r = max(FE_STOPS[0][0], min(FE_STOPS[-1][0], float(ratio)))
    for (a, ca), (b, cb) in zip(FE_STOPS, FE_STOPS[1:]):
        if r <= b:
            t = (r - a) / (b - a)
            return "#" + "".join(f"{int(round(x + (y - x) * t)):02x}" for x, y in zip(ca, cb))
    return "#%02x%02x%02x" % FE_STOPS[-1][1]


def fe_ratios(fe, level: int) -> dict[str, float]:
    """{grid element id: FE load / tributary load} of one level of an FE check result.

    The per-level JSON (``to_dict()["levels"][k]["columns"|"beams"]``) is read first, since grid
    ids repeat from level to level; ``ratio_by_id`` keyed by ``(level, id)`` or ``id`` otherwise.
    """
    if fe is None:
        return {}
    out: dict[str, float] = {}
    try:
        data = fe.to_dict() if hasattr(fe, "to_dict") else None
    except Exception:
        data = None
    if isinstance(data, dict) and data.get("levels"):
        for lv in data["levels"]:
            if lv.get("index") == level:
                for item in (*lv.get("columns", ()), *lv.get("beams", ())):
                    if item.get("ratio") is not None:
                        out[str(item["id"])] = float(item["ratio"])
        return out
    for key, ratio in (getattr(fe, "ratio_by_id", None) or {}).items():
        if ratio is None:
            continue
        if isinstance(key, tuple) and len(key) == 2:
            if key[0] == level:
                out[str(key[1])] = float(ratio)
        else:
            out.setdefault(str(key), float(ratio))
    return out


def fe_lifted(fe, level: int) -> dict[str, float]:
    """{grid element id: share of it that lifted off} of one level of an FE check result.

    Walls and columns carry compression only: the FE model releases a support that would pull
    the slab down (``lib.solvers.structural.fe``), so an element in this mapping with share 1
    carries nothing in the FE model, and one with a smaller share lifted off over part of its
    length (typically a slab's corner rising). Elements that stayed in contact are absent.
    """
    if fe is None or not hasattr(fe, "to_dict"):
        return {}
    out: dict[str, float] = {}
    for lv in fe.to_dict().get("levels", ()):
        if lv.get("index") == level:
            for item in (*lv.get("columns", ()), *lv.get("beams", ())):
                share = float(item.get("lifted_fraction") or 0.0)
                if share > 0.0:
                    out[str(item["id"])] = share
    return out


def lifted_words(share: float) -> str:
    """What the hover says of an element that lifted off in the FE model, by the share that did."""
    if share >= 1.0 - 1e-9:
        return "lifted off in the FE model (it would have to pull the slab down), carries 0 kN"
    return f"lifted off over {100 * share:.0f} % of its length in the FE model (that part would have to pull)"


#: The FE colouring of a support that lifted off whole: it carries nothing in the FE model.
FE_LIFTED = "#c4c9d2"

PLAN_WALL_WORDS = "plan wall (a partition if no beam)"


def legend(view: PlanView, result: Optional[PlanResult] = None) -> list[tuple[str, str, str]]:
    """(colour, shape "line" | "dot" | "box", words) of what the colouring shown means; the plan's
    own dark wall lines always have their entry (they show where no wall beam runs over them)."""
    wall = [(WALL, "line", PLAN_WALL_WORDS)]
    if view.colour == "utilisation":
        return [(utilisation_colour(0.0), "box", "ω/Ω = 0 (load ω over capacity Ω)"),
                (utilisation_colour(0.5), "box", "0.5"), (utilisation_colour(1.0), "box", "1"),
                (FAIL, "box", "over 1: unstable")] + wall
    if view.colour == "fe":
        if result is None or result.fe is None:
            return [("#9aa3b2", "box", "run the FE check to colour by FE load / tributary load")] + wall
        return [(fe_colour(0.5), "box", "FE/tributary ≤ 0.5"), (fe_colour(1.0), "box", "1"),
                (fe_colour(1.25), "box", "1.25"), (fe_colour(1.6), "box", "≥ 1.6 (FE load over §4.4's)"),
                (FE_LIFTED, "box", "lifted off: it would have to pull, carries 0 kN")] + wall
    return [(GRID_WALL, "line", "wall beam / wall column"), (REAL_BEAM, "line", "real beam"),
            (REAL_COL, "dot", "real column"), (FAIL, "dot", "unstable")] + wall


def describe_wall(building: Building, result: Optional[PlanResult], view: PlanView) -> str:
    """The plan wall under the pointer (``view.hover`` and ``view.hover_side``) in words: where it
    is and whether it bears load, i.e. whether wall beams of the grid shown run on it (§4.3: a
    room side is a load-bearing wall only where the same wall stands on every level)."""
    ident, side = view.hover, view.hover_side
    if ident is None or side is None:
        return ""
    r = element_rect(building, min(view.level, len(building.levels) - 1), ident)
    if r is None:
        return ""
    (ax, ay), (bx, by) = side_segment(r, side)
    owner = "the boundary" if ident == "boundary" else f"{KIND_WORDS.get(kind_of(building, ident), 'element')} {ident}"
    where = (f"y = {metres_text(ay)} m, x {metres_text(ax)}–{metres_text(bx)} m" if ay == by else f"x = {metres_text(ax)} m, y {metres_text(ay)}–{metres_text(by)} m")
    text = f"Wall: the {side} side of {owner} ({where})"
    grid, _ = shown_grid(result, view)
    if grid is None:
        return text
    on = [bm for bm in grid.beams if bm.kind == "wall" and _on_line(bm, ax, ay, bx, by)]
    if on:
        length = sum(bm.length_m for bm in on)
        return (text + f": load-bearing, {len(on)} wall beam{'s' if len(on) != 1 else ''} ({metres_text(length)} m) on it "
                "— hover one for its load, click it for where the load comes from")
    if kind_of(building, ident) == "rooms":
        return (text + ": a partition — it does not stand on every level, so it carries no load and the grid "
                "has no wall beam on it (§4.3)")
    return text + ": no wall beam runs on it in this grid"


def _on_line(bm, ax, ay, bx, by) -> bool:
    """Whether grid beam ``bm`` lies on the segment (ax, ay)–(bx, by) (axis-aligned), overlapping it."""
    if ay == by:
        return (abs(bm.y0 - ay) < 1e-6 and abs(bm.y1 - ay) < 1e-6
                and min(bm.x1, bx) - max(bm.x0, ax) > 1e-6)
    return (abs(bm.x0 - ax) < 1e-6 and abs(bm.x1 - ax) < 1e-6
            and min(bm.y1, by) - max(bm.y0, ay) > 1e-6)


def _member_colour(view: PlanView, kind: str, ok: bool, load, cap, ratio, is_wall: bool) -> str:
    if view.colour == "fe":
        if ratio is not None:
            return fe_colour(ratio)
        return "#9aa3b2"
    if not ok:
        return FAIL
    if view.colour == "utilisation":
        return utilisation_colour(load / cap if cap else 0.0)
    if kind == "column":
        return GRID_WALL if is_wall else REAL_COL
    return GRID_WALL if is_wall else REAL_BEAM


def plan_prims(building: Building, view: PlanView, wall_px: float = 3.0) -> list[Prim]:
    """The plan of the level shown, with the level below as a dashed ghost to align walls."""
    k = min(view.level, len(building.levels) - 1)
    out = plan_scene(building, k, wall_px)
    if k > 0:   # over the plan's fills, or the rooms would hide it
        below = building.levels[k - 1]
        out += [rect_poly(r, stroke="#9aa6bd", width_px=1, dash=True)
                for r in [below.boundary, *[x.rect for x in below.rooms]]]
    return out


def overlay_prims(building: Building, result: Optional[PlanResult], view: PlanView) -> list[Prim]:
    """Broken rules in red, then the structural grid in the colouring shown."""
    out: list[Prim] = []
    if result is None:
        return out
    k = min(view.level, len(building.levels) - 1)
    if result.check is not None:
        for v in result.check.violations:
            if v.element == "boundary" or building.find(v.element) is not None:
                r = element_rect(building, k, v.element)
                if r is not None:
                    out.append(rect_poly(r, fill=FAIL, alpha=0.3))
    if not view.show_grid:
        return out
    grid, a = shown_grid(result, view)
    if grid is None:
        return out
    for s, ok in zip(grid.slabs, a.slab_feasible):
        if s.is_void:
            continue
        x0, y0, x1, y1 = s.rect
        out.append(rect_poly(s.rect, fill=SLAB if ok else FAIL, alpha=0.08 if ok else 0.18))
    ratios = fe_ratios(result.fe, k) if view.colour == "fe" else {}
    lifted = fe_lifted(result.fe, k) if view.colour == "fe" else {}
    for bm, w, cap, ok in zip(grid.beams, a.beam_load_kN, a.beam_capacity_kN, a.beam_feasible):
        colour = (FE_LIFTED if lifted.get(bm.id, 0.0) >= 1.0 - 1e-9 else
                  _member_colour(view, "beam", ok, w, cap, ratios.get(bm.id), bm.kind == "wall"))
        out.append(segment((bm.x0, bm.y0), (bm.x1, bm.y1), colour, 4.0 if bm.kind == "wall" else 2.5))
    for col, w, cap, ok in zip(grid.columns, a.column_load_kN, a.column_capacity_kN, a.column_feasible):
        colour = (FE_LIFTED if lifted.get(col.id, 0.0) >= 1.0 - 1e-9 else
                  _member_colour(view, "column", ok, w, cap, ratios.get(col.id), col.is_wall))
        out.append(Circle((col.x, col.y), 4.0 if col.is_wall else 6.0, fill=colour))
    out += explain_prims(explanation(result, view), grid, view)
    if view.target is not None:
        kind, i = view.target
        if kind == "column" and i < len(grid.columns):
            out.append(Circle((grid.columns[i].x, grid.columns[i].y), 9.0, stroke=SELECT, width_px=2.0))
        elif kind == "beam" and i < len(grid.beams):
            bm = grid.beams[i]
            out.append(Poly(((bm.x0, bm.y0), (bm.x1, bm.y1)), stroke=SELECT, width_px=6.0, closed=False, alpha=0.4))
    return out


def scene(building: Building, result: Optional[PlanResult] = None, view: PlanView = PlanView(),
          wall_px: float = 3.0) -> list[Prim]:
    """Everything the canvas shows of the document and its analysis, as primitives.

    Parameters
    ----------
    building : Building
    result : PlanResult, optional
        The analyses; None draws the plan alone.
    view : PlanView
        Level, colouring (``"kinds"``, ``"utilisation"`` ω/Ω, ``"fe"`` FE/tributary) and stage.
    wall_px : float
        Wall line width (px).

    Returns
    -------
    list of Prim
        The plan (§3.1 templates), the broken rules in red, the structural grid of the stage
        shown. The selection and the pointer's marks are not part of it (:func:`interaction_prims`).
    """
    return plan_prims(building, view, wall_px) + overlay_prims(building, result, view)


def outline_prims(building: Building, level: int, element_id: str, colour: str, width_px: float) -> list[Prim]:
    lv = building.levels[level]
    found = building.find(element_id) if element_id != "boundary" else None
    if found is not None and found[1] == "columns":
        return [Circle((found[2].x, found[2].y), 9, stroke=colour, width_px=width_px)]
    if found is not None and found[1] == "beams":
        bm = found[2]
        return [Poly(((bm.x0, bm.y0), (bm.x1, bm.y1)), stroke=colour, width_px=width_px + 4, closed=False)]
    if found is not None and found[1] == "openings":
        host = lv.host_rect(found[2].host)
        if host is None:
            return []
        a, b = found[2].segment(host)
        return [Poly((a, b), stroke=colour, width_px=width_px + 5, closed=False)]
    r = element_rect(building, level, element_id)
    return [rect_poly(r, stroke=colour, width_px=width_px, dash=element_id == "boundary")] if r else []


def interaction_prims(building: Building, view: PlanView, line=None, rubber=None) -> list[Prim]:
    """Selection, hover, drag marks, and the beam or rectangle being drawn."""
    out: list[Prim] = []
    k = view.level
    for ident in view.red:
        r = element_rect(building, k, ident)
        if r:
            out.append(rect_poly(r, fill=FAIL, stroke="#c0262d", width_px=3, alpha=0.35))
    for ident in view.flash:
        r = element_rect(building, k, ident)
        if r:
            out.append(rect_poly(r, stroke="#f5a524", width_px=4))
    if view.hover and view.hover != view.selected:
        out += outline_prims(building, k, view.hover, "#8fb6f0", 2)
    if view.selected:
        out += outline_prims(building, k, view.selected, SELECT, 3)
    if line:
        out.append(Poly(tuple(line), stroke=SELECT, width_px=3, closed=False, dash=True))
    if rubber:
        out.append(rect_poly(rubber, fill=SELECT, stroke=SELECT, width_px=2, alpha=0.25))
        out.append(rect_poly(rubber, stroke=SELECT, width_px=2, dash=True))
    return out



# ---- the load of one element explained (§4.4–4.5) ---------------------------------------------------
EXPLAIN_SLAB = "#2f7fd0"
EXPLAIN_ABOVE = "#c026d3"
EXPLAIN_BEAM = "#d97706"
EXPLAIN_PATH = "#1a7f37"
SOURCE_WORDS = {"wall_beam": "wall", "wall_column": "wall column", "real_column": "column", "wall": "walls"}


_EXPLAINED: list = [None, None]      # the last (key, explanation): hover renders ask again and again


def explanation(result: Optional[PlanResult], view: PlanView) -> Optional[dict]:
    """:func:`lib.solvers.structural.explain.explain_grid` of the element ``view.explained`` on the
    grids drawn (the level and stage shown), or None when nothing is explained or it is gone.

    The last answer is kept (results are immutable and compared by identity), since every render
    of the page and every redraw of the overlay asks for it."""
    if result is None or view.explained is None:
        return None
    key = (result.check, result.optimized, view.level, view.stage, view.explained)
    last = _EXPLAINED[0]
    if last is not None and all(a is b if i < 2 else a == b for i, (a, b) in enumerate(zip(last, key))):
        return _EXPLAINED[1]
    out = _explanation(result, view)
    _EXPLAINED[0], _EXPLAINED[1] = key, out
    return out


def _explanation(result: PlanResult, view: PlanView) -> Optional[dict]:
    source = result.optimized if result.optimized is not None else result.check
    if source is None:
        return None
    from lib.solvers.structural.analysis import level_c_col
    from lib.solvers.structural.explain import ExplainError, explain_grid
    b = source.building
    n = len(source.levels)
    if view.level >= n:
        return None
    shown = [shown_grid(result, replace(view, level=k)) for k in range(n)]
    if any(g is None for g, _ in shown):
        return None
    try:
        exp = explain_grid([g for g, _ in shown], [a for _, a in shown], [lv.id for lv in b.levels], view.level,
                           view.explained, b.materials, level_c_col(b, view.level))
    except ExplainError:
        return None
    shown_kN = rounded_to_total([p["kN"] for p in exp["parts"]], 1, exp["load_kN"])
    for p, text in zip(exp["parts"], shown_kN):
        p["kN_shown"] = text
    exp["load_shown"] = f"{round(exp['load_kN'] * 10) / 10:.1f}"       # the total the parts were fitted to
    return exp


def rounded_to_total(values, digits: int = 1, total: Optional[float] = None) -> list[str]:
    """``values`` written with ``digits`` decimals so that the written numbers add up to their
    written total (largest remainders get the last unit), as a table of parts must.

    Examples
    --------
    >>> rounded_to_total([156.25, 312.5])      # 156.2 + 312.5 would be 468.7 beside 468.8
    ['156.3', '312.5']
    """
    scale = 10 ** digits
    total = round((sum(values) if total is None else total) * scale)
    floors = [math.floor(v * scale + 1e-9) for v in values]
    rest = total - sum(floors)
    order = sorted(range(len(values)), key=lambda k: -(values[k] * scale - floors[k]))
    for k in order[:max(rest, 0)]:
        floors[k] += 1
    return [f"{n / scale:.{digits}f}" for n in floors]


def part_source(part: dict) -> str:
    """Where a part of a load comes from: ``"slab s3"``, ``"real beam b5"``, ``"L1: wall b12"``."""
    if part["kind"] == "slab":
        return f"slab {part['from']}"
    if part["kind"] == "beam":
        return f"real beam {part['from']}"
    level, _, ident = part["from"].partition(":")
    what = SOURCE_WORDS.get(part.get("source_kind"), "walls")
    return f"{level}: {what} {ident}" if ident else part["from"]


def part_label(part: dict) -> str:
    """A part of a load in words: ``"slab s3: 12.5 m², 312.5 kN"``, ``"from L1: wall b12, 34.2 kN"``."""
    kN = part.get("kN_shown", f"{part['kN']:.1f}")
    if part["kind"] == "slab":
        return f"slab {part['from']}: {part['area_m2']:.2f} m², {kN} kN"
    if part["kind"] == "beam":
        return f"real beam {part['from']}: {kN} kN"
    return f"from {part_source(part)}, {kN} kN"


def _poly_centroid(points):
    a = cx = cy = 0.0
    for (x0, y0), (x1, y1) in zip(points, points[1:] + points[:1]):
        cr = x0 * y1 - x1 * y0
        a += cr
        cx += (x0 + x1) * cr
        cy += (y0 + y1) * cr
    if abs(a) < 1e-12:
        return (sum(p[0] for p in points) / len(points), sum(p[1] for p in points) / len(points)), 0.0
    return (cx / (3 * a), cy / (3 * a)), abs(a) / 2


def _geometry_prims(at, colour: str, width_px: float, dash: bool = False) -> list[Prim]:
    if at is None:
        return []
    if len(at) == 2:
        return [Circle(tuple(at), 9.0, stroke=colour, width_px=3.0)]
    return [Poly(((at[0], at[1]), (at[2], at[3])), stroke=colour, width_px=width_px, closed=False, dash=dash,
                 alpha=0.8)]


def _mid(at, t: float = 0.5):
    """A point ``t`` of the way along a member (a column is its own point)."""
    return tuple(at) if len(at) == 2 else (at[0] + (at[2] - at[0]) * t, at[1] + (at[3] - at[1]) * t)


def explain_prims(exp: Optional[dict], grid, view: PlanView) -> list[Prim]:
    """The explained element on the plan: the slab areas it carries shaded with their m² and kN,
    the members that bring it load from above (dashed, named) or through beams, its path down."""
    if exp is None or grid is None:
        return []
    out: list[Prim] = []
    labels: list[Prim] = []
    here = exp["level"] + ":"
    geometry = {c.id: (c.x, c.y) for c in grid.columns}
    geometry.update({b.id: (b.x0, b.y0, b.x1, b.y1) for b in grid.beams})
    # the path on this level first, so that a member above it (a wall over this wall) shows on top
    for ident in exp["path"]:
        if ident.startswith(here) and ident[len(here):] in geometry:
            own = ident[len(here):] == exp["element"]
            out += _geometry_prims(geometry[ident[len(here):]], SELECT if own else EXPLAIN_PATH, 8.0 if own else 6.0)
    for part in exp["parts"]:
        if part["kind"] in ("slab", "beam"):
            shapes = part.get("shapes") or []
            colour = EXPLAIN_SLAB if part["kind"] == "slab" else EXPLAIN_BEAM
            for poly in shapes:
                out.append(Poly(tuple(poly), fill=colour, stroke=colour, width_px=1.0,
                                alpha=0.3 if part["kind"] == "slab" else 0.18))
            if part["kind"] == "beam":
                out += _geometry_prims(part.get("at"), EXPLAIN_BEAM, 7.0)
                if part.get("at"):
                    labels.append(Text(_mid(part["at"]), part_label(part), "#8a4b00", 11))
            elif shapes:
                best = max((_poly_centroid(list(p)) for p in shapes), key=lambda c: c[1])
                labels.append(Text(best[0], f"{part['area_m2']:.2f} m², {part.get('kN_shown', round(part['kN'], 1))} kN",
                                   "#1d4f8a", 11))
        elif part.get("at"):
            out += _geometry_prims(part["at"], EXPLAIN_ABOVE, 5.0, dash=True)
            # a quarter along, clear of the slab label at the middle and the path's at three quarters
            x, y = _mid(part["at"], 0.25)
            labels.append(Text((x, y + (0.3 if len(part["at"]) == 2 else 0.0)), part_label(part), "#86198f", 11))
    below = [p for p in exp["path"] if not p.startswith(here)]
    at = geometry.get(exp["element"])
    if at is not None:
        nxt = next((p for p in below if p != "ground"), None)
        words = f"↓ {nxt.split(':')[0]}, then to the ground" if nxt else "↓ the ground"
        x, y = _mid(at, 0.75)
        labels.append(Text((x, y - 0.3), words, EXPLAIN_PATH, 11))
    return out + _spread(labels, view.transform.scale_px_per_m if view.transform is not None else None)


def _spread(labels: list, px_per_m: Optional[float]) -> list:
    """The labels moved up or down a line where one would cover another at ``px_per_m`` (the
    two slab areas beside a wall have their labels at the same height, a metre apart: at a class's
    zoom they lay over one another and over the path's words). A label's box is estimated wide
    enough for DejaVu Sans (digits 0.64 em), centred on its point as the backends draw it."""
    if not px_per_m or px_per_m <= 0:
        return labels

    def box(t: Text, at) -> tuple:
        w = 0.66 * t.size_px * len(t.text) / px_per_m / 2
        h = 0.62 * t.size_px / px_per_m
        return at[0] - w, at[1] - h, at[0] + w, at[1] + h

    def clear(b, placed) -> bool:
        return all(not (b[0] < o[2] and o[0] < b[2] and b[1] < o[3] and o[1] < b[3]) for o in placed)

    placed, out = [], []
    for t in labels:
        step = 1.3 * t.size_px / px_per_m
        for k in (0, -1, 1, -2, 2, -3, 3, -4, 4):
            at = (t.at[0], t.at[1] + k * step)
            if clear(box(t, at), placed):
                break
        else:
            at = t.at           # nowhere clear within four lines: where it was
        placed.append(box(t, at))
        out.append(t if at == t.at else Text(at, t.text, t.color, t.size_px))
    return out


def describe_target(result: PlanResult, view: PlanView) -> str:
    """Load, capacity (and FE ratio) of the grid element under the pointer, in words."""
    grid, a = shown_grid(result, view)
    if grid is None or view.target is None:
        return ""
    kind, i = view.target
    ratios = fe_ratios(result.fe, view.level)
    lifted = fe_lifted(result.fe, view.level)
    if kind == "column" and i < len(grid.columns):
        col = grid.columns[i]
        w, cap = a.column_load_kN[i], a.column_capacity_kN[i]
        beta = a.column_beta[i]
        text = (f"Column {col.id} ({col.kind.replace('_', ' ')}) at ({col.x:g}, {col.y:g}) m: load ω = {w:.0f} kN, "
                f"capacity Ω = {cap:.0f} kN ({100 * w / cap if cap else 0:.0f} %)")
        if beta is not None:
            text += f"; β = {beta:.2f}: the wall spreads the beam's concentrated load, taking β × C_conc (eqs. 7–8)"
        if col.id in lifted:
            text += f"; {lifted_words(lifted[col.id])}"
        elif col.id in ratios:
            text += f"; FE load {ratios[col.id]:.2f} × tributary"
        return text + ("" if a.column_feasible[i] else " — unstable")
    if kind == "beam" and i < len(grid.beams):
        bm = grid.beams[i]
        w, cap = a.beam_load_kN[i], a.beam_capacity_kN[i]
        if cap is None:
            body = f"carries {w:.0f} kN of slab to its columns; span {bm.length_m:.2f} m of at most 8 m"
        else:
            body = f"load ω = {w:.0f} kN, capacity Ω = {cap:.0f} kN ({100 * w / cap if cap else 0:.0f} %)"
        if lifted.get(bm.id, 0.0) >= 1.0 - 1e-9:
            body += f"; {lifted_words(lifted[bm.id])}"
        elif bm.id in ratios:
            body += f"; FE load {ratios[bm.id]:.2f} × tributary"
            if bm.id in lifted:
                body += f", {lifted_words(lifted[bm.id])}"
        why = ""
        if not a.beam_feasible[i] and (cap is None or w <= cap):
            # within its own capacity: unstable because a wall column at its end fails (§4.5)
            failing = [grid.columns[k].id for k in (bm.i, bm.j)
                       if k < len(grid.columns) and not a.column_feasible[k]]
            if failing:
                why = f": its wall column{'s' if len(failing) > 1 else ''} {' and '.join(failing)} carr" \
                      f"{'y' if len(failing) > 1 else 'ies'} more than its capacity"
        return (f"{'Wall' if bm.kind == 'wall' else 'Real'} beam {bm.id}, {bm.length_m:.2f} m: {body}"
                + ("" if a.beam_feasible[i] else " — unstable" + why))
    return ""


def unstable_reasons(grid, a, limit: int = 3) -> list[str]:
    """Why elements are unstable, in words (the first ``limit``): a slab's span, a column's or
    beam's load over its capacity."""
    out = []
    from lib.solvers.structural.loads import MAX_SPAN_M
    for s, ok in zip(grid.slabs, a.slab_feasible):
        if not ok:
            x0, y0, x1, y1 = s.rect
            out.append(f"slab {s.id} ({x1 - x0:.2f} × {y1 - y0:.2f} m) spans {min(x1 - x0, y1 - y0):.2f} m, "
                       f"over the {MAX_SPAN_M:g} m a slab spans (§4.2): add a wall, a room or a beam")
    for c, w, cap, ok in zip(grid.columns, a.column_load_kN, a.column_capacity_kN, a.column_feasible):
        if not ok:
            out.append(f"column {c.id} carries {w:.0f} kN of its {cap:.0f} kN")
    for b, w, cap, ok in zip(grid.beams, a.beam_load_kN, a.beam_capacity_kN, a.beam_feasible):
        if not ok:
            out.append(f"beam {b.id} carries {w:.0f} kN of its {cap:.0f} kN" if cap is not None
                       else f"beam {b.id} spans {b.length_m:.2f} m, over 8 m")
    return out[:limit]

