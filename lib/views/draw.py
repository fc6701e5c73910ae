"""Drawing as data: primitives in world units and the one backend that draws them.

Every tool's ``scene(...)`` returns a list of ``Poly``, ``Circle`` and ``Text``; the canvas
(``draw_on_canvas``), the SVG export (``to_svg``) and the PNG export (``to_png``) all draw the
same list through a ``ViewTransform``, so what is exported is what is seen. Coordinates are
world units (metres, y up) mapped by the transform; line widths and text sizes are in pixels.
A scene already in screen pixels (the masonry viewer's projection) uses ``ViewTransform.identity``-
like transforms: any object with ``to_screen(x, y) -> (px, py)`` works.
"""
from __future__ import annotations

import html
import math
from dataclasses import dataclass
from typing import Iterable, Optional, Sequence, Union

from lib.views.interaction import ViewTransform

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


def rect_poly(r, **style) -> Poly:
    x0, y0, x1, y1 = r
    return Poly(((x0, y0), (x1, y0), (x1, y1), (x0, y1)), **style)


def segment(a: Point, b: Point, stroke: str, width_px: float = 1.0, dash: bool = False) -> Poly:
    return Poly((a, b), stroke=stroke, width_px=width_px, closed=False, dash=dash)



def hex_rgb(color: str) -> tuple[int, int, int]:
    """``"#rrggbb"`` or ``"#rgb"`` as an (r, g, b) tuple of 0–255 (the one colour converter)."""
    c = color.lstrip("#")
    if len(c) == 3:
        c = "".join(ch * 2 for ch in c)
    return int(c[0:2], 16), int(c[2:4], 16), int(c[4:6], 16)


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
    r, g, b = hex_rgb(color)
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
