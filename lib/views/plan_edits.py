"""The Structure tab's edits: document in, new document out, and their words.

A click, a drag or a field of the properties panel becomes a new ``Building`` (the input is
never changed); validation of the result is ``Building.validated()``, and a refusal is put in
plain words by :func:`refusal_message`; what the consistency check (§3.3) changed and why by
:func:`describe_adjustments`.
"""
from __future__ import annotations

import math
from dataclasses import replace
from typing import Optional

from lib.model import Beam, Building, Column, DocumentError, Materials, Opening, Projection, Room, Stair, Void
from lib.model.building import MATERIAL_PRESETS, apply_preset, side_segment
from lib.views.interaction import distance_to_segment, move_rect, resize_rect, snap
from lib.views.plan import KIND_WORDS, element_rect, metres_text

# ---- edits: document in, new document out ------------------------------------------------------
RECT_KINDS = {"projection": ("projections", Projection, "P"), "room": ("rooms", Room, "R"),
              "stair": ("stairs", Stair, "S"), "void": ("voids", Void, "V")}
OPENING_DEFAULTS = {"door": (0.9, 2.1, 0.0), "window": (1.2, 1.2, 0.9)}  # width, height, sill (m)
MIN_SIZE_M = 0.2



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


def wall_sides(building: Building, level_index: int):
    """(host id, side, segment) of every wall of a level: the envelope's sides, then every room's."""
    lv = building.levels[level_index]
    return envelope_sides(building, level_index) + [(room.id, side, side_segment(room.rect, side))
                                                    for room in lv.rooms
                                                    for side in ("south", "east", "north", "west")]


def add_opening_at(building: Building, level_index: int, kind: str, x_m: float, y_m: float, tol_m: float,
                   grid_m: float) -> tuple[Building, str]:
    """A door or window centred at the click on the nearest wall within ``tol_m``.

    Any wall of the level hosts it: a side of the boundary or of a projection, or a side of a
    room (an inner wall; the structural grid cuts a load-bearing one with a lintel, §4.3). Where
    a room's side lies on the envelope, the envelope hosts it (it is the same wall, and the
    envelope's side is the longer one)."""
    best = None
    for host, side, (a, b) in wall_sides(building, level_index):
        d = distance_to_segment(x_m, y_m, a, b)
        if d <= tol_m and (best is None or d < best[0] - 1e-9):
            best = (d, host, side, a, b)
    if best is None:
        raise ValueError(f"place a {kind} on a wall: a side of the boundary, of a projection or of a room")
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


def delete_element(building: Building, element_id: str) -> Building:
    """The building without ``element_id`` (openings on a deleted room go with it)."""
    if element_id == "boundary":
        raise ValueError("the boundary cannot be deleted; draw a new one with the Boundary tool")
    if building.find(element_id) is None:
        raise KeyError(f"there is no element {element_id} to delete")
    return building.without_element(element_id)


def nudge_element(building: Building, level_index: int, element_id: str, dx_m: float, dy_m: float,
                  grid_m: float) -> Building:
    """Move an element by whole snap steps (the arrow keys); the boundary stays where it is."""
    if element_id == "boundary":
        raise ValueError("the boundary is moved side by side: drag one of its sides")
    return move_element(building, level_index, element_id, dx_m, dy_m, grid_m)


MATERIAL_KEYS = ("C_col_kN", "C_wall_kN_m2", "C_concentrate_kN_m2", "C_ceil_kN_m2", "wall_thickness_m")


def shown_preset(materials: Materials) -> Optional[str]:
    """The Table 2 preset the materials are (its letter), or None for custom values."""
    name = materials.preset
    if name in MATERIAL_PRESETS and all(abs(getattr(MATERIAL_PRESETS[name], k) - getattr(materials, k)) < 1e-9
                                        for k in MATERIAL_KEYS):
        return name
    return None


def set_material(building: Building, key: str, value: float) -> Building:
    """One material constant changed; the values become custom, the same on every floor
    (a preset's per-floor C_col is dropped, since the field shows one value for all)."""
    if key not in MATERIAL_KEYS:
        raise KeyError(f"no material constant {key}")
    value = float(value)
    if not math.isfinite(value) or value <= 0:
        raise ValueError(f"{key} must be a positive number, got {value:g}")
    m = building.materials
    if abs(getattr(m, key) - value) < 1e-12:
        return building
    new = replace(m, **{key: value}, preset=None)
    return replace(building, materials=new, levels=tuple(replace(lv, C_col_kN=None) for lv in building.levels))


def set_preset(building: Building, name: Optional[str]) -> Building:
    """Table 2's constants of building ``name`` (per-floor C_col included); None keeps the
    values and marks them custom."""
    if name is None:
        return replace(building, materials=replace(building.materials, preset=None))
    return apply_preset(building, name)


def edit_properties(building: Building, level_index: int, element_id: str, values: dict) -> Building:
    """The properties panel's fields applied to one element (only the keys given change).

    Keys: ``rect`` (x0, y0, x1, y1) for rectangles, beams and the boundary; ``x``, ``y`` for a
    column; ``height_m`` for the boundary (the storey height); ``name`` for a room;
    ``direction``, ``landing_ratio`` for a stair; ``offset_m``, ``width_m``, ``height_m``,
    ``sill_m`` for an opening.
    """
    lv = building.levels[level_index]
    if element_id == "boundary":
        return building.with_level(level_index, replace(
            lv, boundary=tuple(float(v) for v in values.get("rect", lv.boundary)),
            height_m=float(values.get("height_m", lv.height_m))))
    found = building.find(element_id)
    if found is None:
        raise KeyError(f"there is no element {element_id}")
    i, kind, el = found
    if kind == "columns":
        el2 = replace(el, x=float(values.get("x", el.x)), y=float(values.get("y", el.y)))
    elif kind == "beams":
        r = values.get("rect", (el.x0, el.y0, el.x1, el.y1))
        el2 = replace(el, x0=float(r[0]), y0=float(r[1]), x1=float(r[2]), y1=float(r[3]))
    elif kind == "openings":
        el2 = replace(el, **{k: float(values[k]) for k in ("offset_m", "width_m", "height_m", "sill_m") if k in values})
    else:
        el2 = replace(el, rect=tuple(float(v) for v in values.get("rect", el.rect)))
        if kind == "rooms" and "name" in values:
            el2 = replace(el2, name=str(values["name"]))
        if kind == "stairs":
            el2 = replace(el2, **{k: values[k] for k in ("direction", "landing_ratio") if k in values})
    return building.with_element(i, kind, el2)



def extent_text(building: Building, element_id: str) -> str:
    """Where an element is, for a message: ``"x 4.55–9.65 m, y 0–5 m"``, ``"(3, 2.5) m"``."""
    if element_id == "boundary":
        r = building.levels[0].boundary
        return f"x {metres_text(r[0])}–{metres_text(r[2])} m, y {metres_text(r[1])}–{metres_text(r[3])} m"
    found = building.find(element_id)
    if found is None:
        return "where it was"
    _, kind, el = found
    if kind == "columns":
        return f"({metres_text(el.x)}, {metres_text(el.y)}) m"
    if kind == "beams":
        return f"({metres_text(el.x0)}, {metres_text(el.y0)})–({metres_text(el.x1)}, {metres_text(el.y1)}) m"
    if kind == "openings":
        return f"{metres_text(el.offset_m)} m along its wall, {metres_text(el.width_m)} m wide"
    x0, y0, x1, y1 = el.rect
    return f"x {metres_text(x0)}–{metres_text(x1)} m, y {metres_text(y0)}–{metres_text(y1)} m"


def _why(exc: BaseException) -> str:
    text = exc.message if isinstance(exc, DocumentError) else str(exc).strip("'\"")
    for word, plain in (("lies outside the boundary and projections", "would leave the boundary"),
                        ("runs outside the boundary and projections", "would run outside the boundary")):
        if word in text:
            return plain
    return text


def refusal_message(action: str, element_id: Optional[str], exc: BaseException, building: Building) -> str:
    """A refused edit in plain words, with where the element stays.

    ``building`` is the document as it stays. Example: ``"Move R4: R4 would leave the boundary;
    it stays at x 4.55–9.65 m, y 0–5 m"`` — never an internal path such as
    ``levels[0].rooms[3].rect``.
    """
    why = _why(exc)
    if element_id and (element_id == "boundary" or building.find(element_id) is not None):
        if why.startswith(("would", "is ", "has ")):
            why = f"{element_id} {why}"
        return f"{action}: {why}; it stays at {extent_text(building, element_id)}"
    return f"{action} was not applied: {why}; the plan is as it was"


RULE_REASONS = {
    "boundary": "the boundary's long side is at most 40 m and at most 4 × its short side (§3.2)",
    "projection_shape": "a projection juts out from one edge of the boundary only (§3.2)",
    "projection_spacing": "projections on one wall are at least 0.2 m apart (§3.2)",
    "projection_area": "projections are less than 15 % of the floor area (§3.2)",
    "same_outline": "every level has the same outline (§3.2)",
    "room_inside": "a room lies inside the boundary",
    "room_size": "a room's longer side is under 8 m (§3.2)",
    "wall_distance": "parallel walls closer than 0.8 m are snapped together (§3.2)",
    "stair_inside": "a stair lies inside the boundary",
    "stair_width": "a stair is at most 1.5 m wide (§3.2)",
    "stair_length": "a stair's run holds two flights at 17.5/28 cm for the storey height plus a landing (§3.2)",
    "stair_distance": "stair and void sides closer than 0.8 m to a wall are snapped to it (§3.2)",
    "stair_void": "a stair needs a void above it for head-room (§3.2)",
    "openings": "an opening ends within its wall",
}


def adjustment_reasons(building: Building, reference_level: int = 0) -> dict[str, list[str]]:
    """{element id: [rule names]} of the rules the consistency check would fix on ``building``."""
    from lib.solvers.structural.rules import consistency_check
    out: dict[str, list[str]] = {}
    for v in consistency_check(building, reference_level=reference_level, fix=False).violations:
        if v.message.endswith(f"breaks the {v.rule} rule"):
            out.setdefault(v.element, [])
            if v.rule not in out[v.element]:
                out[v.element].append(v.rule)
    return out


def _size(r) -> str:
    return f"{r[2] - r[0]:.2f} × {r[3] - r[1]:.2f} m"


def describe_adjustments(before: Building, after: Building, ids, reasons: Optional[dict] = None) -> str:
    """What the consistency check changed, element by element, and why.

    Example: ``"S1 resized from 1.90 × 4.40 m to 1.15 × 6.30 m (a stair is at most 1.5 m wide
    (§3.2); …)"``; an element the check created is ``"added void S1_void …"``.
    """
    reasons = reasons or {}
    parts = []
    for eid in ids:
        why = "; ".join(RULE_REASONS.get(r, r.replace("_", " ")) for r in reasons.get(eid, ()))
        why = f" ({why})" if why else ""
        old = before.find(eid)
        new = after.find(eid)
        if new is None and old is None:
            lv_old = next((lv for lv in before.levels if lv.id == eid), None)
            lv_new = next((lv for lv in after.levels if lv.id == eid), None)
            if lv_old is not None and lv_new is not None and lv_old.boundary != lv_new.boundary:
                parts.append(f"the boundary of {eid} resized from {_size(lv_old.boundary)} to "
                             f"{_size(lv_new.boundary)}{why}")
            continue
        if old is None and new is not None:
            el = new[2]
            where = f" at {extent_text(after, eid)}" if hasattr(el, "rect") else ""
            parts.append(f"added {KIND_WORDS.get(new[1], new[1])} {eid}{where}{why}")
            continue
        if new is None:
            parts.append(f"removed {eid}{why}")
            continue
        a, b = old[2], new[2]
        if hasattr(a, "rect") and a.rect != b.rect:
            if _size(a.rect) != _size(b.rect):
                parts.append(f"{eid} resized from {_size(a.rect)} to {_size(b.rect)}{why}")
            else:
                parts.append(f"{eid} moved to {extent_text(after, eid)}{why}")
        elif old[1] == "openings" and a != b:
            parts.append(f"{eid} narrowed from {a.width_m:.2f} m to {b.width_m:.2f} m{why}")
        elif a != b:
            parts.append(f"{eid} changed{why}")
    return "; ".join(parts)


