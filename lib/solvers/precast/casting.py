"""Fabrication-aware reshaping: casting every wall with precast panels (Liu et al. 2013, §6).

Walls get a thickness ``t`` and are built as two layers of panels, one on each face
(Fig. 7). A face layer runs along a wall line between the walls that meet it on that
side; at an outer corner it runs on to the outer face of the crossing wall. This gives
the paper's four wall-segment types at once: a layer is ``t`` shorter than the centre
line at each end where a wall meets its face and ``t/2`` longer at each outer corner,
so the two layers of one segment differ when its ends meet one, two or three walls
(:func:`segment_types` lists each segment's neighbours and layer offsets).
Collinear layers with nothing meeting them in between are one layer (the paper joins
them "since it helps to save unnecessary cuts").

Doors and windows are holes through both layers: the panels above (and below) an
opening are special panels, and the pieces on either side are filled separately (§6 (ii)).
A door is placed on the longest wall of every connected pair of rooms, an entrance door
on an outer wall of the entry, and a window on the longest outer wall of every habitable
room.

**Direct casting** fills the layers of the layout as it is (openings centred on their
walls); every piece whose length the panels cannot fill exactly costs one cut panel.
**Optimized casting** is the wall traverse of §6 (iii): on each storey, the wall lines of
each axis are visited in order, and each is moved (by at most ``max_shift_m``) to the
position that makes the most layers ending on it exactly fillable, the layers starting on
lines already placed; every layer is changed once, and orthogonality and collinearity
are kept because whole grid lines move. Openings then slide along their walls so that
the pieces beside them are fillable.

Choices the paper leaves open:

- **Layers are lines** on the wall faces; panel thickness is ignored (the paper's 1D
  formulation). Lengths are whole millimetres.
- **Outline**: the outer walls may move like the others (keep_outline=False) unless asked
  to stay; the storeys of a building share the moved outline and stair.
- **Several storeys** are cast floor by floor; the storey holding the first stair goes
  first and fixes the outline and stair lines for the others (§6, last paragraph).
- **Areas**: the traverse alone would move every line by up to ``max_shift_m`` for a
  fillable layer, which takes a 1.5 m wide toilet 20 % or more off its area (the proxy
  optimization had brought it within 1 %). Each line is placed, first, so that the rooms on
  either side of it stay within ``AREA_TOLERANCE`` of their target scaled to the outline
  (:func:`~lib.solvers.precast.layout.scaled_targets_m2`) — the candidates include the
  positions that restore a room's area exactly, and the y pass, which runs on the moved x
  lines, can make up what the x pass took — then for the most fillable layers, then for the
  least move; when no position within the move limit keeps a room inside, the least excess
  wins. 14 % is the loosest tolerance that keeps the mean error under 10 % on programs of
  mostly small rooms (three rooms of 3–4 m² beside a 21 m² one: 16 % gave 10.3 %); on the
  five example programs it cost 35/12/37/25/67 cuts against 24/12/33/25/58 for the
  cuts-only traverse, and no room ended more than 22 % from its scaled target. With the
  layouts that pass the Structure rules and the stair lines kept (below) the examples take
  27/12/62/28/83 cuts (``benchmarks/precast.py``, December 2026, a loaded machine, the
  default 10 s budget; there the search is cut short on Program 05, whose 4 m² bath ends
  31 % off, against 16 % when the search runs its counted steps).
- **Never worse**: if the traverse would need more cuts than direct casting on a storey,
  that storey keeps its direct casting.
- **Stairs stay** on a building of several storeys: the stair storey's traverse keeps the
  stair rooms' wall lines where they are (an outer side too, where a stair room lies on
  it). A stair room is as long as the straight stair the Structure rules want
  (:func:`~lib.solvers.precast.layout.stair_in_room`), so a shorter one would not hold it;
  and the rooms beside the stair on the other storeys follow those lines, so a move made
  for the stair storey's cuts took up to 27 % off a bathroom upstairs that its traverse never
  saw (Program 03).
"""
from __future__ import annotations

import threading
import time
from dataclasses import dataclass, replace
from typing import Callable, Optional

import numpy as np

from .fill import Fill, Filler, to_mm
from .layout import Grid, WallSegment, scaled_targets_m2, wall_edges, wall_segments
from lib.model.layout import Layout, PlacedRoom, NO_ROOM

SPAN_LIMITS_MM = (850, 7950)  # room extents the traverse avoids (Structure: under 8 m, walls 0.8 m apart)
AREA_TOLERANCE = 0.14  # the traverse keeps each room within 14 % of its scaled target where it can


WINDOW_KINDS = ("living", "dining", "bedroom", "kitchen", "study", "office", "meeting", "room")
ENTRANCE_KINDS = ("entry", "porch", "hall", "living")


@dataclass(frozen=True)
class Layer:
    """One face layer of a wall line, in mm.

    ``axis`` is ``"x"`` for a layer along a horizontal wall (it runs in x) and ``"y"`` for a
    vertical one; ``line_mm`` is the wall's centre-line coordinate and ``face`` −1/+1 the
    side (south/west or north/east). ``p``, ``q`` index the grid lines where the layer
    starts and ends along its axis, ``start_off``, ``end_off`` (mm) take the face ends
    from those lines.
    """

    storey: int
    axis: str
    line: int
    face: int
    p: int
    q: int
    start_off: int
    end_off: int


@dataclass(frozen=True)
class Opening:
    """A door or window through a wall, along ``axis`` on grid line ``line`` (mm)."""

    storey: int
    kind: str
    axis: str
    line: int
    lo_mm: int
    hi_mm: int
    offset_mm: int
    width_mm: int
    rooms: tuple[str, ...]
    a: int = 0
    b: int = 0
    line_mm: int = 0

    def to_dict(self) -> dict:
        return {"storey": self.storey, "kind": self.kind, "axis": self.axis, "offset_m": self.offset_mm / 1000,
                "width_m": self.width_mm / 1000, "rooms": list(self.rooms)}


@dataclass(frozen=True)
class Piece:
    """A stretch of a layer between its ends and openings, with its panels."""

    storey: int
    axis: str
    line_mm: int
    face: int
    start_mm: int
    end_mm: int
    fill: Fill

    @property
    def is_cut(self) -> bool:
        return self.fill.is_cut

    def to_dict(self) -> dict:
        return {"storey": self.storey, "axis": self.axis, "line_m": self.line_mm / 1000, "face": self.face,
                "start_m": self.start_mm / 1000, "end_m": self.end_mm / 1000, "counts": list(self.fill.counts),
                "cut": self.is_cut}


@dataclass(frozen=True)
class CastingResult:
    """Direct and optimized casting of a layout.

    ``layout`` is the adjusted layout (coordinates moved by the wall traverse, in whole
    mm); ``pieces_direct`` / ``pieces_optimized`` every filled stretch; ``cuts_*`` the
    numbers of cut panels; ``panels`` the panels of each width used by the optimized
    casting (order of ``panels_m``); ``special_panels`` those above and below openings.
    """

    layout: Layout
    pieces_direct: tuple[Piece, ...]
    pieces_optimized: tuple[Piece, ...]
    openings_direct: tuple[Opening, ...]
    openings_optimized: tuple[Opening, ...]
    cuts_direct: int
    cuts_optimized: int
    panels: tuple[int, ...]
    special_panels: int
    max_shift_m: float
    seconds: float
    status: str
    keep_outline: bool = False
    cuts_outline_free: Optional[int] = None

    @property
    def outline_cuts(self) -> Optional[int]:
        """With ``keep_outline``: the cut panels that keeping the outline costs (the optimized
        cuts minus those of the same traverse free to move the outer walls); else None."""
        if self.cuts_outline_free is None:
            return None
        return self.cuts_optimized - self.cuts_outline_free


# ---- the wall-segment types of Fig. 7 ------------------------------------------------------

def segment_types(layout: Layout, storey: int) -> list[tuple[WallSegment, tuple[int, int], tuple[int, int]]]:
    """Each wall segment with its neighbouring walls at both ends and its two layer offsets.

    Returns ``(segment, (n_start, n_end), (δ_south_or_west, δ_north_or_east))``. ``n`` (1–3)
    counts the wall segments meeting an end: 1 at a corner, 2 at a T, 3 at a crossing —
    the "one, two, or three neighbouring walls" of §6. ``δ`` (mm) is how much longer than
    the centre line each face's stretch is: −t/2 at an end where a wall meets that face,
    +t/2 at an outer corner, 0 where the face runs on into the next segment. These are the
    layer configurations of Fig. 7.
    """
    g = Grid.of(layout, storey)
    V, H = wall_edges(g.labels)
    nx, ny = g.labels.shape
    half = to_mm(layout.program.wall_thickness_m) // 2
    xi = {float(v): i for i, v in enumerate(g.xs)}
    yi = {float(v): i for i, v in enumerate(g.ys)}
    out = []
    for w in wall_segments(layout, storey, g):
        counts, deltas = [], [0, 0]
        if w.is_horizontal:
            j = yi[w.y0]
            ends = ((xi[min(w.x0, w.x1)], -1), (xi[max(w.x0, w.x1)], 0))
            for i, ahead in ends:
                side = (j > 0 and bool(V[i, j - 1]), j < ny and bool(V[i, j]))       # south, north
                k = i + ahead
                goes_on = 0 <= k < nx and bool(H[k, j])
                counts.append(sum(side) + goes_on)
                for f in (0, 1):
                    deltas[f] += -half if side[f] else (0 if goes_on else half)
        else:
            i = xi[w.x0]
            ends = ((yi[min(w.y0, w.y1)], -1), (yi[max(w.y0, w.y1)], 0))
            for j, ahead in ends:
                side = (i > 0 and bool(H[i - 1, j]), i < nx and bool(H[i, j]))       # west, east
                k = j + ahead
                goes_on = 0 <= k < ny and bool(V[i, k])
                counts.append(sum(side) + goes_on)
                for f in (0, 1):
                    deltas[f] += -half if side[f] else (0 if goes_on else half)
        out.append((w, tuple(counts), tuple(deltas)))
    return out


# ---- geometry of layers ------------------------------------------------------------------

@dataclass
class _Storey:
    storey: int
    xs: np.ndarray      # mm
    ys: np.ndarray
    labels: np.ndarray
    layers: list
    openings: list
    t_half: int = 0


def _layers(labels: np.ndarray, storey: int, t_half: int) -> list[Layer]:
    V, H = wall_edges(labels)
    nx, ny = labels.shape
    out = []
    for axis, E, P, n_along, n_lines in (("x", H, V, nx, ny), ("y", V, H, ny, nx)):
        # E[k, line]: wall edge k along the axis on grid line `line`;
        # P[vertex, line-1 | line]: perpendicular walls below / above the line at a vertex
        for line in range(n_lines + 1):
            edges = E[:, line] if axis == "x" else E[line, :]
            k = 0
            while k < n_along:
                if not edges[k]:
                    k += 1
                    continue
                a = k
                while k < n_along and edges[k]:
                    k += 1
                b = k
                for face in (-1, 1):
                    def perp(vtx):
                        side = line if face > 0 else line - 1
                        if side < 0 or side >= n_lines:
                            return False
                        return bool(P[vtx, side] if axis == "x" else P[side, vtx])
                    cuts = [v for v in range(a + 1, b) if perp(v)]
                    stops = [a, *cuts, b]
                    for p, q in zip(stops, stops[1:]):
                        so = t_half if (p != a or perp(a)) else -t_half
                        eo = -t_half if (q != b or perp(b)) else t_half
                        out.append(Layer(storey, axis, line, face, p, q, so, eo))
    return out


def _layer_span(layer: Layer, xs, ys) -> tuple[int, int, int]:
    along, across = (xs, ys) if layer.axis == "x" else (ys, xs)
    return int(along[layer.p] + layer.start_off), int(along[layer.q] + layer.end_off), int(across[layer.line])


def _place_openings(layout: Layout, storey: int, g: Grid, xs, ys, t_half: int, extra_doors=()) -> list[Opening]:
    """Doors for connected pairs, one entrance, windows for habitable rooms (centred)."""
    prog = layout.program
    door, window = to_mm(prog.door_m[0]), to_mm(prog.window_m[0])
    xi = {float(v): i for i, v in enumerate(g.xs)}
    yi = {float(v): i for i, v in enumerate(g.ys)}
    segs = wall_segments(layout, storey, g)
    names = [r.name for r in layout.rooms]
    out = []

    def opening(seg, kind, width, rooms):
        if seg.is_horizontal:
            axis, line, a, b = "x", yi[seg.y0], xi[seg.x0], xi[seg.x1]
            lo, hi = xs[a], xs[b]
        else:
            axis, line, a, b = "y", xi[seg.x0], yi[seg.y0], yi[seg.y1]
            lo, hi = ys[a], ys[b]
        lo, hi = int(lo) + t_half, int(hi) - t_half
        if hi - lo < width:
            return None
        across = int(ys[line]) if axis == "x" else int(xs[line])
        return Opening(storey, kind, axis, line, lo, hi, lo + (hi - lo - width) // 2, width, rooms, a, b, across)

    used = set()
    seen, pairs = set(), []
    for a, b in (*prog.adjacency, *extra_doors):
        if frozenset((a, b)) not in seen:
            seen.add(frozenset((a, b)))
            pairs.append((a, b))
    for a, b in pairs:
        ia, ib = layout.index(a), layout.index(b)
        if layout.rooms[ia].storey != storey or layout.rooms[ib].storey != storey:
            continue
        shared = [s for s in segs if {s.left, s.right} == {ia, ib}]
        if shared:
            seg = max(shared, key=lambda s: s.length_m)
            op = opening(seg, "door", door, (a, b))
            if op:
                out.append(op)
                used.add(id(seg))
    exterior = [s for s in segs if s.is_exterior]
    if storey == 0:
        for kind in ENTRANCE_KINDS:
            rooms = [i for i in layout.storey_rooms(0) if layout.rooms[i].kind == kind]
            cands = [s for s in exterior if s.left in rooms or s.right in rooms]
            if cands:
                seg = max(cands, key=lambda s: s.length_m)
                op = opening(seg, "door", door, (names[seg.left if seg.left != NO_ROOM else seg.right],))
                if op:
                    out.append(op)
                    used.add(id(seg))
                    break
    for i in layout.storey_rooms(storey):
        if layout.rooms[i].kind not in WINDOW_KINDS:
            continue
        cands = [s for s in exterior if (s.left == i or s.right == i) and id(s) not in used]
        if cands:
            seg = max(cands, key=lambda s: s.length_m)
            op = opening(seg, "window", window, (names[i],))
            if op:
                out.append(op)
                used.add(id(seg))
    return out


def _pieces(st: _Storey, filler: Filler, openings=None) -> list[Piece]:
    openings = st.openings if openings is None else openings
    by_line: dict = {}
    for op in openings:
        by_line.setdefault((op.axis, op.line), []).append(op)
    out = []
    for layer in st.layers:
        s, e, c = _layer_span(layer, st.xs, st.ys)
        line_mm = c + layer.face * st.t_half
        holes = sorted((op.offset_mm, op.offset_mm + op.width_mm) for op in by_line.get((layer.axis, layer.line), ())
                       if op.offset_mm < e and op.offset_mm + op.width_mm > s)
        cur = s
        for h0, h1 in holes:
            if h0 > cur:
                out.append(Piece(st.storey, layer.axis, line_mm, layer.face, cur, h0, filler.fill_mm(h0 - cur)))
            cur = max(cur, h1)
        if e > cur:
            out.append(Piece(st.storey, layer.axis, line_mm, layer.face, cur, e, filler.fill_mm(e - cur)))
    return out


def _build_storey(layout: Layout, storey: int, t_half: int, extra_doors=()) -> _Storey:
    g = Grid.of(layout, storey)
    if (g.labels == NO_ROOM).any() or g.overlap:
        raise ValueError(f"storey {storey} does not tile the outline; regenerate the layout before casting")
    xs = np.array([to_mm(v) for v in g.xs], dtype=np.int64)
    ys = np.array([to_mm(v) for v in g.ys], dtype=np.int64)
    layers = _layers(g.labels, storey, t_half)
    return _Storey(storey, xs, ys, g.labels, layers,
                   _place_openings(layout, storey, g, xs, ys, t_half, extra_doors), t_half)


class _RoomAreas:
    """Room areas along one axis of the traverse, to keep each room near its reference area.

    ``strip[i, a]`` is room ``i``'s extent (mm) across cell column ``a`` of the axis, so its
    area on grid lines ``c`` is ``Σ_a (c[a+1] − c[a]) · strip[i, a]``; ``reference[i]`` is the
    area (mm²) the casting should stay near. While line ``j`` is placed, the lines before it
    are at their new positions and the lines after it still at their old ones: that predicts
    the area of every room on either side of ``j``.
    """

    def __init__(self, labels: np.ndarray, axis: str, across: np.ndarray, reference: np.ndarray, tolerance: float,
                 coords: np.ndarray):
        lab = labels if axis == "x" else labels.T
        widths = np.diff(across).astype(float)
        n = len(reference)
        self.strip = np.zeros((n, lab.shape[0]))
        for i in range(n):
            self.strip[i] = ((lab == i) * widths[None, :]).sum(axis=1)
        self.reference = reference.astype(float)
        self.tolerance = tolerance
        self.coords = coords.astype(float)
        cols = [np.nonzero(s)[0] for s in self.strip]
        self.first = np.array([c[0] if len(c) else 0 for c in cols])
        self.last = np.array([c[-1] if len(c) else 0 for c in cols])

    def touching(self, j: int) -> np.ndarray:
        """Rooms with a cell on either side of line ``j``."""
        left = self.strip[:, j - 1] if j >= 1 else 0
        right = self.strip[:, j] if j < self.strip.shape[1] else 0
        return np.nonzero((left + right) > 0)[0]

    def _lines(self, j: int, x: float, new: np.ndarray) -> np.ndarray:
        lines = self.coords.copy()
        lines[:j] = new[:j]
        lines[j] = x
        return lines

    def excess(self, rooms: np.ndarray, j: int, x: int, new: np.ndarray) -> float:
        lines = self._lines(j, x, new)
        area = self.strip[rooms] @ np.diff(lines)
        ref = self.reference[rooms]
        dev = np.abs(area / np.where(ref > 0, ref, 1.0) - 1.0)
        out = float(np.sum(np.maximum(0.0, dev - self.tolerance)))
        # a room the move would take to 8 m or more, or make narrower than 0.85 m, is worse than
        # any area error: the Structure rules want rooms under 8 m and walls 0.8 m apart. A room
        # that was narrower already (its area and length make it so) is not widened for it.
        extent = lines[self.last[rooms] + 1] - lines[self.first[rooms]]
        before = self.coords[self.last[rooms] + 1] - self.coords[self.first[rooms]]
        narrower = (extent < SPAN_LIMITS_MM[0]) & (extent < before - 0.5)
        out += 10.0 * float(np.sum((extent >= SPAN_LIMITS_MM[1]) | narrower))
        return out

    def keeping_positions(self, rooms: np.ndarray, j: int, new: np.ndarray) -> list[int]:
        """For each room, the position of line ``j`` that gives it exactly its reference area."""
        out = []
        for i in rooms:
            slope = (self.strip[i, j - 1] if j >= 1 else 0.0) - (self.strip[i, j] if j < self.strip.shape[1] else 0.0)
            if abs(slope) < 1e-9:
                continue
            area = float(self.strip[i] @ np.diff(self._lines(j, self.coords[j], new)))
            out.append(int(round(self.coords[j] + (self.reference[i] - area) / slope)))
        return out


def _traverse(coords: np.ndarray, layers: list[Layer], axis: str, holes: dict, filler: Filler,
              max_shift: int, pinned: dict[int, int], min_cell: int,
              areas: Optional["_RoomAreas"] = None) -> np.ndarray:
    """Move the grid lines of one axis in order so that most layers become fillable (§6 (iii)).

    With ``areas``, a line position that would take a room on either side of it further
    than ``areas.tolerance`` from its reference area is only chosen when no position keeps
    them within (module notes, "Areas").
    """
    new = coords.copy()
    ending: dict[int, list] = {}
    for L in layers:
        if L.axis == axis:
            ending.setdefault(L.q, []).append(L)
    for j in range(1, len(coords)):
        if j in pinned:
            new[j] = pinned[j]
            continue
        lo = max(coords[j] - max_shift, new[j - 1] + max(min_cell, (coords[j] - coords[j - 1]) // 2))
        hi = coords[j] + max_shift
        if lo > hi:
            new[j] = max(coords[j], new[j - 1] + 1)
            continue
        mine = ending.get(j, [])
        cands = {int(np.clip(coords[j], lo, hi))}
        near = areas.touching(j) if areas is not None else ()
        if len(near):
            for keep in areas.keeping_positions(near, j, new):
                if lo <= keep <= hi:
                    cands.add(int(keep))
        for L in mine:
            base = new[L.p] + L.start_off - L.end_off + holes.get((L.axis, L.line, L.face, L.p), 0)
            want = coords[j] - base
            for f in (filler.best_mm(want), filler.next_fillable_mm(max(0, want))):
                cand = base + f
                if lo <= cand <= hi:
                    cands.add(int(cand))

        def score(x):
            good = 0
            for L in mine:
                length = x + L.end_off - (new[L.p] + L.start_off) - holes.get((L.axis, L.line, L.face, L.p), 0)
                good += filler.is_fillable_mm(int(length))
            excess = areas.excess(near, j, x, new) if len(near) else 0.0
            return (round(excess, 6), -good, abs(x - coords[j]))

        new[j] = min(cands, key=score)
    return new


def _slide_openings(st: _Storey, filler: Filler) -> list[Opening]:
    """Slide each opening along its wall so the pieces beside it fill exactly (§6 (ii))."""
    ops = list(st.openings)
    layers_by_line: dict = {}
    for L in st.layers:
        layers_by_line.setdefault((L.axis, L.line), []).append(L)
    for k, op in enumerate(ops):
        layers = layers_by_line.get((op.axis, op.line), [])
        spans = [_layer_span(L, st.xs, st.ys) for L in layers]
        cands = {op.offset_mm}
        ends = {v for s, e, _ in spans for v in (s, e)} | {x.offset_mm + x.width_mm for x in ops if x is not op}
        starts = {v for s, e, _ in spans for v in (s, e)} | {x.offset_mm for x in ops if x is not op}
        reach = op.hi_mm - op.lo_mm + filler.g
        for f in range(0, reach, filler.g):
            for o in [e + f for e in ends] + [b - f - op.width_mm for b in starts]:
                if op.lo_mm <= o <= op.hi_mm - op.width_mm:
                    cands.add(int(o))
        centre = op.lo_mm + (op.hi_mm - op.lo_mm - op.width_mm) // 2

        def cost(o):
            trial = ops[:k] + [replace(op, offset_mm=o)] + ops[k + 1:]
            line_ops = [x for x in trial if (x.axis, x.line) == (op.axis, op.line)]
            sub = _Storey(st.storey, st.xs, st.ys, st.labels, layers, line_ops, st.t_half)
            return (sum(p.is_cut for p in _pieces(sub, filler)), abs(o - centre))

        ops[k] = replace(op, offset_mm=min(sorted(cands), key=cost))
    return ops


def _holes_before(st: _Storey) -> dict:
    """Total opening width on each layer (keyed by its start line), for the traverse's score."""
    out: dict = {}
    for L in st.layers:
        s, e, _ = _layer_span(L, st.xs, st.ys)
        w = sum(op.width_mm for op in st.openings if (op.axis, op.line) == (L.axis, L.line)
                and op.offset_mm >= s and op.offset_mm + op.width_mm <= e)
        if w:
            out[(L.axis, L.line, L.face, L.p)] = w
    return out


def cast_layout(layout: Layout, max_shift_m: float = 0.3, keep_outline: bool = False, optimize: bool = True,
                time_limit_s: float = 5.0, extra_doors=(), cancel: Optional[threading.Event] = None,
                progress: Optional[Callable[[float, str], None]] = None,
                area_tolerance: Optional[float] = AREA_TOLERANCE) -> CastingResult:
    """Cast a tiled layout with the program's panels, directly and after the wall traverse (§6).

    Parameters
    ----------
    layout : Layout
        A layout that tiles its outline on every storey.
    max_shift_m : float
        Largest move of a wall line (m) the traverse may make.
    keep_outline : bool
        Keep the outer walls where the user put them; the layers along them then take cut
        panels where the traverse would have moved the outline.
    optimize : bool
        Run the traverse (False: direct casting only, the optimized fields repeat it).
    time_limit_s : float
        Wall-clock budget (s); storeys not reached keep their direct casting.
    extra_doors : iterable of (str, str)
        Further pairs of touching rooms that get a door (the routes restoring connections
        a swap lost, §5.1 (ii)).
    cancel : threading.Event, optional
        Stops after the current storey.
    progress : callable, optional
        ``progress(fraction, message)``.
    area_tolerance : float or None
        Largest relative change of a room's area the traverse makes for the sake of fewer
        cuts (module notes, "Areas"); None lets it move lines for cuts alone, as the paper does.

    Returns
    -------
    CastingResult

    Raises
    ------
    ValueError
        The layout does not tile its outline, or the narrowest panel is wider than every layer.
    """
    t0 = time.perf_counter()
    prog = layout.program
    filler = Filler(prog.panels_m)
    t_mm = to_mm(prog.wall_thickness_m)
    t_half = t_mm // 2
    storeys = [_build_storey(layout, s, t_half, tuple(extra_doors)) for s in range(prog.storeys)]
    longest = max((e - s for st in storeys for L in st.layers for s, e, _ in [_layer_span(L, st.xs, st.ys)]),
                  default=0)
    if min(filler.widths_mm) > longest:
        raise ValueError(f"the narrowest panel ({min(filler.widths_mm) / 1000:g} m) is wider than every wall "
                         f"layer (the longest is {longest / 1000:g} m)")
    direct = [_pieces(st, filler) for st in storeys]
    cuts_direct = sum(p.is_cut for ps in direct for p in ps)
    order = list(range(prog.storeys))
    stair_storey = next((s for s in order if any(r.kind == "stair" for r in layout.rooms if r.storey == s)), 0)
    order.remove(stair_storey)
    order.insert(0, stair_storey)
    xmap: dict[int, int] = {}
    ymap: dict[int, int] = {}
    results: dict[int, tuple] = {}
    status = "ok"
    max_shift = to_mm(max_shift_m)
    scaled = scaled_targets_m2(layout)
    for n_done, s in enumerate(order):
        st = storeys[s]
        if not optimize or (cancel is not None and cancel.is_set()) or time.perf_counter() - t0 > time_limit_s:
            if optimize:
                status = "cancelled" if cancel is not None and cancel.is_set() else "time_limit"
            results[s] = (st.xs, st.ys, st.openings, direct[s])
            continue
        W, H = int(st.xs[-1]), int(st.ys[-1])
        pin_x = {j: xmap[int(v)] for j, v in enumerate(st.xs) if int(v) in xmap and (j == len(st.xs) - 1 or
                                                                                  _is_stair_line(layout, s, v, "x"))}
        pin_y = {j: ymap[int(v)] for j, v in enumerate(st.ys) if int(v) in ymap and (j == len(st.ys) - 1 or
                                                                                  _is_stair_line(layout, s, v, "y"))}
        if keep_outline:
            pin_x[len(st.xs) - 1], pin_y[len(st.ys) - 1] = W, H
        if prog.storeys > 1 and s == stair_storey:
            # the stair rooms keep their size: moved, a stair room of the Structure rules' length
            # would come out too short for its stair, and the rooms beside it on the other storeys,
            # which follow its lines, would lose area the traverse of this storey never sees
            pin_x.update({j: int(v) for j, v in enumerate(st.xs) if j > 0 and _is_stair_line(layout, s, v, "x")})
            pin_y.update({j: int(v) for j, v in enumerate(st.ys) if j > 0 and _is_stair_line(layout, s, v, "y")})
        holes = _holes_before(st)
        ax = ay = None
        if area_tolerance is not None:
            before = scaled * 1e6
            ax = _RoomAreas(st.labels, "x", st.ys, before, area_tolerance, st.xs)
        nxs = _traverse(st.xs, st.layers, "x", holes, filler, max_shift, pin_x, t_mm + 1, ax)
        if area_tolerance is not None:
            ay = _RoomAreas(st.labels, "y", nxs, before, area_tolerance, st.ys)
        nys = _traverse(st.ys, st.layers, "y", holes, filler, max_shift, pin_y, t_mm + 1, ay)
        moved = _Storey(s, nxs, nys, st.labels, st.layers,
                        [_move_opening(op, st, nxs, nys) for op in st.openings], st.t_half)
        moved.openings = _slide_openings(moved, filler)
        pieces = _pieces(moved, filler)
        if sum(p.is_cut for p in pieces) > sum(p.is_cut for p in direct[s]) and not pin_x and not pin_y:
            results[s] = (st.xs, st.ys, st.openings, direct[s])
        else:
            results[s] = (nxs, nys, moved.openings, pieces)
        if s == stair_storey:
            for old, new in zip(st.xs, results[s][0]):
                xmap[int(old)] = int(new)
            for old, new in zip(st.ys, results[s][1]):
                ymap[int(old)] = int(new)
            xmap[W] = int(results[s][0][-1])
            ymap[H] = int(results[s][1][-1])
        if progress:
            progress((n_done + 1) / len(order), f"cast storey {s}")
    if sum(p.is_cut for s in range(prog.storeys) for p in results[s][3]) > cuts_direct:
        results = {s: (st.xs, st.ys, st.openings, direct[s]) for s, st in enumerate(storeys)}
        status = "direct_kept"
    # adjusted layout: every room rebuilt from its cells on the moved grid
    rooms = list(layout.rooms)
    outline = layout.outline_m
    shift = 0
    for s in range(prog.storeys):
        nxs, nys, _, _ = results[s]
        st = storeys[s]
        shift = max(shift, int(np.max(np.abs(nxs - st.xs))), int(np.max(np.abs(nys - st.ys))))
        if s == stair_storey:
            outline = (nxs[-1] / 1000.0, nys[-1] / 1000.0)
        from .layout import cells_to_rects
        for i in layout.storey_rooms(s):
            parts = cells_to_rects(st.labels == i, nxs / 1000.0, nys / 1000.0)
            r = rooms[i]
            rooms[i] = PlacedRoom(r.name, r.kind, r.storey, parts, r.target_m2)
    adjusted = replace(layout, outline_m=(float(outline[0]), float(outline[1])), rooms=tuple(rooms))
    pieces_opt = tuple(p for s in range(prog.storeys) for p in results[s][3])
    ops_opt = tuple(op for s in range(prog.storeys) for op in results[s][2])
    counts = np.zeros(len(filler.widths_mm), dtype=int)
    for p in pieces_opt:
        counts += np.array(p.fill.counts)
    counts = tuple(int(c) for c in counts)
    special = sum(2 * (1 if op.kind == "door" else 2) for op in ops_opt)
    free = None
    if keep_outline and optimize:
        free = cast_layout(layout, max_shift_m, False, True, time_limit_s, extra_doors, cancel, None,
                           area_tolerance).cuts_optimized
    return CastingResult(adjusted, tuple(p for ps in direct for p in ps), pieces_opt,
                         tuple(op for st in storeys for op in st.openings), ops_opt, int(cuts_direct),
                         int(sum(p.is_cut for p in pieces_opt)), counts, special, shift / 1000.0,
                         time.perf_counter() - t0, status, keep_outline, free)


def _is_stair_line(layout: Layout, storey: int, v_mm, axis: str) -> bool:
    for r in layout.rooms:
        if r.storey == storey and r.kind == "stair":
            x0, y0, x1, y1 = r.rect
            vals = (x0, x1) if axis == "x" else (y0, y1)
            if any(to_mm(c) == int(v_mm) for c in vals):
                return True
    return False


def _move_opening(op: Opening, st: _Storey, nxs, nys) -> Opening:
    """Carry an opening to the moved grid, keeping its relative position on its wall."""
    along = nxs if op.axis == "x" else nys
    across = int((nys if op.axis == "x" else nxs)[op.line])
    op = replace(op, line_mm=across)
    lo, hi = int(along[op.a]) + st.t_half, int(along[op.b]) - st.t_half
    room = max(1, op.hi_mm - op.lo_mm - op.width_mm)
    offset = lo + int(round((op.offset_mm - op.lo_mm) / room * max(0, hi - lo - op.width_mm)))
    if hi - lo < op.width_mm:
        return replace(op, lo_mm=lo, hi_mm=lo + op.width_mm, offset_mm=lo)
    return replace(op, lo_mm=lo, hi_mm=hi, offset_mm=offset)
