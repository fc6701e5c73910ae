"""Adjacency measured on the room polygons as they are returned (Hua 2016, §2.2.2, eq. 1).

The paper's Q_ij is 1 when two rooms "share a common edge (which must be wide enough for a
doorway)". A result is checked here on the very polygons the user sees, so that a reported
connection is one a person can point at: a shared edge at least ``Program.door_m[0]`` long,
never a corner touch.

Choices
-------
* Rooms drawn on either side of a wall line or a closed door gap do not touch: a strip as wide
  as the wall lies between them. Two polygons are taken to share the part of the boundary of
  each that lies within ``g + 2 tol`` of the other, g their smallest distance (the wall's
  thickness, 0 for abutting regions) and tol two working pixels (a wobbly stroke is a pixel or
  two thicker in places). The contact is the shorter of the two parts less 4 tol, the stretch of
  the edges running away from the shared edge that its two ends bring in (exact for abutting
  rectangles). Polygons further apart
  than ``max_gap_m`` (wider than any drawn wall, e.g. across the removed background) never
  touch.
* A corner touch then counts 0 for abutting regions and under 0.1 m across a cross of
  0.2–0.3 m walls at 0.05 m a pixel, far below any door.
"""
from __future__ import annotations

from typing import Mapping, Optional

from shapely.geometry import Polygon

from lib.model import Program

DEFAULT_MAX_GAP_M = 0.5


def shared_edge_m(p: Polygon, q: Polygon, max_gap_m: float = DEFAULT_MAX_GAP_M, tol_m: float = 0.1) -> float:
    """Length (m) of the edge two room polygons share, across a wall strip up to ``max_gap_m``.

    Parameters
    ----------
    p, q : shapely.geometry.Polygon
        Room outlines in metres.
    max_gap_m : float
        Widest wall strip between two rooms that still lets them touch, m.
    tol_m : float
        Slack on the strip's width for wobbly lines and smoothed outlines, m.

    Returns
    -------
    float
        0 when the polygons are further apart than ``max_gap_m`` or either is empty.

    Examples
    --------
    Two 3 m squares side by side share 3 m; corner to corner, only the slack near the corner:

    >>> from shapely.geometry import box
    >>> round(shared_edge_m(box(0, 0, 3, 3), box(3, 0, 6, 3)), 6)
    3.0
    >>> shared_edge_m(box(0, 0, 3, 3), box(3, 3, 6, 6)) < 0.5
    True
    """
    if p.is_empty or q.is_empty:
        return 0.0
    g = float(p.distance(q))
    if g > max_gap_m:
        return 0.0
    reach = g + 2.0 * tol_m
    a = p.exterior.intersection(q.buffer(reach, quad_segs=2)).length
    if a == 0.0:
        return 0.0
    b = q.exterior.intersection(p.buffer(reach, quad_segs=2)).length
    # each end of a shared edge adds about 2 tol of the edges running away from it
    return float(max(0.0, min(a, b) - 4.0 * tol_m))


def connection_contacts(polygons: Mapping[str, Polygon], program: Program, max_gap_m: float = DEFAULT_MAX_GAP_M,
                        tol_m: Optional[float] = None) -> tuple[tuple[str, str, float], ...]:
    """(room, room, shared edge in m) for each required connection of ``program``.

    ``tol_m`` defaults to two pixels at ``program.scale_m_per_px``.
    """
    tol = 2.0 * program.scale_m_per_px if tol_m is None else tol_m
    out = []
    for a, b in program.adjacency:
        pa, pb = polygons.get(a), polygons.get(b)
        length = 0.0 if pa is None or pb is None else shared_edge_m(pa, pb, max_gap_m, tol)
        out.append((a, b, length))
    return tuple(out)


def missing_connections(polygons: Mapping[str, Polygon], program: Program, max_gap_m: float = DEFAULT_MAX_GAP_M,
                        tol_m: Optional[float] = None) -> tuple[tuple[str, str, float], ...]:
    """The required connections whose rooms share less than a door width (``program.door_m[0]``).

    Their count is the topology error T of eq. 1 measured on the polygons.
    """
    door = program.door_m[0]
    return tuple(c for c in connection_contacts(polygons, program, max_gap_m, tol_m) if c[2] < door)
