"""Adjacency measured on the room polygons as they are returned (Hua 2016, §2.2.2, eq. 1).

The paper's Q_ij is 1 when two rooms "share a common edge (which must be wide enough for a
doorway)". A result is checked here on the very polygons the user sees, so that a reported
connection is one a person can point at: a shared edge at least ``Program.door_m[0]`` long,
never a corner touch.

Choices
-------
* Rooms drawn on either side of a wall line or a closed door gap do not touch: a strip as wide
  as the wall lies between them. Two polygons are taken to share the part of the boundary of
  each that lies within ``g + tol`` of the other, g their smallest distance (the wall's
  thickness, 0 for abutting regions) and tol the larger of two working pixels and g (a
  hand-drawn stroke is thicker in places than where it is thinnest, by up to its own width).
  The edges running away from each end of the shared edge add a stretch proportional to the
  slack, so the length within ``g + 2 tol`` is measured too and the end effect extrapolated
  away: ``2 L(g + tol) - L(g + 2 tol)`` (exact for rectangles whose ends
  line up, abutting or a wall apart; where one room's edge ends in the middle of the other's,
  the end is overcounted by up to about 0.6 g: 0.18 m across a 0.3 m wall). The contact is
  the shorter of the two sides' values. Polygons further apart than ``max_gap_m`` (wider than
  any drawn wall, e.g. across the removed background) never touch.
* A corner touch then counts 0 for abutting regions and about 0.2 times the wall thickness
  across a cross of walls, far below any door.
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
    # a drawn wall is thicker in places than where it is thinnest: the slack grows with it
    tol_m = max(tol_m, g)

    def along(x: Polygon, y: Polygon) -> float:
        # the boundary of x within g + 2 tol and within g + tol of y; the edges running away
        # from each end of the shared edge add in proportion to the slack, so 2 L(tol) - L(2 tol)
        # is the shared edge with that end effect extrapolated away
        far = x.exterior.intersection(y.buffer(g + 2.0 * tol_m, quad_segs=2)).length
        if far == 0.0:
            return 0.0
        near = x.exterior.intersection(y.buffer(g + tol_m, quad_segs=2)).length
        return 2.0 * near - far

    a = along(p, q)
    if a <= 0.0:
        return 0.0
    return float(max(0.0, min(a, along(q, p))))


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


def door_segment(p: Polygon, q: Polygon, door_m: float, max_gap_m: float = DEFAULT_MAX_GAP_M,
                 tol_m: float = 0.1, near_m: Optional[tuple[float, float]] = None
                 ) -> Optional[tuple[tuple[float, float], tuple[float, float]]]:
    """Where a door between two rooms goes: a segment ``door_m`` long in the wall they share.

    The paper's plans "do not specify doorways" (Fig. 3); a plan that a person reads needs to show
    which rooms connect, so a door is put in the middle of the longest stretch of the shared edge
    (or, with ``near_m``, centred at the point of that edge nearest to it: a drawn door), halfway
    across the wall strip between the two outlines.

    Parameters
    ----------
    p, q : shapely.geometry.Polygon
        The two rooms' outlines, m.
    door_m : float
        The door's clear width, m; a shared edge shorter than this gets a door as long as it.
    max_gap_m, tol_m : float
        As for :func:`shared_edge_m`.
    near_m : (float, float), optional
        Centre the door as close to this point as the shared edge allows (m).

    Returns
    -------
    ((x, y), (x, y)) or None
        The door's two ends in metres; None when the rooms share no edge.

    Examples
    --------
    Two 3 m squares side by side: a 0.9 m door in the middle of the wall x = 3.

    >>> from shapely.geometry import box
    >>> (a, b) = door_segment(box(0, 0, 3, 3), box(3, 0, 6, 3), 0.9)
    >>> sorted([tuple(round(v, 6) for v in a), tuple(round(v, 6) for v in b)])
    [(3.0, 1.05), (3.0, 1.95)]
    """
    import shapely
    from shapely.geometry import Point
    from shapely.ops import linemerge, nearest_points

    if p.is_empty or q.is_empty:
        return None
    g = float(p.distance(q))
    if g > max_gap_m:
        return None
    tol = max(tol_m, g)
    edge = p.exterior.intersection(q.buffer(g + tol, quad_segs=2))
    parts = [e for e in shapely.get_parts(edge) if e.geom_type == "LineString" and e.length > 0]
    if not parts:
        return None
    merged = linemerge(parts) if len(parts) > 1 else parts[0]
    lines = list(shapely.get_parts(merged))
    if near_m is not None:
        at = Point(near_m)
        line = min(lines, key=lambda ln: ln.distance(at))
        mid = line.project(at)
    else:
        line = max(lines, key=lambda ln: ln.length)
        mid = 0.5 * line.length
    half = 0.5 * min(float(door_m), line.length)
    mid = min(max(mid, half), line.length - half)
    ends = []
    for s in (mid - half, mid + half):
        a = line.interpolate(s)
        b = nearest_points(a, q.exterior)[1]
        ends.append((0.5 * (a.x + b.x), 0.5 * (a.y + b.y)))   # halfway across the wall strip
    return ends[0], ends[1]
