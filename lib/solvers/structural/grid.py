"""Structural grids of a building's levels (Steiner et al. 2016, §4.1 and §4.3).

A level's grid is a planar graph L = (C, B) (eq. 1): columns C are its vertices, beams B its
edges and slabs S its faces. Every beam is axis-aligned, so the grid is built from
horizontal and vertical segments by one noding routine (:func:`node_segments`), which splits
segments at every crossing or touching point, merges coinciding segments keeping the most
restrictive kind (a wall beam wins over a real beam, §4.3 "clean-up") and joins collinear
pieces that meet at a bare point.

Construction of level k (§4.3):

1. Exterior walls: the outline of boundary ∪ projections.
2. Interior walls: room sides, kept only where the same wall exists on *every* level (the
   base grid; a wall that stops on some floor is a partition).
3. Openings of level k cut their wall beam, on the envelope or inside it (beyond the paper,
   which has envelope openings only): a real beam (lintel) spans the opening and the jambs
   become fixed wall columns. An opening in a partition (a room side that is not a wall on
   every level) cuts nothing: there is no wall beam there.
4. Elements of the floor above: its real beams and columns (real columns stay fixed, with
   the load they carry as initial load ω_I), and its voids and stairs, which rest on the
   ceiling of level k.
5. A void of level k+1 is a hole in the ceiling of level k: four fixed real columns at its
   corners, real beams along its sides, and from each corner a real beam to the next wall
   parallel to the void's shorter sides.
6. A stair of level k+1 starts on the ceiling of level k: two fixed real columns under its
   lower end, each with real beams to the next wall in all four directions.
7. Members stored on level k (``Level.columns``, ``Level.beams``: placed by the designer or
   written by an accepted stabilization): a stored column is a fixed real column, a stored
   beam a real beam with fixed columns at its ends (wall columns where an end is on a wall),
   split where other beams cross it like every other element.
8. Slabs must be rectangles: from every column whose free angle exceeds 180° (a reflex
   corner, or the free end of a wall) a real beam is run to the next load-bearing wall,
   until every face is a rectangle.

Choices the paper leaves open (tested in ``tests/structural``):

- A void on level k is a hole in the floor of level k, i.e. in the ceiling of level k-1, the
  convention of the foundation's examples (a stair on level k, its void on level k+1).
- A split beam from a reflex corner continues one of the corner's two walls; of the two, the
  shorter one is used (less new beam, the same rectangles), unless it would end inside a
  door or window (on its lintel, where it would need a column in the opening) and the other
  would not. A free wall end continues straight on, wherever it lands. On building B this
  takes the two columns out of its windows and the added elements from 6/1/6 to 4/2/4
  (RC/WC/RB); the other look-alikes do not change. (Before beams and lines could be dropped
  the same preference gave more columns on B, 31 instead of 18 real columns.) The
  optimizer cannot move a column into an opening: a jamb is a fixed column on the wall, and
  the order constraints (14), (16) keep a beam's end from passing it.
- Rays (split beams, stair and void connections, stabilization beams) run through real beams
  to the next *wall* beam, as §4.3 and §5 say, but stop at the edge of a void: a beam cannot
  cross a hole in the slab.
- A stored column that stands on no beam gets real beams to the next wall in all four
  directions (as a stair's foot does): a column carries the slab only through beams. Stored
  beams are protected like a lintel (never dropped by the optimizer, kept where beams
  coincide); a beam that is not axis-aligned cannot be part of the grid and is named in
  ``Grid.notes`` instead.
- Column kinds follow from the topology plus "pins": a node on a wall is a wall column,
  fixed where walls end or meet (or where it is pinned: opening jambs, the feet of elements
  from the floor above); a node off the walls is a real column, fixed when pinned (void and
  stair columns, columns carried down from the floor above), else variable.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

import numpy as np
import shapely.geometry as _shp

from lib.model import Building, Level

Rect = tuple[float, float, float, float]
KIND_FIXED_WALL = "fixed_wall"
KIND_VARIABLE_WALL = "variable_wall"
KIND_FIXED_REAL = "fixed_real"
KIND_VARIABLE_REAL = "variable_real"
COLUMN_KINDS = (KIND_FIXED_WALL, KIND_VARIABLE_WALL, KIND_FIXED_REAL, KIND_VARIABLE_REAL)
BEAM_WALL = "wall"
BEAM_REAL = "real"

_DIGITS = 6          # coordinates are rounded to 1 µm so that equal points compare equal
_EPS = 1e-6
_E, _N, _W, _S = 0, 1, 2, 3
_STEP = {_E: (1.0, 0.0), _N: (0.0, 1.0), _W: (-1.0, 0.0), _S: (0.0, -1.0)}


def _r(v: float) -> float:
    return round(float(v), _DIGITS) + 0.0


# ---------------------------------------------------------------------------------------
# Input of the noding routine
# ---------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Segment:
    """An axis-aligned beam before noding (metres); ``origin`` says where it came from."""

    x0: float
    y0: float
    x1: float
    y1: float
    kind: str = BEAM_REAL
    origin: str = "wall"


@dataclass(frozen=True)
class Pin:
    """A point whose column is fixed whatever the topology says.

    ``load_kN`` is the initial load ω_I carried down from the floor above (§4.4);
    ``origin`` one of ``above``, ``void``, ``stair``, ``jamb``.
    """

    x: float
    y: float
    origin: str
    load_kN: float = 0.0
    source: str = ""


@dataclass(frozen=True)
class Column:
    id: str
    kind: str
    x: float
    y: float
    origin: str = "grid"
    initial_load_kN: float = 0.0

    @property
    def is_wall(self) -> bool:
        return self.kind in (KIND_FIXED_WALL, KIND_VARIABLE_WALL)

    @property
    def is_fixed(self) -> bool:
        return self.kind in (KIND_FIXED_WALL, KIND_FIXED_REAL)


@dataclass(frozen=True)
class Beam:
    id: str
    kind: str
    i: int          # index of the west or south column
    j: int          # index of the east or north column
    x0: float
    y0: float
    x1: float
    y1: float
    origin: str = "wall"

    @property
    def length_m(self) -> float:
        return abs(self.x1 - self.x0) + abs(self.y1 - self.y0)

    @property
    def is_horizontal(self) -> bool:
        return self.y0 == self.y1


@dataclass(frozen=True)
class Slab:
    id: str
    rect: Rect
    is_void: bool = False

    @property
    def area_m2(self) -> float:
        x0, y0, x1, y1 = self.rect
        return (x1 - x0) * (y1 - y0)


@dataclass(frozen=True)
class Grid:
    """One level's structural grid: columns C, beams B and slabs S (eq. 1–3)."""

    level_index: int
    columns: tuple[Column, ...]
    beams: tuple[Beam, ...]
    slabs: tuple[Slab, ...]
    height_m: float
    void_rects: tuple[Rect, ...] = ()
    # loads of the walls above, (x0, y0, x1, y1, kN): spread over a segment, or a point load
    inherited_forces: tuple[tuple[float, float, float, float, float], ...] = ()
    diagnostics: tuple[str, ...] = ()      # faces that are not rectangles
    notes: tuple[str, ...] = ()            # stored members the grid could not use

    def column_index(self) -> dict[str, int]:
        return {c.id: k for k, c in enumerate(self.columns)}

    def counts(self) -> dict[str, int]:
        out = {k: 0 for k in COLUMN_KINDS}
        for c in self.columns:
            out[c.kind] += 1
        out["wall_beams"] = sum(b.kind == BEAM_WALL for b in self.beams)
        out["real_beams"] = sum(b.kind == BEAM_REAL for b in self.beams)
        out["slabs"] = sum(not s.is_void for s in self.slabs)
        return out


# ---------------------------------------------------------------------------------------
# Noding: segments -> nodes and edges
# ---------------------------------------------------------------------------------------
@dataclass
class _Net:
    xs: list
    ys: list
    edges: list           # (a, b, kind, origin) with a west/south of b
    pins: dict            # node -> Pin
    node_origin: list


def _line_intervals(items):
    """Merge (a, b, kind, origin) intervals on one line; wall beats real where they overlap."""
    cuts = sorted({v for a, b, _, _ in items for v in (a, b)})
    out = []
    if len(cuts) < 2:
        return out
    cuts_arr = np.asarray(cuts)
    best = [None] * (len(cuts) - 1)        # (priority, kind, origin) of each elementary piece
    index = {v: k for k, v in enumerate(cuts)}
    for a, b, kind, org in items:
        prio = origin_priority(kind, org)
        for k in range(index[a], index[b]):
            if best[k] is None or prio > best[k][0]:
                best[k] = (prio, kind, org)
    for k, item in enumerate(best):
        if item is not None:
            out.append((cuts_arr[k], cuts_arr[k + 1], item[1], item[2]))
    return out


# Where beams coincide the most restrictive survives (§4.3 "clean-up", B_R → B_W): a wall,
# then a beam the plan needs (an opening's lintel, a void's edge or ties, a stair's ties, a
# beam carried down from above), then the beams the splits and the stabilization added.
_PROTECTED = ("lintel", "void", "void_link", "stair", "above", "designer")


def origin_priority(kind: str, origin: str) -> int:
    if kind == BEAM_WALL:
        return 2
    return 1 if origin in _PROTECTED else 0


def node_segments(segments, pins=()) -> _Net:
    """Split axis-aligned segments at every crossing, touching point and pin.

    Coinciding pieces keep the most restrictive kind (wall over real). Pieces that meet at a
    point with no other beam and no pin are joined again, so that a node is a real column
    or wall junction and not an artefact of how the input was drawn.

    Examples
    --------
    >>> net = node_segments([Segment(0, 0, 4, 0, "wall"), Segment(2, -1, 2, 1, "real")])
    >>> sorted(zip(net.xs, net.ys))
    [(0.0, 0.0), (2.0, -1.0), (2.0, 0.0), (2.0, 1.0), (4.0, 0.0)]
    >>> len(net.edges)
    4
    """
    hor: dict[float, list] = {}
    ver: dict[float, list] = {}
    for s in segments:
        x0, y0, x1, y1 = _r(s.x0), _r(s.y0), _r(s.x1), _r(s.y1)
        if y0 == y1 and x0 != x1:
            hor.setdefault(y0, []).append((min(x0, x1), max(x0, x1), s.kind, s.origin))
        elif x0 == x1 and y0 != y1:
            ver.setdefault(x0, []).append((min(y0, y1), max(y0, y1), s.kind, s.origin))
        elif x0 != x1 and y0 != y1:
            raise ValueError(f"beam from ({x0:g}, {y0:g}) to ({x1:g}, {y1:g}) is not axis-aligned")
    H = [(y, a, b, k, o) for y, items in hor.items() for a, b, k, o in _line_intervals(items)]
    V = [(x, a, b, k, o) for x, items in ver.items() for a, b, k, o in _line_intervals(items)]
    pin_pts = {(_r(p.x), _r(p.y)): p for p in pins}

    hy = np.array([h[0] for h in H]) if H else np.zeros(0)
    ha = np.array([h[1] for h in H]) if H else np.zeros(0)
    hb = np.array([h[2] for h in H]) if H else np.zeros(0)
    vx = np.array([v[0] for v in V]) if V else np.zeros(0)
    va = np.array([v[1] for v in V]) if V else np.zeros(0)
    vb = np.array([v[2] for v in V]) if V else np.zeros(0)
    cross = ((ha[:, None] - _EPS <= vx[None, :]) & (vx[None, :] <= hb[:, None] + _EPS) &
             (va[None, :] - _EPS <= hy[:, None]) & (hy[:, None] <= vb[None, :] + _EPS))
    px = np.array([p[0] for p in pin_pts]) if pin_pts else np.zeros(0)
    py = np.array([p[1] for p in pin_pts]) if pin_pts else np.zeros(0)

    node_of: dict[tuple[float, float], int] = {}
    xs: list = []
    ys: list = []

    def node(x, y):
        key = (x, y)
        k = node_of.get(key)
        if k is None:
            k = node_of[key] = len(xs)
            xs.append(x)
            ys.append(y)
        return k

    edges = []
    for h, (y, a, b, kind, org) in enumerate(H):
        cuts = {a, b}
        cuts.update(vx[cross[h]].tolist())
        if len(px):
            on = (np.abs(py - y) < _EPS) & (px >= a - _EPS) & (px <= b + _EPS)
            cuts.update(px[on].tolist())
        cuts = sorted(_r(c) for c in cuts)
        for c0, c1 in zip(cuts, cuts[1:]):
            if c1 - c0 > _EPS:
                edges.append((node(c0, y), node(c1, y), kind, org))
    for v, (x, a, b, kind, org) in enumerate(V):
        cuts = {a, b}
        cuts.update(hy[cross[:, v]].tolist())
        if len(px):
            on = (np.abs(px - x) < _EPS) & (py >= a - _EPS) & (py <= b + _EPS)
            cuts.update(py[on].tolist())
        cuts = sorted(_r(c) for c in cuts)
        for c0, c1 in zip(cuts, cuts[1:]):
            if c1 - c0 > _EPS:
                edges.append((node(x, c0), node(x, c1), kind, org))
    node_pins = {}
    for key, p in pin_pts.items():
        node_pins[node(*key)] = p
    net = _Net(xs, ys, edges, node_pins, [""] * len(xs))
    return _join_collinear(net)


def _join_collinear(net: _Net) -> _Net:
    """Remove bare degree-2 nodes between two collinear edges of the same kind."""
    n = len(net.xs)
    inc: list[list[int]] = [[] for _ in range(n)]
    for e, (a, b, _, _) in enumerate(net.edges):
        inc[a].append(e)
        inc[b].append(e)
    alive = [True] * len(net.edges)
    edges = list(net.edges)
    removed = set()
    for v in range(n):
        if v in net.pins or len(inc[v]) != 2:
            continue
        e1, e2 = inc[v]
        a1, b1, k1, o1 = edges[e1]
        a2, b2, k2, o2 = edges[e2]
        if k1 != k2:
            continue
        hor1 = net.ys[a1] == net.ys[b1]
        hor2 = net.ys[a2] == net.ys[b2]
        if hor1 != hor2:
            continue
        # e1 ends at v and e2 starts at v (or the reverse): join into one edge
        ends = [a1 if b1 == v else b1, a2 if b2 == v else b2]
        key = (lambda k: net.xs[k]) if hor1 else (lambda k: net.ys[k])
        lo, hi = sorted(ends, key=key)
        alive[e1] = alive[e2] = False
        edges.append((lo, hi, k1, o1 if origin_priority(k1, o1) >= origin_priority(k2, o2) else o2))
        alive.append(True)
        new = len(edges) - 1
        for end in (lo, hi):
            inc[end] = [new if e in (e1, e2) else e for e in inc[end]]
        inc[v] = []
        removed.add(v)
    keep = [k for k in range(n) if k not in removed]
    remap = {old: new for new, old in enumerate(keep)}
    out_edges = [(remap[a], remap[b], k, o) for (a, b, k, o), ok in zip(edges, alive) if ok]
    return _Net([net.xs[k] for k in keep], [net.ys[k] for k in keep], out_edges,
                {remap[k]: p for k, p in net.pins.items()}, [net.node_origin[k] for k in keep])


Net = _Net
join_collinear = _join_collinear


# ---------------------------------------------------------------------------------------
# Geometry of the plan
# ---------------------------------------------------------------------------------------
def outline_segments(level: Level) -> list[Segment]:
    """Exterior walls: the edges of boundary ∪ projections (§4.3, first step)."""
    env = level.envelope()
    polys = list(env.geoms) if hasattr(env, "geoms") else [env]
    out = []
    for poly in polys:
        rings = [poly.exterior, *poly.interiors]
        for ring in rings:
            pts = list(ring.coords)
            for (xa, ya), (xb, yb) in zip(pts, pts[1:]):
                if abs(xa - xb) > _EPS or abs(ya - yb) > _EPS:
                    out.append(Segment(xa, ya, xb, yb, BEAM_WALL, "exterior"))
    return out


def _interval_sets(segments):
    """{('h', y) or ('v', x): sorted disjoint [a, b] list} of a set of segments."""
    lines: dict = {}
    for s in segments:
        if abs(s.y0 - s.y1) < _EPS:
            key, a, b = ("h", _r(s.y0)), _r(min(s.x0, s.x1)), _r(max(s.x0, s.x1))
        else:
            key, a, b = ("v", _r(s.x0)), _r(min(s.y0, s.y1)), _r(max(s.y0, s.y1))
        lines.setdefault(key, []).append((a, b))
    for key, iv in lines.items():
        iv.sort()
        merged = []
        for a, b in iv:
            if merged and a <= merged[-1][1] + _EPS:
                merged[-1] = (merged[-1][0], max(merged[-1][1], b))
            else:
                merged.append((a, b))
        lines[key] = merged
    return lines


def _intersect_intervals(p, q):
    out = []
    i = j = 0
    while i < len(p) and j < len(q):
        a = max(p[i][0], q[j][0])
        b = min(p[i][1], q[j][1])
        if b - a > _EPS:
            out.append((a, b))
        if p[i][1] < q[j][1]:
            i += 1
        else:
            j += 1
    return out


def room_wall_segments(level: Level) -> list[Segment]:
    out = []
    for room in level.rooms:
        x0, y0, x1, y1 = room.rect
        out += [Segment(x0, y0, x1, y0, BEAM_WALL, "interior"), Segment(x0, y1, x1, y1, BEAM_WALL, "interior"),
                Segment(x0, y0, x0, y1, BEAM_WALL, "interior"), Segment(x1, y0, x1, y1, BEAM_WALL, "interior")]
    return out


def base_interior_walls(building: Building) -> list[Segment]:
    """Interior walls present on every level (the base grid of §4.3)."""
    common = None
    for level in building.levels:
        sets = _interval_sets(room_wall_segments(level))
        if common is None:
            common = sets
        else:
            common = {k: _intersect_intervals(common[k], sets[k]) for k in common if k in sets}
    out = []
    for (axis, c), ivs in (common or {}).items():
        for a, b in ivs:
            out.append(Segment(a, c, b, c, BEAM_WALL, "interior") if axis == "h"
                       else Segment(c, a, c, b, BEAM_WALL, "interior"))
    return out


def _cut_openings(walls: list[Segment], level: Level) -> tuple[list[Segment], list[Pin]]:
    """Replace the wall beam over each opening by a real beam (lintel) with fixed jambs."""
    spans: dict = {}
    for op in level.openings:
        host = level.host_rect(op.host)
        if host is None:
            continue
        (ax, ay), (bx, by) = op.segment(host)
        if ay == by:
            spans.setdefault(("h", _r(ay)), []).append((_r(ax), _r(bx), op.id))
        else:
            spans.setdefault(("v", _r(ax)), []).append((_r(ay), _r(by), op.id))
    if not spans:
        return walls, []
    out, pins = [], []
    for s in walls:
        hor = abs(s.y0 - s.y1) < _EPS
        key = ("h", _r(s.y0)) if hor else ("v", _r(s.x0))
        if key not in spans:
            out.append(s)
            continue
        a, b = (min(s.x0, s.x1), max(s.x0, s.x1)) if hor else (min(s.y0, s.y1), max(s.y0, s.y1))
        pieces = [(a, b)]
        for oa, ob, _ in spans[key]:
            nxt = []
            for pa, pb in pieces:
                if ob <= pa + _EPS or oa >= pb - _EPS:
                    nxt.append((pa, pb))
                    continue
                if oa > pa + _EPS:
                    nxt.append((pa, oa))
                if ob < pb - _EPS:
                    nxt.append((ob, pb))
            pieces = nxt
        c = key[1]
        for pa, pb in pieces:
            out.append(Segment(pa, c, pb, c, s.kind, s.origin) if hor else Segment(c, pa, c, pb, s.kind, s.origin))
    walls_on = _interval_sets(walls)
    for (axis, c), items in spans.items():
        for oa, ob, oid in items:
            # the lintel spans the part of the opening that interrupts a load-bearing wall; an
            # opening in a partition (a wall that stops on some level) leaves the grid as it is
            for la, lb in _intersect_intervals(walls_on.get((axis, c), []), [(oa, ob)]):
                if axis == "h":
                    out.append(Segment(la, c, lb, c, BEAM_REAL, "lintel"))
                    pins += [Pin(la, c, "jamb", source=oid), Pin(lb, c, "jamb", source=oid)]
                else:
                    out.append(Segment(c, la, c, lb, BEAM_REAL, "lintel"))
                    pins += [Pin(c, la, "jamb", source=oid), Pin(c, lb, "jamb", source=oid)]
    return out, pins


_BLOCKING = ("void", "lintel")   # a ray stops at walls, at a hole's edge and at an opening's lintel


class _Blockers:
    """Wall beams, lintels and void edges a ray stops at, as arrays for fast ray casting."""

    def __init__(self, segments):
        h = [(s.y0, min(s.x0, s.x1), max(s.x0, s.x1), s.origin == "lintel") for s in segments
             if abs(s.y0 - s.y1) < _EPS and (s.kind == BEAM_WALL or s.origin in _BLOCKING)]
        v = [(s.x0, min(s.y0, s.y1), max(s.y0, s.y1), s.origin == "lintel") for s in segments
             if abs(s.x0 - s.x1) < _EPS and (s.kind == BEAM_WALL or s.origin in _BLOCKING)]
        self.h = np.array(h, float).reshape(-1, 4)
        self.v = np.array(v, float).reshape(-1, 4)

    def _first(self, x: float, y: float, d: int):
        if d in (_E, _W):
            arr = self.v
            if not len(arr):
                return None, None
            ok = (arr[:, 1] - _EPS <= y) & (y <= arr[:, 2] + _EPS)
            dist = (arr[:, 0] - x) if d == _E else (x - arr[:, 0])
        else:
            arr = self.h
            if not len(arr):
                return None, None
            ok = (arr[:, 1] - _EPS <= x) & (x <= arr[:, 2] + _EPS)
            dist = (arr[:, 0] - y) if d == _N else (y - arr[:, 0])
        ok &= dist > _EPS
        if not ok.any():
            return None, None
        t = float(dist[ok].min())
        at = ok & (np.abs(dist - t) < _EPS)
        return t, arr[at]

    def hit(self, x: float, y: float, d: int) -> Optional[float]:
        """Distance from (x, y) along direction ``d`` to the first blocker, or None."""
        return self._first(x, y, d)[0]

    def lands_on_opening(self, x: float, y: float, d: int) -> Optional[tuple[float, float]]:
        """The (lo, hi) span of the lintel a ray ends on, when it ends on nothing else."""
        t, rows = self._first(x, y, d)
        if t is None or not len(rows) or not rows[:, 3].all():
            return None
        return float(rows[:, 1].min()), float(rows[:, 2].max())


# public names for the other modules of the package (directions of a ray, ray casting, noding)
EAST, NORTH, WEST, SOUTH = _E, _N, _W, _S
Blockers = _Blockers


def ray(x: float, y: float, d: int, blockers: _Blockers, origin: str) -> Optional[Segment]:
    t = blockers.hit(x, y, d)
    if t is None:
        return None
    dx, dy = _STEP[d]
    return Segment(x, y, x + dx * t, y + dy * t, BEAM_REAL, origin)


# ---------------------------------------------------------------------------------------
# Grid specification (everything a level's grid is built from) and its construction
# ---------------------------------------------------------------------------------------
@dataclass(frozen=True)
class GridSpec:
    level_index: int
    height_m: float
    segments: tuple[Segment, ...]
    pins: tuple[Pin, ...]
    void_rects: tuple[Rect, ...]
    envelope_rects: tuple[Rect, ...]
    inherited_forces: tuple[tuple[float, float, float, float, float], ...] = ()
    diagnostics: tuple[str, ...] = ()


def _inside(envelope_rects, void_rects, x, y) -> bool:
    # closed rectangles: a point on the seam between boundary and projection is inside
    inside = any(r[0] - 1e-9 <= x <= r[2] + 1e-9 and r[1] - 1e-9 <= y <= r[3] + 1e-9 for r in envelope_rects)
    return inside and not any(r[0] < x < r[2] and r[1] < y < r[3] for r in void_rects)


def _split_reflex(spec: GridSpec, segments: list, max_rounds: int = 50):
    """§4.3: run beams from columns with a free angle over 180° until all slabs are rectangles."""
    delta = 1e-3
    for _ in range(max_rounds):
        net = node_segments(segments, spec.pins)
        n = len(net.xs)
        dirs = [set() for _ in range(n)]
        for a, b, _, _ in net.edges:
            if net.ys[a] == net.ys[b]:
                dirs[a].add(_E)
                dirs[b].add(_W)
            else:
                dirs[a].add(_N)
                dirs[b].add(_S)
        blockers = _Blockers(segments)
        new = []
        covered = set()
        by_y: dict = {}
        by_x: dict = {}
        for w in range(n):
            by_y.setdefault(net.ys[w], []).append(net.xs[w])
            by_x.setdefault(net.xs[w], []).append(net.ys[w])
        for v in range(n):
            x, y = net.xs[v], net.ys[v]
            if (x, y) in covered:
                continue
            d = dirs[v]
            options = []
            if len(d) == 0:
                options = [[_E], [_N], [_W], [_S]]
                shoot_all = True
            else:
                shoot_all = False
                if len(d) == 1:
                    (e,) = d
                    opposite = (e + 2) % 4
                    sx, sy = _STEP[opposite]
                    if _inside(spec.envelope_rects, spec.void_rects, x + sx * delta, y + sy * delta):
                        options = [[opposite]]      # a free wall end: straight on, as the wall runs
                elif len(d) == 2:
                    e1, e2 = sorted(d)
                    if (e2 - e1) % 2 == 1:      # perpendicular: an L corner
                        free = [k for k in range(4) if k not in d]
                        fx = sum(_STEP[k][0] for k in free)
                        fy = sum(_STEP[k][1] for k in free)
                        if _inside(spec.envelope_rects, spec.void_rects, x + fx * delta, y + fy * delta):
                            options = [[k] for k in free]
            if not options:
                continue
            rays = []
            for opt in options:
                r = ray(x, y, opt[0], blockers, "split")
                if r is not None:
                    # a ray that would end inside a door or window ranks after one that does not
                    in_opening = blockers.lands_on_opening(x, y, opt[0]) is not None
                    rays.append((in_opening, abs(r.x1 - r.x0) + abs(r.y1 - r.y0), r))
            if not rays:
                continue
            if shoot_all:
                rays = [r for _, _, r in rays]
            else:
                rays = [min(rays, key=lambda item: item[:2])[2]]
            for r in rays:
                new.append(r)
                # points this ray passes through no longer need their own ray this round
                if r.y0 == r.y1:
                    lo, hi = min(r.x0, r.x1), max(r.x0, r.x1)
                    covered.update((wx, r.y0) for wx in by_y.get(r.y0, ()) if lo - _EPS <= wx <= hi + _EPS)
                else:
                    lo, hi = min(r.y0, r.y1), max(r.y0, r.y1)
                    covered.update((r.x0, wy) for wy in by_x.get(r.x0, ()) if lo - _EPS <= wy <= hi + _EPS)
        if not new:
            return net, segments
        segments = segments + new
    return node_segments(segments, spec.pins), segments


def grid_spec(building: Building, k: int, above: Optional["Grid"] = None,
              above_loads: Optional[dict] = None, base_walls: Optional[list] = None) -> GridSpec:
    """Everything level ``k``'s grid is built from (§4.3), given the final grid of level k+1.

    Parameters
    ----------
    building : Building
    k : int
        Level index (0 is the ground floor).
    above : Grid, optional
        The (final) grid of level k+1, whose real beams and columns are carried down.
    above_loads : dict, optional
        ``{"columns": [kN per column of above], "beams": [kN per beam of above]}``: the loads
        on the level above, passed down as initial loads ω_I.
    base_walls : list of Segment, optional
        Precomputed :func:`base_interior_walls`.
    """
    level = building.levels[k]
    walls = outline_segments(level) + (base_walls if base_walls is not None else base_interior_walls(building))
    segments, pins = _cut_openings(walls, level)
    void_rects = []
    if k + 1 < len(building.levels):
        up = building.levels[k + 1]
        for v in up.voids:
            x0, y0, x1, y1 = v.rect
            void_rects.append(tuple(v.rect))
            segments += [Segment(x0, y0, x1, y0, BEAM_REAL, "void"), Segment(x0, y1, x1, y1, BEAM_REAL, "void"),
                         Segment(x0, y0, x0, y1, BEAM_REAL, "void"), Segment(x1, y0, x1, y1, BEAM_REAL, "void")]
            pins += [Pin(x0, y0, "void", source=v.id), Pin(x1, y0, "void", source=v.id),
                     Pin(x0, y1, "void", source=v.id), Pin(x1, y1, "void", source=v.id)]
    blockers = _Blockers(segments)
    if k + 1 < len(building.levels):
        up = building.levels[k + 1]
        for v in up.voids:
            x0, y0, x1, y1 = v.rect
            # beams to the next wall parallel to the void's shorter sides
            if x1 - x0 <= y1 - y0:
                shots = [(x0, y0, _W), (x0, y1, _W), (x1, y0, _E), (x1, y1, _E)]
            else:
                shots = [(x0, y0, _S), (x1, y0, _S), (x0, y1, _N), (x1, y1, _N)]
            for x, y, d in shots:
                r = ray(x, y, d, blockers, "void_link")
                if r is not None:
                    segments.append(r)
        for st in up.stairs:
            x0, y0, x1, y1 = st.rect
            feet = {"+y": [(x0, y0), (x1, y0)], "-y": [(x0, y1), (x1, y1)],
                    "+x": [(x0, y0), (x0, y1)], "-x": [(x1, y0), (x1, y1)]}[st.direction]
            for x, y in feet:
                pins.append(Pin(x, y, "stair", source=st.id))
                for d in (_E, _N, _W, _S):
                    r = ray(x, y, d, blockers, "stair")
                    if r is not None:
                        segments.append(r)
    designer_pins = []
    designer_diag = []
    envelope = level.envelope() if (level.columns or level.beams) else None
    for bm in level.beams:
        x0, y0, x1, y1 = _r(bm.x0), _r(bm.y0), _r(bm.x1), _r(bm.y1)
        if x0 != x1 and y0 != y1:
            designer_diag.append(f"beam {bm.id} is not axis-aligned; the grid leaves it out")
            continue
        if not envelope.buffer(_EPS).covers(_shp.LineString([(x0, y0), (x1, y1)])):
            designer_diag.append(f"beam {bm.id} runs outside the plan; the grid leaves it out")
            continue
        segments.append(Segment(x0, y0, x1, y1, BEAM_REAL, "designer"))
        designer_pins += [Pin(x0, y0, "designer", source=bm.id), Pin(x1, y1, "designer", source=bm.id)]
    lone = []
    for col in level.columns:
        x, y = _r(col.x), _r(col.y)
        if not envelope.buffer(_EPS).covers(_shp.Point(x, y)):
            designer_diag.append(f"column {col.id} stands outside the plan; the grid leaves it out")
            continue
        designer_pins.append(Pin(x, y, "designer", source=col.id))
        if not any(_on_segment(s, x, y) for s in segments):
            lone.append((x, y))
    forces = []
    if above is not None:
        loads = above_loads or {}
        col_loads = loads.get("columns", [0.0] * len(above.columns))
        beam_loads = loads.get("beams", [0.0] * len(above.beams))
        for b, w in zip(above.beams, beam_loads):
            if b.kind == BEAM_REAL:
                if b.origin not in ("lintel", "void"):
                    segments.append(Segment(b.x0, b.y0, b.x1, b.y1, BEAM_REAL, "above"))
                    pins += [Pin(b.x0, b.y0, "above"), Pin(b.x1, b.y1, "above")]
            elif w > 0:
                # a wall's load from above, spread evenly along it (a wall bears evenly)
                forces.append((b.x0, b.y0, b.x1, b.y1, w))
        for c, w in zip(above.columns, col_loads):
            if c.is_wall:
                if w > 0:
                    forces.append((c.x, c.y, c.x, c.y, w))
            else:
                pins.append(Pin(c.x, c.y, "above", w, c.id))
    for x, y in lone:
        # a column standing free in a slab gets beams to the walls in all four directions
        # (as a stair's foot does), unless a beam from the floor above already reaches it
        if any(_on_segment(s, x, y) for s in segments):
            continue
        for d in (_E, _N, _W, _S):
            r = ray(x, y, d, blockers, "designer")
            if r is not None:
                segments.append(r)
    # the other pins win where they coincide: a load carried down or a jamb is kept
    pins = designer_pins + pins
    env_rects = (tuple(level.boundary),) + tuple(tuple(p.rect) for p in level.projections)
    return GridSpec(k, level.height_m, tuple(segments), tuple(pins), tuple(void_rects), env_rects, tuple(forces),
                    tuple(designer_diag))


def _on_segment(s: Segment, x: float, y: float) -> bool:
    return (min(s.x0, s.x1) - _EPS <= x <= max(s.x0, s.x1) + _EPS
            and min(s.y0, s.y1) - _EPS <= y <= max(s.y0, s.y1) + _EPS)


def build_grid(spec: GridSpec, extra_segments=(), extra_pins=(), split: bool = True) -> Grid:
    """Node, split into rectangles and type the grid described by ``spec`` (§4.3).

    Parameters
    ----------
    spec : GridSpec
        Segments, pins, voids and envelope of one level (see :func:`grid_spec`).
    extra_segments : sequence of Segment
        Beams added on top (stabilization).
    extra_pins : sequence of Pin
    split : bool
        Run the reflex-corner splitting (True), or only node the segments.

    Returns
    -------
    Grid
        Columns (ids ``c0…`` by position), beams (``b0…``) and slabs (``s0…``); a face that is
        not a rectangle is named in ``diagnostics``.
    """
    segments = list(spec.segments) + list(extra_segments)
    pins = tuple(spec.pins) + tuple(extra_pins)
    spec2 = GridSpec(spec.level_index, spec.height_m, tuple(segments), pins, spec.void_rects,
                     spec.envelope_rects, spec.inherited_forces, spec.diagnostics)
    if split:
        net, _ = _split_reflex(spec2, segments)
    else:
        net = node_segments(segments, pins)
    return grid_from_net(net, spec2)


def grid_from_net(net: _Net, spec: GridSpec) -> Grid:
    n = len(net.xs)
    wall_dirs = [set() for _ in range(n)]
    real_deg = [0] * n
    for a, b, kind, _ in net.edges:
        hor = net.ys[a] == net.ys[b]
        if kind == BEAM_WALL:
            wall_dirs[a].add(_E if hor else _N)
            wall_dirs[b].add(_W if hor else _S)
        else:
            real_deg[a] += 1
            real_deg[b] += 1
    # order nodes by position so that ids are stable between runs
    order = sorted(range(n), key=lambda k: (net.ys[k], net.xs[k]))
    new_index = {old: new for new, old in enumerate(order)}
    columns = []
    for new, old in enumerate(order):
        wd = wall_dirs[old]
        pin = net.pins.get(old)
        if wd:
            straight = wd in ({_E, _W}, {_N, _S})
            fixed = (not straight) or pin is not None
            kind = KIND_FIXED_WALL if fixed else KIND_VARIABLE_WALL
        else:
            kind = KIND_FIXED_REAL if pin is not None else KIND_VARIABLE_REAL
        origin = pin.origin if pin is not None else "grid"
        load = pin.load_kN if (pin is not None and not wd) else 0.0
        columns.append(Column(f"c{new}", kind, net.xs[old], net.ys[old], origin, load))
    beams = []
    edges = sorted(((new_index[a], new_index[b], kind, org) for a, b, kind, org in net.edges),
                   key=lambda e: (columns[e[0]].y, columns[e[0]].x, columns[e[1]].y, columns[e[1]].x))
    for k, (a, b, kind, org) in enumerate(edges):
        ca, cb = columns[a], columns[b]
        beams.append(Beam(f"b{k}", kind, a, b, ca.x, ca.y, cb.x, cb.y, org or "wall"))
    slabs, diag = _faces(columns, beams, spec.void_rects)
    return Grid(spec.level_index, tuple(columns), tuple(beams), tuple(slabs), spec.height_m,
                tuple(spec.void_rects), tuple(spec.inherited_forces), tuple(diag), tuple(spec.diagnostics))


def columns_in_openings(grid: Grid) -> int:
    """How many columns stand inside a door or window: between two pieces of its lintel."""
    lintel = [0] * len(grid.columns)
    for b in grid.beams:
        if b.origin == "lintel":
            lintel[b.i] += 1
            lintel[b.j] += 1
    return sum(n >= 2 for n in lintel)


def _faces(columns, beams, void_rects):
    """Slabs as the bounded faces of the planar graph (shapely polygonize)."""
    import shapely
    lines = shapely.linestrings([[(b.x0, b.y0), (b.x1, b.y1)] for b in beams]) if beams else []
    if not len(lines):
        return [], []
    polys = shapely.get_parts(shapely.polygonize(lines))
    slabs, diag = [], []
    if not len(polys):
        return slabs, diag
    bounds = np.round(shapely.bounds(polys), _DIGITS) + 0.0
    areas = shapely.area(polys)
    order = np.lexsort((bounds[:, 0], bounds[:, 1]))
    for k, idx in enumerate(order):
        x0, y0, x1, y1 = (float(v) for v in bounds[idx])
        rect_area = (x1 - x0) * (y1 - y0)
        if abs(areas[idx] - rect_area) > 1e-6 * max(1.0, rect_area):
            diag.append(f"face at ({x0:g}, {y0:g}) is not a rectangle")
        cx, cy = (x0 + x1) / 2, (y0 + y1) / 2
        is_void = any(r[0] - _EPS <= cx <= r[2] + _EPS and r[1] - _EPS <= cy <= r[3] + _EPS
                      and r[0] - _EPS <= x0 and x1 <= r[2] + _EPS and r[1] - _EPS <= y0 and y1 <= r[3] + _EPS
                      for r in void_rects)
        slabs.append(Slab(f"s{k}", (x0, y0, x1, y1), is_void))
    return slabs, diag
