"""A continuity-aware check beside the tributary loads: a plate-and-member FE model per level.

The tributary split of Steiner et al. 2016, §4.4 treats every slab as simply supported on its
own four sides (45° lines, eq. 4) and every real beam as simply supported (eq. 5). A real
slab is continuous over its interior supports, which therefore carry more: two equal
continuous spans put 1.25 × the tributary load on the middle support, a flat plate on 2 × 2
bays about 1.55 × on the middle column. The paper checked its grids with SAP2000 (§6.3.2; 30 s
for building B, 5 minutes for D); :func:`fe_check` does the same with PyNite (PyPI
``pynitefea``), level by level, on the grids of :func:`~lib.solvers.structural.check_building`:

- slabs: MITC4 quads, 0.25 m concrete (E = 30 GPa, ν = 0.2), on a mesh that conforms to every
  grid line (a tensor mesh over the level, cells of at most ``mesh_m``), loaded by C_ceil;
- wall beams: vertical line supports (every mesh node on them); real columns: vertical point
  supports; real beams (lintels included): frame members 0.3 × 0.6 m on the mesh nodes;
- loads from the level above (the ω_I of §4.4): a column's load at its column, a wall's load
  spread over the nodes of the wall below, a wall column's load at its point, as nodal loads;
- every node is held in its plane (DX, DY, RZ): the check is about vertical load only;
- supports push but cannot pull: a masonry wall or column carries compression only, and a
  slab resting on it rises off it rather than pulling it up. Elastically, with supports that
  hold both ways, building D's level 2 pulled −573 kN on column c20 (tributary +129 kN) and
  slab corners pulled on short wall pieces. So the model is a contact problem: every support
  node that would pull is released and the plate re-solved until none pulls and no released
  node sinks into its support (an active set on the one stiffness matrix; PyNite's own
  compression-only springs, ``def_support_spring(..., direction='+')``, give the same answer
  and are the reference of the tests, at 15 to 40 times the time on a strip). A plate that
  only stands by pulling (an overhang past its last support) tips: that level's check fails
  and says so. The elements released
  whole are listed as ``lifted_off`` (their FE load is 0), those released over part of their
  length as ``partly_lifted`` (``lifted_fraction`` says how much; slab corners rising off
  walls, as the corners of any plate on line supports do).

Element loads compared (``tributary_kN`` beside ``fe_kN``): every real column (its FE
reaction), and every wall beam: the FE reactions of the nodes along it, a node where wall
beams meet shared equally among them, beside its tributary load plus the same equal share of
the concentrated loads of the wall columns at its ends (eq. 7's loads reach the wall there).
Wall columns themselves are points of a wall, not supports of their own, so they are not
listed. Totals: ``load_kN`` is what the level carries in the tributary model (its ceiling
and the loads from above), ``fe_reaction_kN`` the FE model's total vertical reaction; they
agree to the solver's precision (equilibrium).

Mesh size, chosen for speed: ``mesh_m`` = 1.0 m by default (each interval between grid lines
gets at least one cell). Building B takes about 1.5 s, the four levels of D about 5 s (see
``benchmarks/structure.py``; the paper's SAP2000 runs took 30 s and 5 minutes). The 1 m mesh
reproduces the continuity figures to about 1 %: two equal spans 1.245 × on the middle support
(1.25 exact), a flat plate on 2 × 2 bays 1.53 × on the middle column (1.55 at 0.5 m, which
costs three times as long).

Warnings
--------
Linear elastic between contacts, uncracked, rigid supports: ratios far beyond the continuity figures above
point at a modelling difference (a beam end cantilevering past its last column, an opening,
support stiffness), not at continuity.
"""
from __future__ import annotations

import math
import time
import warnings
from dataclasses import dataclass
from typing import Callable, Optional

import numpy as np

from lib.model import Building

from .analysis import rounded
from .grid import BEAM_WALL, Grid
from .loads import LevelAnalysis

E_CONCRETE_KN_M2 = 30e6
NU_CONCRETE = 0.2
SLAB_T_M = 0.25
BEAM_B_M, BEAM_H_M = 0.3, 0.6
MESH_M = 1.0
_TOL = 1e-6


@dataclass(frozen=True)
class FEElement:
    """One element's load in the tributary model and in the FE model (kN).

    ``lifted_fraction`` is the share of the support that lifted off in the FE model (it would
    have pulled, and walls and columns carry compression only): 1 for a column released, for a
    wall beam the share of its length whose nodes were released (each node counts for half the
    mesh intervals on either side of it along the wall).
    """

    id: str
    tributary_kN: float
    fe_kN: float
    lifted_fraction: float = 0.0

    @property
    def lifted_off(self) -> bool:
        """True where the whole support lifted off: the FE model puts nothing on it."""
        return self.lifted_fraction >= 1.0 - 1e-9

    @property
    def partly_lifted(self) -> bool:
        """True where part of a wall lifted off (typically the corner of a slab rising)."""
        return 0.0 < self.lifted_fraction < 1.0 - 1e-9

    @property
    def ratio(self) -> Optional[float]:
        """fe / tributary, None where the tributary load is zero."""
        return self.fe_kN / self.tributary_kN if abs(self.tributary_kN) > 1e-9 else None

    def to_dict(self) -> dict:
        return {"id": self.id, "tributary_kN": rounded(self.tributary_kN), "fe_kN": rounded(self.fe_kN),
                "ratio": rounded(self.ratio), "lifted_fraction": rounded(self.lifted_fraction)}


@dataclass(frozen=True)
class FELevel:
    index: int
    load_kN: float
    fe_reaction_kN: float
    columns: tuple[FEElement, ...]
    beams: tuple[FEElement, ...]

    @property
    def ratio_by_id(self) -> dict[str, float]:
        """{element id of this level's grid: fe / tributary}."""
        return {e.id: e.ratio for e in (*self.columns, *self.beams) if e.ratio is not None}

    @property
    def lifted_off(self) -> tuple[str, ...]:
        """Ids of the columns and wall beams that lifted off whole (they would only have pulled)."""
        return tuple(e.id for e in (*self.columns, *self.beams) if e.lifted_off)

    @property
    def partly_lifted(self) -> tuple[str, ...]:
        """Ids of the wall beams of which a part lifted off."""
        return tuple(e.id for e in (*self.columns, *self.beams) if e.partly_lifted)

    def to_dict(self) -> dict:
        return {"index": self.index, "load_kN": rounded(self.load_kN), "fe_reaction_kN": rounded(self.fe_reaction_kN),
                "columns": [e.to_dict() for e in self.columns], "beams": [e.to_dict() for e in self.beams],
                "lifted_off": list(self.lifted_off), "partly_lifted": list(self.partly_lifted)}


class RatioMap(dict):
    """``{(level index, element id): fe / tributary}``; a bare id is refused, not missed.

    Grid ids (``c3``, ``b7``) repeat on every level, so a plain id cannot name one element:
    looking one up raises a ``KeyError`` that says so, rather than finding nothing or the
    wrong level's element.
    """

    def _check(self, key):
        if not isinstance(key, tuple):
            raise KeyError(f"ratio_by_id is keyed by (level index, element id), got {key!r}: grid ids repeat "
                           "on every level; use level(k).ratio_by_id for one level's ids")

    def __getitem__(self, key):
        self._check(key)
        return super().__getitem__(key)

    def get(self, key, default=None):
        self._check(key)
        return super().get(key, default)

    def __contains__(self, key):
        self._check(key)
        return super().__contains__(key)


@dataclass(frozen=True)
class FECheckResult:
    """FE loads beside tributary loads, level by level (``levels[i].index`` is the level).

    ``status`` is ``"done"``, ``"cancelled"`` or ``"time limit"`` (the levels analysed so far
    are kept), or ``"failed"`` (``message`` says which level and why).
    """

    levels: tuple[FELevel, ...]
    seconds: float
    mesh_m: float = MESH_M
    status: str = "done"
    message: str = ""

    @property
    def ratio_by_id(self) -> RatioMap:
        """{(level index, element id): fe / tributary} over all levels (see :class:`RatioMap`).

        Grid ids (``c3``, ``b7``) repeat from level to level, so the key carries the level;
        ``level(k).ratio_by_id`` gives one level's ratios keyed by the plain id.
        """
        return RatioMap({(lv.index, eid): r for lv in self.levels for eid, r in lv.ratio_by_id.items()})

    def level(self, index: int) -> Optional[FELevel]:
        return next((lv for lv in self.levels if lv.index == index), None)

    @property
    def lifted_off(self) -> tuple[tuple[int, str], ...]:
        """(level index, element id) of every support that lifted off whole, top level last."""
        return tuple((lv.index, eid) for lv in self.levels for eid in lv.lifted_off)

    def to_dict(self) -> dict:
        return {"levels": [lv.to_dict() for lv in self.levels], "seconds": round(self.seconds, 6),
                "lifted_off": [{"level": k, "id": eid} for k, eid in self.lifted_off]}


# ---------------------------------------------------------------------------------------
# the FE model of one floor
# ---------------------------------------------------------------------------------------
def _key(x: float, y: float):
    return (round(float(x), 6) + 0.0, round(float(y), 6) + 0.0)


def mesh_coordinates(values, step_m: float) -> list[float]:
    """Sorted coordinates through every value in ``values``, no interval longer than ``step_m``.

    Examples
    --------
    >>> mesh_coordinates([0, 3, 4], 1.0)
    [0.0, 1.0, 2.0, 3.0, 4.0]
    >>> mesh_coordinates([0, 2.5], 1.0)
    [0.0, 0.833333, 1.666667, 2.5]
    """
    vs = sorted({round(float(v), 6) for v in values})
    out: list[float] = []
    for a, b in zip(vs, vs[1:]):
        n = max(1, int(math.ceil((b - a) / step_m - 1e-9)))
        out.extend(round(a + (b - a) * k / n, 6) for k in range(n))
    if vs:
        out.append(vs[-1])
    return out


class PlateReactions(dict):
    """``{(x, y): kN}`` of every supported node, upward positive; ``lifted`` holds the nodes
    whose support was released because it would have pulled (compression-only supports)."""

    lifted: frozenset = frozenset()


def plate_reactions(slabs, walls=(), columns=(), beams=(), pressure_kN_m2: float = 25.0, point_loads=(),
                    line_loads=(), mesh_m: float = MESH_M, compression_only: bool = True) -> PlateReactions:
    """Vertical reactions (kN, upward positive) of a floor plate on walls and columns.

    Parameters
    ----------
    slabs : sequence of (x0, y0, x1, y1)
        Loaded plate rectangles (m); they must meet edge to edge.
    walls : sequence of (x0, y0, x1, y1)
        Axis-aligned line supports (m).
    columns : sequence of (x, y)
        Point supports (m).
    beams : sequence of (x0, y0, x1, y1)
        Axis-aligned frame members (m), 0.3 × 0.6 m concrete.
    pressure_kN_m2 : float
        Uniform load on the slabs (kN/m²).
    point_loads : sequence of (x, y, kN)
        Downward nodal loads.
    line_loads : sequence of (x0, y0, x1, y1, kN)
        Downward loads spread evenly along an axis-aligned segment (lumped on its nodes).
    mesh_m : float
        Longest quad side (m).
    compression_only : bool
        Walls and columns push but cannot pull (masonry, and a slab only resting on its
        supports): a support node that would pull is released and the plate re-solved until
        none pulls (:func:`_solve_vertical_reactions`). False gives the linear elastic answer
        with supports that hold both ways.

    Returns
    -------
    PlateReactions
        ``{(x, y): kN}`` for every supported node (rounded to 1 µm), never below zero when
        ``compression_only``; ``.lifted`` the nodes released.

    Examples
    --------
    A 4 × 4 m plate on four walls carries 25 kN/m² × 16 m² = 400 kN:

    >>> walls = [(0, 0, 4, 0), (4, 0, 4, 4), (0, 4, 4, 4), (0, 0, 0, 4)]
    >>> round(sum(plate_reactions([(0, 0, 4, 4)], walls, mesh_m=1.0).values()), 6)
    400.0

    A 1 m strip over spans of 8 m and 2 m on three walls, 1 kN/m²: elastically the end wall of
    the short span pulls (−2.25 kN, three-moment equation); it lifts off and the short span
    cantilevers:

    >>> strip = [(0, 0, 8, 1), (8, 0, 10, 1)]
    >>> ends = [(0, 0, 0, 1), (8, 0, 8, 1), (10, 0, 10, 1)]
    >>> rx = plate_reactions(strip, ends, pressure_kN_m2=1.0, mesh_m=0.5)
    >>> sorted({x for x, _ in rx.lifted}), round(sum(v for (x, _), v in rx.items() if x == 10), 6)
    ([10.0], 0.0)
    """
    from Pynite import FEModel3D
    xs_in = [v for r in slabs for v in (r[0], r[2])] + [c[0] for c in columns] + [p[0] for p in point_loads]
    ys_in = [v for r in slabs for v in (r[1], r[3])] + [c[1] for c in columns] + [p[1] for p in point_loads]
    for seg in (*walls, *beams, *[ll[:4] for ll in line_loads]):
        xs_in += [seg[0], seg[2]]
        ys_in += [seg[1], seg[3]]
    xs = mesh_coordinates(xs_in, mesh_m)
    ys = mesh_coordinates(ys_in, mesh_m)
    m = FEModel3D()
    m.add_material("concrete", E_CONCRETE_KN_M2, E_CONCRETE_KN_M2 / (2 * (1 + NU_CONCRETE)), NU_CONCRETE, 25.0)
    inertia = BEAM_B_M * BEAM_H_M ** 3 / 12.0
    m.add_section("beam", BEAM_B_M * BEAM_H_M, inertia, inertia, 0.003)
    names: dict = {}

    def node(key):
        name = names.get(key)
        if name is None:
            name = names[key] = m.add_node(f"N{len(names)}", key[0], key[1], 0.0)
        return name
    q = 0
    for x0, y0, x1, y1 in slabs:
        cx = [x for x in xs if x0 - _TOL <= x <= x1 + _TOL]
        cy = [y for y in ys if y0 - _TOL <= y <= y1 + _TOL]
        for xa, xb in zip(cx, cx[1:]):
            for ya, yb in zip(cy, cy[1:]):
                quad = m.add_quad(f"Q{q}", node(_key(xa, ya)), node(_key(xb, ya)), node(_key(xb, yb)),
                                  node(_key(xa, yb)), SLAB_T_M, "concrete")
                m.add_quad_surface_pressure(quad, pressure_kN_m2)   # +Z in PyNite: the load's sense
                q += 1

    def on_segment(x0, y0, x1, y1):
        """Mesh nodes on an axis-aligned segment, in order along it (created where missing)."""
        if abs(y0 - y1) < _TOL:
            lo, hi = sorted((x0, x1))
            return [_key(x, y0) for x in xs if lo - _TOL <= x <= hi + _TOL]
        lo, hi = sorted((y0, y1))
        return [_key(x0, y) for y in ys if lo - _TOL <= y <= hi + _TOL]

    supported = set()
    for seg in walls:
        supported.update(on_segment(*seg))
    supported.update(_key(x, y) for x, y in columns)
    k = 0
    for seg in beams:
        pts = on_segment(*seg)
        for a, b in zip(pts, pts[1:]):
            m.add_member(f"M{k}", node(a), node(b), "concrete", "beam")
            k += 1
    for x, y, w in point_loads:
        m.add_node_load(node(_key(x, y)), "FZ", float(w))
    for x0, y0, x1, y1, w in line_loads:
        pts = on_segment(x0, y0, x1, y1)
        if len(pts) == 1:
            m.add_node_load(node(pts[0]), "FZ", float(w))
            continue
        length = abs(x1 - x0) + abs(y1 - y0)
        s = [abs(p[0] - pts[0][0]) + abs(p[1] - pts[0][1]) for p in pts]
        for i, p in enumerate(pts):
            share = ((s[i + 1] - s[i]) if i + 1 < len(pts) else 0.0) + ((s[i] - s[i - 1]) if i > 0 else 0.0)
            m.add_node_load(node(p), "FZ", float(w) * share / (2.0 * length))
    used = set()
    for quad in m.quads.values():
        used.update((quad.i_node.name, quad.j_node.name, quad.m_node.name, quad.n_node.name))
    for mem in m.members.values():
        used.update((mem.i_node.name, mem.j_node.name))
    for key in supported:
        node(key)
    one_way = []
    for key, name in names.items():
        if name not in used:
            # a support or a load with no element: it passes its load straight into its reaction
            m.def_support(name, True, True, True, True, True, True)
        else:
            m.def_support(name, True, True, key in supported, False, False, True)
            if key in supported and compression_only:
                one_way.append(name)
    reactions, released = _solve_vertical_reactions(m, one_way)
    out = PlateReactions({key: 0.0 - float(reactions[m.nodes[names[key]].ID]) for key in supported})
    out.lifted = frozenset(key for key in supported if m.nodes[names[key]].ID in released)
    return out


def _solve_vertical_reactions(m, one_way=()) -> tuple[np.ndarray, frozenset]:
    """Solve the linear model and return every node's vertical reaction (kN), by node ID.

    PyNite's ``analyze_linear`` does the same but afterwards recomputes every element's
    stiffness and forces to sum the reactions, three quarters of its time here. The steps
    below are its own (``Pynite.Analysis`` of pynitefea 3.2.0), with the reactions taken as
    R = K·D − (P − FER) on the restrained degrees of freedom, and with one stiffness matrix
    per quad size: every quad lies in the XY plane with its nodes counter-clockwise from the
    south-west corner, so equal sizes have equal global matrices.

    ``one_way`` names nodes whose vertical support can only push (walls and columns carry
    compression only). They are solved as a contact problem by an active set: a support that
    pulls is released (its DZ becomes free), a released node that would sink into its support
    is held again, and the model is re-solved until neither happens. The stiffness matrix is
    assembled once; each round is one sparse solve. Returns the reactions (PyNite's sign:
    loads act in +Z, so a support that pushes has a negative reaction) and the IDs of the
    nodes released.
    """
    from Pynite import Analysis
    from scipy.sparse.linalg import splu
    cache: dict = {}
    for quad in m.quads.values():
        size = (round(quad.m_node.X - quad.i_node.X, 9), round(quad.m_node.Y - quad.i_node.Y, 9))
        if size not in cache:
            cache[size] = quad.Ke()
        quad.Ke = (lambda K=cache[size]: K)           # this instance only
    Analysis._prepare_model(m)
    d1, d2, D2 = Analysis._partition_D(m)
    combo = next(iter(m.load_combos))
    K = m.Ke(combo, False, False, True).tocsc()
    f = (np.asarray(m.P(combo), float) - np.asarray(m.FER(combo), float)).reshape(-1)
    n = K.shape[0]
    known = np.zeros(n)
    known[np.asarray(d2, int)] = np.asarray(D2, float).reshape(-1)
    held = np.zeros(n, bool)
    held[np.asarray(d2, int)] = True
    dz = {m.nodes[name].ID * 6 + 2 for name in one_way}
    dz = np.array(sorted(k for k in dz if held[k] and known[k] == 0.0), int)
    load_scale = max(1.0, float(np.abs(f).sum()))
    tol_r = 1e-9 * load_scale                      # kN: a reaction this small is zero, not a pull

    def solve(released: np.ndarray):
        h = held.copy()
        h[released] = False
        free, fixed = np.flatnonzero(~h), np.flatnonzero(h)
        D = known.copy()
        D[released] = 0.0
        if len(free):
            rhs = f[free] - K[free][:, fixed] @ D[fixed]
            try:
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore")
                    D[free] = splu(K[free][:, free].tocsc()).solve(rhs)
            except RuntimeError:                    # "Factor is exactly singular"
                return None
        R = K @ D - f
        R[free] = 0.0
        # an unsupported part of the plate shows as non-finite numbers or as lost equilibrium
        if not np.all(np.isfinite(D)) or abs(R[2::6].sum() + f[2::6].sum()) > 1e-6 * load_scale:
            return None
        return D, R

    released = np.zeros(0, int)
    out = solve(released)
    if out is None:
        raise np.linalg.LinAlgError("the plate is not supported (singular stiffness matrix)")
    seen = set()
    for _round in range(200):
        D, R = out
        active = np.setdiff1d(dz, released)
        pulls = active[R[active] > tol_r]                 # +Z reaction: the support pulls the plate down
        tol_d = 1e-9 * max(1e-12, float(np.abs(D[2::6]).max()))
        sinks = released[D[released] > tol_d]             # +Z: the node moved into its support
        if not len(pulls) and not len(sinks):
            R[active] = np.minimum(R[active], 0.0)        # within tol_r of zero: zero
            return R[2::6], frozenset(int(k) // 6 for k in released)
        state = (tuple(released), tuple(pulls), tuple(sinks))
        if state in seen or len(seen) > 40:
            # the all-at-once update cycles: move one support at a time, the worst first
            if len(pulls):
                pulls = pulls[[int(np.argmax(R[pulls]))]]
                sinks = sinks[:0]
            else:
                sinks = sinks[[int(np.argmax(D[sinks]))]]
        seen.add(state)
        trial = np.union1d(np.setdiff1d(released, sinks), pulls)
        out = solve(trial)
        if out is None and len(pulls) > 1:
            # releasing all pulling supports at once left part of the plate free: the worst alone
            trial = np.union1d(np.setdiff1d(released, sinks), pulls[[int(np.argmax(R[pulls]))]])
            out = solve(trial)
        if out is None:
            raise np.linalg.LinAlgError("the plate would tip off its supports once those that pull are released")
        released = trial
    raise np.linalg.LinAlgError("the supports that lift off could not be settled in 200 rounds")


def _lifted_share(beam, nodes, lifted) -> float:
    """Share of a wall beam's length whose support nodes lifted off (each node stands for half
    the intervals on either side of it along the beam)."""
    if not lifted or not nodes:
        return 0.0
    along = sorted(((p[0] if beam.is_horizontal else p[1]), p) for p in nodes)
    s = [a for a, _ in along]
    total = s[-1] - s[0]
    if total <= _TOL:
        return 1.0 if any(p in lifted for _, p in along) else 0.0
    off = 0.0
    for i, (_, p) in enumerate(along):
        if p in lifted:
            off += ((s[i + 1] - s[i]) if i + 1 < len(s) else 0.0) / 2 + ((s[i] - s[i - 1]) if i else 0.0) / 2
    return min(1.0, off / total)


def _level_fe(grid: Grid, analysis: LevelAnalysis, C_ceil_kN_m2: float, mesh_m: float) -> FELevel:
    slabs = [s.rect for s in grid.slabs if not s.is_void]
    walls = [(b.x0, b.y0, b.x1, b.y1) for b in grid.beams if b.kind == BEAM_WALL]
    reals = [(c.x, c.y) for c in grid.columns if not c.is_wall]
    members = [(b.x0, b.y0, b.x1, b.y1) for b in grid.beams if b.kind != BEAM_WALL]
    points = [(c.x, c.y, c.initial_load_kN) for c in grid.columns if c.initial_load_kN > 0]
    lines = []
    for x0, y0, x1, y1, w in grid.inherited_forces:
        if x0 == x1 and y0 == y1:
            points.append((x0, y0, w))
        else:
            lines.append((x0, y0, x1, y1, w))
    if slabs or points or lines:
        rx = plate_reactions(slabs, walls, reals, members, C_ceil_kN_m2, points, lines, mesh_m)
    else:
        rx = {}
    # wall beams through every support node, for sharing the nodes where walls meet
    walls_at: dict = {}
    for k, b in enumerate(grid.beams):
        if b.kind != BEAM_WALL:
            continue
        lo, hi = (min(b.x0, b.x1), max(b.x0, b.x1)) if b.is_horizontal else (min(b.y0, b.y1), max(b.y0, b.y1))
        for p in rx:
            along, across, at = (p[0], p[1], b.y0) if b.is_horizontal else (p[1], p[0], b.x0)
            if abs(across - at) < _TOL and lo - _TOL <= along <= hi + _TOL:
                walls_at.setdefault(p, []).append(k)
    fe_wall: dict = {}
    for p, ks in walls_at.items():
        for k in ks:
            fe_wall[k] = fe_wall.get(k, 0.0) + rx[p] / len(ks)
    trib_wall = {k: analysis.beam_load_kN[k] for k, b in enumerate(grid.beams) if b.kind == BEAM_WALL}
    for i, c in enumerate(grid.columns):
        if c.is_wall and analysis.column_load_kN[i]:
            ks = walls_at.get(_key(c.x, c.y), [])
            for k in ks:
                trib_wall[k] += analysis.column_load_kN[i] / len(ks)
    lifted = getattr(rx, "lifted", frozenset())
    columns = tuple(FEElement(c.id, analysis.column_load_kN[i], rx.get(_key(c.x, c.y), 0.0),
                              1.0 if _key(c.x, c.y) in lifted else 0.0)
                    for i, c in enumerate(grid.columns) if not c.is_wall)
    beams = tuple(FEElement(grid.beams[k].id, trib_wall[k], fe_wall.get(k, 0.0),
                            _lifted_share(grid.beams[k], [p for p, ks in walls_at.items() if k in ks], lifted))
                  for k in sorted(trib_wall))
    return FELevel(grid.level_index, analysis.total_applied_kN, float(sum(rx.values())), columns, beams)


def fe_check(building: Building, progress: Optional[Callable[[float, str], None]] = None, cancel=None,
             mesh_m: float = MESH_M, time_limit_s: float = 300.0) -> FECheckResult:
    """FE loads of every column and wall beam beside the tributary ones, level by level.

    Parameters
    ----------
    building : Building
        The plan; its grids are those of :func:`~lib.solvers.structural.check_building`
        (stored columns and beams included).
    progress : callable, optional
        ``progress(fraction, message)``, called before each level.
    cancel : threading.Event, optional
        Checked between levels.
    mesh_m : float
        Longest quad side (m); 1.0 m by default, chosen for speed (module docstring).
    time_limit_s : float
        No new level starts after this many seconds.

    Returns
    -------
    FECheckResult
        ``levels`` top floor last (by index), ``seconds``, ``status``.

    Examples
    --------
    >>> from lib.model import Building, Level
    >>> b = Building(levels=(Level("L0", 3.0, (0.0, 0.0, 6.0, 4.0)),))
    >>> lv = fe_check(b).levels[0]
    >>> round(lv.load_kN, 6), round(lv.fe_reaction_kN, 6)
    (600.0, 600.0)
    """
    from .analysis import check_building
    if not (isinstance(mesh_m, (int, float)) and math.isfinite(mesh_m) and mesh_m > 0):
        raise ValueError(f"expected a positive mesh size in metres, got {mesh_m!r}")
    t0 = time.perf_counter()
    report = progress or (lambda f, m: None)
    check = check_building(building)
    C_ceil = check.building.materials.C_ceil_kN_m2
    out: list[FELevel] = []
    status, message = "done", ""
    n = len(check.levels)
    for step, lv in enumerate(sorted(check.levels, key=lambda r: -r.index)):
        if cancel is not None and cancel.is_set():
            status, message = "cancelled", f"cancelled after {step} of {n} levels"
            break
        if time.perf_counter() - t0 > time_limit_s:
            status, message = "time limit", f"time limit of {time_limit_s:g} s reached after {step} of {n} levels"
            break
        report(step / n, f"FE model of level {lv.index}")
        try:
            out.append(_level_fe(lv.grid, lv.analysis, C_ceil, float(mesh_m)))
        except (np.linalg.LinAlgError, ZeroDivisionError, ValueError, RuntimeError) as e:
            status = "failed"
            message = f"the FE model of level {lv.index} could not be solved ({e}); levels above it are kept"
            break
    report(1.0, "FE check done")
    return FECheckResult(tuple(sorted(out, key=lambda r: r.index)), time.perf_counter() - t0, float(mesh_m),
                         status, message)
