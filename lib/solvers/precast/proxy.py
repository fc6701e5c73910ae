"""Proxy optimization of a layout (Liu et al. 2013, §5.2).

Each room is a rectangle proxy ``(x, y, u, v)``: centre (m) and x-, y-extent (m). We
minimise eq. (1)

    C = λ_a·C_a + λ_r·C_r + λ_b·C_b + λ_c·C_c

with eq. (2) ``C_a`` (relative, see below), eq. (3) ``C_r = Σ ((u_i − v_i)/max(u_i, v_i))²``
(not for hall, entry, porch, stair), eq. (4) ``C_b = Σ_k (l_b[k] − Σ_j l_j^k)²`` over the four
outline sides of every storey, and eq. (5) ``C_c = Σ (l_i − Σ_j w_j n_j^i)²`` over the walls,
subject to linear constraints: neighbourhood consistency (``x_j − x_i = u_i/2 + u_j/2`` for a
left neighbour, likewise below), boundary rooms kept on their outline side, the outline, a
least room extent ``max(l_b)/10``, and the stairs of every storey equal to the reference
storey's. The paper used ALGLIB's active-set
``minbleic``; we use scipy's SLSQP with analytic gradients on the null space of the
equalities, which solves the same nonlinear-least-squares-under-linear-constraints problem.

Choices the paper leaves open:

- **Areas are proportions.** Eq. (2) reads ``C_a = Σ (A_i − u_i v_i)²`` with the program's
  areas. When the targets sum to less than the outline, that absolute form hands the surplus
  to whichever room absorbs it most cheaply (a 4 m² store grew to 6.84 m², +47 % over its
  share, while an 8 m² hall kept exactly 8). We scale each storey's targets to the outline's
  area first (:func:`~lib.solvers.precast.layout.scaled_targets_m2`) and weigh each room's
  *relative* error: ``C_a = Ā² Σ (1 − u_i v_i / A'_i)²``, ``A'`` the scaled targets and
  ``Ā`` their mean, so the term keeps the paper's m⁴ magnitude (and its λ = 1 balance
  against eqs. 3–5) while a small room's error counts as much as a large one's.

- **Boundary walls of eq. (4)** are the sides of the rooms that touch an outline side in
  the layout being optimized (the topology is frozen during one optimization).
- **Walls of eq. (5)** are the rooms' own extents ``u_i`` and ``v_i`` ("the length or width of a
  certain room", as the paper says). A room's inner wall faces are ``u − t`` long between the
  faces of the walls at its ends (t the wall thickness), so the target is
  ``t + fill(u − t)`` with ``fill`` the nearest length the panels fill exactly (§6), fixed
  from the starting layout ("approximately estimated", as the paper says).
- **Least extent**: ``max(l_b)/10`` as in the paper, lowered to a room's current extent if
  it is already narrower, so the starting layout is always feasible.
- **Boundary rooms stay on the outline** (``x − u/2 = 0`` for a room on the west side, …): the
  paper lets them drift and translates them back in regeneration (§5.3), which breaks the
  walls they share with inner neighbours; holding them there keeps those walls glued, and
  the translation of §5.3 remains as the safety net. On the five example programs the
  regenerated layouts cost C = 16.8, 1.3, 6.9, 33, 14 this way against 62, 1.8, 11, 333, 16
  with free proxies (``keep_boundary=False``), with fewer L-shaped rooms and fewer lost connections.
- **Connections kept**: two rooms the program connects and the layout already joins keep a
  shared wall of at least ``door width + t`` (four linear inequalities per pair), so the
  optimization cannot squeeze out a door the partition found; where the start has more,
  up to ``DOOR_SLACK_M`` = 0.6 m more is kept, because the casting's wall traverse (§6)
  may then move each of the two end lines by 0.3 m.
- **Neighbours** are found on the proxies (bounding rectangles): every pair whose proxies
  share a side over a positive length is kept together. All these equalities hold at the
  start, so the problem is always feasible.
- **Several storeys** are optimized together, the stair equalities tying them; the paper's
  "optimize the active floor, then align the others" is the same optimum reached in one
  solve, and it needs no choice of active floor.
- **Spans a masonry plan can take**: a layout goes on to the Structure tool, whose rules want
  every room shorter than 8 m and parallel walls at least 0.8 m apart (Steiner et al. 2016,
  §3.2). A soft term ``C_s = Σ max(0, e − 7.6)² + max(0, e_min − e)²`` over every room extent
  ``e`` (``e_min`` the larger of 0.9 m and the least extent) keeps rooms inside with room for
  the casting's 0.3 m moves; weighted 10 (0.3 m past a limit costs what a 10 % area error of a 10 m² room does), so it wins
  over small area and aspect errors. It is not one of the paper's λ terms and is reported as ``"span"``.
- **Stairs that fit**: on several storeys a stair room's longer extent stays at least the run
  of the straight stair it holds (``4.8 m + its width`` for a 3 m storey, the Structure rules'
  two flights at 17.5/28 cm and a landing as deep as the stair is wide), where it starts so.
- **Units**: each term is used in the paper's units (m⁴ for C_a, none for C_r, m² for C_b
  and C_c), with the paper's default λ = 1.
"""
from __future__ import annotations

import threading
import time
from dataclasses import dataclass
from typing import Callable, Optional

import numpy as np
from scipy.linalg import null_space
from scipy.optimize import minimize

from .fill import Filler, to_mm
from .search import STAIR_RUN_M, STAIR_WIDTH_MAX_M
from .layout import scaled_targets_m2
from lib.model.layout import Layout, PlacedRoom

NO_ASPECT_KINDS = ("hall", "entry", "porch", "stair")
# Room extents a masonry plan can take (Steiner et al. 2016, §3.2: rooms shorter than 8 m, parallel
# walls at least 0.8 m apart), with room for the casting's 0.3 m wall moves on either side.
SPAN_MAX_M = 7.6
SPAN_MIN_M = 0.9
SPAN_WEIGHT = 10.0   # m⁴ per m² past a limit: 0.3 m past it costs as much as a 10 % area error of a 10 m² room
DOOR_SLACK_M = 0.6   # kept beyond door + wall where the start has it: the casting moves each wall line ≤ 0.3 m
_TOUCH = 1e-6


@dataclass(frozen=True)
class ProxyProblem:
    """The data of eq. (1) for one layout; :meth:`cost` and :meth:`gradient` take z = [x, y, u, v]."""

    z0: np.ndarray
    A: np.ndarray
    area_scale_m4: float
    aspect: np.ndarray
    boundary_groups: tuple[tuple[float, np.ndarray, np.ndarray], ...]
    wall_targets: np.ndarray
    weights: tuple[float, float, float, float]
    A_eq: np.ndarray
    b_eq: np.ndarray
    A_ub: np.ndarray
    b_ub: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    span_m: tuple[float, float] = (SPAN_MIN_M, SPAN_MAX_M)

    @property
    def n(self) -> int:
        return len(self.A)

    def terms(self, z: np.ndarray) -> dict[str, float]:
        n = self.n
        u, v = z[2 * n:3 * n], z[3 * n:]
        ca = float(self.area_scale_m4 * np.sum((1.0 - u * v / self.A) ** 2))
        m = np.maximum(u, v)
        cr = float(np.sum(self.aspect * ((u - v) / m) ** 2))
        cb = 0.0
        for lb, iu, iv in self.boundary_groups:
            cb += (lb - u[iu].sum() - v[iv].sum()) ** 2
        uv = np.concatenate([u, v])
        cc = float(np.sum((uv - self.wall_targets) ** 2))
        lo, hi = self.span_m
        cs = float(np.sum(np.maximum(0.0, uv - hi) ** 2 + np.maximum(0.0, lo - uv) ** 2))
        return {"area": ca, "aspect": cr, "boundary": float(cb), "precast": cc, "span": cs}

    def cost(self, z: np.ndarray) -> float:
        t = self.terms(z)
        la, lr, lb, lc = self.weights
        return la * t["area"] + lr * t["aspect"] + lb * t["boundary"] + lc * t["precast"] + SPAN_WEIGHT * t["span"]

    def gradient(self, z: np.ndarray) -> np.ndarray:
        n = self.n
        la, lr, lb, lc = self.weights
        u, v = z[2 * n:3 * n], z[3 * n:]
        g = np.zeros_like(z)
        ra = 1.0 - u * v / self.A
        gu = la * self.area_scale_m4 * (-2 * ra * v / self.A)
        gv = la * self.area_scale_m4 * (-2 * ra * u / self.A)
        # eq. (3): d/du ((u-v)/max)^2, branch by which side is longer
        d = u - v
        ulong = u >= v
        m = np.where(ulong, u, v)
        f = 2 * d / m
        du = np.where(ulong, f * (1 / u - d / u ** 2), f / v)
        dv = np.where(ulong, -f / u, f * (-1 / v - d / v ** 2))
        gu += lr * self.aspect * du
        gv += lr * self.aspect * dv
        for lbk, iu, iv in self.boundary_groups:
            r = lbk - u[iu].sum() - v[iv].sum()
            np.add.at(gu, iu, lb * -2 * r)
            np.add.at(gv, iv, lb * -2 * r)
        wt = self.wall_targets
        gu += lc * 2 * (u - wt[:n])
        gv += lc * 2 * (v - wt[n:])
        lo, hi = self.span_m
        gu += SPAN_WEIGHT * (2 * np.maximum(0.0, u - hi) - 2 * np.maximum(0.0, lo - u))
        gv += SPAN_WEIGHT * (2 * np.maximum(0.0, v - hi) - 2 * np.maximum(0.0, lo - v))
        g[2 * n:3 * n] = gu
        g[3 * n:] = gv
        return g


def build_problem(layout: Layout, keep_boundary: bool = True) -> ProxyProblem:
    """Assemble eq. (1) and its constraints for the rooms of ``layout`` (all storeys)."""
    prog = layout.program
    rooms = layout.rooms
    n = len(rooms)
    W, H = layout.outline_m
    rects = np.array([r.rect for r in rooms], dtype=float)
    x = 0.5 * (rects[:, 0] + rects[:, 2])
    y = 0.5 * (rects[:, 1] + rects[:, 3])
    u = rects[:, 2] - rects[:, 0]
    v = rects[:, 3] - rects[:, 1]
    z0 = np.concatenate([x, y, u, v])
    A = scaled_targets_m2(layout)
    area_scale = float(np.mean(A) ** 2)
    aspect = np.array([0.0 if r.kind in NO_ASPECT_KINDS else 1.0 for r in rooms])
    groups = []
    for s in range(prog.storeys):
        idx = np.array(layout.storey_rooms(s), dtype=int)
        rs = rects[idx]
        empty = np.zeros(0, dtype=int)
        groups.append((W, idx[np.abs(rs[:, 1]) < _TOUCH], empty))                 # south
        groups.append((W, idx[np.abs(rs[:, 3] - H) < _TOUCH], empty))             # north
        groups.append((H, empty, idx[np.abs(rs[:, 0]) < _TOUCH]))                 # west
        groups.append((H, empty, idx[np.abs(rs[:, 2] - W) < _TOUCH]))             # east
    t = prog.wall_thickness_m
    filler = Filler(prog.panels_m)
    t_mm = to_mm(t)

    def target(length):
        inner = to_mm(length) - t_mm
        lo = filler.best_mm(inner)
        hi = filler.next_fillable_mm(max(inner, 0))
        best = lo if (inner - lo) <= (hi - inner) and lo > 0 else hi
        return (best + t_mm) / 1000.0

    wall_targets = np.array([target(L) for L in np.concatenate([u, v])])
    # neighbourhood consistency (equalities on proxies that share a side)
    rows = []
    need = prog.door_m[0] + prog.wall_thickness_m
    linked = {frozenset((layout.index(a), layout.index(b))) for a, b in prog.adjacency}
    keep_rows, keep_b = [], []
    rhs_eq: dict[int, float] = {}
    for s in range(prog.storeys):
        idx = layout.storey_rooms(s)
        for a in idx:
            for b in idx:
                if a == b:
                    continue
                ra, rb = rects[a], rects[b]
                yov = min(ra[3], rb[3]) - max(ra[1], rb[1])
                xov = min(ra[2], rb[2]) - max(ra[0], rb[0])
                if abs(ra[2] - rb[0]) < _TOUCH and yov > _TOUCH:        # a left of b
                    row = np.zeros(4 * n)
                    row[b], row[a], row[2 * n + a], row[2 * n + b] = 1, -1, -0.5, -0.5
                    rows.append(row)
                    if frozenset((a, b)) in linked and yov >= need - 1e-9:
                        _keep_overlap(keep_rows, keep_b, n, a, b, n, 3 * n, min(yov, need + DOOR_SLACK_M))
                if abs(ra[3] - rb[1]) < _TOUCH and xov > _TOUCH:        # a below b
                    row = np.zeros(4 * n)
                    row[n + b], row[n + a], row[3 * n + a], row[3 * n + b] = 1, -1, -0.5, -0.5
                    rows.append(row)
                    if frozenset((a, b)) in linked and xov >= need - 1e-9:
                        _keep_overlap(keep_rows, keep_b, n, a, b, 0, 2 * n, min(xov, need + DOOR_SLACK_M))
    # boundary rooms keep their side on the outline
    for i in range(n):
        for c, e, lo_touch, hi_touch, L in ((i, 2 * n + i, rects[i, 0], rects[i, 2], W),
                                             (n + i, 3 * n + i, rects[i, 1], rects[i, 3], H)):
            if keep_boundary and abs(lo_touch) < _TOUCH:
                row = np.zeros(4 * n)
                row[c], row[e] = 1, -0.5          # x - u/2 = 0
                rows.append(row)
            if keep_boundary and abs(hi_touch - L) < _TOUCH:
                row = np.zeros(4 * n)
                row[c], row[e] = 1, 0.5           # x + u/2 = W
                rows.append(row)
                rhs_eq[len(rows) - 1] = L
    # stairs: the k-th stair of every storey equals the k-th stair of the lowest storey having one
    stairs = [[i for i in layout.storey_rooms(s) if rooms[i].kind == "stair"] for s in range(prog.storeys)]
    ref = next((st for st in stairs if st), [])
    for st in stairs:
        for a, b in zip(ref, st):
            if a == b:
                continue
            for k in range(4):
                row = np.zeros(4 * n)
                row[k * n + a], row[k * n + b] = 1, -1
                rows.append(row)
    A_eq = np.array(rows) if rows else np.zeros((0, 4 * n))
    b_eq = np.zeros(len(rows))
    for k, value in rhs_eq.items():
        b_eq[k] = value
    # inside the outline: x - u/2 >= 0, x + u/2 <= W (as A_ub z <= b_ub)
    ub_rows, ub_b = [], []
    for i in range(n):
        for c, s_, L in ((i, 2 * n + i, W), (n + i, 3 * n + i, H)):
            r1 = np.zeros(4 * n)
            r1[c], r1[s_] = -1, 0.5
            ub_rows.append(r1)
            ub_b.append(0.0)
            r2 = np.zeros(4 * n)
            r2[c], r2[s_] = 1, 0.5
            ub_rows.append(r2)
            ub_b.append(L)
    ub_rows += keep_rows
    ub_b += keep_b
    least = max(W, H) / 10.0
    span = (min(max(least, SPAN_MIN_M), SPAN_MAX_M), SPAN_MAX_M)
    lower = np.concatenate([np.zeros(2 * n), np.minimum(least, u), np.minimum(least, v)])
    if prog.storeys > 1:
        # a stair room keeps the length its straight stair needs (Structure rules, see the notes)
        for st in stairs:
            for i in st:
                short, long_k = (u[i], 3 * n + i) if v[i] >= u[i] else (v[i], 2 * n + i)
                need = STAIR_RUN_M + min(short + 0.1, STAIR_WIDTH_MAX_M) + 0.05
                lower[long_k] = max(lower[long_k], min(need, z0[long_k]))
    upper = np.concatenate([np.full(n, W), np.full(n, H), np.full(n, W), np.full(n, H)])
    w = prog.weights
    return ProxyProblem(z0, A, area_scale, aspect, tuple(groups), wall_targets, (w.area, w.aspect, w.boundary, w.precast),
                        A_eq, b_eq, np.array(ub_rows), np.array(ub_b), lower, upper, span)


def _keep_overlap(rows, rhs, n, a, b, centre, extent, need) -> None:
    """Rows keeping the shared side of a and b at least ``need`` long (as ``A z ≤ b``).

    The overlap ``min(e_a, e_b) − max(s_a, s_b)`` of the intervals ``[c − w/2, c + w/2]`` is
    at least ``need`` exactly when each end is ``need`` past each start: four linear rows.
    """
    for hi in (a, b):
        for lo in (a, b):
            row = np.zeros(4 * n)
            # -(c_hi + w_hi/2 - c_lo + w_lo/2) <= -need
            row[centre + hi] -= 1
            row[extent + hi] -= 0.5
            row[centre + lo] += 1
            row[extent + lo] -= 0.5
            rows.append(row)
            rhs.append(-need)


@dataclass(frozen=True)
class ProxyResult:
    """Optimized proxies: ``layout`` holds one rectangle per room (they may overlap or leave gaps)."""

    layout: Layout
    cost_before: float
    cost_after: float
    terms_before: dict
    terms_after: dict
    status: str
    iterations: int
    seconds: float


def is_feasible(problem: ProxyProblem, z: np.ndarray, tol: float = 1e-6) -> bool:
    if not np.all(np.isfinite(z)):
        return False
    if problem.A_eq.size and np.max(np.abs(problem.A_eq @ z - problem.b_eq)) > tol:
        return False
    if np.any(problem.A_ub @ z - problem.b_ub > tol):
        return False
    return bool(np.all(z >= problem.lower - tol) and np.all(z <= problem.upper + tol))


def optimize_proxies(layout: Layout, time_limit_s: float = 5.0, max_iterations: int = 300, keep_boundary: bool = True,
                     cancel: Optional[threading.Event] = None,
                     progress: Optional[Callable[[float, str], None]] = None) -> ProxyResult:
    """Minimise eq. (1) over the room proxies of ``layout`` (§5.2).

    Parameters
    ----------
    layout : Layout
        The layout to improve; its rooms' bounding rectangles are the starting proxies.
    time_limit_s : float
        Wall-clock budget (s); the best feasible iterate so far is returned when it runs out.
    max_iterations : int
        SLSQP iteration limit.
    keep_boundary : bool
        Hold boundary rooms on their outline side (module notes); False is the paper's
        free proxies, put back by regeneration.
    cancel : threading.Event, optional
        Set it to stop early (the best feasible iterate is returned).
    progress : callable, optional
        ``progress(fraction, message)``.

    Returns
    -------
    ProxyResult
        ``status`` is ``"optimal"``, ``"time_limit"``, ``"cancelled"`` or ``"not_improved"``
        (the solver failed to leave the start; the start is returned).
    """
    t0 = time.perf_counter()
    prob = build_problem(layout, keep_boundary)
    z0 = prob.z0
    c0 = prob.cost(z0)
    best = {"z": z0.copy(), "c": c0, "it": 0}
    reason = {"why": None}

    def callback(zk, *args):
        best["it"] += 1
        ck = prob.cost(zk)
        if ck < best["c"] and is_feasible(prob, zk, 1e-6):
            best["z"], best["c"] = zk.copy(), ck
        if progress:
            progress(min(0.99, best["it"] / max_iterations), f"optimizing proxies, C = {best['c']:.4g}")
        if cancel is not None and cancel.is_set():
            reason["why"] = "cancelled"
            raise StopIteration
        if time.perf_counter() - t0 > time_limit_s:
            reason["why"] = "time_limit"
            raise StopIteration

    # Equalities (neighbours, stairs) are eliminated: z = z0 + N·w with N a basis of the
    # null space of A_eq, so every iterate keeps the topology exactly and SLSQP works on
    # about half the variables with only the inequalities left.
    N = null_space(prob.A_eq) if prob.A_eq.size else np.eye(len(z0))
    n = prob.n
    G = np.vstack([prob.A_ub, -np.eye(4 * n)[2 * n:], np.eye(4 * n)[2 * n:]])
    h = np.concatenate([prob.b_ub, -prob.lower[2 * n:], prob.upper[2 * n:]])
    Gw, hw = G @ N, h - G @ z0
    keep = np.linalg.norm(Gw, axis=1) > 1e-12
    Gw, hw = Gw[keep], hw[keep]
    status = "optimal"
    if N.shape[1] == 0:
        status = "fixed"
    else:
        def fw(w):
            return prob.cost(z0 + N @ w)

        def gw(w):
            return N.T @ prob.gradient(z0 + N @ w)

        def cb(wk, *args):
            callback(z0 + N @ wk)

        try:
            res = minimize(fw, np.zeros(N.shape[1]), jac=gw, method="SLSQP", callback=cb,
                           constraints=[{"type": "ineq", "fun": lambda w: hw - Gw @ w, "jac": lambda w: -Gw}],
                           options={"maxiter": max_iterations, "ftol": 1e-10})
            z = z0 + N @ res.x
            if is_feasible(prob, z, 1e-6) and prob.cost(z) <= best["c"]:
                best["z"], best["c"] = z.copy(), prob.cost(z)
            if reason["why"]:
                status = reason["why"]
            elif not res.success and best["c"] >= c0:
                status = "not_improved"
        except StopIteration:
            status = reason["why"] or "time_limit"
    z = best["z"]
    rooms = []
    W, H = layout.outline_m
    for i, r in enumerate(layout.rooms):
        x, y, u, v = z[i], z[n + i], z[2 * n + i], z[3 * n + i]
        rect = (max(0.0, x - u / 2), max(0.0, y - v / 2), min(W, x + u / 2), min(H, y + v / 2))
        rooms.append(PlacedRoom(r.name, r.kind, r.storey, (rect,), r.target_m2))
    if progress:
        progress(1.0, "proxies optimized")
    return ProxyResult(layout.with_rooms(rooms), c0, float(best["c"]), prob.terms(z0), prob.terms(z), status,
                       best["it"], time.perf_counter() - t0)
