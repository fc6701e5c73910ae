"""Drawing as data: a plan becomes a list of primitives in metres, drawn by three backends.

``plan_scene`` says what a level looks like once; the canvas (``lib.widgets.canvas``),
SVG export and PNG export all draw the same list, so what is exported is what is seen.
Coordinates are world metres (y up); line widths and text sizes are in pixels.
"""
from __future__ import annotations

import math
from typing import Optional

from lib.model import Building
from lib.views.draw import (Circle, Point, Poly, Prim, Text, draw_on_canvas, hex_rgb, rect_poly, segment,  # noqa: F401
                             to_png, to_svg)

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


def scene_bounds(building: Building, level_index: Optional[int] = None, margin_m: float = 1.0):
    """A box around every level's envelope (or one level's), with a margin."""
    levels = building.levels if level_index is None else [building.levels[level_index]]
    xs, ys = [], []
    for lv in levels:
        for r in (lv.boundary, *[p.rect for p in lv.projections]):
            xs += [r[0], r[2]]
            ys += [r[1], r[3]]
    return (min(xs) - margin_m, min(ys) - margin_m, max(xs) + margin_m, max(ys) + margin_m)


