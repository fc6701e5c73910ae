"""Rectilinear room layouts on a rectangular outline (Liu et al. 2013, §4–§5).

A :class:`Layout` is the common currency of the Precast tool: every step (initial
partition, proxy optimization, regeneration, wall moves, swaps, casting) takes one and
returns a new one. Each room owns a tuple of disjoint axis-aligned rectangles
(``parts``); a room is usually one rectangle, but regeneration (§5.3) may leave it
L-shaped, exactly as the paper's gap and overlap merging does.

Choices the paper leaves open:

- **Walls** are the edges of the grid spanned by all room vertices (§5.3's grid) where the
  room on one side differs from the room on the other, or where the outline is. A *wall
  segment* runs between two consecutive junctions (vertices where another wall meets it),
  which is the paper's "connecting neighbouring room corners".
- **Two rooms connect** when they share a wall of at least ``door width + wall thickness``
  on the same storey: a door fits between the faces of the walls that end there. A pair of
  the program on different storeys connects through the stair and is not checked.
- Coordinates are metres; the casting step (§6) rounds them to whole millimetres.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Optional, Sequence

import numpy as np

from lib.model import Building, Level, Opening, Room, Stair, Void
from lib.model.layout import EPS_M, NO_ROOM, Layout, Rect


# ---- the grid of room vertices (§5.3) --------------------------------------------------

@dataclass(frozen=True)
class Grid:
    """Cells between all room vertices of one storey, each labelled with its room.

    ``labels[i, j]`` is the layout index of the room covering cell
    ``[xs[i], xs[i+1]] × [ys[j], ys[j+1]]`` (``NO_ROOM`` for a gap); ``overlap`` says
    whether some cell centre was covered twice (then the first cover is kept).
    """

    xs: np.ndarray
    ys: np.ndarray
    labels: np.ndarray
    overlap: bool = False

    @classmethod
    def of(cls, layout: Layout, storey: int, extra_xs=(), extra_ys=()) -> "Grid":
        idx = layout.storey_rooms(storey)
        W, H = layout.outline_m
        xs = grid_lines([0.0, W, *extra_xs, *(v for i in idx for p in layout.rooms[i].parts for v in (p[0], p[2]))])
        ys = grid_lines([0.0, H, *extra_ys, *(v for i in idx for p in layout.rooms[i].parts for v in (p[1], p[3]))])
        labels = np.full((len(xs) - 1, len(ys) - 1), NO_ROOM, dtype=int)
        overlap = False
        cx = 0.5 * (xs[:-1] + xs[1:])
        cy = 0.5 * (ys[:-1] + ys[1:])
        for i in idx:
            for p in layout.rooms[i].parts:
                mx = (cx > p[0]) & (cx < p[2])
                my = (cy > p[1]) & (cy < p[3])
                block = np.ix_(mx, my)
                cur = labels[block]
                if (cur != NO_ROOM).any():
                    overlap = True
                labels[block] = np.where(cur == NO_ROOM, i, cur)
        return cls(xs, ys, labels, overlap)

    def cell_areas(self) -> np.ndarray:
        return np.outer(np.diff(self.xs), np.diff(self.ys))

    def parts_of(self, label: int) -> tuple[Rect, ...]:
        return cells_to_rects(self.labels == label, self.xs, self.ys)


def grid_lines(values) -> np.ndarray:
    """Sorted distinct coordinates (m), closer than 1e-7 m counted once: the lines of a grid."""
    v = np.sort(np.asarray(values, dtype=float))
    keep = np.concatenate([[True], np.diff(v) > 1e-7])
    return v[keep]


def cells_to_rects(mask: np.ndarray, xs, ys) -> tuple[Rect, ...]:
    """Cover a boolean cell mask with few disjoint rectangles (greedy maximal strips).

    Runs along y in each grid column are merged with identical runs of the next columns,
    so a rectangle of cells always comes back as a single rectangle.
    """
    mask = mask.copy()
    nx, ny = mask.shape
    out = []
    for i in range(nx):
        j = 0
        while j < ny:
            if not mask[i, j]:
                j += 1
                continue
            j1 = j
            while j1 + 1 < ny and mask[i, j1 + 1]:
                j1 += 1
            i1 = i
            while i1 + 1 < nx and mask[i1 + 1, j:j1 + 1].all():
                i1 += 1
            mask[i:i1 + 1, j:j1 + 1] = False
            out.append((float(xs[i]), float(ys[j]), float(xs[i1 + 1]), float(ys[j1 + 1])))
            j = j1 + 1
    return tuple(out)


# ---- walls ------------------------------------------------------------------------------

@dataclass(frozen=True)
class WallSegment:
    """A straight wall between two junctions, on its centre line (metres).

    ``left``/``right`` are the layout indices of the rooms on either side (below/above for
    a horizontal wall, west/east for a vertical one); ``NO_ROOM`` is outside the outline.
    """

    storey: int
    x0: float
    y0: float
    x1: float
    y1: float
    left: int
    right: int

    @property
    def is_horizontal(self) -> bool:
        return abs(self.y1 - self.y0) < EPS_M

    @property
    def length_m(self) -> float:
        return abs(self.x1 - self.x0) + abs(self.y1 - self.y0)

    @property
    def is_exterior(self) -> bool:
        return self.left == NO_ROOM or self.right == NO_ROOM

    def to_dict(self) -> dict:
        return {"x0": round(self.x0, 6), "y0": round(self.y0, 6), "x1": round(self.x1, 6),
                "y1": round(self.y1, 6), "storey": self.storey}


def wall_edges(labels: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Boolean wall flags: ``V[i, j]`` on x=xs[i] over cell row j; ``H[i, j]`` on y=ys[j] over column i."""
    nx, ny = labels.shape
    pad = np.full((nx + 2, ny + 2), -2, dtype=int)
    pad[1:-1, 1:-1] = labels
    V = pad[:-1, 1:-1] != pad[1:, 1:-1]  # (nx+1, ny)
    H = pad[1:-1, :-1] != pad[1:-1, 1:]  # (nx, ny+1)
    return V, H


def wall_segments(layout: Layout, storey: int, grid: Optional[Grid] = None) -> list[WallSegment]:
    """Every wall segment of a storey, split at junctions (see the module notes)."""
    g = grid or Grid.of(layout, storey)
    V, H = wall_edges(g.labels)
    nx, ny = g.labels.shape

    def lab(i, j):
        return int(g.labels[i, j]) if 0 <= i < nx and 0 <= j < ny else NO_ROOM

    out = []
    # horizontal walls on y = ys[j]; junction at vertex i if a vertical wall touches it
    for j in range(ny + 1):
        i = 0
        while i < nx:
            if not H[i, j]:
                i += 1
                continue
            start = i
            key = (lab(i, j - 1), lab(i, j))
            while True:
                i += 1
                if i >= nx or not H[i, j]:
                    break
                touches = (j < ny and V[i, j]) or (j > 0 and V[i, j - 1])
                if touches or (lab(i, j - 1), lab(i, j)) != key:
                    break
            out.append(WallSegment(storey, float(g.xs[start]), float(g.ys[j]), float(g.xs[i]), float(g.ys[j]),
                                   key[0], key[1]))
    for i in range(nx + 1):
        j = 0
        while j < ny:
            if not V[i, j]:
                j += 1
                continue
            start = j
            key = (lab(i - 1, j), lab(i, j))
            while True:
                j += 1
                if j >= ny or not V[i, j]:
                    break
                touches = (i < nx and H[i, j]) or (i > 0 and H[i - 1, j])
                if touches or (lab(i - 1, j), lab(i, j)) != key:
                    break
            out.append(WallSegment(storey, float(g.xs[i]), float(g.ys[start]), float(g.xs[i]), float(g.ys[j]),
                                   key[0], key[1]))
    return out


def connection_length_m(layout: Layout, storey: int) -> dict[frozenset, float]:
    """Longest shared wall segment (m) of every pair of rooms that touch on a storey."""
    out: dict[frozenset, float] = {}
    for w in wall_segments(layout, storey):
        if w.is_exterior:
            continue
        key = frozenset((w.left, w.right))
        out[key] = max(out.get(key, 0.0), w.length_m)
    return out


def missing_adjacencies(layout: Layout) -> list[tuple[str, str]]:
    """Pairs of the program that share no wall long enough for a door (module notes)."""
    prog = layout.program
    need = prog.door_m[0] + prog.wall_thickness_m - 1e-6
    shared = {s: connection_length_m(layout, s) for s in range(prog.storeys)}
    out = []
    for a, b in prog.adjacency:
        ra, rb = layout.room(a), layout.room(b)
        if ra.storey != rb.storey:
            continue
        key = frozenset((layout.index(a), layout.index(b)))
        if shared[ra.storey].get(key, 0.0) < need:
            out.append((a, b))
    return out


@dataclass(frozen=True)
class AreaError:
    """One room's area against its target scaled to the outline (m², and the relative error)."""

    name: str
    storey: int
    area_m2: float
    target_m2: float
    scaled_target_m2: float

    @property
    def error(self) -> float:
        """Signed relative error ``(area − scaled target) / scaled target``."""
        return (self.area_m2 - self.scaled_target_m2) / self.scaled_target_m2

    def to_dict(self) -> dict:
        return {"name": self.name, "storey": self.storey, "area_m2": round(self.area_m2, 4),
                "target_m2": round(self.target_m2, 4), "scaled_target_m2": round(self.scaled_target_m2, 4),
                "error": round(self.error, 4)}


def scaled_targets_m2(layout: Layout, outline_m: Optional[tuple[float, float]] = None) -> np.ndarray:
    """Every room's target area scaled so that each storey's targets fill its outline (m²).

    A program's areas are proportions of the outline: rooms fill the whole rectangle, so
    when the targets sum to less (or more) than the outline the surplus is shared in
    proportion to the targets, never left to whichever room absorbs it most cheaply.

    Examples
    --------
    >>> from lib.model import PlacedRoom, Program, ProgramRoom
    >>> p = Program(rooms=(ProgramRoom("a", 30.0), ProgramRoom("b", 10.0)), outline_m=(10.0, 5.0))
    >>> lay = Layout(p, (10.0, 5.0), (PlacedRoom("a", "room", 0, ((0, 0, 7, 5),), 30.0),
    ...                                PlacedRoom("b", "room", 0, ((7, 0, 10, 5),), 10.0)))
    >>> scaled_targets_m2(lay).tolist()
    [37.5, 12.5]
    """
    W, H = outline_m or layout.outline_m
    targets = np.array([r.target_m2 for r in layout.rooms], dtype=float)
    out = targets.copy()
    for s in range(layout.program.storeys):
        idx = layout.storey_rooms(s)
        total = targets[idx].sum()
        if idx and total > 0:
            out[idx] = targets[idx] * (W * H / total)
    return out


def area_errors(layout: Layout) -> tuple[AreaError, ...]:
    """Each room's area against its scaled target (:func:`scaled_targets_m2`), in room order."""
    scaled = scaled_targets_m2(layout)
    return tuple(AreaError(r.name, r.storey, r.area_m2, r.target_m2, float(scaled[i]))
                 for i, r in enumerate(layout.rooms))


def area_error_mean_and_worst(errors: Sequence[AreaError]) -> tuple[float, Optional[AreaError]]:
    """The mean of the rooms' relative area errors ``|error|`` and the room whose ``|error|`` is largest.

    Where the Precast tab, its command line (``area_error_mean``, ``area_error_max``), the
    class checks, the weight sweeps and the benchmarks take these two numbers from. Of equal
    worst rooms the first is returned; no rooms give ``(0.0, None)``.

    Examples
    --------
    >>> errs = (AreaError("a", 0, 11.0, 10.0, 10.0), AreaError("b", 0, 9.5, 10.0, 10.0),
    ...         AreaError("c", 0, 8.0, 10.0, 10.0))
    >>> mean, worst = area_error_mean_and_worst(errs)
    >>> round(mean, 4), worst.name, round(abs(worst.error), 4)
    (0.1167, 'c', 0.2)
    """
    if not errors:
        return 0.0, None
    return float(np.mean([abs(e.error) for e in errors])), max(errors, key=lambda e: abs(e.error))


# ---- to the Structure tool -------------------------------------------------------------

def layout_to_building(layout: Layout, storey_height_m: float = 3.0, name: str = "", openings=()) -> Building:
    """The layout as a :class:`lib.model.Building`: rooms become rooms, the outline the boundary.

    An L-shaped room becomes one ``Room`` per rectangle (ids ``name``, ``name_2``, …, all
    with the room's name), because the Building model holds rectangles only. Stair rooms
    also hold a straight stair running along their longer side (:func:`stair_in_room`), on
    every storey but the top one, where the flight from below arrives, with the void its
    head-room needs in the floor above (as the Structure rules would add it). ``openings`` (from a
    :class:`~lib.solvers.precast.casting.CastingResult`) become openings of the level: those
    on the outline are hosted by the boundary, an inner door by the side of a rectangle of
    one of its two rooms that holds the whole door.

    Examples
    --------
    >>> from lib.model import PlacedRoom, Program, ProgramRoom
    >>> p = Program(rooms=(ProgramRoom("a", 6.0), ProgramRoom("b", 6.0)), outline_m=(4.0, 3.0))
    >>> lay = Layout(p, (4.0, 3.0), (PlacedRoom("a", "room", 0, ((0, 0, 2, 3),), 6.0),
    ...                              PlacedRoom("b", "room", 0, ((2, 0, 4, 3),), 6.0)))
    >>> [r.rect for r in layout_to_building(lay).levels[0].rooms]
    [(0.0, 0.0, 2.0, 3.0), (2.0, 0.0, 4.0, 3.0)]
    """
    W, H = layout.outline_m
    levels = []
    used: set[str] = set()

    def fresh(base: str) -> str:
        base = base if base != "boundary" else "room_boundary"
        cand, n = base, 1
        while cand in used:
            n += 1
            cand = f"{base}_{n}"
        used.add(cand)
        return cand

    voids_above: dict[int, list] = {}
    for s in range(layout.program.storeys):
        lid = fresh(f"L{s}")
        rooms, stairs = [], []
        part_ids: dict[str, list] = {}
        for i in layout.storey_rooms(s):
            r = layout.rooms[i]
            for p in r.parts:
                rooms.append(Room(fresh(f"{r.name}" if s == 0 else f"{r.name}@{s}"),
                                  tuple(float(v) for v in p), r.name))
                part_ids.setdefault(r.name, []).append(rooms[-1])
            if r.kind == "stair" and s + 1 < layout.program.storeys:
                # the stair room of the top storey is where the flight below arrives: it is a
                # void over that stair (the Structure rules add it), not a stair of its own
                rect, direction = stair_in_room(r.rect, storey_height_m)
                stairs.append(Stair(fresh(f"stair_{r.name}@{s}"), rect, direction))
                from lib.solvers.structural.rules import headroom_rect
                need = headroom_rect(stairs[-1], storey_height_m)
                if need[2] - need[0] > EPS_M and need[3] - need[1] > EPS_M:
                    voids_above.setdefault(s + 1, []).append(Void(fresh(f"{stairs[-1].id}_void"), need))
        ops = []
        for op in openings:
            if op.storey != s:
                continue
            is_door = op.kind == "door"
            height = layout.program.door_m[1] if is_door else layout.program.window_m[1]
            sill = 0.0 if is_door else min(0.9, max(0.0, storey_height_m - height - 0.3))
            if sill + height > storey_height_m:
                continue
            found = _opening_host(op, part_ids)
            if found is None:
                continue   # an inner door straddling two rectangles of an L-shaped room
            host, side, offset = found
            ops.append(Opening(fresh(f"{op.kind}_{'_'.join(op.rooms)}@{s}"), op.kind, host, side,
                               max(0.0, offset), op.width_mm / 1000.0, height, sill))
        levels.append(Level(lid, storey_height_m, (0.0, 0.0, float(W), float(H)), rooms=tuple(rooms),
                            stairs=tuple(stairs), voids=tuple(voids_above.get(s, ())), openings=tuple(ops)))
    return Building(tuple(levels), name=name or layout.program.name).validated()


def stair_in_room(rect: Rect, storey_height_m: float = 3.0) -> tuple[Rect, str]:
    """The straight stair a stair room holds, sized as the Structure rules want it (Steiner et al. 2016, §3.2).

    The stair runs along the room's longer side from its south or west end, against its
    west or south wall. Its width is the room's shorter side up to 1.5 m (the widest stair
    the rules allow); a wider room keeps at least 0.85 m beside it (parallel walls 0.8 m
    apart, plus the rules' 0.05 m snap) or the stair would be snapped onto the far wall.
    Its run is the least the rules accept (both panels at the constant slope and a landing
    as deep as the stair is wide, rounded up to 0.05 m), or the whole room where less than
    0.85 m would be left. A room shorter than that run holds a stair as long as the room:
    the rules will lengthen it (:func:`lib.solvers.precast.handover.structure_issues` says so).

    Parameters
    ----------
    rect : (x0, y0, x1, y1)
        The stair room (m).
    storey_height_m : float
        Floor to floor (m).

    Returns
    -------
    (rect, direction)
        The stair's rectangle (m) and its direction, ``"+y"`` or ``"+x"``.

    Examples
    --------
    >>> stair_in_room((0.0, 0.0, 2.9, 8.0), 3.0)     # 1.5 m wide, a run of 4.8 + 1.5 m
    ((0.0, 0.0, 1.5, 6.3), '+y')
    >>> stair_in_room((0.0, 0.0, 2.9, 7.0), 3.0)     # 0.7 m would be left: the whole room's length
    ((0.0, 0.0, 1.5, 7.0), '+y')
    >>> stair_in_room((0.0, 0.0, 3.0, 1.2), 3.0)     # narrow and too short: the whole room
    ((0.0, 0.0, 3.0, 1.2), '+x')
    """
    from lib.solvers.structural.rules import RuleParams
    p = RuleParams()
    x0, y0, x1, y1 = (float(v) for v in rect)
    along_y = (y1 - y0) >= (x1 - x0)
    short, length = ((x1 - x0), (y1 - y0)) if along_y else ((y1 - y0), (x1 - x0))
    gap = p.min_distance_m + p.snap_m
    width = short if short <= p.max_stair_width_m + 1e-9 else min(p.max_stair_width_m, short - gap)
    if width < gap - 1e-9:          # no width both fits and keeps its distance: the whole room
        width = short
    need = math.ceil((storey_height_m / p.slope + width) / p.snap_m - 1e-9) * p.snap_m
    run = need if length - need >= gap - 1e-9 else length
    width, run = round(width, 6), round(run, 6)
    if along_y:
        return (x0, y0, round(x0 + width, 6), round(y0 + run, 6)), "+y"
    return (x0, y0, round(x0 + run, 6), round(y0 + width, 6)), "+x"


def _opening_host(op, part_ids: dict) -> Optional[tuple[str, str, float]]:
    """(host id, side, offset m) of a casting opening in the Building model."""
    lo, hi, c = op.offset_mm / 1000.0, (op.offset_mm + op.width_mm) / 1000.0, op.line_mm / 1000.0
    if len(op.rooms) == 1:       # on the outline
        if op.axis == "x":
            return "boundary", ("south" if op.line == 0 else "north"), lo
        return "boundary", ("west" if op.line == 0 else "east"), lo
    for name in op.rooms:
        for room in part_ids.get(name, ()):
            x0, y0, x1, y1 = room.rect
            a0, a1, near, far = (x0, x1, y0, y1) if op.axis == "x" else (y0, y1, x0, x1)
            if not (a0 - 1e-9 <= lo and hi <= a1 + 1e-9):
                continue
            names = ("south", "north") if op.axis == "x" else ("west", "east")
            if abs(near - c) < 1e-6:
                return room.id, names[0], lo - a0
            if abs(far - c) < 1e-6:
                return room.id, names[1], lo - a0
    return None
