"""Local search over slicing trees for layouts that meet the program's connections.

The partition of §4 builds a *slicing tree*: every inner node cuts its region in two in
proportion to the areas below it, every leaf is a room. The paper then swaps rooms of
similar area while that lowers the missing connections. That pass is a one-move
hill-climb and leaves hubs such as a corridor with eight neighbours short of doors
(5 of 12 connections missing on the office floor). Beyond the paper, this module runs a
seeded simulated annealing on the tree itself, started from the paper's partition, with
the moves

- flip the cut of an inner node (vertical ↔ horizontal),
- exchange the two sides of an inner node,
- exchange two rooms (the paper's swap, for any two rooms: the areas are re-split),
- prune a subtree and graft it next to another node, on either side, cut either way,
- (around a stair) move a subtree to another piece of the storey,
- (aimed, ``JOIN_PROBABILITY`` of the moves while connections are missing) graft a room
  of a missing pair beside the other room or a near ancestor of it, or re-cut a node on
  the path between them,

followed, when a run ends with connections missing, by :func:`descend`, a best-improvement
descent over all flips, side and room exchanges and grafts of the rooms of missing pairs.

Every tree gives exact areas (the cuts follow the areas), so the energy is

    E = 10·missing + 2·Σ tight + λ·(3·Σ((a − A)/A)² + Σ eq.(3) + 15·Σ thin² + 2·Σ over²)

with ``missing`` the program pairs whose rectangles share less than ``door + wall``;
``tight`` = shortfall / slack for a pair sharing less than that plus ``slack`` (0.6 m,
the proxy optimization's ``DOOR_SLACK_M``: the casting moves wall lines by up to 0.3 m);
``a`` and ``A`` a room's area and target (they differ in the pieces around a stair, whose
areas are fixed, and when the program does not fill the outline); eq. (3) the aspect term
of the proxy cost for the rooms that have one; ``thin`` = ``max(0, m − min(u, v)) / m``
with ``m = max(W, H)/10`` the optimization's least extent (§5.2); ``over`` the side ratio
beyond 3 (10 for hall, entry, porch). ``λ`` grows from 0.02 to 1 over the first 60 % of a
run (a continuation: rooms first meet, then take shape; with full weights from the start
the walk rarely reached a fully connected 14-room plan). Layouts are ranked by
(rooms past the hard limits, missing connections, E): a room more than 35 % off its
area, thinner than 0.8·m or 1.5 past its side ratio is not the room asked for, so no
connection is bought with such a room; then missing connections come first. Two
rectangles share exactly the overlap of their touching sides, so a tree is scored without
building the wall grid (a test checks this against the grid).

A layout goes on to the Structure tool, whose rules (Steiner et al. 2016, §3.2) want every
room shorter than 8 m and a stair room long enough for its straight stair (both flights of a
3 m storey at 17.5/28 cm, 4.8 m, plus a landing as deep as the stair is wide, at most 1.5 m,
and ``STAIR_MARGIN_M``). The energy adds, per room, ``3·((l − 7.6)/7.6)²`` past 7.6 m (the
proxy optimization's span limit) and ``3·((need − l)/need)²`` for a stair room short of its
run, with its long side ``l``, and ``STRUCTURE_WEIGHT`` = 4 for each room that breaks one of
these rules (past 7.9 m, or short of the run): under a missing connection's 10, so no
connection is given up for them, and over the shape terms, so a layout that passes them wins.
A stair's side ratio may reach 5 (a 9 m² stair is 1.45 × 6.25 m). On several storeys the
reference storey (the one the stair is placed on) is searched
first; the other storeys are searched around its stair, for both ways of cutting the
space around the stair into pieces; if an upper storey still misses connections the
reference storey is searched again from another seed, within the budget.
"""
from __future__ import annotations

import math
import random
import time
from dataclasses import dataclass
from typing import Optional, Union

from lib.model.layout import Rect

Tree = Union[str, tuple]          # a room name, or (axis, first, second) with axis "x" or "y"
MISSING_WEIGHT = 10.0
TIGHT_WEIGHT = 2.0
AREA_WEIGHT = 3.0
THIN_WEIGHT = 15.0
RATIO_WEIGHT = 2.0
SHAPE_START = 0.02         # weight of the shape terms at the start of a run ...
SHAPE_RAMP = 0.6           # ... growing geometrically to 1 over this share of the run
JOIN_PROBABILITY = 0.2     # share of moves that graft a room of a missing pair beside the other
HARD_AREA = 0.35           # a room more than 35 % off its area is not the room asked for
HARD_THIN = 0.8            # a room thinner than 0.8 × least extent is not a usable room
HARD_RATIO_EXCESS = 1.5    # nor one 1.5 past its largest side ratio
MAX_RATIO = 3.0             # rooms with an aspect term
MAX_RATIO_PASSAGE = 10.0    # hall, entry, porch
MAX_RATIO_STAIR = 5.0       # a straight stair is a strip: 1.45 × 6.25 m for 9 m² (Structure rules)
# The Structure tool's rules (Steiner et al. 2016, §3.2), which a layout sent there must pass:
SPAN_SOFT_M = 7.6           # rooms shorter than 8 m, with room for the casting's 0.3 m moves (as the proxy's span term)
SPAN_HARD_M = 7.9           # a room longer than this is counted as breaking the 8 m rule
STAIR_RUN_M = 4.8           # both flights of a 3 m storey at 17.5/28 cm; the landing adds the stair's width
STAIR_WIDTH_MAX_M = 1.5
STAIR_MARGIN_M = 0.1        # the proxy may widen the stair by 0.1 m (its run follows); the casting keeps stair lines
STRUCTURE_WEIGHT = 4.0      # energy per room that breaks one of those rules (under a missing connection's 10)
TOUCH_M = 1e-6


# ---- trees -------------------------------------------------------------------------------

def tree_area(tree: Tree, areas: dict[str, float], cache: Optional[dict] = None) -> float:
    """Total area below a node.

    ``cache`` (a dict kept for one set of areas) memoizes subtrees by identity: the search
    shares unchanged subtrees between states, and each entry keeps its subtree alive so
    an identity is never reused while cached.
    """
    if isinstance(tree, str):
        return areas[tree]
    if cache is not None:
        got = cache.get(id(tree))
        if got is None or got[0] is not tree:
            got = cache[id(tree)] = (tree, tree_area(tree[1], areas, cache) + tree_area(tree[2], areas, cache))
        return got[1]
    return tree_area(tree[1], areas) + tree_area(tree[2], areas)


def tree_rects(tree: Tree, region: Rect, areas: dict[str, float], out: Optional[dict] = None,
               cache: Optional[dict] = None) -> dict[str, Rect]:
    """Rectangles of the leaves: each cut splits its region in proportion to the areas below.

    ``("x", a, b)`` cuts with a vertical line, ``a`` to the west; ``("y", a, b)`` with a
    horizontal line, ``a`` to the south.

    Examples
    --------
    >>> tree_rects(("x", "a", ("y", "b", "c")), (0, 0, 4, 2), {"a": 4, "b": 2, "c": 2})
    {'a': (0, 0, 2.0, 2), 'b': (2.0, 0, 4, 1.0), 'c': (2.0, 1.0, 4, 2)}
    """
    out = {} if out is None else out
    _rects(tree, *region, areas, out, {} if cache is None else cache)
    return out


def _area(tree, areas, cache) -> float:
    if type(tree) is str:
        return areas[tree]
    got = cache.get(id(tree))
    if got is not None and got[0] is tree:
        return got[1]
    value = _area(tree[1], areas, cache) + _area(tree[2], areas, cache)
    cache[id(tree)] = (tree, value)
    return value


def _rects(tree, x0, y0, x1, y1, areas, out, cache) -> None:
    if type(tree) is str:
        out[tree] = (x0, y0, x1, y1)
        return
    axis, a, b = tree
    aa, ab = _area(a, areas, cache), _area(b, areas, cache)
    frac = aa / (aa + ab)
    if axis == "x":
        xm = x0 + frac * (x1 - x0)
        _rects(a, x0, y0, xm, y1, areas, out, cache)
        _rects(b, xm, y0, x1, y1, areas, out, cache)
    else:
        ym = y0 + frac * (y1 - y0)
        _rects(a, x0, y0, x1, ym, areas, out, cache)
        _rects(b, x0, ym, x1, y1, areas, out, cache)


def leaves(tree: Tree) -> list[str]:
    if isinstance(tree, str):
        return [tree]
    return leaves(tree[1]) + leaves(tree[2])


def _paths(tree: Tree, prefix=()) -> list[tuple]:
    out = [prefix]
    if not isinstance(tree, str):
        out += _paths(tree[1], prefix + (1,))
        out += _paths(tree[2], prefix + (2,))
    return out


def _get(tree: Tree, path) -> Tree:
    for k in path:
        tree = tree[k]
    return tree


def _set(tree: Tree, path, new: Tree) -> Tree:
    if not path:
        return new
    k = path[0]
    parts = list(tree)
    parts[k] = _set(tree[k], path[1:], new)
    return tuple(parts)


def _remove(tree: Tree, path) -> Tree:
    """The tree without the subtree at ``path`` (its sibling takes the parent's place)."""
    parent = path[:-1]
    sibling = _get(tree, parent)[3 - path[-1]]
    return _set(tree, parent, sibling)


# ---- scoring -----------------------------------------------------------------------------

def shared_length(a: Rect, b: Rect) -> float:
    """Length (m) of the side two non-overlapping rectangles share (0 if they do not touch)."""
    if abs(a[2] - b[0]) < TOUCH_M or abs(b[2] - a[0]) < TOUCH_M:
        return max(0.0, min(a[3], b[3]) - max(a[1], b[1]))
    if abs(a[3] - b[1]) < TOUCH_M or abs(b[3] - a[1]) < TOUCH_M:
        return max(0.0, min(a[2], b[2]) - max(a[0], b[0]))
    return 0.0


@dataclass(frozen=True)
class Scorer:
    """The energy of the module notes for the rooms of one storey."""

    pairs: tuple[tuple[str, str], ...]
    targets: dict
    aspect: frozenset
    need_m: float
    least_m: float
    max_ratio: dict
    slack_m: float = 0.0
    stairs: frozenset = frozenset()     # stair rooms that must hold a straight stair (several storeys)
    span_max_m: float = 0.0             # 0: no limit on a room's length

    def stair_run_m(self, short_m: float) -> float:
        """The long side a stair room needs for a straight stair as wide as it can be (≤ 1.5 m)."""
        return STAIR_RUN_M + min(short_m, STAIR_WIDTH_MAX_M) + STAIR_MARGIN_M

    def structure_flaws(self, rects: dict[str, Rect]) -> int:
        """Rooms that break the Structure rules: longer than ``SPAN_HARD_M``, or a stair room too
        short for its stair."""
        n_bad = 0
        for n in self.targets:
            r = rects[n]
            u, v = r[2] - r[0], r[3] - r[1]
            lo, hi = (u, v) if u < v else (v, u)
            if self.span_max_m and hi > SPAN_HARD_M:
                n_bad += 1
            if n in self.stairs and hi < self.stair_run_m(lo) - 1e-9:
                n_bad += 1
        return n_bad

    def missing(self, rects: dict[str, Rect]) -> int:
        need = self.need_m
        return sum(shared_length(rects[a], rects[b]) < need for a, b in self.pairs)

    def missing_pairs(self, rects: dict[str, Rect]) -> list[tuple[str, str]]:
        need = self.need_m
        return [(a, b) for a, b in self.pairs if shared_length(rects[a], rects[b]) < need]

    def soft(self, rects: dict[str, Rect]) -> float:
        return self.shape(rects)[0]

    def shape(self, rects: dict[str, Rect]) -> tuple[float, int]:
        """(area, aspect and thinness terms of the energy; rooms past the hard limits)."""
        total, flaws = 0.0, 0
        least, targets, aspect, max_ratio = self.least_m, self.targets, self.aspect, self.max_ratio
        for n, r in rects.items():
            u, v = r[2] - r[0], r[3] - r[1]
            A = targets[n]
            e = (u * v - A) / A
            total += AREA_WEIGHT * e * e
            flaws += abs(e) > HARD_AREA
            lo, hi = (u, v) if u < v else (v, u)
            if n in aspect:
                e = (hi - lo) / hi
                total += e * e
            if lo < least:
                e = (least - lo) / least
                total += THIN_WEIGHT * e * e
                flaws += lo < HARD_THIN * least
            e = hi / max(lo, 1e-9) - max_ratio[n]
            if e > 0:
                total += RATIO_WEIGHT * e * e
                flaws += e > HARD_RATIO_EXCESS
            if self.span_max_m and hi > self.span_max_m:
                e = (hi - self.span_max_m) / self.span_max_m
                total += AREA_WEIGHT * e * e + STRUCTURE_WEIGHT * (hi > SPAN_HARD_M)
            if n in self.stairs:
                need = self.stair_run_m(lo)
                if hi < need:
                    e = (need - hi) / need
                    total += AREA_WEIGHT * e * e + STRUCTURE_WEIGHT
        return total, flaws

    def energy(self, rects: dict[str, Rect]) -> tuple[float, int]:
        m = self.missing(rects)
        return MISSING_WEIGHT * m + self.soft(rects), m

    def key(self, rects: dict[str, Rect]) -> tuple[int, int, float]:
        """Ranking of layouts: rooms past the hard limits, then missing connections, then the energy.

        A connection met with less than ``slack_m`` to spare adds ``TIGHT_WEIGHT × (shortfall /
        slack)`` to the energy: the later steps move walls and may take it away.
        """
        need, full = self.need_m, self.need_m + self.slack_m
        m, tight = 0, 0.0
        for a, b in self.pairs:
            L = shared_length(rects[a], rects[b])
            if L < need:
                m += 1
            elif L < full:
                tight += (full - L) / self.slack_m
        s, flaws = self.shape(rects)
        return flaws, m, MISSING_WEIGHT * m + TIGHT_WEIGHT * tight + s


# ---- annealing ---------------------------------------------------------------------------

@dataclass(frozen=True)
class StoreyState:
    """Trees of the pieces of one storey (one piece unless a stair is cut out)."""

    regions: tuple[Rect, ...]
    trees: tuple[Tree, ...]
    fixed: tuple[tuple[str, Rect], ...] = ()

    def rects(self, areas, cache: Optional[dict] = None) -> dict[str, Rect]:
        """Rectangles of every room (the cuts follow ``areas``; scaling them changes nothing)."""
        out = dict(self.fixed)
        for reg, t in zip(self.regions, self.trees):
            tree_rects(t, reg, areas, out, cache)
        return out


def _node_paths(tree: Tree, cache: dict) -> tuple[list, list]:
    """(paths of inner nodes, paths of leaves) of a tree, memoized in ``cache``."""
    got = cache.get(id(tree))
    if got is None or got[0] is not tree:
        inner, leaf = [], []
        for p in _paths(tree):
            (leaf if isinstance(_get(tree, p), str) else inner).append(p)
        got = cache[id(tree)] = (tree, inner, leaf)
    return got[1], got[2]


def _propose(state: StoreyState, rng: random.Random, cache: Optional[dict] = None) -> Optional[StoreyState]:
    cache = {} if cache is None else cache
    trees = list(state.trees)
    k = rng.randrange(len(trees))
    t = trees[k]
    move = rng.randrange(5 if len(trees) > 1 else 4)
    inner = _node_paths(t, cache)[0]
    if move == 0 and inner:                                  # flip a cut
        p = inner[rng.randrange(len(inner))]
        axis, a, b = _get(t, p)
        trees[k] = _set(t, p, ("y" if axis == "x" else "x", a, b))
    elif move == 1 and inner:                                # exchange sides
        p = inner[rng.randrange(len(inner))]
        axis, a, b = _get(t, p)
        trees[k] = _set(t, p, (axis, b, a))
    elif move == 2:                                          # exchange two rooms
        spots = [(i, p) for i, tr in enumerate(trees) for p in _node_paths(tr, cache)[1]]
        if len(spots) < 2:
            return None
        i, j = rng.randrange(len(spots)), rng.randrange(len(spots) - 1)
        j += j >= i
        (ti, pi), (tj, pj) = spots[i], spots[j]
        ni, nj = _get(trees[ti], pi), _get(trees[tj], pj)
        trees[ti] = _set(trees[ti], pi, nj)
        trees[tj] = _set(trees[tj], pj, ni)
    else:                                                    # prune and graft (maybe to another piece)
        dest = k if move == 3 else rng.randrange(len(trees))
        inner_t, leaf_t = _node_paths(t, cache)
        sub_paths = [p for p in inner_t if p] + leaf_t
        if len(sub_paths) < 2:
            return None
        p = sub_paths[rng.randrange(len(sub_paths))]
        sub = _get(t, p)
        rest = _remove(t, p)
        trees[k] = rest
        host = trees[dest]
        targets = _node_paths(host, cache)
        targets = targets[0] + targets[1]
        q = targets[rng.randrange(len(targets))]
        node = _get(host, q)
        axis = "x" if rng.getrandbits(1) else "y"
        pair = (axis, sub, node) if rng.getrandbits(1) else (axis, node, sub)
        trees[dest] = _set(host, q, pair)
    return StoreyState(state.regions, tuple(trees), state.fixed)


def _find(tree: Tree, name: str, prefix=()) -> Optional[tuple]:
    if isinstance(tree, str):
        return prefix if tree == name else None
    return _find(tree[1], name, prefix + (1,)) or _find(tree[2], name, prefix + (2,))


def _propose_join(state: StoreyState, pair: tuple[str, str], rng: random.Random) -> Optional[StoreyState]:
    """A move aimed at one missing pair: either prune one of its rooms and graft it beside the
    other (or one of its near ancestors), or flip or exchange a cut on the path between them."""
    mover, stay = pair if rng.getrandbits(1) else pair[::-1]
    trees = list(state.trees)
    where = {}
    for i, t in enumerate(trees):
        for n in (mover, stay):
            p = _find(t, n)
            if p is not None:
                where[n] = (i, p)
    if mover not in where or stay not in where:
        return None                                   # a fixed room (stair): move the other
    i, p = where[mover]
    if rng.random() < 0.5 and where[stay][0] == i:    # re-cut on the path between the two rooms
        q = where[stay][1]
        common = 0
        while common < min(len(p), len(q)) and p[common] == q[common]:
            common += 1
        path = p if rng.getrandbits(1) else q
        spots = [path[:d] for d in range(common, len(path))]
        if spots:
            at = spots[rng.randrange(len(spots))]
            axis, a, b = _get(trees[i], at)
            new = ("y" if axis == "x" else "x", a, b) if rng.getrandbits(1) else (axis, b, a)
            trees[i] = _set(trees[i], at, new)
            return StoreyState(state.regions, tuple(trees), state.fixed)
    if not p:
        return None                                   # alone in its piece
    trees[i] = _remove(trees[i], p)
    j = where[stay][0]
    q = _find(trees[j], stay)
    up = 0                                            # mostly beside the room itself
    while up < len(q) and rng.random() >= 0.6:
        up += 1
    q = q[:len(q) - up]
    node = _get(trees[j], q)
    axis = "x" if rng.getrandbits(1) else "y"
    trees[j] = _set(trees[j], q, (axis, mover, node) if rng.getrandbits(1) else (axis, node, mover))
    return StoreyState(state.regions, tuple(trees), state.fixed)


def anneal(state: StoreyState, areas: dict[str, float], scorer: Scorer, iterations: int, seed: int,
           deadline: Optional[float] = None, t_start: float = 6.0,
           t_end: float = 0.01, polish: Optional[int] = None) -> tuple[StoreyState, tuple[int, int, float]]:
    """Seeded simulated annealing from ``state`` on the energy of the module notes.

    Returns the best state met and its :meth:`Scorer.key` (rooms past the hard limits,
    missing connections, energy), best in that order. With ``polish``, the walk stops that
    many iterations after it first meets a state with no flaw and no missing connection.
    """
    rng = random.Random(seed)
    cache: dict = {}
    paths: dict = {}

    def energy(st, lam):
        flaws, m, e = scorer.key(st.rects(areas, cache))
        return MISSING_WEIGHT * m + lam * (e - MISSING_WEIGHT * m), m, (flaws, m, e)

    lam0 = SHAPE_START
    ramp = max(1, int(SHAPE_RAMP * iterations))
    lam = lam0
    e_cur, m_cur, k_cur = energy(state, lam)
    cur, best, k_best = state, state, k_cur
    cur_missing = None
    stop = iterations
    for it in range(iterations):
        if it >= stop or (deadline is not None and (it & 63) == 0 and time.perf_counter() > deadline):
            break
        temp = t_start * (t_end / t_start) ** (it / max(1, iterations - 1))
        if it <= ramp:     # shape terms weighed in gradually (a continuation): rooms first meet, then take shape
            lam = lam0 ** (1.0 - it / ramp)
            if (it & 15) == 0:
                e_cur = energy(cur, lam)[0]
        if len(cache) > 50000:
            cache.clear()
        if len(paths) > 20000:
            paths.clear()
        if m_cur and rng.random() < JOIN_PROBABILITY:
            if cur_missing is None:
                cur_missing = scorer.missing_pairs(cur.rects(areas, cache))
            cand = _propose_join(cur, cur_missing[rng.randrange(len(cur_missing))], rng)
        else:
            cand = _propose(cur, rng, paths)
        if cand is None:
            continue
        e, m, k = energy(cand, lam)
        if e <= e_cur or rng.random() < math.exp((e_cur - e) / temp):
            cur, e_cur, m_cur, cur_missing = cand, e, m, None
            if k < k_best:
                best, k_best = cur, k
                if polish is not None and stop == iterations and k[0] == 0 and k[1] == 0:
                    stop = it + polish
    return best, k_best


def _neighbours(state: StoreyState, missing: list[tuple[str, str]]):
    """Every flip, side exchange and room exchange, and every graft of a room of a missing
    pair at any node of the storey (either side, cut either way)."""
    trees = state.trees
    for k, t in enumerate(trees):
        for p in _paths(t):
            node = _get(t, p)
            if isinstance(node, str):
                continue
            axis, a, b = node
            for new in (("y" if axis == "x" else "x", a, b), (axis, b, a)):
                yield StoreyState(state.regions, trees[:k] + (_set(t, p, new),) + trees[k + 1:], state.fixed)
    spots = [(k, p, _get(t, p)) for k, t in enumerate(trees) for p in _paths(t) if isinstance(_get(t, p), str)]
    for i in range(len(spots)):
        for j in range(i + 1, len(spots)):
            (ki, pi, ni), (kj, pj, nj) = spots[i], spots[j]
            new = list(trees)
            new[ki] = _set(new[ki], pi, nj)
            new[kj] = _set(new[kj], pj, ni)
            yield StoreyState(state.regions, tuple(new), state.fixed)
    movers = {n for pair in missing for n in pair}
    for k, t in enumerate(trees):
        for mover in sorted(movers):
            p = _find(t, mover)
            if not p:
                continue
            base = list(trees)
            base[k] = _remove(t, p)
            for j, host in enumerate(base):
                for q in _paths(host):
                    node = _get(host, q)
                    for axis in ("x", "y"):
                        for pair in ((axis, mover, node), (axis, node, mover)):
                            new = list(base)
                            new[j] = _set(host, q, pair)
                            yield StoreyState(state.regions, tuple(new), state.fixed)


def descend(state: StoreyState, areas: dict[str, float], scorer: Scorer, max_steps: int = 20,
            deadline: Optional[float] = None) -> tuple[StoreyState, tuple[int, int, float]]:
    """Best-improvement local search on :meth:`Scorer.key` over :func:`_neighbours`.

    The paper's swap pass (§4) is the room-exchange part of this neighbourhood.
    """
    cache: dict = {}
    cur = state
    k_cur = scorer.key(cur.rects(areas, cache))
    for _ in range(max_steps):
        missing = scorer.missing_pairs(cur.rects(areas, cache))
        best, k_best = None, k_cur
        for cand in _neighbours(cur, missing):
            k = scorer.key(cand.rects(areas, cache))
            if k < k_best:
                best, k_best = cand, k
        if best is None or (deadline is not None and time.perf_counter() > deadline):
            if best is not None:
                cur, k_cur = best, k_best
            break
        cur, k_cur = best, k_best
    return cur, k_cur
