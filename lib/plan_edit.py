"""Edits of a ``Building`` plan as pure functions: what a click or a drag does to the document.

The plan editor widget only tracks the gesture; these functions compute the new document
(always a new ``Building``; the input is never changed), so every editing rule is tested
without a canvas. Validation of the result is ``Building.validated()``.
"""
from __future__ import annotations

from dataclasses import replace
from typing import Optional

from lib.interaction import Hit, distance_to_segment, hit_test, move_rect, resize_rect, snap
from lib.model import Beam, Building, Column, Opening, Projection, Room, Stair, Void
from lib.model.building import side_segment

RECT_KINDS = {"projection": ("projections", Projection, "P"), "room": ("rooms", Room, "R"),
              "stair": ("stairs", Stair, "S"), "void": ("voids", Void, "V")}
OPENING_DEFAULTS = {"door": (0.9, 2.1, 0.0), "window": (1.2, 1.2, 0.9)}  # width, height, sill (m)
MIN_SIZE_M = 0.2


def plan_items(building: Building, level_index: int) -> list[tuple[str, tuple]]:
    """(id, rect) of the level's rectangles in drawing order; the boundary is ``"boundary"``."""
    lv = building.levels[level_index]
    items = [("boundary", lv.boundary)]
    items += [(p.id, p.rect) for p in lv.projections]
    items += [(r.id, r.rect) for r in lv.rooms]
    items += [(v.id, v.rect) for v in lv.voids]
    items += [(s.id, s.rect) for s in lv.stairs]
    return items


def hit_element(building: Building, level_index: int, x_m: float, y_m: float, tol_m: float) -> Optional[Hit]:
    """Columns, beams and openings first (they are small and sit on other elements), then
    rectangles and their sides."""
    lv = building.levels[level_index]
    best = None
    for c in lv.columns:
        d = ((c.x - x_m) ** 2 + (c.y - y_m) ** 2) ** 0.5
        if d <= 1.5 * tol_m and (best is None or d < best[0]):
            best = (d, Hit(c.id))
    if best:
        return best[1]
    for bm in lv.beams:
        d = distance_to_segment(x_m, y_m, (bm.x0, bm.y0), (bm.x1, bm.y1))
        if d <= tol_m and (best is None or d < best[0]):
            best = (d, Hit(bm.id))
    for op in lv.openings:
        host = lv.host_rect(op.host)
        if host is None:
            continue
        d = distance_to_segment(x_m, y_m, *op.segment(host))
        if d <= tol_m and (best is None or d < best[0]):
            best = (d, Hit(op.id))
    if best:
        return best[1]
    return hit_test(x_m, y_m, plan_items(building, level_index), tol_m)


def element_rect(building: Building, level_index: int, element_id: str):
    lv = building.levels[level_index]
    if element_id == "boundary":
        return lv.boundary
    for _, el in lv.elements():
        if el.id == element_id and hasattr(el, "rect"):
            return el.rect
    return None


def set_rect(building: Building, level_index: int, element_id: str, rect) -> Building:
    """The building with one rectangle replaced (the boundary included)."""
    lv = building.levels[level_index]
    rect = tuple(float(v) for v in rect)
    if element_id == "boundary":
        return building.with_level(level_index, replace(lv, boundary=rect))
    found = building.find(element_id)
    if found is None or found[0] != level_index:
        raise KeyError(f"no element {element_id!r} on this level")
    _, kind, el = found
    return building.with_element(level_index, kind, replace(el, rect=rect))


def move_element(building: Building, level_index: int, element_id: str, dx_m: float, dy_m: float,
                 grid_m: float) -> Building:
    """Translate an element by a snapped offset; an opening slides along its wall."""
    found = building.find(element_id)
    if found is not None and found[1] == "openings":
        return slide_opening(building, level_index, element_id, dx_m, dy_m, grid_m)
    if found is not None and found[1] in ("columns", "beams"):
        _, kind, el = found
        dx, dy = snap(dx_m, grid_m), snap(dy_m, grid_m)
        if kind == "columns":
            return building.with_element(level_index, kind, replace(el, x=el.x + dx, y=el.y + dy))
        return building.with_element(level_index, kind, replace(el, x0=el.x0 + dx, y0=el.y0 + dy,
                                                                x1=el.x1 + dx, y1=el.y1 + dy))
    r = element_rect(building, level_index, element_id)
    if r is None:
        raise KeyError(f"no element {element_id!r} on this level")
    dx, dy = snap(dx_m, grid_m), snap(dy_m, grid_m)
    return set_rect(building, level_index, element_id, move_rect(r, dx, dy))


def slide_opening(building: Building, level_index: int, opening_id: str, dx_m: float, dy_m: float,
                  grid_m: float) -> Building:
    lv = building.levels[level_index]
    _, _, op = building.find(opening_id)
    host = lv.host_rect(op.host)
    (ax, ay), (bx, by) = side_segment(host, op.side)
    length = abs(bx - ax) + abs(by - ay)
    delta = dx_m if ay == by else dy_m
    offset = min(max(snap(op.offset_m + delta, grid_m), 0.0), max(length - op.width_m, 0.0))
    return building.with_element(level_index, "openings", replace(op, offset_m=offset))


def resize_element(building: Building, level_index: int, element_id: str, side: str, value_m: float,
                   grid_m: float) -> Building:
    """Move one side of a rectangle to a snapped coordinate (the segment drag of §3.1)."""
    r = element_rect(building, level_index, element_id)
    if r is None:
        raise KeyError(f"no rectangle {element_id!r} on this level")
    return set_rect(building, level_index, element_id, resize_rect(r, side, snap(value_m, grid_m), MIN_SIZE_M))


def add_rect_element(building: Building, level_index: int, tool: str, rect) -> tuple[Building, str]:
    """Add a projection, room, stair or void (or set the boundary); returns (building, id)."""
    x0, y0, x1, y1 = rect
    if x1 - x0 < MIN_SIZE_M or y1 - y0 < MIN_SIZE_M:
        raise ValueError(f"draw a rectangle at least {MIN_SIZE_M:g} m on each side")
    if tool == "boundary":
        return set_rect(building, level_index, "boundary", rect), "boundary"
    kind, cls, prefix = RECT_KINDS[tool]
    new_id = building.new_id(prefix)
    extra = {}
    if tool == "stair":
        extra["direction"] = "+y" if (y1 - y0) >= (x1 - x0) else "+x"
    if tool == "room":
        extra["name"] = f"Room {new_id[1:]}"
    el = cls(id=new_id, rect=tuple(float(v) for v in rect), **extra)
    return building.with_element(level_index, kind, el), new_id


def add_column_at(building: Building, level_index: int, x_m: float, y_m: float, grid_m: float) -> tuple[Building, str]:
    """A real column at the snapped point."""
    new_id = building.new_id("C")
    col = Column(new_id, snap(x_m, grid_m), snap(y_m, grid_m))
    return building.with_element(level_index, "columns", col), new_id


def add_beam(building: Building, level_index: int, a_m, b_m, grid_m: float) -> tuple[Building, str]:
    """A real beam between two snapped points, along the dominant axis of the drag (the
    structural grid is orthogonal, so a beam runs east-west or north-south)."""
    x0, y0 = snap(a_m[0], grid_m), snap(a_m[1], grid_m)
    x1, y1 = snap(b_m[0], grid_m), snap(b_m[1], grid_m)
    if abs(x1 - x0) < abs(y1 - y0):
        x1 = x0
    else:
        y1 = y0
    if ((x1 - x0) ** 2 + (y1 - y0) ** 2) ** 0.5 < MIN_SIZE_M:
        raise ValueError(f"draw a beam at least {MIN_SIZE_M:g} m long")
    new_id = building.new_id("B")
    return building.with_element(level_index, "beams", Beam(new_id, x0, y0, x1, y1)), new_id


def envelope_sides(building: Building, level_index: int):
    """(host id, side, segment) of every side of the boundary and the projections."""
    lv = building.levels[level_index]
    out = []
    for host, r in [("boundary", lv.boundary), *[(p.id, p.rect) for p in lv.projections]]:
        for side in ("south", "east", "north", "west"):
            out.append((host, side, side_segment(r, side)))
    return out


def add_opening_at(building: Building, level_index: int, kind: str, x_m: float, y_m: float, tol_m: float,
                   grid_m: float) -> tuple[Building, str]:
    """A door or window centred at the click on the nearest envelope wall within ``tol_m``."""
    best = None
    for host, side, (a, b) in envelope_sides(building, level_index):
        d = distance_to_segment(x_m, y_m, a, b)
        if d <= tol_m and (best is None or d < best[0]):
            best = (d, host, side, a, b)
    if best is None:
        raise ValueError(f"place a {kind} on a wall of the boundary or of a projection")
    _, host, side, (ax, ay), (bx, by) = best
    length = abs(bx - ax) + abs(by - ay)
    width, height, sill = OPENING_DEFAULTS[kind]
    lv = building.levels[level_index]
    height = min(height, lv.height_m - sill)
    if width > length:
        raise ValueError(f"this wall is {length:.2f} m long, too short for a {width:g} m {kind}")
    along = (x_m - ax) if ay == by else (y_m - ay)
    offset = min(max(snap(along - width / 2, grid_m), 0.0), length - width)
    new_id = building.new_id("D" if kind == "door" else "W")
    op = Opening(new_id, kind, host, side, offset, width, height, sill)
    return building.with_element(level_index, "openings", op), new_id


def add_level(building: Building, above_index: int) -> tuple[Building, int]:
    """A new level above ``above_index`` with the same envelope (boundary and projections)."""
    src = building.levels[above_index]
    taken = building.ids()

    def fresh(prefix: str) -> str:
        n = 1
        while f"{prefix}{n}" in taken:
            n += 1
        taken.add(f"{prefix}{n}")
        return f"{prefix}{n}"

    new = replace(src, id=fresh("L"), projections=tuple(Projection(fresh("P"), p.rect) for p in src.projections),
                  rooms=(), stairs=(), voids=(), openings=())
    levels = list(building.levels)
    levels.insert(above_index + 1, new)
    return replace(building, levels=tuple(levels)), above_index + 1


def remove_level(building: Building, index: int) -> Building:
    if len(building.levels) <= 1:
        raise ValueError("a building needs at least one level")
    levels = list(building.levels)
    del levels[index]
    return replace(building, levels=tuple(levels))
