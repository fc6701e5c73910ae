"""What lies under the pointer on the Structure tab's canvas: elements and grid members.

:func:`hit_element` with the priority stated in its docstring, :func:`grid_target` for the
column or beam of the structural grid drawn under the pointer.
"""
from __future__ import annotations

import math
from typing import Optional

from lib.model import Building
from lib.views.interaction import Hit, distance_to_segment, point_in_rect, rect_sides
from lib.views.plan import PlanResult, PlanView, element_rect, kind_of, plan_items, shown_grid

# ---- hit tests ---------------------------------------------------------------------------------
# Among sides within the tolerance, sides this close to each other (in units of the tolerance)
# count as one, and the kind order below decides: a room's wall is what a person aims at when
# a stair or void sits against it.
SIDE_TIE = 0.35
SIDE_RANK = {"rooms": 0, "boundary": 1, "projections": 2, "stairs": 3, "voids": 4}



def hit_element(building: Building, level_index: int, x_m: float, y_m: float, tol_m: float,
                tool: str = "select", selected: Optional[str] = None, purpose: str = "pick") -> Optional[Hit]:
    """What a press at (x_m, y_m) acts on, in this order of priority.

    1. A column under the pointer (1.5 × ``tol_m``): the smallest thing drawn, on top of walls
       and beams.
    2. A side (handle) of the selected element under the pointer: the selection is what the
       user targets, so its side wins even where a stair's side lies on a room's wall; the
       selected beam or opening itself when the pointer is on it.
    3. An opening on its wall.
    4. A real beam — only for ``purpose="pick"`` (a click selects it) or with the beam tool:
       a drag never grabs a beam that is not selected, so rooms stay draggable once beams exist.
    5. A side of a rectangle within ``tol_m``: the nearest; sides within ``SIDE_TIE × tol_m`` of
       each other count as one and then rooms win over the boundary, projections, stairs and
       voids (``SIDE_RANK``).
    6. The smallest rectangle containing the point (a stair inside a room is reachable).

    Parameters
    ----------
    building : Building
    level_index : int
    x_m, y_m : float
        The pointer (m).
    tol_m : float
        Pick tolerance (m), a few pixels at the current zoom.
    tool : str
        The active tool (``"select"``, ``"beam"``, …).
    selected : str, optional
        Id of the selected element.
    purpose : {"pick", "grab"}
        A click that selects, or a press that starts a drag.

    Returns
    -------
    Hit or None
    """
    lv = building.levels[level_index]
    rects = plan_items(building, level_index)
    # 1. columns
    best = None
    for c in lv.columns:
        d = math.hypot(c.x - x_m, c.y - y_m)
        if d <= 1.5 * tol_m and (best is None or d < best[0]):
            best = (d, Hit(c.id))
    if best:
        return best[1]
    # 2. the selection's own handles
    if selected is not None:
        found = building.find(selected) if selected != "boundary" else (level_index, "boundary", None)
        if found is not None and found[0] == level_index:
            kind, el = found[1], found[2]
            if kind == "beams" and distance_to_segment(x_m, y_m, (el.x0, el.y0), (el.x1, el.y1)) <= tol_m:
                return Hit(selected)
            if kind == "openings":
                host = lv.host_rect(el.host)
                if host is not None and distance_to_segment(x_m, y_m, *el.segment(host)) <= tol_m:
                    return Hit(selected)
            r = element_rect(building, level_index, selected)
            if r is not None:
                near = [(distance_to_segment(x_m, y_m, a, b), side) for side, (a, b) in rect_sides(r).items()]
                d, side = min(near)
                if d <= tol_m:
                    return Hit(selected, side)
    # 3. openings
    for op in lv.openings:
        host = lv.host_rect(op.host)
        if host is None:
            continue
        d = distance_to_segment(x_m, y_m, *op.segment(host))
        if d <= tol_m and (best is None or d < best[0]):
            best = (d, Hit(op.id))
    if best:
        return best[1]
    # 4. beams, for a click or with the beam tool
    if purpose == "pick" or tool == "beam":
        for bm in lv.beams:
            d = distance_to_segment(x_m, y_m, (bm.x0, bm.y0), (bm.x1, bm.y1))
            if d <= tol_m and (best is None or d < best[0]):
                best = (d, Hit(bm.id))
        if best:
            return best[1]
    # 5. sides
    sides = []
    for ident, r in rects:
        for side, (a, b) in rect_sides(r).items():
            d = distance_to_segment(x_m, y_m, a, b)
            if d <= tol_m:
                sides.append((d, SIDE_RANK.get(kind_of(building, ident), 9), ident, side))
    if sides:
        d_min = min(s[0] for s in sides)
        close = [s for s in sides if s[0] <= d_min + SIDE_TIE * tol_m]
        _, _, ident, side = min(close, key=lambda s: (s[1], s[0]))
        return Hit(ident, side)
    # 6. the smallest rectangle containing the point
    inside = [((r[2] - r[0]) * (r[3] - r[1]), -k, ident) for k, (ident, r) in enumerate(rects)
              if point_in_rect(x_m, y_m, r)]
    return Hit(min(inside)[2]) if inside else None



def grid_target(result: Optional[PlanResult], view: PlanView, x_m: float, y_m: float,
                tol_m: float) -> Optional[tuple[str, int]]:
    """The grid column (nearest within ``tol_m``), else beam (within 0.7 ``tol_m``) under the pointer."""
    if not view.show_grid:
        return None
    grid, _ = shown_grid(result, view)
    if grid is None:
        return None
    best = None
    for i, col in enumerate(grid.columns):
        d = math.hypot(col.x - x_m, col.y - y_m)
        if d <= tol_m and (best is None or d < best[0]):
            best = (d, "column", i)
    if best is None:
        for i, bm in enumerate(grid.beams):
            d = distance_to_segment(x_m, y_m, (bm.x0, bm.y0), (bm.x1, bm.y1))
            if d <= 0.7 * tol_m and (best is None or d < best[0]):
                best = (d, "beam", i)
    return None if best is None else (best[1], best[2])


