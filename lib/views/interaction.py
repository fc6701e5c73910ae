"""Pure geometry of canvas interaction: the view transform, grid snap, hit testing, drags.

Nothing here touches a widget, so every rule of the editors is testable as plain data:
the canvas base (``lib.widgets.canvas``) only feeds pixel coordinates in and draws what
comes out.

Screen pixels have y down; the world is in metres with y up (north), as plans are drawn.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Iterable, Optional, Sequence

Rect = tuple[float, float, float, float]

DEFAULT_GRID_M = 0.05
DRAG_THRESHOLD_PX = 4.0
HIT_TOLERANCE_PX = 6.0


@dataclass(frozen=True)
class ViewTransform:
    """world (m, y up) ↔ screen (px, y down): ``x_px = tx + s·x``, ``y_px = ty − s·y``."""

    scale_px_per_m: float = 40.0
    tx_px: float = 20.0
    ty_px: float = 500.0

    def to_screen(self, x_m: float, y_m: float) -> tuple[float, float]:
        return self.tx_px + self.scale_px_per_m * x_m, self.ty_px - self.scale_px_per_m * y_m

    def to_world(self, x_px: float, y_px: float) -> tuple[float, float]:
        s = self.scale_px_per_m
        return (x_px - self.tx_px) / s, (self.ty_px - y_px) / s

    def rect_to_screen(self, r: Rect) -> tuple[float, float, float, float]:
        """A world rectangle as (left_px, top_px, width_px, height_px)."""
        x0, y1 = self.to_screen(r[0], r[3])
        s = self.scale_px_per_m
        return x0, y1, (r[2] - r[0]) * s, (r[3] - r[1]) * s

    def length_to_world(self, px: float) -> float:
        return px / self.scale_px_per_m

    def zoomed(self, factor: float, about_px: tuple[float, float]) -> "ViewTransform":
        """Zoom by ``factor`` keeping the world point under ``about_px`` fixed."""
        factor = min(max(factor, 1e-3), 1e3)
        s = min(max(self.scale_px_per_m * factor, 0.5), 5000.0)
        wx, wy = self.to_world(*about_px)
        return ViewTransform(s, about_px[0] - s * wx, about_px[1] + s * wy)

    def panned(self, dx_px: float, dy_px: float) -> "ViewTransform":
        return replace(self, tx_px=self.tx_px + dx_px, ty_px=self.ty_px + dy_px)

    @staticmethod
    def fit(box_m: Rect, width_px: float, height_px: float, margin_px: float = 24.0) -> "ViewTransform":
        """The transform that shows ``box_m`` centred, as large as fits with a margin."""
        w = max(box_m[2] - box_m[0], 1e-6)
        h = max(box_m[3] - box_m[1], 1e-6)
        s = max(min((width_px - 2 * margin_px) / w, (height_px - 2 * margin_px) / h), 0.5)
        cx, cy = (box_m[0] + box_m[2]) / 2, (box_m[1] + box_m[3]) / 2
        return ViewTransform(s, width_px / 2 - s * cx, height_px / 2 + s * cy)


def snap(value_m: float, grid_m: float = DEFAULT_GRID_M) -> float:
    """Round to the grid; ``grid_m <= 0`` disables snapping.

    >>> snap(1.337, 0.05)
    1.35
    """
    if grid_m <= 0:
        return value_m
    return round(round(value_m / grid_m) * grid_m, 9)


def normalized_rect(ax: float, ay: float, bx: float, by: float) -> Rect:
    return (min(ax, bx), min(ay, by), max(ax, bx), max(ay, by))


def point_in_rect(x: float, y: float, r: Rect, tol: float = 0.0) -> bool:
    return r[0] - tol <= x <= r[2] + tol and r[1] - tol <= y <= r[3] + tol


def distance_to_segment(px: float, py: float, a: tuple[float, float], b: tuple[float, float]) -> float:
    ax, ay = a
    bx, by = b
    dx, dy = bx - ax, by - ay
    L2 = dx * dx + dy * dy
    t = 0.0 if L2 == 0 else max(0.0, min(1.0, ((px - ax) * dx + (py - ay) * dy) / L2))
    return math.hypot(px - (ax + t * dx), py - (ay + t * dy))


SIDES = ("south", "east", "north", "west")


def rect_sides(r: Rect) -> dict[str, tuple[tuple[float, float], tuple[float, float]]]:
    x0, y0, x1, y1 = r
    return {"south": ((x0, y0), (x1, y0)), "east": ((x1, y0), (x1, y1)),
            "north": ((x0, y1), (x1, y1)), "west": ((x0, y0), (x0, y1))}


@dataclass(frozen=True)
class Hit:
    """What lies under the pointer: an element, optionally one of its sides."""

    element_id: str
    side: Optional[str] = None


def hit_test(x_m: float, y_m: float, items: Sequence[tuple[str, Rect]], tol_m: float) -> Optional[Hit]:
    """The topmost item under a point, preferring a side within ``tol_m``.

    ``items`` are (id, rect) in drawing order (last drawn is on top). A side hit wins over
    an interior hit so that a wall shared by two rooms can be grabbed; among interiors the
    smallest rectangle wins, because a small element drawn inside a large one (a stair in
    a room) is otherwise unreachable.
    """
    best_side: Optional[tuple[float, int, Hit]] = None
    best_inside: Optional[tuple[float, int, Hit]] = None
    for order, (ident, r) in enumerate(items):
        for side, (a, b) in rect_sides(r).items():
            d = distance_to_segment(x_m, y_m, a, b)
            if d <= tol_m:
                key = (d, -order)
                if best_side is None or key < best_side[:2]:
                    best_side = (d, -order, Hit(ident, side))
        if point_in_rect(x_m, y_m, r):
            area = (r[2] - r[0]) * (r[3] - r[1])
            key = (area, -order)
            if best_inside is None or key < best_inside[:2]:
                best_inside = (area, -order, Hit(ident))
    if best_side is not None:
        return best_side[2]
    return best_inside[2] if best_inside is not None else None


def move_rect(r: Rect, dx: float, dy: float) -> Rect:
    return (r[0] + dx, r[1] + dy, r[2] + dx, r[3] + dy)


def resize_rect(r: Rect, side: str, value_m: float, min_size_m: float = 0.1) -> Rect:
    """Move one side of a rectangle to ``value_m`` (x for east/west, y for north/south),
    never letting it cross the opposite side (a minimum size is kept)."""
    x0, y0, x1, y1 = r
    if side == "west":
        x0 = min(value_m, x1 - min_size_m)
    elif side == "east":
        x1 = max(value_m, x0 + min_size_m)
    elif side == "south":
        y0 = min(value_m, y1 - min_size_m)
    elif side == "north":
        y1 = max(value_m, y0 + min_size_m)
    else:
        raise ValueError(f"unknown side {side!r}")
    return (x0, y0, x1, y1)


def bounds(rects: Iterable[Rect]) -> Optional[Rect]:
    rects = list(rects)
    if not rects:
        return None
    return (min(r[0] for r in rects), min(r[1] for r in rects), max(r[2] for r in rects), max(r[3] for r in rects))


class DragMachine:
    """Press → (move past a threshold) → drag → release, as events.

    ``feed(kind, x_px, y_px)`` with kind "down", "move", "up" or "out" returns the list of
    gesture events it implies: ("down",), ("drag_start",), ("drag",), ("drag_end",),
    ("click",), ("hover",). A press that never travels ``threshold_px`` is a click, so a
    trembling hand does not move a wall.
    """

    def __init__(self, threshold_px: float = DRAG_THRESHOLD_PX):
        self.threshold_px = threshold_px
        self.state = "idle"
        self.start_px: Optional[tuple[float, float]] = None
        self.last_px: Optional[tuple[float, float]] = None

    def feed(self, kind: str, x_px: float, y_px: float) -> list[str]:
        out: list[str] = []
        if kind == "down":
            self.state = "pressed"
            self.start_px = self.last_px = (x_px, y_px)
            out.append("down")
        elif kind == "move":
            if self.state == "idle":
                out.append("hover")
            else:
                if self.state == "pressed" and math.dist(self.start_px, (x_px, y_px)) >= self.threshold_px:
                    self.state = "dragging"
                    out.append("drag_start")
                if self.state == "dragging":
                    out.append("drag")
            self.last_px = (x_px, y_px)
        elif kind in ("up", "out"):
            if self.state == "dragging":
                out.append("drag_end")
            elif self.state == "pressed" and kind == "up":
                out.append("click")
            if self.state != "idle":
                out.append("up")
            self.state = "idle"
        return out
