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
    """The storey's walls as boxes in painter's order, with the panels on their visible faces.

    Returns ``(floor, boxes)``: ``floor`` is the projected outline polygon; each box is a
    dict with ``faces`` (three projected polygons: south face, west face, top — the faces
    a viewer from the south-west sees), ``colours``, and ``panels``: projected quads of
    the panels on its visible faces with ``cut`` flags. Boxes are sorted far to near.
    """
    t = layout.program.wall_thickness_m
    W, H = layout.outline_m
    boxes = []
    for w in wall_segments(layout, storey):
        if w.is_horizontal:
            a0, a1, c = min(w.x0, w.x1), max(w.x0, w.x1), w.y0
            box = (a0 - t / 2, c - t / 2, a1 + t / 2, c + t / 2)
        else:
            a0, a1, c = min(w.y0, w.y1), max(w.y0, w.y1), w.x0
            box = (c - t / 2, a0 - t / 2, c + t / 2, a1 + t / 2)
        boxes.append({"axis": "x" if w.is_horizontal else "y", "c": c, "a0": a0, "a1": a1, "box": box,
                      "panels": []})
    if casting is not None:
        widths = [w * 1000 for w in casting.layout.program.panels_m]
        for p in casting.pieces_optimized:
            if p.storey != storey or p.face != -1:
                continue   # only south and west faces face the viewer
            centre = (p.line_mm / 1000) + t / 2
            seq = sorted((widths[j] for j, n in enumerate(p.fill.counts) for _ in range(n)), reverse=True)
            spans, cur = [], p.start_mm
            for wd in seq:
                spans.append((cur, cur + wd, False))
                cur += wd
            if p.end_mm > cur:
                spans.append((cur, p.end_mm, True))
            for b in boxes:
                if b["axis"] == p.axis and abs(b["c"] - centre) < 1e-6 and \
                        b["a0"] - t <= p.start_mm / 1000 <= b["a1"] + t:
                    for s0, s1, cut in spans:
                        s0, s1 = s0 / 1000, s1 / 1000
                        f = p.line_mm / 1000
                        pts = ([(s0, f, 0), (s1, f, 0), (s1, f, height_m), (s0, f, height_m)] if p.axis == "x"
                               else [(f, s0, 0), (f, s1, 0), (f, s1, height_m), (f, s0, height_m)])
                        b["panels"].append((np.array([isometric(*q) for q in pts]), cut))
                    break
    boxes.sort(key=lambda b: -(b["box"][0] + b["box"][1] + b["box"][2] + b["box"][3]))
    out = []
    for b in boxes:
        x0, y0, x1, y1 = b["box"]
        h = height_m
        south = [(x0, y0, 0), (x1, y0, 0), (x1, y0, h), (x0, y0, h)]
        west = [(x0, y0, 0), (x0, y1, 0), (x0, y1, h), (x0, y0, h)]
        top = [(x0, y0, h), (x1, y0, h), (x1, y1, h), (x0, y1, h)]
        out.append({"faces": [np.array([isometric(*q) for q in f]) for f in (south, west, top)],
                    "colours": ["#c9c4bb", "#b3ada3", "#ece8e0"], "panels": b["panels"]})
    floor = np.array([isometric(*q) for q in [(0, 0, 0), (W, 0, 0), (W, H, 0), (0, H, 0)]])
    return floor, out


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
