"""Drawing helpers of the Precast tab: room colours, panel strips, the isometric preview, SVG.

Pure functions from a layout (and its casting) to screen-ready geometry, so the page only
sends batches to the canvas and the geometry is testable without a browser.
"""
from __future__ import annotations

import html
import math
from typing import Optional

import numpy as np

from lib.solvers.precast import CastingResult, Layout, wall_segments

KIND_COLOURS = {
    "living": "#f6d8a8", "dining": "#f3c98b", "kitchen": "#f0b87a", "bedroom": "#b9d3ee", "study": "#c8e0c0",
    "office": "#c8e0c0", "meeting": "#d9cfe9", "bath": "#a9dedb", "toilet": "#a9dedb", "laundry": "#c3e4e2",
    "storage": "#d8d8d8", "hall": "#ece6da", "entry": "#e4dccb", "porch": "#e4dccb", "stair": "#b0a89c",
    "balcony": "#dfeccd", "room": "#e6e0f0",
}


def room_colour(kind: str) -> str:
    return KIND_COLOURS.get(kind, "#e6e0f0")


def hex_rgb(colour: str) -> tuple[int, int, int]:
    c = colour.lstrip("#")
    return int(c[0:2], 16), int(c[2:4], 16), int(c[4:6], 16)


def panel_strips(casting: CastingResult, storey: int, optimized: bool = True, depth_m: float = 0.06):
    """Rectangles (x0, y0, x1, y1, is_cut) of every panel on the storey's face layers (m).

    Each piece is drawn as its panels laid from its start, then the cut panel filling the
    leftover; the strip sits on the face line, ``depth_m`` thick towards the wall's centre.
    """
    pieces = casting.pieces_optimized if optimized else casting.pieces_direct
    widths = [w * 1000 for w in casting.layout.program.panels_m]
    out = []
    for p in pieces:
        if p.storey != storey:
            continue
        cur = p.start_mm
        seq = []
        for j, n in enumerate(p.fill.counts):
            seq += [widths[j]] * n
        seq.sort(reverse=True)
        spans = []
        for w in seq:
            spans.append((cur, cur + w, False))
            cur += w
        if p.end_mm > cur:
            spans.append((cur, p.end_mm, True))
        c = p.line_mm / 1000
        off = -p.face * depth_m
        a, b = sorted((c, c + off))
        for s0, s1, cut in spans:
            if p.axis == "x":
                out.append((s0 / 1000, a, s1 / 1000, b, cut))
            else:
                out.append((a, s0 / 1000, b, s1 / 1000, cut))
    return out


def isometric(x: float, y: float, z: float, angle_deg: float = 30.0) -> tuple[float, float]:
    """Isometric projection to a 2D world point (m): x to the lower right, y to the upper right."""
    a = math.radians(angle_deg)
    return (x - y) * math.cos(a), (x + y) * math.sin(a) + z


def iso_walls(layout: Layout, storey: int, height_m: float = 2.8, casting: Optional[CastingResult] = None):
    """Faces of the storey's walls (and panel joints) as projected polygons, back to front.

    Returns a list of (polygon (4, 2) array, colour) in painter's order: each wall is a box
    of the wall thickness; its top and its two long faces are drawn.
    """
    t = layout.program.wall_thickness_m
    boxes = []
    for w in wall_segments(layout, storey):
        if w.is_horizontal:
            x0, x1 = min(w.x0, w.x1) - t / 2, max(w.x0, w.x1) + t / 2
            y0, y1 = w.y0 - t / 2, w.y0 + t / 2
        else:
            y0, y1 = min(w.y0, w.y1) - t / 2, max(w.y0, w.y1) + t / 2
            x0, x1 = w.x0 - t / 2, w.x0 + t / 2
        boxes.append((x0, y0, x1, y1))
    # far boxes first: larger x + y is nearer the viewer? with (x - y, x + y) up, the viewer
    # looks from low x+y; draw high (x + y) first
    boxes.sort(key=lambda b: -(b[0] + b[1] + b[2] + b[3]))
    polys = []
    for x0, y0, x1, y1 in boxes:
        h = height_m
        front_y = [(x0, y0, 0), (x1, y0, 0), (x1, y0, h), (x0, y0, h)]
        front_x = [(x0, y0, 0), (x0, y1, 0), (x0, y1, h), (x0, y0, h)]
        top = [(x0, y0, h), (x1, y0, h), (x1, y1, h), (x0, y1, h)]
        for face, colour in ((front_y, "#c9c4bb"), (front_x, "#b3ada3"), (top, "#ece8e0")):
            polys.append((np.array([isometric(*p) for p in face]), colour))
    floor = [(0, 0, 0), (layout.outline_m[0], 0, 0), (layout.outline_m[0], layout.outline_m[1], 0),
             (0, layout.outline_m[1], 0)]
    polys.insert(0, (np.array([isometric(*p) for p in floor]), "#f4f1ea"))
    joints = []
    if casting is not None:
        for x0, y0, x1, y1, cut in panel_strips(casting, storey, depth_m=0.0):
            for x, y in ((x0, y0),):
                a, b = isometric(x, y, 0), isometric(x, y, height_m)
                joints.append((a, b, cut))
    return polys, joints


def layout_svg(layout: Layout, storey: int, casting: Optional[CastingResult] = None, scale_px_per_m: float = 40.0,
               margin_px: float = 20.0, optimized: bool = True) -> str:
    """SVG of one storey: rooms with names and areas, walls, and (optionally) the panels."""
    W, H = layout.outline_m
    s = scale_px_per_m
    w_px, h_px = W * s + 2 * margin_px, H * s + 2 * margin_px

    def X(x):
        return margin_px + x * s

    def Y(y):
        return margin_px + (H - y) * s

    out = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{w_px:.0f}" height="{h_px:.0f}" '
           f'viewBox="0 0 {w_px:.1f} {h_px:.1f}" font-family="sans-serif">']
    for i in layout.storey_rooms(storey):
        r = layout.rooms[i]
        for p in r.parts:
            out.append(f'<rect x="{X(p[0]):.1f}" y="{Y(p[3]):.1f}" width="{(p[2] - p[0]) * s:.1f}" '
                       f'height="{(p[3] - p[1]) * s:.1f}" fill="{room_colour(r.kind)}"/>')
    t = layout.program.wall_thickness_m
    for w in wall_segments(layout, storey):
        out.append(f'<line x1="{X(w.x0):.1f}" y1="{Y(w.y0):.1f}" x2="{X(w.x1):.1f}" y2="{Y(w.y1):.1f}" '
                   f'stroke="#333" stroke-width="{max(1.0, t * s):.1f}" stroke-linecap="square"/>')
    if casting is not None:
        for x0, y0, x1, y1, cut in panel_strips(casting, storey, optimized):
            out.append(f'<rect x="{X(x0):.1f}" y="{Y(y1):.1f}" width="{max(0.5, (x1 - x0) * s):.1f}" '
                       f'height="{max(0.5, (y1 - y0) * s):.1f}" fill="{"#d62828" if cut else "#5b6b7f"}" '
                       f'stroke="#fff" stroke-width="0.5"/>')
    for i in layout.storey_rooms(storey):
        r = layout.rooms[i]
        big = max(r.parts, key=lambda p: (p[2] - p[0]) * (p[3] - p[1]))
        cx, cy = X((big[0] + big[2]) / 2), Y((big[1] + big[3]) / 2)
        out.append(f'<text x="{cx:.1f}" y="{cy:.1f}" font-size="11" text-anchor="middle">'
                   f'{html.escape(r.name)}</text>')
        out.append(f'<text x="{cx:.1f}" y="{cy + 13:.1f}" font-size="10" text-anchor="middle" fill="#555">'
                   f'{r.area_m2:.1f} m²</text>')
    out.append("</svg>")
    return "\n".join(out)
