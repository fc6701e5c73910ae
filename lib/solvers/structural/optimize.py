"""Column merging and layout optimization (Steiner et al. 2016, §5), per floor or globally.

Column merging minimises obj = Σ_b g(|p(c'_i) − p(c'_j)|), g(x) = x^0.9 (eq. 11), under the
constraints (12)–(19): fixed columns stay put, a beam's two columns keep their common
coordinate and their order, real beams are at most 8 m long, and every element stays
feasible. Because every beam is axis-aligned, constraints (13) and (15) tie all columns of a
straight chain of beams to one coordinate: the free variables are the positions of the
*lines* of the grid (a vertical chain's x, a horizontal chain's y), and a line is fixed when
it holds a wall beam or a fixed column (eq. 12). The order constraints (14), (16) and the
length limit (17) are linear in those positions, so the feasible set without (18)–(19) is a
polytope, and a concave objective such as eq. (11) attains its minimum over a polytope at a
vertex: where lines have moved onto their neighbours and the columns between them merged,
or where a real beam has reached the 8 m limit of eq. (17).
Instead of a gradient method started from the stabilized grid (the paper's fmincon with
central differences, 45 s to minutes), the optimizer therefore walks over those vertices
directly: it moves one free line onto the nearest line it is connected to (or as far towards
it as eq. (17) allows), merges into fixed lines (walls) first, as the paper's merge order
C_VR → C_FR → C_VW → C_FW prefers the most restrictive element, then merges of free lines,
then slides, each in the order of the largest decrease of eq. (11); it re-nodes the grid (the merged column keeps the most
restrictive kind, C_VR → C_FR → C_VW → C_FW; coinciding beams keep the wall, B_R → B_W),
recomputes loads and capacities with the merged element as representative, and keeps the
move when every element is still feasible (18)–(19), no real column was added and either the
number of columns went down or it stayed and eq. (11) decreased: a descent on (columns,
objective), which ends. It stops when no move helps or at the time limit.

One move goes beyond the paper's: a line made only of beams that §4.3's splits or the
stabilization added may be dropped altogether, with the free columns on it, or one piece of
such a beam between two crossings (the two rectangles beside it join into one), when no
beam is left dangling and every element stays feasible. Merging cannot do this when a line ends on a
fixed column it does not need (a door jamb, say); on the look-alikes it takes the added real
columns from 5 to 2 on building A (Table 1's count) and from 18 to 6 on building B (measured before splits avoided openings). Walls,
lintels and the beams of voids, stairs and the floor above are never dropped.

Layout optimization (eq. 20) moves the remaining free lines so that the beams on the two
sides of each variable column have equal lengths. With the topology fixed, eq. (20) is a
sum of absolute values of linear expressions of the line positions, so it is solved exactly
as a linear program (scipy's HiGHS) under the linear constraints (13)–(17), with beams kept
at least min(0.8 m, their length) long so that no new merge or crossing appears. The load
constraints (18)–(19) are then checked with the load model on the segment from the merged
layout to the LP optimum; the farthest feasible point found by bisection is kept.

Stable, or the plan as it was and why (beyond the paper). The per-floor chain stops at the
first level that neither the rounds of the stabilization nor any regular bay grid within the
budget (``stabilize.search_bay_grids``; at most one added column per 6 m² of floor) make
stable. Then nothing is added: the result holds the initial grids, names the elements that
stay overloaded (``limits``, ``reason``), says what was tried ("no grid of up to 37 added
columns carries it (tried 75 bay grids and 2 rounds …)") and what would carry them
(``needed``: C_wall, C_concentrate, or C_col per level). A first estimate comes from the
loads (eqs. 6–7 and §4.5 solved for the constant, rounded up to two figures), raised by what
a floor below then needs until the optimization with it is stable (``needed_checked``); then
each value is bisected down over the values of two significant figures to the least one at
which the same per-floor search is stable (:func:`_least_needed`), and the reason names the
value below it that fails. The bisection may use half the time left; cut short, the reason
says a lower value may do. Hundreds of columns are never a result.

Global mode (beyond the paper). Per-floor optimization fixes each floor's columns before the
floor below is seen, though a column carried down costs nothing where the floor below needs
one anyway, and a heavy column upstairs can overload the fixed column under it, which no
column added downstairs relieves. The global mode keeps, for every floor, a few alternatives
(the merged grid, stable grids met on the way to it down to the stabilized one, and the
floor optimized as if its columns had half their capacity: more, lighter columns) and
searches the combinations floor by floor (a beam search of width ``beam_width``) for the
fewest added real columns over all floors, then real beams, then wall columns; the
per-floor result is compared at the end and kept when it is as good, so the global result
is never worse.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, replace
from typing import Callable, Optional

import numpy as np

from lib.model import Building

from .analysis import LevelResult, analyze_building, level_c_col
from .grid import (BEAM_REAL, BEAM_WALL, Grid, GridSpec, Net, Pin, Segment, base_interior_walls, build_grid,
                   grid_from_net, grid_spec, join_collinear, node_segments)
from .loads import LevelAnalysis, analyze_grid, carried_loads
from .metrics import added_elements, added_members
from .rules import consistency_check
from .stabilize import added_cost, describe_limits, limits, search_bay_grids, stabilize_grid

_EPS = 1e-6
EXPONENT = 0.9


def g(x: np.ndarray | float):
    """The concave merge penalty g(x) = x^0.9 of eq. (11) (x in m).

    Examples
    --------
    >>> float(g(1.0)), round(float(g(2.0)), 6), float(g(0.0))
    (1.0, 1.866066, 0.0)
    """
    return np.power(np.abs(x), EXPONENT)


def merge_objective(grid: Grid) -> float:
    """obj(C, B) = Σ_b g(l(b)) of eq. (11), in m^0.9."""
    return float(sum(g(b.length_m) for b in grid.beams))


def merge_objective_gradient(grid: Grid) -> np.ndarray:
    """∂obj/∂(x_c, y_c) of eq. (11) for every column, shape (n_columns, 2).

    For a beam of length l = |p_j − p_i| along one axis, ∂g/∂p_j = 0.9 l^-0.1 sign(p_j − p_i);
    zero-length beams (merged columns) contribute nothing.
    """
    out = np.zeros((len(grid.columns), 2))
    for b in grid.beams:
        l = b.length_m
        if l <= _EPS:
            continue
        d = EXPONENT * l ** (EXPONENT - 1.0)
        axis = 0 if b.is_horizontal else 1
        out[b.j, axis] += d
        out[b.i, axis] -= d
    return out


# ---------------------------------------------------------------------------------------
# lines of a grid
# ---------------------------------------------------------------------------------------
@dataclass
class _Lines:
    of_node: list          # per axis: line index of every node (axis 0: vertical line -> x)
    fixed: list
    coord: list
    members: list


def grid_lines(grid: Grid) -> _Lines:
    """Vertical (x) and horizontal (y) lines: chains of collinear beams and their freedom."""
    n = len(grid.columns)
    of_node, fixed, coord, members = [], [], [], []
    for axis in (0, 1):             # 0: vertical lines share x (joined by vertical beams)
        parent = list(range(n))

        def find(a):
            while parent[a] != a:
                parent[a] = parent[parent[a]]
                a = parent[a]
            return a
        wall_nodes = set()
        for b in grid.beams:
            vertical = not b.is_horizontal
            if vertical == (axis == 0):
                ra, rb = find(b.i), find(b.j)
                if ra != rb:
                    parent[ra] = rb
                if b.kind == BEAM_WALL:
                    wall_nodes.add(b.i)
        roots = {}
        node_line = []
        for v in range(n):
            r = find(v)
            if r not in roots:
                roots[r] = len(roots)
            node_line.append(roots[r])
        m = len(roots)
        fx = [False] * m
        mem = [[] for _ in range(m)]
        for v in range(n):
            mem[node_line[v]].append(v)
        for v in wall_nodes:
            fx[node_line[v]] = True
        for v, c in enumerate(grid.columns):
            if c.is_fixed:
                fx[node_line[v]] = True
        for L in range(m):
            if len(mem[L]) == 1:
                fx[L] = True
        co = [(grid.columns[mem[L][0]].x if axis == 0 else grid.columns[mem[L][0]].y) for L in range(m)]
        of_node.append(node_line)
        fixed.append(fx)
        coord.append(co)
        members.append(mem)
    return _Lines(of_node, fixed, coord, members)


def _rebuild(grid: Grid, spec: GridSpec, xs, ys) -> Grid:
    """The grid with columns moved to (xs, ys), re-noded so coinciding elements merge."""
    segs = [Segment(xs[b.i], ys[b.i], xs[b.j], ys[b.j], b.kind, b.origin) for b in grid.beams
            if abs(xs[b.i] - xs[b.j]) + abs(ys[b.i] - ys[b.j]) > _EPS]
    pins = [Pin(xs[k], ys[k], c.origin, c.initial_load_kN) for k, c in enumerate(grid.columns) if c.origin != "grid"]
    net = node_segments(segs, pins)
    return grid_from_net(net, spec)


def _n_real(grid: Grid) -> int:
    return sum(not c.is_wall for c in grid.columns)


@dataclass(frozen=True)
class MergeResult:
    grid: Grid
    analysis: LevelAnalysis
    moves: int
    tried: int
    objective_before: float
    objective_after: float
    stopped: str
    trail: tuple = ()          # the stable grids from the start to ``grid``, one per move


def merge_columns(grid: Grid, spec: GridSpec, materials, C_col_kN=None, deadline: float = math.inf,
                  cancel=None, max_span_m: float = 8.0, beam_width: int = 3, branching: int = 2) -> MergeResult:
    """Merge columns by moving free lines onto their neighbours (§5, eqs. 11–19).

    A greedy descent ends in the first local minimum (a line merged onto a door jamb can
    block a better merge), so the descent is a beam search: from each of the ``beam_width``
    best grids so far, the first ``branching`` acceptable moves of each class (merges into
    fixed lines, merges of free lines, slides to the span limit, dropped lines, dropped beam
    pieces) are taken, and the best ``beam_width`` of the results, by fewest real columns,
    then eq. (11), go on. ``beam_width = branching = 1`` is a plain greedy descent.

    Parameters
    ----------
    grid : Grid
        A stable grid (the stabilized one).
    spec : GridSpec
    materials : Materials
    C_col_kN : float, optional
        Real column capacity (kN).
    deadline : float
        ``time.perf_counter()`` value after which no new move is tried.
    cancel : threading.Event, optional
    max_span_m : float
        Longest real beam (m), eq. (17).
    beam_width, branching : int
        Width of the beam search and moves taken from each grid.
    """
    analysis = analyze_grid(grid, materials, C_col_kN, max_span_m)
    obj0 = merge_objective(grid)
    start = (_rank(grid), grid, analysis, (grid,))
    beam = [start]
    best = start
    seen = {_signature(grid)}
    moves = tried = 0
    stopped = "converged"
    while beam and stopped == "converged":
        pool = []
        for _, g0, _, trail in beam:
            lines = grid_lines(g0)
            taken = {0: 0, 1: 0, 2: 0, 3: 0, 4: 0}
            for rank, delta, axis, L, target in _candidates(g0, lines, max_span_m):
                if taken[rank] >= branching:
                    continue
                if time.perf_counter() > deadline:
                    stopped = "time limit"
                    break
                if cancel is not None and cancel.is_set():
                    stopped = "cancelled"
                    break
                tried += 1
                new = _move(g0, spec, lines, axis, L, target)
                if new is None or not _improves(g0, new, slide=rank == 2):
                    continue
                sig = _signature(new)
                if sig in seen:
                    continue
                seen.add(sig)
                a = analyze_grid(new, materials, C_col_kN, max_span_m)
                if not a.feasible:
                    continue
                pool.append((_rank(new), new, a, trail + (new,)))
                taken[rank] += 1
                if min(taken.values()) >= branching:
                    break
            if stopped != "converged":
                break
        if not pool:
            break
        moves += 1
        pool.sort(key=lambda item: item[0])
        beam = pool[:beam_width]
        if beam[0][0] < best[0]:
            best = beam[0]
    _, grid, analysis, trail = best
    return MergeResult(grid, analysis, moves, tried, obj0, merge_objective(grid), stopped, trail)


def _rank(grid: Grid):
    return (_n_real(grid), round(merge_objective(grid), 9))


def _signature(grid: Grid) -> bytes:
    """Identity of a grid's geometry: its beams (hence its columns), in a fixed order."""
    seg = np.round(np.array([(b.x0, b.y0, b.x1, b.y1) for b in grid.beams]), 5).reshape(-1, 4)
    return seg[np.lexsort(seg.T[::-1])].tobytes()


def _improves(old: Grid, new: Grid, slide: bool = False) -> bool:
    """Whether a move may be taken: it never adds a real column (§5) and it removes one, or a
    column, or (at equal counts) lowers eq. (11); a slide to the span limit may also keep the
    counts and raise eq. (11), as the step that makes a later merge possible (the beam search
    never revisits a grid, so this cannot cycle)."""
    if new.diagnostics:
        return False
    nr_old, nr_new = _n_real(old), _n_real(new)
    if nr_new != nr_old:
        return nr_new < nr_old
    if len(new.columns) != len(old.columns):
        return len(new.columns) < len(old.columns)
    return slide or merge_objective(new) < merge_objective(old) - 1e-9


DROPPABLE = ("stabilize", "split")     # beams added by §4.3's splits and §5's stabilization


def _without_bare_nodes(net: Net) -> Net:
    """Drop nodes no edge touches any more (unless pinned: those stay, and are rejected later)."""
    used = {v for a, b, _, _ in net.edges for v in (a, b)} | set(net.pins)
    keep = [k for k in range(len(net.xs)) if k in used]
    remap = {old: new for new, old in enumerate(keep)}
    return Net([net.xs[k] for k in keep], [net.ys[k] for k in keep],
                [(remap[a], remap[b], kind, o) for a, b, kind, o in net.edges],
                {remap[k]: p for k, p in net.pins.items()}, [net.node_origin[k] for k in keep])


def _drop(grid: Grid, spec: GridSpec, lines: "_Lines", axis: int, L: int) -> Optional[Grid]:
    """The grid without the beams along one line (``axis`` −1: without beam ``L`` only);
    None if a beam would be left dangling."""
    if axis < 0:
        gone = {L}
    else:
        gone = {k for k, b in enumerate(grid.beams)
                if (not b.is_horizontal) == (axis == 0) and lines.of_node[axis][b.i] == L}
    # removing beams creates no crossing: the remaining edges are already noded, and only
    # the bare collinear joints they leave need joining (much cheaper than re-noding)
    pins = {k: Pin(c.x, c.y, c.origin, c.initial_load_kN) for k, c in enumerate(grid.columns) if c.origin != "grid"}
    net = Net([c.x for c in grid.columns], [c.y for c in grid.columns],
               [(b.i, b.j, b.kind, b.origin) for k, b in enumerate(grid.beams) if k not in gone], pins,
               [""] * len(grid.columns))
    net = join_collinear(_without_bare_nodes(net))
    new = grid_from_net(net, spec)
    degree = [0] * len(new.columns)
    for b in new.beams:
        degree[b.i] += 1
        degree[b.j] += 1
    if any(d < 2 for d in degree) or new.diagnostics:
        return None
    return new


def _move(grid: Grid, spec: GridSpec, lines: "_Lines", axis: int, L: int, target: Optional[float]) -> Optional[Grid]:
    """The grid with one line moved (or dropped when ``target`` is None); None if that would
    create a new crossing (eqs. 14, 16) or leave a beam dangling."""
    if target is None:
        return _drop(grid, spec, lines, axis, L)
    xs = [c.x for c in grid.columns]
    ys = [c.y for c in grid.columns]
    for v in lines.members[axis][L]:
        if axis == 0:
            xs[v] = target
        else:
            ys[v] = target
    new = _rebuild(grid, spec, xs, ys)
    moved = {(round(x, 6), round(y, 6)) for x, y in zip(xs, ys)}
    if any((round(c.x, 6), round(c.y, 6)) not in moved for c in new.columns):
        return None
    return new


def _candidates(grid: Grid, lines: "_Lines", max_span_m: float):
    """Moves of free lines: (class, Δ eq. 11, axis, line, target), best first."""
    xs = [c.x for c in grid.columns]
    ys = [c.y for c in grid.columns]
    cand = []
    for axis in (0, 1):
        perp_edges: dict = {}
        for b in grid.beams:
            if b.is_horizontal == (axis == 0):
                perp_edges.setdefault(b.i, []).append((b.j, b.length_m, b.kind))
                perp_edges.setdefault(b.j, []).append((b.i, b.length_m, b.kind))
        pos = xs if axis == 0 else ys
        for L, mem in enumerate(lines.members[axis]):
            if lines.fixed[axis][L]:
                continue
            here = lines.coord[axis][L]
            others = [(pos[w], l, kind, lines.fixed[axis][lines.of_node[axis][w]])
                      for v in mem for w, l, kind in perp_edges.get(v, ())]
            ups = [p for p, _, _, _ in others if p > here + _EPS]
            downs = [p for p, _, _, _ in others if p < here - _EPS]
            for near, sign in ((min(ups) if ups else None, 1.0), (max(downs) if downs else None, -1.0)):
                if near is None:
                    continue
                onto_fixed = any(fx and abs(p - near) < _EPS for p, _, _, fx in others)
                targets = [(near, 0 if onto_fixed else 1)]
                # a vertex where a growing real beam reaches the span limit (eq. 17)
                growing = [p for p, _, kind, _ in others if kind == BEAM_REAL and (p - here) * sign < 0]
                if growing:
                    stop = here + sign * max(0.0, max_span_m - max(abs(here - p) for p in growing))
                    if abs(stop - here) > 1e-3 and (near - stop) * sign > 1e-3:
                        targets.append((round(stop, 6), 2))
                for target, rank in targets:
                    delta = sum(float(g(abs(p - target)) - g(l)) for p, l, _, _ in others)
                    cand.append((rank, delta, axis, L, target))
    # a line of added beams may also go altogether (its free columns with it)
    along: dict = {}
    for k, b in enumerate(grid.beams):
        axis = 1 if b.is_horizontal else 0
        along.setdefault((axis, lines.of_node[axis][b.i]), []).append(k)
    for (axis, L), ks in along.items():
        if all(grid.beams[k].kind == BEAM_REAL and grid.beams[k].origin in DROPPABLE for k in ks):
            cand.append((3, -sum(float(g(grid.beams[k].length_m)) for k in ks), axis, L, None))
    # … or one piece of such a beam between two crossings (the two slabs beside it join):
    # only where each end keeps two collinear beams or three or more, else a slab would
    # lose its rectangle or a beam would dangle
    dirs: list = [set() for _ in grid.columns]
    for b in grid.beams:
        dirs[b.i].add(0 if b.is_horizontal else 1)
        dirs[b.j].add(2 if b.is_horizontal else 3)
    for k, b in enumerate(grid.beams):
        if b.kind == BEAM_REAL and b.origin in DROPPABLE:
            ok = True
            for end, d in ((b.i, 0 if b.is_horizontal else 1), (b.j, 2 if b.is_horizontal else 3)):
                rest = dirs[end] - {d}
                if len(rest) < 2 or (len(rest) == 2 and sorted(rest) not in ([0, 2], [1, 3])):
                    ok = False
            if ok:
                cand.append((4, -float(g(b.length_m)), -1, k, None))
    # merges into fixed lines (walls) first, then merges of free lines, then slides to the
    # span limit, then dropped lines; within each class the largest decrease of eq. (11) first
    cand.sort(key=lambda c: (c[0], c[1]))
    return cand


def layout_objective(grid: Grid) -> float:
    """Eq. (20): Σ over variable columns of |l − l̄| of the beams at the column, per axis (m)."""
    total = 0.0
    east: dict = {}
    north: dict = {}
    for b in grid.beams:
        (east if b.is_horizontal else north)[b.i] = b.length_m
    west = {b.j: b.length_m for b in grid.beams if b.is_horizontal}
    south = {b.j: b.length_m for b in grid.beams if not b.is_horizontal}
    for k, c in enumerate(grid.columns):
        if c.is_fixed:
            continue
        for a, bb in ((east, west), (north, south)):
            if k in a and k in bb:
                total += abs(a[k] - bb[k])
    return total


def layout_columns(grid: Grid, spec: GridSpec, materials, C_col_kN=None, min_gap_m: float = 0.8,
                   max_span_m: float = 8.0, deadline: float = math.inf) -> tuple[Grid, LevelAnalysis, str]:
    """Even out the beams around variable columns (eq. 20) under eqs. (12)–(19).

    Parameters
    ----------
    grid : Grid
        A stable (merged) grid.
    spec : GridSpec
    materials : Materials
    C_col_kN : float, optional
        Real column capacity (kN).
    min_gap_m : float
        Beams keep at least min(this, their length) (m), so no column merges or crosses.
    max_span_m : float
        Longest real beam (m), eq. (17).
    deadline : float
        ``time.perf_counter()`` value after which the bisection stops.

    Returns
    -------
    (Grid, LevelAnalysis, str)
        The laid-out grid, its analysis and what happened: ``"optimal"`` (the LP optimum is
        feasible), a partial move towards it, or why the merged layout was kept.

    Notes
    -----
    For a free column with neighbours p₋ and p₊ along an axis, eq. (20)'s two terms are
    |l₊ − l̄| + |l₋ − l̄| = |p₊ + p₋ − 2p|, linear inside the absolute value; with slack
    variables s ≥ ±(…) the problem is the LP min Σ s under the linear constraints.
    """
    from scipy.optimize import linprog
    analysis = analyze_grid(grid, materials, C_col_kN, max_span_m)
    lines = grid_lines(grid)
    var = {}
    for axis in (0, 1):
        for L, fx in enumerate(lines.fixed[axis]):
            if not fx:
                var[(axis, L)] = len(var)
    if not var:
        return grid, analysis, "no free columns"
    nv = len(var)
    u0 = np.zeros(nv)
    for (axis, L), k in var.items():
        u0[k] = lines.coord[axis][L]

    def expr(axis, node):
        """(coefficient dict, constant) of a node's coordinate along ``axis``."""
        L = lines.of_node[axis][node]
        if (axis, L) in var:
            return {var[(axis, L)]: 1.0}, 0.0
        return {}, lines.coord[axis][L]

    A_ub, b_ub, terms = [], [], []
    east, west, north, south = {}, {}, {}, {}
    for b in grid.beams:
        axis = 0 if b.is_horizontal else 1
        (ci, ki), (cj, kj) = expr(axis, b.i), expr(axis, b.j)
        if not ci and not cj:
            continue
        row = {}
        for k, v in cj.items():
            row[k] = row.get(k, 0.0) + v
        for k, v in ci.items():
            row[k] = row.get(k, 0.0) - v
        const = kj - ki
        m = min(min_gap_m, b.length_m)
        # p_j - p_i >= m  ->  -(row) <= const - m
        A_ub.append({k: -v for k, v in row.items()})
        b_ub.append(const - m)
        if b.kind == BEAM_REAL:
            A_ub.append(row)
            b_ub.append(max_span_m - const)
        if b.is_horizontal:
            east[b.i], west[b.j] = b.j, b.i
        else:
            north[b.i], south[b.j] = b.j, b.i
    for k, c in enumerate(grid.columns):
        if c.is_fixed:
            continue
        for axis, a, bb in ((0, east, west), (1, north, south)):
            if k in a and k in bb:
                # l_+ - l_- = p_next + p_prev - 2 p_k
                row, const = {}, 0.0
                for node, w in ((a[k], 1.0), (bb[k], 1.0), (k, -2.0)):
                    co, cc = expr(axis, node)
                    for kk, v in co.items():
                        row[kk] = row.get(kk, 0.0) + w * v
                    const += w * cc
                if any(abs(v) > 0 for v in row.values()):
                    terms.append((row, const))
    if not terms:
        return grid, analysis, "nothing to even out"
    nt = len(terms)
    n = nv + nt
    rows, rhs = [], []
    for r, b in zip(A_ub, b_ub):
        vec = np.zeros(n)
        for k, v in r.items():
            vec[k] += v
        rows.append(vec)
        rhs.append(b)
    for t, (r, const) in enumerate(terms):
        # |r·u + const| <= s_t
        for sign in (1.0, -1.0):
            vec = np.zeros(n)
            for k, v in r.items():
                vec[k] += sign * v
            vec[nv + t] = -1.0
            rows.append(vec)
            rhs.append(-sign * const)
    c = np.concatenate([np.zeros(nv), np.ones(nt)])
    res = linprog(c, A_ub=np.array(rows), b_ub=np.array(rhs), bounds=[(None, None)] * nv + [(0, None)] * nt,
                  method="highs")
    if res.status != 0:
        return grid, analysis, f"layout LP {res.message.lower()}"
    u_star = res.x[:nv]
    xs0 = np.array([cc.x for cc in grid.columns])
    ys0 = np.array([cc.y for cc in grid.columns])

    def at(t):
        u = u0 + t * (u_star - u0)
        xs, ys = xs0.copy(), ys0.copy()
        for (axis, L), k in var.items():
            for v in lines.members[axis][L]:
                (xs if axis == 0 else ys)[v] = round(float(u[k]), 6)
        new = _rebuild(grid, spec, xs.tolist(), ys.tolist())
        if new.diagnostics or len(new.columns) != len(grid.columns):
            return None
        a = analyze_grid(new, materials, C_col_kN, max_span_m)
        return (new, a) if a.feasible else None

    best = at(1.0)
    if best is not None:
        return best[0], best[1], "optimal"
    lo, hi, found = 0.0, 1.0, None
    for _ in range(8):
        if time.perf_counter() > deadline:
            break
        mid = (lo + hi) / 2
        r = at(mid)
        if r is None:
            hi = mid
        else:
            lo, found = mid, r
    if found is None:
        return grid, analysis, "kept the merged layout (every move made an element infeasible)"
    return found[0], found[1], f"moved {lo:.0%} of the way to the LP optimum before a load limit"


# ---------------------------------------------------------------------------------------
# one level, one building
# ---------------------------------------------------------------------------------------
def optimize_level(spec: GridSpec, materials, C_col_kN=None, deadline: float = math.inf, cancel=None,
                   merge: bool = True, max_span_m: float = 8.0,
                   progress: Optional[Callable[[float, str], None]] = None,
                   want_trail: bool = False, first_stable: bool = False) -> tuple[LevelResult, Grid]:
    """Initial grid → stabilized → merged → laid out (Fig. 2b–f) for one level.

    Parameters
    ----------
    spec : GridSpec
    materials : Materials
    C_col_kN : float, optional
        Real column capacity of the level (kN).
    deadline : float
        ``time.perf_counter()`` value at which work stops and the best grid so far is kept.
    cancel : threading.Event, optional
    merge : bool
        Merge and lay out after stabilizing (False: the stabilized grid is the result).
    max_span_m : float
        Longest real beam and slab span (m).
    progress : callable, optional
        ``progress(fraction of this level, stage name)``.
    want_trail : bool
        Also return the merge trail (the stable grids from stabilized to merged).
    first_stable : bool
        Whether the level can be stabilized is all that is asked: the first stable grid met
        (the rounds', else the first bay grid) is the result, unmerged. Stable exactly when
        the full search is (merging and laying out keep a grid stable); an unstable result
        is the full search's.

    Returns
    -------
    (LevelResult, Grid) or (LevelResult, Grid, tuple of Grid)
        The result with its stages, the initial grid (and the trail).
    """
    report = progress or (lambda f, m: None)
    merge = merge and not first_stable
    initial = build_grid(spec)
    report(0.05, "stabilizing")
    stab = stabilize_grid(spec, initial, materials, C_col_kN, cancel=cancel, deadline=deadline)
    tried = None
    best = None
    if stab.status == "stable":
        report(0.3, "merging columns")
        best = _merged(stab, spec, materials, C_col_kN, deadline, cancel, max_span_m, merge, report) + (stab,)
    candidates = []
    if not analyze_grid(initial, materials, C_col_kN).feasible and not (first_stable and best is not None):
        # the rounds are greedy: before the level is called impossible, and to keep the fewest
        # added elements, try regular bay grids as well (stabilize.search_bay_grids); once the
        # rounds have a merged result, only grids with no more real columns than it can win
        # (merging never adds one), so the search stops there
        report(0.5, "trying bay grids")
        budget = stab.max_added_columns
        bound = budget if best is None else min(budget, added_cost(initial, best[0])[0] + 2)
        bays = search_bay_grids(spec, initial, materials, C_col_kN, bound, keep=3,
                                cancel=cancel, deadline=deadline, first=first_stable)
        candidates = list(bays.results)
        tried = {"rounds": stab.rounds_tried, "bay_grids": bays.tried, "max_added_columns": budget}
    report(0.7, "merging columns")
    # fewest added elements before merging first; merging takes off at most a few real
    # columns of a regular grid, so one with two more than the best merged one is not merged,
    # and (merging costs seconds on a large floor) two merges of bay grids at most
    candidates.sort(key=lambda c: added_cost(initial, c.grid))
    for cand in candidates[:1 if best is not None else 2]:
        if best is not None and added_cost(initial, cand.grid)[0] > added_cost(initial, best[0])[0] + 2:
            continue
        out = _merged(cand, spec, materials, C_col_kN, deadline, cancel, max_span_m, merge, report)
        if best is None or added_cost(initial, out[0]) < added_cost(initial, best[0]):
            best = out + (cand,)
        if time.perf_counter() > deadline or (cancel is not None and cancel.is_set()):
            break
    if best is not None:
        grid, analysis, stages, message, trail, chosen = best
        status = "stable"
        stages = [("initial", initial), ("stabilized", chosen.grid)] + stages
        if tried is not None:
            tried["chosen"] = chosen.origin
    else:
        chosen = stab
        grid, analysis, trail = stab.grid, stab.analysis, (stab.grid,)
        status, message = "unstable", stab.message
        stages = [("initial", initial), ("stabilized", stab.grid)]
        if tried is not None:
            message = (f"no stable grid: no grid of up to {tried['max_added_columns']} added columns carries it "
                       f"(tried {_plural(tried['bay_grids'], 'bay grid')} and {_plural(tried['rounds'], 'round')})"
                       + stab.message[len("no stable grid"):].split(")", 1)[-1])
    added = added_elements(initial, grid)
    reasons = () if analysis.feasible else tuple(describe_limits(limits(grid, analysis, materials), materials,
                                                                 C_col_kN))
    result = LevelResult(spec.level_index, grid, analysis, tuple(stages), added, status, message, reasons,
                         stab.stopped if status != "stable" else "", tried)
    if want_trail:
        return result, initial, trail
    return result, initial


def _merged(stab, spec, materials, C_col_kN, deadline, cancel, max_span_m, merge, report):
    """A stable grid merged (§5) and laid out (eq. 20): (grid, analysis, stages, message, trail)."""
    grid, analysis, stages, message, trail = stab.grid, stab.analysis, [], "", (stab.grid,)
    if merge:
        m = merge_columns(stab.grid, spec, materials, C_col_kN, deadline, cancel, max_span_m)
        grid, analysis = m.grid, m.analysis
        trail = m.trail
        stages.append(("merged", grid))
        report(0.9, "laying out")
        if m.stopped != "converged":
            message = f"merging stopped ({m.stopped}) after {m.moves} merges"
        if time.perf_counter() < deadline and not (cancel is not None and cancel.is_set()):
            grid, analysis, lay = layout_columns(grid, spec, materials, C_col_kN, max_span_m=max_span_m,
                                                 deadline=deadline)
        stages.append(("laid out", grid))
    return grid, analysis, stages, message, trail


@dataclass(frozen=True)
class OptimizeResult:
    """Stabilized and optimized grids, or the plan as it was and why it cannot be stabilized.

    Either ``status == "stable"`` and every element of every level is within its capacity, or
    nothing is added (``levels`` are the initial grids, ``totals`` zero, ``optimized`` the plan
    itself) and ``reason`` says in a plain sentence which elements the paper's moves cannot
    make carry their load and what would: ``needed`` maps ``C_wall_kN_m2``,
    ``C_concentrate_kN_m2`` and ``C_col_kN`` (``{level index: kN}``) to the values that
    would do it, ``needed_checked`` tells whether an optimization with those values was run
    and found a stable layout, and ``limits`` lists the elements (see
    :func:`~lib.solvers.structural.stabilize.limits`).
    """

    building: Building
    levels: tuple[LevelResult, ...]
    mode: str                            # "per-floor" or "global"
    status: str                          # "stable", "unstable", "cancelled", "time limit"
    message: str
    totals: dict
    per_floor_totals: Optional[dict]
    violations: tuple
    adjusted: tuple
    seconds: float
    optimized: Optional[Building] = None   # ``building`` with the added columns and beams stored
    reason: str = ""
    limits: tuple = ()
    needed: Optional[dict] = None
    needed_checked: bool = False

    @property
    def feasible(self) -> bool:
        return not self.violations and all(lv.feasible for lv in self.levels)

    def to_dict(self) -> dict:
        out = {"feasible": self.feasible, "violations": [v.to_dict() for v in self.violations],
               "adjusted": list(self.adjusted), "mode": self.mode, "status": self.status,
               "message": self.message, "reason": self.reason, "totals": dict(self.totals),
               "levels": [lv.to_dict() for lv in self.levels], "seconds": round(self.seconds, 6)}
        if self.optimized is not None:
            out["building"] = self.optimized.to_dict()
        if self.per_floor_totals is not None:
            out["per_floor_totals"] = dict(self.per_floor_totals)
        if self.needed is not None:
            out["needed"] = {k: ({str(lv): round(x, 6) for lv, x in v.items()} if isinstance(v, dict)
                                 else round(v, 6)) for k, v in self.needed.items()}
            out["needed_checked"] = self.needed_checked
            out["limits"] = [{k: (round(v, 6) if isinstance(v, float) else v) for k, v in it.items()
                              if k != "size_m"} for it in self.limits]
        return out


def _totals(levels) -> dict:
    out = {"real_columns": 0, "wall_columns": 0, "real_beams": 0}
    for lv in levels:
        for k in out:
            out[k] += (lv.added or {}).get(k, 0)
    return out


def _cost(levels):
    t = _totals(levels)
    unstable = sum(not lv.feasible for lv in levels)
    return (unstable, t["real_columns"], t["real_beams"], t["wall_columns"])


def _chain(building, base, k, above, variants, deadline, cancel, progress=None, first_stable=False):
    """Results for level k given the final grid (and loads) of level k+1, one per variant."""
    spec = grid_spec(building, k, above[0] if above else None, above[1] if above else None, base)
    c_col = level_c_col(building, k)
    out = []
    for merge in variants:
        res, _ = optimize_level(spec, building.materials, c_col, deadline, cancel, merge=merge, progress=progress,
                                first_stable=first_stable)
        out.append(res)
    return out


def _alternatives(building, base, k, above, deadline, cancel, n_alt: int = 3):
    """The merged result of level k and a few stable grids met on the way (more columns).

    The merge trail runs from the stabilized grid to the merged one; besides its end, the
    grids with the most, and evenly spaced intermediate numbers of, real columns are kept as
    the alternatives the global search weighs against the floors below.
    """
    spec = grid_spec(building, k, above[0] if above else None, above[1] if above else None, base)
    c_col = level_c_col(building, k)
    res, initial, trail = optimize_level(spec, building.materials, c_col, deadline, cancel, want_trail=True)
    out = [res]
    if k == 0:
        return out          # the ground floor carries no floor: more columns there never help
    if len(trail) > 1:
        picks = sorted({round(i * (len(trail) - 2) / max(n_alt - 1, 1)) for i in range(n_alt)})
        for i in picks:
            g_ = trail[i]
            a = analyze_grid(g_, building.materials, c_col)
            if a.feasible:
                out.append(LevelResult(k, g_, a, res.stages[:2] + (("merged", g_), ("laid out", g_)),
                                       added_elements(initial, g_), "stable", "partly merged (global search)"))
    if k > 0:
        # lighter columns: the floor optimized as if its columns had half their capacity,
        # so that the columns carried down leave room for the floors below
        light, _ = optimize_level(spec, building.materials, 0.5 * c_col, deadline, cancel)
        a = analyze_grid(light.grid, building.materials, c_col)
        if light.status == "stable" and a.feasible:
            out.append(replace(light, analysis=a, message="columns sized for the floors below (global search)"))
    return out


def optimize_building(building: Building, global_mode: bool = False, time_limit_s: float = 60.0,
                      progress: Optional[Callable[[float, str], None]] = None, cancel=None,
                      beam_width: int = 6, reference_level: int = 0, find_needed: bool = True) -> OptimizeResult:
    """Stabilize and optimize every level, top floor first (§5).

    Parameters
    ----------
    building : Building
    global_mode : bool
        Search per-floor alternatives jointly for the fewest added elements over all floors.
    time_limit_s : float
        Wall-clock limit (s); when reached, the best stable grids found so far are returned.
    progress : callable, optional
        ``progress(fraction, message)``.
    cancel : threading.Event, optional
    beam_width : int
        Partial solutions kept per floor in global mode.
    find_needed : bool
        When the plan cannot be stabilized, check the material values its limits call for and
        search for the least that works (``needed``, ``needed_checked``). False: the result and
        its reason name the failing elements and the first estimate only, unchecked (for a
        caller that asks only whether the plan stands: that search is most of an unstable run).
    """
    t0 = time.perf_counter()
    if not (isinstance(time_limit_s, (int, float)) and time_limit_s > 0 and math.isfinite(time_limit_s)):
        raise ValueError(f"expected a positive time limit in seconds, got {time_limit_s!r}")
    deadline = t0 + time_limit_s
    rules = consistency_check(building, reference_level=reference_level)
    b = rules.building
    base = base_interior_walls(b)
    n = len(b.levels)
    report = progress or (lambda f, m: None)

    # per-floor (the paper's method), top down; a level that cannot be stabilized ends it
    chain = _per_floor(b, base, deadline, cancel, report, 1.0 / (n * (2 if global_mode else 1)))
    per_floor = tuple(sorted(chain, key=lambda r: r.index))
    best = per_floor
    mode = "per-floor"
    per_floor_totals = None
    if global_mode:
        mode = "global"
        # floor by floor adds nothing when it cannot stabilize every level (as its own result would)
        per_floor_ok = len(per_floor) == n and all(lv.feasible for lv in per_floor)
        per_floor_totals = _totals(per_floor) if per_floor_ok else {"real_columns": 0, "wall_columns": 0,
                                                                    "real_beams": 0}
    if global_mode and n > 1:
        beams = [((), None)]
        for step, k in enumerate(reversed(range(n))):
            report(0.5 + 0.5 * step / n, f"level {k}: global search over {len(beams)} partial layouts")
            nxt = []
            for levels, above in beams:
                if time.perf_counter() > deadline or (cancel is not None and cancel.is_set()):
                    break
                for res in _alternatives(b, base, k, above, deadline, cancel):
                    nxt.append((levels + (res,), _carried(res)))
            if not nxt:
                break
            nxt.sort(key=lambda item: _cost(item[0]))
            beams = nxt[:beam_width]
        complete = [lv for lv, _ in beams if len(lv) == n]
        if complete:
            cand = tuple(sorted(min(complete, key=_cost), key=lambda r: r.index))
            if len(per_floor) < n or _cost(cand) < _cost(per_floor):
                best = cand
    stable = len(best) == n and all(lv.feasible for lv in best)
    status = "stable" if stable else "unstable"
    msgs = [f"level {lv.index}: {lv.message}" for lv in best if lv.message]
    if cancel is not None and cancel.is_set():
        status, msgs = "cancelled", msgs + ["cancelled"]
    elif time.perf_counter() > deadline:
        status, msgs = "time limit", msgs + [f"time limit of {time_limit_s:g} s reached"]
    if not stable:
        out = _unchanged(b, rules, best, mode, status, "; ".join(msgs), per_floor_totals, t0, deadline, cancel,
                         report, time_limit_s, find_needed)
        report(1.0, "done")
        return out
    report(1.0, "done")
    optimized = with_added_members(b, best)
    totals = _totals(best)
    return OptimizeResult(b, best, mode, status, "; ".join(msgs), totals, per_floor_totals,
                          rules.violations, rules.adjusted, time.perf_counter() - t0, optimized,
                          reason=_stable_reason(best, totals, status, time_limit_s))


def _carried(res: LevelResult):
    return res.grid, carried_loads(res.grid, res.analysis)


def _per_floor(b: Building, base, deadline, cancel, report, span: float, stable_only: bool = False) -> list:
    """The paper's per-floor chain, top floor first; stops after the first unstable level.

    ``stable_only``: only whether every level ends stable is asked (the check of a material
    value): the ground floor, which carries no floor, stops at its first stable grid instead
    of merging it (``optimize_level(first_stable=True)``); the floors above are optimized in
    full, since the loads they carry down depend on their merged grids.
    """
    chain, above = [], None
    n = len(b.levels)
    for step, k in enumerate(reversed(range(n))):
        def level_progress(f, msg, step=step, k=k):
            report(span * (step + f), f"level {k}: {msg}")
        level_progress(0.0, "initial grid")
        (res,) = _chain(b, base, k, above, (True,), deadline, cancel, level_progress,
                        first_stable=stable_only and k == 0)
        chain.append(res)
        if not res.feasible:
            break
        above = _carried(res)
    return chain


def _plural(n: int, word: str) -> str:
    return f"{n} {word}{'' if n == 1 else 's'}"


def _stable_reason(levels, totals, status, time_limit_s) -> str:
    if not any(totals.values()):
        text = "Stable as planned: every element is within its capacity and nothing was added."
    else:
        per = "; ".join(f"level {lv.index}: {lv.added['real_columns']}/{lv.added['wall_columns']}/"
                        f"{lv.added['real_beams']}" for lv in sorted(levels, key=lambda r: -r.index)
                        if any((lv.added or {}).values()))
        text = (f"Stable with every element within its capacity after adding "
                f"{_plural(totals['real_columns'], 'real column')}, {_plural(totals['wall_columns'], 'wall column')} "
                f"and {_plural(totals['real_beams'], 'real beam')} (RC/WC/RB {per}).")
    if status == "time limit":
        text += f" Merging stopped at the {time_limit_s:g} s time limit, so fewer columns may do."
    elif status == "cancelled":
        text += " Merging was cancelled, so fewer columns may do."
    return text


_WHY = {"no progress": "more columns in the slabs around do not take that load off",
        "budget": "stabilizing would take more than one added column per 6 m² of floor",
        "no slab": "no slab around can be split again (slabs under 2 m are not)",
        "rounds": "the rounds of added columns ran out first",
        "time limit": "the time limit was reached first", "cancelled": "the run was cancelled"}
_QUANTITY = {"C_wall_kN_m2": ("C_wall", "kN/m²"), "C_concentrate_kN_m2": ("C_concentrate", "kN/m²"),
             "C_col_kN": ("C_col", "kN")}


def _round_up(v: float) -> float:
    """Up to two significant figures (375 -> 380, 3125 -> 3200 kN), never below ``v``."""
    if v <= 0:
        return v
    step = 10.0 ** (math.floor(math.log10(v)) - 1)
    return math.ceil(v / step - 1e-9) * step


def _needs(b: Building, items, needed: Optional[dict] = None) -> dict:
    """Material values that would let ``items`` carry their loads, merged into ``needed``."""
    out = {k: (dict(v) if isinstance(v, dict) else v) for k, v in (needed or {}).items()}
    for it in items:
        q = it["quantity"]
        if q not in _QUANTITY:
            continue
        v = _round_up(it["needed"])
        if q == "C_col_kN":
            per = out.setdefault(q, {})
            per[it["level"]] = max(per.get(it["level"], 0.0), v)
        else:
            out[q] = max(out.get(q, 0.0), v)
    return out


def with_needed_materials(b: Building, needed: dict) -> Building:
    """``b`` with its material constants raised to ``OptimizeResult.needed`` (never lowered).

    ``C_col_kN`` is per level (``{level index: kN}``) and is stored on those levels.
    """
    m = b.materials
    mats = replace(m, preset=None,
                   C_wall_kN_m2=max(m.C_wall_kN_m2, needed.get("C_wall_kN_m2", 0.0)),
                   C_concentrate_kN_m2=max(m.C_concentrate_kN_m2, needed.get("C_concentrate_kN_m2", 0.0)))
    levels = list(b.levels)
    for k, v in needed.get("C_col_kN", {}).items():
        levels[k] = replace(levels[k], C_col_kN=max(level_c_col(b, k), v))
    return replace(b, materials=mats, levels=tuple(levels))


def _needs_text(b: Building, needed: dict) -> str:
    parts = []
    for q, (name, unit) in _QUANTITY.items():
        if q not in needed:
            continue
        if q == "C_col_kN":
            for k, v in sorted(needed[q].items(), reverse=True):
                parts.append(f"C_col ≥ {v:g} {unit} on level {k} (now {level_c_col(b, k):g})")
        else:
            now = getattr(b.materials, q)
            parts.append(f"{name} ≥ {needed[q]:g} {unit} (now {now:g})")
    return " and ".join(parts)


def _ladder(lo: float, hi: float) -> list[float]:
    """Values of two significant figures above ``lo`` up to ``hi`` (both in one unit), rising.

    Examples
    --------
    >>> _ladder(300.0, 350.0)
    [310.0, 320.0, 330.0, 340.0, 350.0]
    >>> _ladder(950.0, 1200.0)
    [960.0, 970.0, 980.0, 990.0, 1000.0, 1100.0, 1200.0]
    """
    out = []
    v = lo
    while True:
        step = 10.0 ** (math.floor(math.log10(v)) - 1) if v > 0 else 1.0
        v = round((math.floor(v / step + 1e-9) + 1) * step, 9)
        if v > hi * (1 + 1e-12):
            break
        out.append(v)
    if not out or out[-1] < hi:
        out.append(hi)
    return out


def _least_needed(b: Building, needed: dict, deadline: float, cancel, report) -> tuple[dict, dict, bool]:
    """The least material values at which the per-floor optimization is stable, by bisection.

    ``needed`` is known to work (it was checked). Each quantity in turn (C_wall, C_concentrate,
    then C_col level by level), the others held where they are, is bisected over the values of
    two significant figures between the plan's own value, which fails, and its checked value,
    with the same search as the optimization itself (:func:`_per_floor`: rounds, bay grids,
    merging). A quantity the plan needs none of is dropped. At the time limit the values found
    so far are kept (each is checked). Returns the values, per quantity the sentence part of
    the next value down that was seen to fail (``"C_wall 460 kN/m²"``), and whether every
    bisection ran to its end.
    """
    complete = True
    base_cache: dict = {}

    def works(trial_needed) -> bool:
        trial = with_needed_materials(b, trial_needed)
        key = (trial.materials.C_wall_kN_m2,)
        base = base_cache.get(key) or base_cache.setdefault(key, base_interior_walls(trial))
        chain = _per_floor(trial, base, deadline, cancel, lambda f, m: None, 0.0, stable_only=True)
        return len(chain) == len(b.levels) and all(lv.feasible for lv in chain) and time.perf_counter() <= deadline

    out = {k: (dict(v) if isinstance(v, dict) else v) for k, v in needed.items()}
    below: dict = {}
    names = [(q, None) for q in ("C_wall_kN_m2", "C_concentrate_kN_m2") if q in out]
    names += [("C_col_kN", k) for k in sorted(out.get("C_col_kN", {}), reverse=True)]
    for q, level in names:
        now = level_c_col(b, level) if q == "C_col_kN" else getattr(b.materials, q)
        hi = out[q][level] if q == "C_col_kN" else out[q]

        def with_value(v):
            trial = {k: (dict(x) if isinstance(x, dict) else x) for k, x in out.items()}
            if q == "C_col_kN":
                trial[q][level] = v
            else:
                trial[q] = v
            return trial
        if len(names) > 1:
            if time.perf_counter() > deadline or (cancel is not None and cancel.is_set()):
                complete = False
                break
            if works(with_value(now)):           # the others alone suffice
                if q == "C_col_kN":
                    del out[q][level]
                    if not out[q]:
                        del out[q]
                else:
                    del out[q]
                continue
        ladder = _ladder(now, hi)
        lo_i, hi_i = -1, len(ladder) - 1          # ladder[hi_i] works; below ladder[0] is ``now``
        while hi_i - lo_i > 1:
            if time.perf_counter() > deadline or (cancel is not None and cancel.is_set()):
                complete = False
                break
            mid = (lo_i + hi_i) // 2
            report(0.97, f"least {_QUANTITY[q][0]} that works: trying {ladder[mid]:g}")
            if works(with_value(ladder[mid])):
                hi_i = mid
            else:
                lo_i = mid
        out = with_value(ladder[hi_i])
        if hi_i - lo_i == 1:
            name, unit = _QUANTITY[q]
            v = ladder[lo_i] if lo_i >= 0 else now
            below[(q, level)] = f"{name} {v:g} {unit}" + (f" on level {level}" if level is not None else "")
    return out, below, complete


def _unchanged(b, rules, tried, mode, status, message, per_floor_totals, t0, deadline, cancel, report,
               time_limit_s, find_needed: bool = True) -> OptimizeResult:
    """The result when some level cannot be stabilized: the plan as it was, and why.

    ``tried`` holds the levels as far as the search got; the unstable ones are the grids of
    least overload their stabilization found. What would make them stable is estimated from
    their loads (eqs. 6, 7 and §4.5 solved for the material constant), then checked: the
    per-floor optimization is run again with those values, and while it still fails (a floor
    below now carries more), the values are raised by what that run needs, a few times, within
    the time limit.
    """
    failing = sorted((lv for lv in tried if not lv.feasible), key=lambda r: -r.index)
    items = [it for lv in failing for it in limits(lv.grid, lv.analysis, b.materials)]
    needed = _needs(b, items)
    spans = [it for it in items if it["quantity"] == "span_m"]
    checked = False
    if status == "unstable" and needed and not spans and find_needed:
        base_trial = None
        for attempt in range(4):
            if time.perf_counter() > deadline or (cancel is not None and cancel.is_set()):
                break
            report(0.95, f"checking what would make it stable ({attempt + 1})")
            trial = with_needed_materials(b, needed)
            base_trial = base_trial or base_interior_walls(trial)
            chain = _per_floor(trial, base_trial, deadline, cancel, lambda f, m: None, 0.0, stable_only=True)
            if len(chain) == len(b.levels) and all(lv.feasible for lv in chain):
                checked = True
                break
            more = [it for lv in chain if not lv.feasible for it in limits(lv.grid, lv.analysis, trial.materials)]
            if any(it["quantity"] == "span_m" for it in more) or time.perf_counter() > deadline:
                break
            needed = _needs(trial, more, needed)
    below, least = {}, True
    if checked:
        # half of the time left at most: the answer with a checked value is already there
        now = time.perf_counter()
        needed, below, least = _least_needed(b, needed, min(deadline, now + 0.5 * max(deadline - now, 0.0)),
                                             cancel, report)
    initial = analyze_building(b)
    levels = tuple(replace(lv, stages=(("initial", lv.grid),), added={"real_columns": 0, "wall_columns": 0,
                                                                      "real_beams": 0},
                           status="unchanged") for lv in initial)
    sentences = []
    for lv in failing:
        why = _WHY.get(lv.stopped, "")
        if lv.tried:
            why = (f"no grid of up to {lv.tried['max_added_columns']} added columns carries it (tried "
                   f"{_plural(lv.tried['bay_grids'], 'bay grid')} and {_plural(lv.tried['rounds'], 'round')} "
                   "of §5's stabilization)")
        sentences.append(f"On level {lv.index}, {'; '.join(lv.reasons)}" + (f", and {why}" if why else "") + ".")
    if not failing:
        sentences.append("The search ended before every level was stable.")
    text = "Not stable, so nothing was added. " + " ".join(sentences)
    if spans:
        text += (" A span over 8 m needs a support (a wall, or a column where the stabilization cannot put "
                 "one): add it in the plan.")
    if needed:
        need = _needs_text(b, needed)
        if checked:
            text += f" With {need}, the stabilization succeeds (checked"
            if below:
                text += "; with " + " or ".join(below.values()) + " it does not"
            if not least:
                text += "; the time limit ended the search for the least value, so less may do"
            text += ")."
        else:
            text += f" It would take at least {need}" + (
                "; the time limit did not leave time to check it." if time.perf_counter() > deadline
                else "; even that was not checked to suffice." if status == "unstable" else ".")
    if status in ("time limit", "cancelled"):
        text += (f" The {time_limit_s:g} s time limit was reached" if status == "time limit"
                 else " The run was cancelled") + " before a stable layout was found."
    return OptimizeResult(b, levels, mode, status, message, {"real_columns": 0, "wall_columns": 0, "real_beams": 0},
                          per_floor_totals, rules.violations, rules.adjusted, time.perf_counter() - t0, b,
                          reason=text, limits=tuple(items), needed=needed, needed_checked=checked)


def _shape(grid: Grid):
    return (sorted((round(c.x, 4), round(c.y, 4), c.is_wall) for c in grid.columns),
            sorted((round(b.x0, 4), round(b.y0, 4), round(b.x1, 4), round(b.y1, 4), b.kind) for b in grid.beams))


def _derived_runs(grid: Grid):
    """Straight runs of the real beams the splits and the stabilization put in ``grid``."""
    empty = Grid(grid.level_index, (), (), (), grid.height_m)
    only = replace(grid, beams=tuple(b for b in grid.beams if b.kind == BEAM_REAL and b.origin in DROPPABLE))
    return added_members(empty, only)[1]


def with_added_members(building: Building, levels) -> Building:
    """``building`` with the real columns and beams the levels' grids add stored on the levels.

    What is stored is what Table 1 counts: every added real column as a ``Column`` and every
    added straight run of real beam as one ``Beam`` (ids ``C1…``, ``B1…``, new in the
    building). A stored column is a fixed real column, a stored beam a real beam split where
    other beams cross it, so checking the stored building gives the optimized grid again.
    Where it would not (the optimizer dropped a beam of §4.3's splits that the check would
    put back, or a stored beam ends on a split beam that is not built yet), the level stores
    the split and stabilization beams of its grid instead, which give the grid back since no
    slab is left to split, less each one the check builds again without it.

    Parameters
    ----------
    building : Building
        The plan the levels were computed for (after the consistency check).
    levels : sequence of LevelResult
        Results with their ``stages``; the first stage is the level's initial grid.
    """
    from lib.model import Beam as BeamElement
    from lib.model import Column as ColumnElement

    def store(b, k, cols, runs):
        for x, y in cols:
            b = b.with_element(k, "columns", ColumnElement(b.new_id("C"), float(x), float(y)))
        for x0, y0, x1, y1 in runs:
            b = b.with_element(k, "beams", BeamElement(b.new_id("B"), float(x0), float(y0), float(x1), float(y1)))
        return b

    by_index = {lv.index: lv for lv in levels if lv.stages}
    out = building
    added = {}
    for k, lv in by_index.items():
        added[k] = added_members(lv.stages[0][1], lv.grid)
        out = store(out, k, *added[k])
    if not by_index:
        return out
    base = base_interior_walls(out)
    above = None
    for k in reversed(range(len(out.levels))):
        spec = grid_spec(out, k, above[0] if above else None, above[1] if above else None, base)
        grid = build_grid(spec)
        lv = by_index.get(k)
        if lv is not None and _shape(grid) != _shape(lv.grid):
            level = building.levels[k]
            bare = out.with_level(k, replace(out.levels[k], columns=level.columns, beams=level.beams))

            def rebuilt(runs):
                b = store(bare, k, added[k][0], runs)
                return b, build_grid(grid_spec(b, k, above[0] if above else None, above[1] if above else None, base))
            keep = list(_derived_runs(lv.grid))
            target = _shape(lv.grid)
            # every run of the splits and the stabilization gives the grid back (no slab is left
            # to split); of those, leave out each one the grid is rebuilt without anyway
            for run in list(keep):
                trial = [r for r in keep if r != run]
                if _shape(rebuilt(trial)[1]) == target:
                    keep = trial
            out, grid = rebuilt(keep)
        analysis = analyze_grid(grid, out.materials, level_c_col(out, k))
        above = grid, carried_loads(grid, analysis)
    return out
