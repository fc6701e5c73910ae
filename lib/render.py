"""Drawing as data: a plan becomes a list of primitives in metres, drawn by three backends.

``plan_scene`` says what a level looks like once; the canvas (``lib.widgets.canvas``),
SVG export and PNG export all draw the same list, so what is exported is what is seen.
Coordinates are world metres (y up); line widths and text sizes are in pixels.
"""
from __future__ import annotations

import html
import math
from dataclasses import dataclass
from typing import Iterable, Optional, Sequence, Union

from lib.interaction import ViewTransform
from lib.model import Building

Point = tuple[float, float]


@dataclass(frozen=True)
class Poly:
    points: tuple[Point, ...]
    fill: Optional[str] = None
    stroke: Optional[str] = None
    width_px: float = 1.0
    closed: bool = True
    dash: bool = False
    alpha: float = 1.0


@dataclass(frozen=True)
class Circle:
    center: Point
    radius_px: float
    fill: Optional[str] = None
    stroke: Optional[str] = None
    width_px: float = 1.0


@dataclass(frozen=True)
class Text:
    at: Point
    text: str
    color: str = "#223"
    size_px: float = 12.0


Prim = Union[Poly, Circle, Text]


def rect_poly(r, **style) -> Poly:
    x0, y0, x1, y1 = r
    return Poly(((x0, y0), (x1, y0), (x1, y1), (x0, y1)), **style)


def segment(a: Point, b: Point, stroke: str, width_px: float = 1.0, dash: bool = False) -> Poly:
    return Poly((a, b), stroke=stroke, width_px=width_px, closed=False, dash=dash)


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


# ---- backends ---------------------------------------------------------------------------------
def _fill_and_stroke(canvas, fill: Optional[str], stroke: Optional[str], width_px: float) -> None:
    """Fill, then stroke, the canvas's current path."""
    if fill:
        canvas.fill_style = fill
        canvas.fill()
    if stroke:
        canvas.stroke_style = stroke
        canvas.line_width = width_px
        canvas.stroke()


def draw_on_canvas(canvas, t: ViewTransform, prims: Iterable[Prim]) -> None:
    """Draw primitives on an ipycanvas Canvas (call inside ``hold_canvas``)."""
    for p in prims:
        if isinstance(p, Poly):
            pts = [t.to_screen(x, y) for x, y in p.points]
            canvas.global_alpha = p.alpha
            canvas.set_line_dash([6, 4] if p.dash else [])
            canvas.begin_path()
            canvas.move_to(*pts[0])
            for q in pts[1:]:
                canvas.line_to(*q)
            if p.closed:
                canvas.close_path()
            _fill_and_stroke(canvas, p.fill if p.closed else None, p.stroke, p.width_px)
            canvas.global_alpha = 1.0
        elif isinstance(p, Circle):
            x, y = t.to_screen(*p.center)
            canvas.set_line_dash([])
            canvas.begin_path()
            canvas.arc(x, y, p.radius_px, 0, 2 * math.pi)
            _fill_and_stroke(canvas, p.fill, p.stroke, p.width_px)
        elif isinstance(p, Text):
            x, y = t.to_screen(*p.at)
            canvas.font = f"{p.size_px:.0f}px sans-serif"
            canvas.text_align = "center"
            canvas.text_baseline = "middle"
            canvas.fill_style = p.color
            canvas.fill_text(p.text, x, y)
    canvas.set_line_dash([])


def to_svg(prims: Sequence[Prim], t: ViewTransform, width_px: int, height_px: int) -> str:
    """SVG text of the primitives as seen through ``t``."""
    out = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{width_px}" height="{height_px}" '
           f'viewBox="0 0 {width_px} {height_px}">', f'<rect width="{width_px}" height="{height_px}" fill="#ffffff"/>']
    for p in prims:
        if isinstance(p, Poly):
            pts = " ".join(f"{x:.2f},{y:.2f}" for x, y in (t.to_screen(*q) for q in p.points))
            tag = "polygon" if p.closed else "polyline"
            fill = p.fill if (p.fill and p.closed) else "none"
            stroke = f' stroke="{p.stroke}" stroke-width="{p.width_px:g}"' if p.stroke else ""
            dash = ' stroke-dasharray="6 4"' if p.dash else ""
            alpha = f' opacity="{p.alpha:g}"' if p.alpha < 1 else ""
            out.append(f'<{tag} points="{pts}" fill="{fill}"{stroke}{dash}{alpha}/>')
        elif isinstance(p, Circle):
            x, y = t.to_screen(*p.center)
            stroke = f' stroke="{p.stroke}" stroke-width="{p.width_px:g}"' if p.stroke else ""
            out.append(f'<circle cx="{x:.2f}" cy="{y:.2f}" r="{p.radius_px:g}" fill="{p.fill or "none"}"{stroke}/>')
        elif isinstance(p, Text):
            x, y = t.to_screen(*p.at)
            out.append(f'<text x="{x:.2f}" y="{y:.2f}" font-family="sans-serif" font-size="{p.size_px:g}" '
                       f'fill="{p.color}" text-anchor="middle" dominant-baseline="middle">{html.escape(p.text)}</text>')
    out.append("</svg>")
    return "\n".join(out)


def _bgr(color: str) -> tuple[int, int, int]:
    c = color.lstrip("#")
    if len(c) == 3:
        c = "".join(ch * 2 for ch in c)
    r, g, b = int(c[0:2], 16), int(c[2:4], 16), int(c[4:6], 16)
    return (b, g, r)


def to_png(prims: Sequence[Prim], t: ViewTransform, width_px: int, height_px: int) -> bytes:
    """PNG bytes of the primitives, rasterised with OpenCV (anti-aliased)."""
    import cv2
    import numpy as np
    img = np.full((height_px, width_px, 3), 255, np.uint8)
    for p in prims:
        if isinstance(p, Poly):
            pts = np.array([t.to_screen(*q) for q in p.points], np.float64)
            ipts = np.round(pts * 16).astype(np.int32).reshape(-1, 1, 2)
            if p.fill and p.closed:
                if p.alpha < 1:
                    layer = img.copy()
                    cv2.fillPoly(layer, [ipts], _bgr(p.fill), cv2.LINE_AA, shift=4)
                    img = cv2.addWeighted(layer, p.alpha, img, 1 - p.alpha, 0)
                else:
                    cv2.fillPoly(img, [ipts], _bgr(p.fill), cv2.LINE_AA, shift=4)
            if p.stroke:
                cv2.polylines(img, [ipts], p.closed, _bgr(p.stroke), max(1, int(round(p.width_px))), cv2.LINE_AA, shift=4)
        elif isinstance(p, Circle):
            x, y = t.to_screen(*p.center)
            c = (int(round(x * 16)), int(round(y * 16)))
            r = int(round(p.radius_px * 16))
            if p.fill:
                cv2.circle(img, c, r, _bgr(p.fill), -1, cv2.LINE_AA, shift=4)
            if p.stroke:
                cv2.circle(img, c, r, _bgr(p.stroke), max(1, int(round(p.width_px))), cv2.LINE_AA, shift=4)
        elif isinstance(p, Text):
            x, y = t.to_screen(*p.at)
            scale = p.size_px / 22.0
            text = p.text.replace("²", "2").encode("ascii", "replace").decode()  # Hershey fonts are ASCII
            (w, h), _ = cv2.getTextSize(text, cv2.FONT_HERSHEY_SIMPLEX, scale, 1)
            cv2.putText(img, text, (int(x - w / 2), int(y + h / 2)), cv2.FONT_HERSHEY_SIMPLEX, scale, _bgr(p.color), 1,
                        cv2.LINE_AA)
    ok, buf = cv2.imencode(".png", img)
    if not ok:
        raise ValueError("could not encode the PNG")
    return buf.tobytes()
