"""Plan geometry the exchange formats share: wall pieces, openings, stairs, elevations.

A :class:`~lib.model.Building` stores rooms and an envelope, not walls; CAD and BIM files
need walls with a thickness. The conventions (the same for DXF and IFC, so both files show
one building):

- **Exterior walls** lie inside the envelope (boundary ∪ projections): the envelope's edge
  is the wall's outer face and the wall is ``wall_thickness_m`` thick, so an 8 m × 5 m box
  at 0.25 m has an outer outline of 8 × 5 m and an inner one of 7.5 × 4.5 m.
- **Interior walls** are centred on the room sides that are not on the envelope's edge
  (t/2 each side), joined where sides are collinear and touch.
- **Pieces**: the wall region is split into one piece per straight wall, without overlap,
  exterior walls first and longer walls first; a later wall is trimmed where an earlier
  one already stands (so the box gives four pieces: two 8 × 0.25 m, two 0.25 × 4.5 m). Each
  piece is one DXF polyline and one ``IfcWall``.
- **Openings** cut the wall piece they lie in: the opening's span on its host's side,
  across the whole wall thickness.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

from shapely.geometry import LineString, MultiPolygon, Point, Polygon, box
from shapely.ops import unary_union

from lib.model import Building, Level, Opening, Stair

_EPS = 1e-6
_DIGITS = 9


@dataclass(frozen=True)
class WallPiece:
    """One straight wall of a level: its outline (m), thickness (m) and axis.

    ``axis`` is ``"x"`` for a wall running east–west and ``"y"`` for north–south;
    ``is_exterior`` says whether it is part of the envelope.
    """

    id: str
    polygon: Polygon
    thickness_m: float
    axis: str
    is_exterior: bool

    @property
    def length_m(self) -> float:
        x0, y0, x1, y1 = self.polygon.bounds
        return (x1 - x0) if self.axis == "x" else (y1 - y0)


@dataclass(frozen=True)
class OpeningBox:
    """An opening's plan rectangle through its wall, and the wall piece it cuts."""

    opening: Opening
    rect: tuple[float, float, float, float]
    axis: str
    wall: Optional[str]


def level_elevations_m(building: Building) -> list[float]:
    """Elevation (m) of each level's floor: the sum of the storey heights below it."""
    out, z = [], 0.0
    for lv in building.levels:
        out.append(round(z, _DIGITS))
        z += lv.height_m
    return out


def _clean(geom) -> list[Polygon]:
    """The polygons of ``geom`` with slivers dropped and collinear vertices removed."""
    if geom.is_empty:
        return []
    polys = list(geom.geoms) if isinstance(geom, MultiPolygon) or hasattr(geom, "geoms") else [geom]
    out = []
    for p in polys:
        if not isinstance(p, Polygon) or p.area < 1e-6:
            continue
        p = p.simplify(1e-9)
        out.append(Polygon([(round(x, _DIGITS) + 0.0, round(y, _DIGITS) + 0.0) for x, y in p.exterior.coords],
                           [[(round(x, _DIGITS) + 0.0, round(y, _DIGITS) + 0.0) for x, y in r.coords]
                            for r in p.interiors]))
    return out


def _envelope_edges(envelope) -> list[tuple[tuple[float, float], tuple[float, float]]]:
    polys = list(envelope.geoms) if hasattr(envelope, "geoms") else [envelope]
    out = []
    for poly in polys:
        simple = poly.simplify(1e-9)
        for ring in (simple.exterior, *simple.interiors):
            pts = list(ring.coords)
            out.extend((pts[k], pts[k + 1]) for k in range(len(pts) - 1))
    return out


def _merge_collinear(segments) -> list[tuple[tuple[float, float], tuple[float, float]]]:
    """Axis-aligned segments joined into maximal runs where they overlap or touch."""
    lines: dict = {}
    for (ax, ay), (bx, by) in segments:
        if abs(ay - by) < _EPS:
            key, lo, hi = ("x", round(ay, 6)), min(ax, bx), max(ax, bx)
        else:
            key, lo, hi = ("y", round(ax, 6)), min(ay, by), max(ay, by)
        if hi - lo > _EPS:
            lines.setdefault(key, []).append((lo, hi))
    out = []
    for (axis, c), spans in sorted(lines.items()):
        spans.sort()
        cur_lo, cur_hi = spans[0]
        for lo, hi in spans[1:] + [(float("inf"), float("inf"))]:
            if lo <= cur_hi + _EPS:
                cur_hi = max(cur_hi, hi)
                continue
            out.append(((cur_lo, c), (cur_hi, c)) if axis == "x" else ((c, cur_lo), (c, cur_hi)))
            cur_lo, cur_hi = lo, hi
    return out


def wall_pieces(level: Level, thickness_m: float) -> list[WallPiece]:
    """The walls of a level as non-overlapping pieces (see the module notes).

    Parameters
    ----------
    level : Level
    thickness_m : float
        Wall thickness (m), the building's ``materials.wall_thickness_m``.

    Returns
    -------
    list of WallPiece
        Exterior walls first; ids ``<level>-W1``, ``<level>-W2``, ….

    Examples
    --------
    >>> from lib.model import Level
    >>> ps = wall_pieces(Level("L0", 3.0, (0.0, 0.0, 8.0, 5.0)), 0.25)
    >>> [p.polygon.bounds for p in ps]
    [(0.0, 0.0, 8.0, 0.25), (0.0, 4.75, 8.0, 5.0), (0.0, 0.25, 0.25, 4.75), (7.75, 0.25, 8.0, 4.75)]
    """
    t = float(thickness_m)
    envelope = level.envelope()
    inner = envelope.buffer(-t, join_style=2)
    ring = envelope.difference(inner)
    edge_line = envelope.boundary
    runs = []   # (is_exterior, axis, candidate region)
    for (ax, ay), (bx, by) in _merge_collinear(_envelope_edges(envelope)):
        axis = "x" if abs(ay - by) < _EPS else "y"
        mx, my = (ax + bx) / 2.0, (ay + by) / 2.0
        if axis == "x":
            inward = 1.0 if envelope.contains(Point(mx, my + _EPS * 10)) else -1.0
            strip = box(min(ax, bx) - t, min(my, my + inward * t), max(ax, bx) + t, max(my, my + inward * t))
        else:
            inward = 1.0 if envelope.contains(Point(mx + _EPS * 10, my)) else -1.0
            strip = box(min(mx, mx + inward * t), min(ay, by) - t, max(mx, mx + inward * t), max(ay, by) + t)
        runs.append((True, axis, strip.intersection(ring), abs(bx - ax) + abs(by - ay)))
    sides = []
    for room in level.rooms:
        x0, y0, x1, y1 = room.rect
        for seg in (((x0, y0), (x1, y0)), ((x0, y1), (x1, y1)), ((x0, y0), (x0, y1)), ((x1, y0), (x1, y1))):
            line = LineString(seg)
            # a side on the envelope's edge is an exterior wall already
            if line.difference(edge_line.buffer(_EPS, cap_style=2)).length <= _EPS:
                continue
            sides.append(seg)
    for (ax, ay), (bx, by) in _merge_collinear(sides):
        axis = "x" if abs(ay - by) < _EPS else "y"
        strip = LineString([(ax, ay), (bx, by)]).buffer(t / 2.0, cap_style=2, join_style=2)
        runs.append((False, axis, strip.intersection(envelope), abs(bx - ax) + abs(by - ay)))
    # exterior first, then longer first: the order in which walls claim their corners
    runs.sort(key=lambda r: (not r[0], -r[3], r[1]))
    taken = Polygon()
    out: list[WallPiece] = []
    for is_ext, axis, region, _ in runs:
        for poly in _clean(region.difference(taken)):
            out.append(WallPiece(f"{level.id}-W{len(out) + 1}", poly, t, axis, is_ext))
        taken = taken.union(region)
    return out


def opening_boxes(level: Level, pieces: list[WallPiece]) -> list[OpeningBox]:
    """Each opening's rectangle through the wall it stands in (m).

    The rectangle spans the opening along its host's side and the wall piece across it; an
    opening on no wall (a side with no wall behind it) keeps a rectangle of the wall
    thickness centred on the side, with ``wall`` None.
    """
    out = []
    t = pieces[0].thickness_m if pieces else 0.25
    for op in level.openings:
        host = level.host_rect(op.host)
        (ax, ay), (bx, by) = op.segment(host)
        axis = "x" if abs(ay - by) < _EPS else "y"
        probe = LineString([(ax, ay), (bx, by)]).buffer(t, cap_style=2, join_style=2)
        best, best_area = None, 0.0
        for p in pieces:
            if p.axis != axis:
                continue
            a = p.polygon.intersection(probe).area
            if a > best_area + _EPS:
                best, best_area = p, a
        if best is not None:
            px0, py0, px1, py1 = best.polygon.bounds
            rect = (ax, py0, bx, py1) if axis == "x" else (px0, ay, px1, by)
        else:
            rect = (ax, ay - t / 2, bx, by + t / 2) if axis == "x" else (ax - t / 2, ay, bx + t / 2, by)
        out.append(OpeningBox(op, tuple(round(v, _DIGITS) + 0.0 for v in rect), axis, best.id if best else None))
    return out


def net_room_polygon(rect, pieces: list[WallPiece]) -> Polygon:
    """A room's floor inside its walls: its rectangle less the wall pieces (m)."""
    walls = unary_union([p.polygon for p in pieces]) if pieces else Polygon()
    parts = _clean(box(*rect).difference(walls))
    return max(parts, key=lambda p: p.area) if parts else box(*rect)


def stair_flights(stair: Stair, height_m: float, riser_max_m: float = 0.18, waist_m: float = 0.15):
    """The side profile of a straight stair with its landing, along its run (m).

    Returns ``(risers, points)``: the number of risers and the closed profile ``(s, z)``,
    ``s`` along the run from its foot, ``z`` above the floor. The landing is as deep as the
    stair is wide (at most a third of the run) and sits at ``landing_ratio`` of the storey
    height; every tread has the same going, so both flights have the same slope. The
    underside runs ``waist_m`` below the inner corners of the steps. The top riser is the
    edge of the floor above, so the profile ends one riser below ``height_m``.
    """
    risers = max(3, int(-(-height_m // riser_max_m)))
    rise = height_m / risers
    run = stair.run_m
    landing = min(stair.width_m, run / 3.0)
    n1 = max(1, min(risers - 1, int(round(stair.landing_ratio * risers))))
    n2 = risers - n1
    going = (run - landing) / (risers - 2)   # the last riser of each flight ends on a floor
    pts = [(0.0, 0.0)]
    s = 0.0
    for k in range(n1):
        pts.append((s, (k + 1) * rise))
        if k < n1 - 1:
            s += going
            pts.append((s, (k + 1) * rise))
    s += landing
    s_end = s
    pts.append((s, n1 * rise))
    for k in range(n2 - 1):        # the top riser is the edge of the floor above
        pts.append((s, (n1 + k + 1) * rise))
        s += going
        pts.append((s, (n1 + k + 1) * rise))
    w = waist_m
    slope = rise / going if going > 0 else float("inf")
    # flight 2's underside is parallel to its nosings, through its inner corners less w
    pts += [(run, max(0.0, height_m - rise - w)), (s_end, max(0.0, n1 * rise - w))]
    # flight 1's underside: z = s·slope − w, meeting the landing's underside
    meet = min(s_end, (n1 * rise) / slope)
    pts += [(meet, max(0.0, n1 * rise - w)), (min(meet, w / slope), 0.0)]
    clean = [pts[0]]
    for p in pts[1:]:
        if abs(p[0] - clean[-1][0]) > 1e-9 or abs(p[1] - clean[-1][1]) > 1e-9:
            clean.append(p)
    if abs(clean[-1][0]) < 1e-9 and abs(clean[-1][1]) < 1e-9:
        clean.pop()
    return risers, [(round(a, _DIGITS) + 0.0, round(b, _DIGITS) + 0.0) for a, b in clean]
