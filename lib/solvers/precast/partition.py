"""Initial layout by binary partition of the outline (Liu et al. 2013, §4).

Rooms are ranked by valence in the connection graph; the two key rooms of a group seed
two sub-groups, the region is split in proportion to the sub-groups' areas, and the
process recurses until every region holds one room. Beyond the paper, when that partition
misses connections its slicing tree is improved by the seeded local search of
:mod:`~lib.solvers.precast.search` (missing connections first, then areas and shapes);
without it the five example programs missed 1, 0, 3, 5 and 5 connections, with it none.
A final pass swaps rooms of comparable area when that lowers the number of missing
connections. A storey whose connections form a non-planar graph can never meet them all
(:func:`impossible_connections` says so in the result). On several storeys
the stair is placed once (on the lowest storey that has one) and the other storeys are
partitioned around the same rectangle.

Choices the paper leaves open:

- **Tie order** of equal valence: ``KIND_ORDER`` (living ≻ dining ≻ bedroom ≻ kitchen ≻ …),
  then the order of the rooms in the program, so the result is deterministic.
- **Valence** inside a recursion step counts links within the group being split (the key
  rooms of a sub-region are the hubs of that sub-region).
- **A room linked to neither key room** joins the sub-group holding more of its
  neighbours already placed (rooms are visited in rank order); only a room with no link
  to either sub-group goes to the less important key room, as the paper says. This
  keeps chains such as bedroom–bath together.
- **Split direction**: the cut runs across the longer side of the region (a 12 × 8 region is
  cut by a vertical line), so the halves stay compact; the first sub-group takes the
  west (or south) part.
- **Comparable areas** for the swap pass: the smaller area is at least 60 % of the larger.
- **Outline** missing from the program: a 4:3 rectangle of the largest storey's room total.
- **Areas that do not fit**: a storey whose rooms total more than 105 % of the outline is
  refused; smaller totals are scaled up to fill the outline (the optimization then pulls
  rooms back towards their targets).
- **The Structure rules** (rooms under 8 m, a stair room that holds a straight stair; see
  :mod:`~lib.solvers.precast.search`): the search also runs when the partition meets every
  connection but has rooms that break them, and its layout is kept when it has fewer missing
  connections or as many and fewer such rooms. Its runs go on within the budget while a room is
  more than ``SEARCH_AREA_GOAL`` = 20 % off its area (the pieces around a stair have fixed
  areas, and the later steps rarely mend them): on Program 05 the first layout to meet every
  connection left a 4 m² bath at +31 % upstairs; a later run, at +16 % at most.
- **Stair on upper storeys**: the outline minus the stair rectangle is cut into up to four
  rectangles along the stair's edges (the variant whose thinnest piece is widest), the
  storey's rooms are dealt to those pieces by area (small pieces first, each taking the
  rooms that best fill it), and each piece is partitioned as above.
"""
from __future__ import annotations

import time
from math import sqrt
from typing import Optional

import numpy as np

from lib.model import DocumentError, Program
from .layout import missing_adjacencies
from lib.model.layout import Layout, PlacedRoom, Rect, rect_area
from .search import (MAX_RATIO, MAX_RATIO_PASSAGE, MAX_RATIO_STAIR, SPAN_SOFT_M, Scorer, StoreyState, anneal, descend,
                     tree_rects)

KIND_ORDER = ("living", "dining", "bedroom", "kitchen", "study", "office", "meeting", "room", "hall", "entry",
              "bath", "toilet", "laundry", "storage", "porch", "balcony", "stair")
FIT_TOLERANCE = 1.05
COMPARABLE_AREA_RATIO = 0.6
ALTERNATE_CUT_RATIO = 1.6


def outline_of(program: Program) -> tuple[float, float]:
    """The program's outline (m), or a 4:3 rectangle of its largest storey's area."""
    if program.outline_m:
        return (float(program.outline_m[0]), float(program.outline_m[1]))
    total = max(sum(r.area_m2 for r in program.rooms if r.storey == s) for s in range(program.storeys))
    return (round(sqrt(total * 4 / 3), 3), round(sqrt(total * 3 / 4), 3))


def check_program(program: Program) -> tuple[float, float]:
    """Refuse programs the layout cannot honour; returns the outline (m).

    Raises
    ------
    DocumentError
        Areas that do not fit, an empty storey, or a connection graph in pieces.
    """
    W, H = outline_of(program)
    for s in range(program.storeys):
        rooms = [r for r in program.rooms if r.storey == s]
        if not rooms:
            raise DocumentError("rooms", f"storey {s} has no rooms")
        total = sum(r.area_m2 for r in rooms)
        if total > FIT_TOLERANCE * W * H:
            raise DocumentError("rooms", f"the rooms of storey {s} need {total:g} m² but the outline "
                                f"{W:g} × {H:g} m holds {W * H:g} m²")
    # connectivity: program links plus the stair joining storeys
    names = [r.name for r in program.rooms]
    parent = {n: n for n in names}

    def find(n):
        while parent[n] != n:
            parent[n] = parent[parent[n]]
            n = parent[n]
        return n

    for a, b in program.adjacency:
        parent[find(a)] = find(b)
    stairs = [r.name for r in program.rooms if r.kind == "stair"]
    for a, b in zip(stairs, stairs[1:]):
        parent[find(a)] = find(b)
    groups = {find(n) for n in names}
    if len(groups) > 1:
        lonely = sorted((n for n in names if sum(find(m) == find(n) for m in names) < len(names) / 2),
                        key=names.index)[:3]
        raise DocumentError("adjacency", "the connection graph is not connected: "
                            f"{', '.join(lonely)} cannot be reached from the other rooms")
    return W, H


def impossible_connections(program: Program) -> tuple[str, ...]:
    """Plain sentences for the storeys whose connections no plan of rectangles can all meet.

    Rooms that tile a storey (rectangles or not) touch along walls like countries on a map,
    so the pairs that share a wall form a planar graph. A storey whose program connections
    form a non-planar graph therefore misses at least one of them in every layout; the
    sentence names the rooms of a Kuratowski subgraph (a K5 or K3,3 in disguise), among
    whose connections one at least must be dropped. Pairs on different storeys join
    through the stair and are not checked.

    Examples
    --------
    >>> from lib.model import Program, ProgramRoom
    >>> names = "abcde"
    >>> p = Program(rooms=tuple(ProgramRoom(n, 10.0) for n in names),
    ...             adjacency=tuple((a, b) for i, a in enumerate(names) for b in names[i + 1:]),
    ...             outline_m=(10.0, 5.0))
    >>> impossible_connections(p)[0][:60]
    'storey 0: the connections among a, b, c, d, e cannot all be '
    """
    import networkx as nx
    out = []
    order = {r.name: i for i, r in enumerate(program.rooms)}
    for s in range(program.storeys):
        names = {r.name for r in program.rooms if r.storey == s}
        g = nx.Graph()
        g.add_edges_from((a, b) for a, b in program.adjacency if a in names and b in names)
        planar, witness = nx.check_planarity(g, counterexample=True)
        if planar:
            continue
        rooms = sorted(witness.nodes, key=order.get)
        out.append(f"storey {s}: the connections among {', '.join(rooms)} cannot all be met: "
                   f"rooms on one floor touch like regions of a map, and these {witness.number_of_edges()} "
                   "connections cannot be drawn on a map without crossing, so at least one is always missing")
    return tuple(out)


def _rank_key(program: Program, degree: dict[str, int]):
    order = {r.name: i for i, r in enumerate(program.rooms)}
    kinds = {r.name: r.kind for r in program.rooms}
    return lambda n: (-degree[n], KIND_ORDER.index(kinds[n]) if kinds[n] in KIND_ORDER else len(KIND_ORDER),
                      order[n])


def _graph(program: Program, names) -> dict[str, set]:
    names = set(names)
    g = {n: set() for n in names}
    for a, b in program.adjacency:
        if a in names and b in names:
            g[a].add(b)
            g[b].add(a)
    return g


def _split_groups(names: list[str], graph: dict[str, set], global_rank) -> tuple[list[str], list[str]]:
    """Two sub-groups seeded by the group's two key rooms (§4)."""
    sub = set(names)
    local = {n: len(graph[n] & sub) for n in names}
    ranked = sorted(names, key=lambda n: (-local[n], global_rank(n)))
    k1, k2 = ranked[0], ranked[1]
    g1, g2 = [k1], [k2]
    for r in ranked[2:]:
        c1, c2 = k1 in graph[r], k2 in graph[r]
        if c1 and c2:
            s1, s2 = len(graph[r] & graph[k1]), len(graph[r] & graph[k2])
            (g1 if s1 >= s2 else g2).append(r)
        elif c1 or c2:
            (g1 if c1 else g2).append(r)
        else:
            n1, n2 = len(graph[r] & set(g1)), len(graph[r] & set(g2))
            (g1 if n1 > n2 else g2).append(r)
    return g1, g2


def partition_tree(region: Rect, names: list[str], areas: dict[str, float], graph: dict[str, set],
                   global_rank, flip=None):
    """The slicing tree of the recursive area-proportional partition of §4.

    Leaves are room names, inner nodes ``(axis, first, second)``: ``"x"`` a vertical cut
    with the first sub-group to the west, ``"y"`` a horizontal cut with it to the south
    (see :func:`~lib.solvers.precast.search.tree_rects`). ``flip()`` (optional) says at
    each split whether the second sub-group takes the west or south part instead of the
    first, and (one time in four) whether a nearly square region (sides within
    ``ALTERNATE_CUT_RATIO``) is cut the other way.
    """
    if len(names) == 1:
        return names[0]
    g1, g2 = _split_groups(names, graph, global_rank)
    if flip is not None and flip():
        g1, g2 = g2, g1
    a1, a2 = sum(areas[n] for n in g1), sum(areas[n] for n in g2)
    frac = a1 / (a1 + a2)
    x0, y0, x1, y1 = region
    across_x = (x1 - x0) >= (y1 - y0)
    ratio = max(x1 - x0, y1 - y0) / max(1e-9, min(x1 - x0, y1 - y0))
    if flip is not None and ratio < ALTERNATE_CUT_RATIO and flip() and flip():
        across_x = not across_x
    if across_x:
        xm = x0 + frac * (x1 - x0)
        r1, r2 = (x0, y0, xm, y1), (xm, y0, x1, y1)
    else:
        ym = y0 + frac * (y1 - y0)
        r1, r2 = (x0, y0, x1, ym), (x0, ym, x1, y1)
    return ("x" if across_x else "y", partition_tree(r1, g1, areas, graph, global_rank, flip),
            partition_tree(r2, g2, areas, graph, global_rank, flip))


def partition_region(region: Rect, names: list[str], areas: dict[str, float], graph: dict[str, set],
                     global_rank, flip=None) -> dict[str, Rect]:
    """Recursive area-proportional binary partition of ``region`` among ``names`` (§4).

    The rectangles of :func:`partition_tree`'s leaves.
    """
    return tree_rects(partition_tree(region, names, areas, graph, global_rank, flip), region, areas)


def _regions_around(W: float, H: float, s: Rect, variant: Optional[int] = None) -> list[Rect]:
    """The outline minus the stair, as up to four rectangles (see module notes).

    ``variant`` 0 keeps full-height strips west and east of the stair, 1 full-width
    strips south and north; None picks the one whose thinnest piece is widest.
    """
    x0, y0, x1, y1 = s
    e = 1e-6
    variants = [
        [(0, 0, x0, H), (x1, 0, W, H), (x0, 0, x1, y0), (x0, y1, x1, H)],
        [(0, 0, W, y0), (0, y1, W, H), (0, y0, x0, y1), (x1, y0, W, y1)],
    ]
    if variant is not None:
        variants = [variants[variant]]
    best, best_thin = None, -1.0
    for v in variants:
        v = [r for r in v if r[2] - r[0] > e and r[3] - r[1] > e]
        thin = min((min(r[2] - r[0], r[3] - r[1]) for r in v), default=0.0)
        if thin > best_thin:
            best, best_thin = v, thin
    return [tuple(float(c) for c in r) for r in best]


def _deal(regions: list[Rect], names: list[str], areas: dict[str, float], graph, rank,
          rng=None) -> list[list[str]]:
    """Deal rooms to the regions around a stair, filling the small regions first.

    Each region's capacity is its share of the rooms' total area. From the smallest region
    up, a region takes the free room whose area is closest to its remaining capacity (with
    ``rng``: one of the two closest, at random) while that brings it nearer its capacity;
    the largest region takes the rest. Every region gets at least one room.
    """
    order = sorted(range(len(regions)), key=lambda k: rect_area(regions[k]))
    free = sum(rect_area(r) for r in regions)
    total = sum(areas[n] for n in names)
    cap = [rect_area(r) * total / free for r in regions]
    groups: list[list[str]] = [[] for _ in regions]
    left = sorted(names, key=rank)
    for k in order[:-1]:
        while left and len(left) > len(order) - 1 - order.index(k):
            room_left = cap[k] - sum(areas[n] for n in groups[k])
            cands = sorted(left, key=lambda n: abs(room_left - areas[n]))
            pick = cands[0] if rng is None or len(cands) < 2 else cands[int(rng.integers(2))]
            if groups[k] and abs(room_left - areas[pick]) >= room_left:
                break
            groups[k].append(pick)
            left.remove(pick)
    groups[order[-1]].extend(left)
    return groups


def swap_to_connect(layout: Layout, storey: int, fixed: frozenset = frozenset(), max_passes: int = 10) -> Layout:
    """Swap rooms of comparable area while that lowers the missing connections (§4)."""
    best = layout
    best_missing = len(missing_adjacencies(best))
    idx = [i for i in best.storey_rooms(storey) if best.rooms[i].name not in fixed]
    for _ in range(max_passes):
        improved = False
        for a in range(len(idx)):
            for b in range(a + 1, len(idx)):
                ra, rb = best.rooms[idx[a]], best.rooms[idx[b]]
                ta, tb = ra.target_m2, rb.target_m2
                if min(ta, tb) < COMPARABLE_AREA_RATIO * max(ta, tb):
                    continue
                rooms = list(best.rooms)
                rooms[idx[a]] = PlacedRoom(ra.name, ra.kind, ra.storey, rb.parts, ra.target_m2)
                rooms[idx[b]] = PlacedRoom(rb.name, rb.kind, rb.storey, ra.parts, rb.target_m2)
                cand = best.with_rooms(rooms)
                m = len(missing_adjacencies(cand))
                if m < best_missing:
                    best, best_missing, improved = cand, m, True
        if not improved:
            break
    return best


def initial_layout(program: Program, trials: int = 24, seed: int = 0, search: bool = True,
                   time_limit_s: float = 3.0) -> Layout:
    """The initial layout f₀ of a program (§4), searched for the program's connections.

    The paper's partition fixes which rooms go together but not which side of a cut each
    sub-group takes; that choice decides which connections survive. We partition
    ``trials`` times — first with every first sub-group to the west/south, then with the
    sides, the cut direction of nearly square regions and, around a stair, the deal of
    rooms to the pieces drawn at random from ``seed`` — and keep the layout with the fewest
    missing connections plus relative area errors ``Σ ((a − A)/A)²``, then the least skewed
    rooms (eq. (3) summed). With ``search`` its slicing trees are then improved by the
    local search of :mod:`~lib.solvers.precast.search` (missing connections first), and
    the paper's swap pass runs last.

    Parameters
    ----------
    program : Program
        Rooms with target areas (m²), connections, outline (m) and storeys.
    trials : int
        Partitions tried (≥ 1).
    seed : int
        Seed of the side choices and of the search.
    search : bool
        Run the slicing-tree search after the partitions.
    time_limit_s : float
        Wall-clock budget (s) of the search; the runs are counted (``SEARCH_RESTARTS`` of
        ``SEARCH_ITERATIONS`` steps), so the budget only cuts a slow machine short.

    Returns
    -------
    Layout
        Rectangular rooms tiling the outline on every storey; stairs at one position.

    Raises
    ------
    DocumentError
        See :func:`check_program`.

    Examples
    --------
    >>> from lib.model import Program, ProgramRoom
    >>> p = Program(rooms=(ProgramRoom("living", 24.0, "living"), ProgramRoom("bed", 12.0, "bedroom")),
    ...             adjacency=(("living", "bed"),), outline_m=(6.0, 6.0))
    >>> [r.rect for r in initial_layout(p).rooms]
    [(0.0, 0.0, 4.0, 6.0), (4.0, 0.0, 6.0, 6.0)]
    """
    W, H = check_program(program)
    t0 = time.perf_counter()
    rng = np.random.default_rng(seed)
    ranked = []
    for t in range(max(1, trials)):
        flip = None if t == 0 else (lambda: bool(rng.integers(2)))
        cand, states = _partition_once(program, W, H, flip, None if t == 0 else rng)
        area_error = sum(((r.area_m2 - r.target_m2) / r.target_m2) ** 2 for r in cand.rooms)
        ranked.append(((len(missing_adjacencies(cand)) + area_error, _skew(cand)), t, cand, states))
    ranked.sort(key=lambda item: item[:2])
    best = ranked[0][2]
    if search and (len(missing_adjacencies(best)) > 0 or structure_flaws(best) > 0):
        # the runs start from the paper's own partition (every first sub-group west/south):
        # on the examples it anneals to full connection more often than the best-scored trial
        first = next(item for item in ranked if item[1] == 0)
        starts = [first[3]] + [item[3] for item in ranked if item[1] != 0][:SEARCH_STARTS - 1]
        found = _search(program, W, H, starts, seed, t0 + time_limit_s)
        if (len(missing_adjacencies(found)), structure_flaws(found)) < (len(missing_adjacencies(best)),
                                                                        structure_flaws(best)):
            best = found
    fixed = frozenset(r.name for r in program.rooms if r.kind == "stair") if program.storeys > 1 else frozenset()
    for s in range(program.storeys):
        best = swap_to_connect(best, s, fixed)
    return best


SEARCH_ITERATIONS = 2000     # annealing steps of one run on one storey
SEARCH_RESTARTS = 24         # runs at most (each from the partition, then from the best so far, in turn)
SEARCH_STARTS = 1            # best partitions the runs start from (more gave no gain on the examples)
DESCENT_STEPS = 4            # improving steps of the descent after a run that left connections missing
SEARCH_POLISH = 400          # steps a run goes on once it meets every connection
SEARCH_AREA_GOAL = 0.2       # runs go on (within the budget) while a room is further than this off its area:
                             # the pieces around a stair have fixed areas, and a later step rarely mends them


def _scorer(program: Program, names, W: float, H: float) -> Scorer:
    """The search's scorer of one storey: a connection counts when its rooms share a door and a
    wall; one with less than the proxy optimization's slack (``DOOR_SLACK_M``) to spare costs
    energy, since the casting's wall moves may take it."""
    from .proxy import DOOR_SLACK_M, NO_ASPECT_KINDS
    names = set(names)
    kinds = {r.name: r.kind for r in program.rooms}
    stairs = frozenset(n for n in names if kinds[n] == "stair") if program.storeys > 1 else frozenset()
    ratio = {n: MAX_RATIO_STAIR if n in stairs else MAX_RATIO if kinds[n] not in NO_ASPECT_KINDS or kinds[n] == "stair"
             else MAX_RATIO_PASSAGE for n in names}
    return Scorer(tuple((a, b) for a, b in program.adjacency if a in names and b in names),
                  {r.name: r.area_m2 for r in program.rooms if r.name in names},
                  frozenset(n for n in names if kinds[n] not in NO_ASPECT_KINDS),
                  program.door_m[0] + program.wall_thickness_m - 1e-6, max(W, H) / 10.0, ratio, DOOR_SLACK_M,
                  stairs, SPAN_SOFT_M)


def structure_flaws(layout: Layout) -> int:
    """Rooms of a layout that break the Structure tool's rules (see :meth:`Scorer.structure_flaws`)."""
    W, H = layout.outline_m
    rects = {r.name: r.rect for r in layout.rooms}
    return sum(_scorer(layout.program, [r.name for r in layout.rooms if r.storey == s], W, H).structure_flaws(rects)
               for s in range(layout.program.storeys))


def _search(program: Program, W: float, H: float, starts: list[dict], seed: int, deadline: float) -> Layout:
    """Anneal the slicing trees of every storey (reference storey first), see :mod:`.search`.

    ``starts`` are the slicing trees of the best partitions, by storey. Runs restart (from
    those partitions in turn, every other run from the best found so far) until every
    storey meets its connections or the runs or the time are used up; the best layout by (rooms past the hard limits, missing connections, energy)
    summed over the storeys is kept. A storey around a stair is searched for both ways of
    cutting the space around the stair.
    """
    areas = {r.name: r.area_m2 for r in program.rooms}
    states = starts[0]
    order = list(states)                      # reference storey first (as partitioned)
    ref = order[0]
    names_of = {s: [r.name for r in program.rooms if r.storey == s] for s in range(program.storeys)}
    stairs_of = {s: [r.name for r in program.rooms if r.storey == s and r.kind == "stair"]
                 for s in range(program.storeys)}
    scorers = {s: _scorer(program, names_of[s], W, H) for s in order}
    floor = len(impossible_connections(program))        # a non-planar storey misses one at least
    best_total, best_rects = None, None
    ref_best = states[ref]
    for restart in range(SEARCH_RESTARTS):
        if restart and time.perf_counter() > deadline:
            break
        start_state = starts[(restart // 2) % len(starts)][ref] if restart % 2 == 0 else ref_best
        st, key = _run(start_state, areas, scorers[ref], seed + 7919 * restart, deadline)
        rects = st.rects(areas)
        total = list(key)
        ref_stairs = [rects[n] for n in stairs_of[ref]]
        for k, s in enumerate(order[1:], start=1):
            rest_names = [n for n in names_of[s] if n not in stairs_of[s]]
            placed = list(zip(stairs_of[s], ref_stairs))
            best_s = None
            for variant in (0, 1):
                start = _around_state(program, W, H, s, rest_names, placed, areas, variant)
                if start is None:
                    continue
                got, ks = start, scorers[s].key(start.rects(areas))
                if ks[:2] != (0, 0):
                    got, ks = _run(start, areas, scorers[s], seed + 104729 * restart + 31 * k + variant, deadline)
                if best_s is None or ks < best_s[0]:
                    best_s = (ks, got)
            if best_s is None:           # pieces the storey's rooms cannot fill: the partition's own
                best_s = (scorers[s].key(states[s].rects(areas)), states[s])
            ks, st_s = best_s
            total = [a + b for a, b in zip(total, ks)]
            rects.update(st_s.rects(areas))
        if best_total is None or tuple(total) < best_total:
            best_total, best_rects, ref_best = tuple(total), rects, st
            best_flaws = sum(sc.structure_flaws(best_rects) for sc in scorers.values())
            best_area = max(abs(rect_area(best_rects[n]) / a - 1.0) for n, a in areas.items())
        if best_total[0] == 0 and best_total[1] <= floor and best_flaws == 0 and best_area <= SEARCH_AREA_GOAL:
            break
    rooms = tuple(PlacedRoom(r.name, r.kind, r.storey, (tuple(float(v) for v in best_rects[r.name]),), r.area_m2)
                  for r in program.rooms)
    return Layout(program, (W, H), rooms)


def _run(state: StoreyState, areas, scorer: Scorer, seed: int, deadline: float):
    """One run of the search on a storey: annealing, then, if it left connections missing or
    rooms past the limits, a best-improvement descent over the whole neighbourhood
    (on the 14-room example it completes about one failed run in five for a third of the cost)."""
    st, key = anneal(state, areas, scorer, SEARCH_ITERATIONS, seed, deadline, polish=SEARCH_POLISH)
    if key[:2] != (0, 0) and time.perf_counter() < deadline:
        st, key = descend(st, areas, scorer, max_steps=DESCENT_STEPS, deadline=deadline)
    return st, key


def _around_state(program, W, H, s, rest, placed, areas, variant) -> Optional[StoreyState]:
    """A starting state of a storey around fixed stairs: pieces cut one way, rooms dealt (§4)."""
    regions = [(0.0, 0.0, W, H)]
    for _, srect in placed:
        regions = [piece for reg in regions for piece in _cut_out(reg, srect, variant)]
    if len(rest) < len(regions):
        return None
    names = [r.name for r in program.rooms if r.storey == s]
    graph = _graph(program, names)
    rank = _rank_key(program, {n: len(graph[n]) for n in names})
    groups = _deal(regions, rest, areas, graph, rank)
    trees = tuple(partition_tree(reg, g, areas, graph, rank) for reg, g in zip(regions, groups))
    return StoreyState(tuple(regions), trees, tuple(placed))


def _skew(layout: Layout) -> float:
    """Σ ((u − v) / max(u, v))² over the rooms that have an aspect term (eq. 3)."""
    from .proxy import NO_ASPECT_KINDS
    total = 0.0
    for r in layout.rooms:
        if r.kind in NO_ASPECT_KINDS:
            continue
        x0, y0, x1, y1 = r.rect
        u, v = x1 - x0, y1 - y0
        total += ((u - v) / max(u, v)) ** 2
    return total


def _partition_once(program: Program, W: float, H: float, flip, rng=None) -> tuple[Layout, dict]:
    """One partition of every storey; also the slicing trees, by storey, reference storey first."""
    areas = {r.name: r.area_m2 for r in program.rooms}
    rects: dict[str, Rect] = {}
    states: dict[int, StoreyState] = {}
    stair_by_storey = {s: [r.name for r in program.rooms if r.storey == s and r.kind == "stair"]
                       for s in range(program.storeys)}
    ref = next((s for s in range(program.storeys) if stair_by_storey[s]), None)
    order = list(range(program.storeys))
    if ref is not None:
        order.remove(ref)
        order.insert(0, ref)
    ref_stairs: list[Rect] = []
    for s in order:
        names = [r.name for r in program.rooms if r.storey == s]
        graph = _graph(program, names)
        rank = _rank_key(program, {n: len(graph[n]) for n in names})
        stairs = stair_by_storey[s]
        if s == ref or not stairs or not ref_stairs:
            outline = (0.0, 0.0, W, H)
            tree = partition_tree(outline, names, areas, graph, rank, flip)
            states[s] = StoreyState((outline,), (tree,))
            rects.update(tree_rects(tree, outline, areas))
            if s == ref:
                ref_stairs = [rects[n] for n in stairs]
            continue
        # stairs of this storey take the reference rectangles; the rest is partitioned around
        placed = list(zip(stairs, ref_stairs))
        for n, r in placed:
            rects[n] = r
        rest = [n for n in names if n not in {p[0] for p in placed}]
        regions = [(0.0, 0.0, W, H)]
        for _, srect in placed:
            regions = [piece for reg in regions for piece in _cut_out(reg, srect)]
        if not rest:
            states[s] = StoreyState((), (), tuple(placed))
            continue
        if len(rest) < len(regions):
            raise DocumentError("rooms", f"storey {s} needs at least {len(regions)} rooms besides the stair "
                                "to fill the space around it")
        trees = []
        for region, group in zip(regions, _deal(regions, rest, areas, graph, rank, rng)):
            trees.append(partition_tree(region, group, areas, graph, rank, flip))
            rects.update(tree_rects(trees[-1], region, areas))
        states[s] = StoreyState(tuple(regions), tuple(trees), tuple(placed))
    rooms = tuple(PlacedRoom(r.name, r.kind, r.storey, (tuple(float(v) for v in rects[r.name]),), r.area_m2)
                  for r in program.rooms)
    return Layout(program, (W, H), rooms), states


def _cut_out(region: Rect, hole: Rect, variant: Optional[int] = None) -> list[Rect]:
    """``region`` minus ``hole`` as rectangles (``region`` itself if they do not overlap)."""
    x0, y0, x1, y1 = region
    if hole[0] >= x1 - 1e-9 or hole[2] <= x0 + 1e-9 or hole[1] >= y1 - 1e-9 or hole[3] <= y0 + 1e-9:
        return [region]
    h = (max(x0, hole[0]), max(y0, hole[1]), min(x1, hole[2]), min(y1, hole[3]))
    local = _regions_around(x1 - x0, y1 - y0, (h[0] - x0, h[1] - y0, h[2] - x0, h[3] - y0), variant)
    return [(r[0] + x0, r[1] + y0, r[2] + x0, r[3] + y0) for r in local]
