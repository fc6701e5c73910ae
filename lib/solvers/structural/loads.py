"""Loads, capacities and feasibility of a structural grid (Steiner et al. 2016, §4.4–4.5).

Loads (§4.4). Each slab side of length l is loaded by the part of the slab closer to it than
to any other side: the 45° lines from the corners split the side into a triangle over
[0, a/2], a rectangle over [a/2, l − a/2] and a triangle over [l − a/2, l], where a is the
slab's shorter side; the load intensity along the side is q(s) = min(s, a/2, l − s) times
C_ceil (kN/m). Every beam on the side receives the part of each of the three areas that lies
over it, as a force w(f) at the centroid of that part: the centre of the interval for the
rectangle, 2/3 of the way from the corner for a whole triangle, the exact centroid for a
partial one. Wall beams carry the sum of their forces (eq. 4); real beams pass them to their
two columns as simply supported reactions (eq. 5).

Initial loads ω_I come from the level above: a real column carries the load of the column
standing on it; the load of a wall above (its beams and the concentrated loads of its wall
columns) is applied to this level's beams at the same place, spread evenly along a wall
beam's length, as a point force where a wall column stood. Over an opening below it lands
on the lintel, which carries it to the jambs.

Capacities (§4.5): wall beams Ω = l·T_wall·C_wall (eq. 6); real columns Ω = C_col; wall
columns Ω = β·A_b·C_concentrate (eqs. 7–8) with

    β = (1 + 0.3 a_l/h_c)(1.5 − 1.1 A_b/A_cf),   1 ≤ β ≤ min(1.25 + a_l/(2 h_c), 1.5),

A_cf = Σ over the wall beams meeting the column of min(l/2, h_c·sin30°/sin60°)·T_wall and
h_c half the storey height. Feasibility: ω ≤ Ω for columns and wall beams (eqs. 9–10); the
wall beams at an infeasible wall column are infeasible too.

Choices the paper leaves open:

- The upper bound of β is printed as "min(1.25 a_l/2h_c, 1.5)", which is below the lower
  bound 1 for a load near a wall's end; Eurocode 6 (EN 1996-1-1, 6.1.3) that the paper cites
  has 1.25 + a_l/(2 h_c), used here.
- A_b, the loaded area, is a bearing as wide as the wall is thick: A_b = T_wall².
- a_l is measured from the column's centre to the nearer end of the straight wall it sits
  on, less half the bearing (T_wall/2), and never below 0; on a wall junction the longest
  such distance of the walls through the column is used.
- Real beams carry no load themselves (their capacity is 0 and their load is passed on), so
  eq. (10) is vacuous for them; their limit is the 8 m span of §4.2, as in eq. (17). A slab
  whose shorter side exceeds the same 8 m span cannot be carried either and is infeasible.
- Void slabs carry no ceiling load.
"""
from __future__ import annotations

import bisect
import math
from dataclasses import dataclass
from typing import Optional

import numpy as np

from lib.model import Materials

from .grid import BEAM_REAL, BEAM_WALL, Grid

MAX_SPAN_M = 8.0
_EPS = 1e-6
_TAN30 = math.sin(math.radians(30)) / math.sin(math.radians(60))


@dataclass(frozen=True)
class LevelAnalysis:
    """Loads ω, capacities Ω and feasibility of every element of one grid (kN)."""

    column_load_kN: tuple[float, ...]
    column_capacity_kN: tuple[float, ...]
    column_feasible: tuple[bool, ...]
    beam_load_kN: tuple[float, ...]
    beam_capacity_kN: tuple[Optional[float], ...]
    beam_feasible: tuple[bool, ...]
    slab_load_kN: tuple[float, ...]
    slab_feasible: tuple[bool, ...]
    column_beta: tuple[Optional[float], ...]
    total_applied_kN: float

    @property
    def feasible(self) -> bool:
        return all(self.column_feasible) and all(self.beam_feasible) and all(self.slab_feasible)

    def n_infeasible(self) -> int:
        return (sum(not f for f in self.column_feasible) + sum(not f for f in self.beam_feasible)
                + sum(not f for f in self.slab_feasible))


def side_load_pieces(l: float, a: float, s0: float, s1: float):
    """Parts of one slab side's load areas over [s0, s1], as (area m², centroid s) pairs.

    The side has length ``l`` (m) and the slab's shorter side is ``a`` (m); positions ``s``
    are measured from the side's start. Pieces: triangle on [0, a/2], rectangle on
    [a/2, l − a/2], triangle on [l − a/2, l] (§4.4, Fig. 5a).

    Examples
    --------
    >>> [(round(A, 6), round(s, 6)) for A, s in side_load_pieces(4.0, 4.0, 0.0, 4.0)]
    [(2.0, 1.333333), (2.0, 2.666667)]
    """
    h = a / 2.0
    out = []
    # triangle 1: q = s on [0, h]
    lo, hi = max(s0, 0.0), min(s1, h)
    if hi - lo > _EPS:
        area = (hi * hi - lo * lo) / 2.0
        out.append((area, (2.0 / 3.0) * (hi ** 3 - lo ** 3) / (hi * hi - lo * lo)))
    # rectangle: q = h on [h, l - h]
    lo, hi = max(s0, h), min(s1, l - h)
    if hi - lo > _EPS:
        out.append((h * (hi - lo), (lo + hi) / 2.0))
    # triangle 2: q = l - s on [l - h, l]
    lo, hi = max(s0, l - h), min(s1, l)
    if hi - lo > _EPS:
        tlo, thi = l - hi, l - lo          # t = l - s runs over [tlo, thi]
        area = (thi * thi - tlo * tlo) / 2.0
        t_c = (2.0 / 3.0) * (thi ** 3 - tlo ** 3) / (thi * thi - tlo * tlo)
        out.append((area, l - t_c))
    return out


class _LineIndex:
    """Beams by line, sorted along it, for finding the beams on a slab side."""

    def __init__(self, grid: Grid):
        self.lines: dict = {}
        for k, b in enumerate(grid.beams):
            if b.y0 == b.y1:
                key, a, c = ("h", b.y0), b.x0, b.x1
            else:
                key, a, c = ("v", b.x0), b.y0, b.y1
            self.lines.setdefault(key, []).append((a, c, k))
        self.starts = {}
        for key, items in self.lines.items():
            items.sort()
            self.starts[key] = [it[0] for it in items]

    def between(self, key, lo: float, hi: float):
        items = self.lines.get(key)
        if not items:
            return []
        k = bisect.bisect_right(self.starts[key], lo + _EPS) - 1
        k = max(k, 0)
        out = []
        while k < len(items) and items[k][0] < hi - _EPS:
            a, c, idx = items[k]
            if c > lo + _EPS:
                out.append((a, c, idx))
            k += 1
        return out

    def covering(self, key, p: float):
        return [it for it in self.between(key, p - 2 * _EPS, p + 2 * _EPS) if it[0] - _EPS <= p <= it[1] + _EPS]


LineIndex = _LineIndex        # public name for the other modules of the package


def slab_sides(rect):
    """The four sides of a slab ``(x0, y0, x1, y1)``: (line key, lo, hi), south, north, west, east."""
    x0, y0, x1, y1 = rect
    return ((("h", y0), x0, x1), (("h", y1), x0, x1), (("v", x0), y0, y1), (("v", x1), y0, y1))


def slab_side_loads(grid: Grid, C_ceil_kN_m2: float, index: Optional[_LineIndex] = None):
    """The load of every slab side on every beam it lies on (eq. 4, §4.4), one stretch at a time.

    Yields
    ------
    (slab index, side index into :func:`slab_sides`, beam index, s0, s1, forces)
        ``[s0, s1]`` is the stretch of the side (m from the side's start) over the beam, and
        ``forces`` the ``(kN, position from the beam's start m)`` of its load-area pieces.
    """
    index = index or _LineIndex(grid)
    for n, slab in enumerate(grid.slabs):
        if slab.is_void:
            continue
        x0, y0, x1, y1 = slab.rect
        a = min(x1 - x0, y1 - y0)
        for side, (key, lo, hi) in enumerate(slab_sides(slab.rect)):
            l = hi - lo
            for ba, bc, idx in index.between(key, lo, hi):
                s0, s1 = max(ba, lo) - lo, min(bc, hi) - lo
                yield n, side, idx, s0, s1, [(area * C_ceil_kN_m2, lo + s - ba)
                                             for area, s in side_load_pieces(l, a, s0, s1)]


def slab_beam_forces(grid: Grid, C_ceil_kN_m2: float, index: Optional[_LineIndex] = None):
    """Forces of every slab on its beams: list of (beam index, position from beam start m, kN)."""
    return [(idx, s, w) for _, _, idx, _, _, pieces in slab_side_loads(grid, C_ceil_kN_m2, index)
            for w, s in pieces]


def inherited_force_targets(grid: Grid, index: Optional[_LineIndex] = None):
    """Where every force of ``grid.inherited_forces`` (ω_I, from the level above) lands.

    A wall's load is spread along the beams under it (over the stretches it covers, in
    proportion to their lengths); a point load (a wall column above) lands on a wall beam
    through its point (any beam when there is no wall beam), else on the column standing
    there, else nowhere.

    Yields
    ------
    (force index, beam index or None, column index or None, kN, position from the beam's start m)
    """
    index = index or _LineIndex(grid)
    pos = None
    for n, (x0, y0, x1, y1, w) in enumerate(grid.inherited_forces):
        if x0 == x1 and y0 == y1:
            hits = index.covering(("h", y0), x0) + index.covering(("v", x0), y0)
            if not hits:
                pos = pos if pos is not None else {(c.x, c.y): k for k, c in enumerate(grid.columns)}
                k = pos.get((x0, y0))
                if k is not None:
                    yield n, None, k, w, 0.0
                continue
            walls = [h for h in hits if grid.beams[h[2]].kind == BEAM_WALL]
            _, _, idx = (walls or hits)[0]
            b = grid.beams[idx]
            yield n, idx, None, w, abs(x0 - b.x0) + abs(y0 - b.y0)
            continue
        key, lo, hi = (("h", y0), min(x0, x1), max(x0, x1)) if y0 == y1 else (("v", x0), min(y0, y1), max(y0, y1))
        parts = [(max(a, lo), min(c, hi), idx) for a, c, idx in index.between(key, lo, hi)]
        covered = sum(q - p for p, q, _ in parts)
        if covered <= _EPS:
            continue
        for p, q, idx in parts:
            # the load over a stretch this level has no beam for (none, normally) is shared out
            b = grid.beams[idx]
            yield n, idx, None, w * (q - p) / covered, (p + q) / 2.0 - (b.x0 if y0 == y1 else b.y0)


def beam_reactions(length_m: float, load_kN: float, moment_kNm: float) -> tuple[float, float]:
    """Reactions (kN) at a simply supported real beam's start and end columns (eq. 5).

    ``moment_kNm`` is Σ w·s of its forces about its start: the end column takes that over the
    length, the start column the rest.

    Examples
    --------
    >>> beam_reactions(4.0, 10.0, 10.0)
    (7.5, 2.5)
    """
    r_j = moment_kNm / length_m
    return load_kN - r_j, r_j


def wall_column_terms(grid: Grid, k: int, T_wall_m: float, chains=None, wall_beams=None) -> dict:
    """a_l, h_c, A_b and A_cf of wall column ``k`` (eq. 8), as :func:`analyze_grid` takes them.

    ``chains`` (:func:`_wall_chains`) and ``wall_beams`` (the indices of the wall beams that
    meet the column) are computed when not given.
    """
    c = grid.columns[k]
    h_c = grid.height_m / 2.0
    spread = h_c * _TAN30
    if wall_beams is None:
        wall_beams = [e for e, b in enumerate(grid.beams) if b.kind == BEAM_WALL and k in (b.i, b.j)]
    A_cf = sum(min(grid.beams[e].length_m / 2.0, spread) * T_wall_m for e in wall_beams)
    a_l = 0.0
    for key, p in ((("h", c.y), c.x), (("v", c.x), c.y)):
        for a, e in (chains if chains is not None else _wall_chains(grid)).get(key, ()):
            if a - _EPS <= p <= e + _EPS:
                a_l = max(a_l, min(p - a, e - p) - T_wall_m / 2.0)
    A_b = T_wall_m * T_wall_m
    return {"a_l_m": max(a_l, 0.0), "h_c_m": h_c, "A_b_m2": A_b, "A_cf_m2": max(A_cf, A_b)}


def _wall_chains(grid: Grid):
    """Per wall line, the merged [a, b] extents of contiguous wall beams."""
    chains: dict = {}
    for b in grid.beams:
        if b.kind != BEAM_WALL:
            continue
        key, a, c = (("h", b.y0), b.x0, b.x1) if b.y0 == b.y1 else (("v", b.x0), b.y0, b.y1)
        chains.setdefault(key, []).append((a, c))
    for key, iv in chains.items():
        iv.sort()
        merged = []
        for a, c in iv:
            if merged and a <= merged[-1][1] + _EPS:
                merged[-1] = (merged[-1][0], max(merged[-1][1], c))
            else:
                merged.append((a, c))
        chains[key] = merged
    return chains


def beta_concentrated(a_l_m: float, h_c_m: float, A_b_m2: float, A_cf_m2: float) -> float:
    """Enhancement factor β for a concentrated load on a wall (eq. 8, EN 1996-1-1 6.1.3).

    Parameters
    ----------
    a_l_m : distance from the wall's nearer end to the loaded area (m)
    h_c_m : height to the level of the load, half the storey height (m)
    A_b_m2 : loaded area (m²)
    A_cf_m2 : effective bearing area at mid-height (m²)

    Examples
    --------
    >>> beta_concentrated(0.0, 1.5, 0.0625, 0.25)   # at a wall end the cap 1.25 applies
    1.225
    >>> beta_concentrated(3.0, 1.5, 0.0625, 0.5)
    1.5
    """
    raw = (1.0 + 0.3 * a_l_m / h_c_m) * (1.5 - 1.1 * A_b_m2 / A_cf_m2)
    upper = min(1.25 + a_l_m / (2.0 * h_c_m), 1.5)
    return float(min(max(raw, 1.0), upper))


def analyze_grid(grid: Grid, materials: Materials, C_col_kN: Optional[float] = None,
                 max_span_m: float = MAX_SPAN_M) -> LevelAnalysis:
    """Loads ω, capacities Ω and feasibility of one level's grid (eqs. 4–10).

    Parameters
    ----------
    grid : Grid
    materials : Materials
        C_ceil (kN/m²), C_wall (kN/m²), C_concentrate (kN/m²), wall thickness (m).
    C_col_kN : float, optional
        Capacity of a real column (kN); ``materials.C_col_kN`` when None.
    max_span_m : float
        Longest real beam and slab span (m), 8 m after §4.2.
    """
    T = materials.wall_thickness_m
    C_col = materials.C_col_kN if C_col_kN is None else C_col_kN
    index = _LineIndex(grid)
    nb, nc = len(grid.beams), len(grid.columns)
    beam_w = np.zeros(nb)
    beam_m = np.zeros(nb)       # Σ w·s about the beam's start, for eq. (5)
    slab_load = []
    for slab in grid.slabs:
        slab_load.append(0.0 if slab.is_void else slab.area_m2 * materials.C_ceil_kN_m2)
    for idx, s, w in slab_beam_forces(grid, materials.C_ceil_kN_m2, index):
        beam_w[idx] += w
        beam_m[idx] += w * s
    total = float(sum(slab_load))
    col_load = np.array([c.initial_load_kN for c in grid.columns], float)
    total += float(col_load.sum())
    for x0, y0, x1, y1, w in grid.inherited_forces:
        total += w
    for _, idx, k, w, s in inherited_force_targets(grid, index):
        if idx is None:
            col_load[k] += w
        else:
            beam_w[idx] += w
            beam_m[idx] += w * s
    beam_load = beam_w.copy()
    for k, b in enumerate(grid.beams):
        if b.kind == BEAM_REAL:
            r_i, r_j = beam_reactions(b.length_m, beam_w[k], beam_m[k])
            col_load[b.i] += r_i
            col_load[b.j] += r_j
    # capacities
    chains = _wall_chains(grid)
    wall_beams_at = [[] for _ in range(nc)]
    for k, b in enumerate(grid.beams):
        if b.kind == BEAM_WALL:
            wall_beams_at[b.i].append(k)
            wall_beams_at[b.j].append(k)
    col_cap = np.zeros(nc)
    col_beta: list = [None] * nc
    for k, c in enumerate(grid.columns):
        if not c.is_wall:
            col_cap[k] = C_col
            continue
        t = wall_column_terms(grid, k, T, chains, wall_beams_at[k])
        beta = beta_concentrated(t["a_l_m"], t["h_c_m"], t["A_b_m2"], t["A_cf_m2"])
        col_beta[k] = beta
        col_cap[k] = beta * t["A_b_m2"] * materials.C_concentrate_kN_m2
    col_ok = col_load <= col_cap * (1 + 1e-9) + 1e-9
    beam_cap: list = []
    beam_ok = np.ones(nb, bool)
    for k, b in enumerate(grid.beams):
        if b.kind == BEAM_WALL:
            cap = b.length_m * T * materials.C_wall_kN_m2
            beam_cap.append(cap)
            beam_ok[k] = beam_load[k] <= cap * (1 + 1e-9) + 1e-9
        else:
            beam_cap.append(None)
            beam_ok[k] = b.length_m <= max_span_m + _EPS
    for k, c in enumerate(grid.columns):
        if c.is_wall and not col_ok[k]:
            for e in wall_beams_at[k]:
                beam_ok[e] = False
    slab_ok = tuple(s.is_void or min(s.rect[2] - s.rect[0], s.rect[3] - s.rect[1]) <= max_span_m + _EPS
                    for s in grid.slabs)
    return LevelAnalysis(tuple(float(v) for v in col_load), tuple(float(v) for v in col_cap),
                         tuple(bool(v) for v in col_ok), tuple(float(v) for v in beam_load), tuple(beam_cap),
                         tuple(bool(v) for v in beam_ok), tuple(slab_load), slab_ok, tuple(col_beta), total)


def inherited_beam_loads(grid: Grid) -> np.ndarray:
    """The part of every beam's load (kN) that comes down from the walls above (§4.4's ω_I).

    The same distribution as :func:`analyze_grid`: a wall's load spread along the beams under
    it, a wall column's point load on the (wall) beam through its point.
    """
    out = np.zeros(len(grid.beams))
    for _, idx, _, w, _ in inherited_force_targets(grid):
        if idx is not None:
            out[idx] += w
    return out


def carried_loads(grid: Grid, analysis: LevelAnalysis) -> dict:
    """The loads this level passes down as ω_I of the level below."""
    return {"columns": list(analysis.column_load_kN),
            "beams": [w if b.kind == BEAM_WALL else 0.0 for b, w in zip(grid.beams, analysis.beam_load_kN)]}
