"""Layout synthesis with parametric wall components (Hua 2016, §2.3; Algorithm 1, eqs. 9–10).

A designer gives wall components (quadrilateral, L, T, cross, or a straight bar), each with a
position, an orientation and arm lengths, inside a rectangular outline. The walls' centre
lines are noded and polygonized into regions (:func:`detect_regions`); the room program's
connection graph is matched into the regions' adjacency (:func:`.matching.match_graphs`); then
simulated annealing nudges the components to reduce f(V) = Σ_i g(R_i, A_i) (eq. 9), rejecting
moves that break an established connection (eq. 10).

The component set is the document ``lib.model.components.ComponentSet`` (its docstring gives
the JSON and each kind's arms).

Choices where the paper leaves details open
-------------------------------------------
* Regions: centre lines clipped to the outline, noded by a unary union and polygonized
  (shapely); regions under ``min_region_m2`` (default 1 m²) are slivers, not rooms, and are
  dropped. Two regions are adjacent when their shared boundary is at least a door wide
  (``Program.door_m[0]``).
* Matching uses an area affinity ``0.5·exp(-|ln(a(R)/A)|)`` so that graduated assignment
  prefers regions of about the right size; exact search decides when it fails.
* Template (eq. 9's m): a ``width_m`` x ``depth_m`` rectangle (a square of ``area_m2`` when
  they are not given) placed to overlap the polygon most. The paper uses "a gradient-based
  algorithm"; the overlap area is only piecewise smooth (kinks where a corner crosses an
  edge), so Nelder–Mead on (x, y, θ) is used, started from the polygon's pole of
  inaccessibility with the orientations of its minimum rotated rectangle, 0° and 90° apart,
  and warm-started from the room's last placement during the annealing. The overlap is a
  hand-written Sutherland–Hodgman clip in the rectangle's frame (about 4x cheaper than
  building a shapely rectangle and intersecting; checked against shapely in the tests).
* g = W1·|a(R) - a(A)| - W2·m(R, A) with a(A) = ``area_m2`` and W1 = W2 = 1 (m²); the quality
  reported is m(R, A)/a(template) (Table 4).
* Eq. 10 prints ``exp(f(V) - f(V')) / (a - b^t)``; as for eq. 8 the Metropolis form
  ``exp((f - f') / T_t)`` with T_t = a·b^t falling from ``t_start`` to ``t_end`` (in m², relative
  to the total program area) is used.
* Tracking rooms across a move: each room follows the new region overlapping its old polygon
  most; a move that gives two rooms one region, or breaks a required connection, is rejected.
* "WHILE (geometry optimization fails)": a round fails when the mean m/A is below
  ``target_quality`` (default 0.85, the paper's typical value). "Move segments V" is a random
  walk: each round moves one or two components (position and one arm by 8 % of the outline,
  angle by 5°) from the current walls, and every 25 rounds the walk restarts from the given
  walls; rounds run until the time limit. The best matched layout of all rounds is returned.
* The walk is steered by :func:`match_deficit` (necessary conditions for a match: region
  count, edge count, degree sequence): while the regions cannot take the program, a step that
  raises the deficit is undone, and walls with deficit > 0 are not matched at all. The
  crosses set of the examples starts with no region of five neighbours for program II's
  corridor; undirected, the walk spent most of its 5 s matching walls that could not match
  (up to 0.8 s a failed match), and 4 of 10 seeds ended below m/A 0.85.
* Start of the geometry: besides graduated assignment's map, the exact search is asked for a
  map trying the regions of the closest area first (M <= 40); the one with the lower eq. 9
  cost is annealed.
"""
from __future__ import annotations

import math
import threading
import time
from dataclasses import dataclass, replace
from typing import Callable, Optional

import numpy as np
import shapely
from shapely.geometry import LineString, MultiLineString, Polygon, box
from shapely.ops import polylabel

from lib.model import ComponentSet, DocumentError, Program

from .matching import match_graphs


@dataclass(frozen=True)
class VectorRoom:
    name: str
    region: int
    polygon: Polygon
    area_m2: float
    desired_area_m2: float
    template: Polygon
    overlap_m2: float
    quality: float  # m(R, A) / a(template), Table 4
    cost: float  # eq. 9, m²


@dataclass(frozen=True)
class VectorResult:
    """``status``: "ok" (matched, mean quality ≥ target), "low_quality" (matched, below target),
    "no_match" (no region graph took the program within the budget), or "cancelled"."""

    rooms: tuple[VectorRoom, ...]
    status: str
    components: ComponentSet
    regions: tuple[Polygon, ...]
    geometric_cost: float
    mean_quality: float
    match_method: str
    rounds: int
    iterations: int
    seconds: float


# ---------------------------------------------------------------------------------------------
# regions, §2.3.2

def wall_lines(cs: ComponentSet) -> list[LineString]:
    x0, y0, x1, y1 = cs.boundary_m
    out = [LineString([(x0, y0), (x1, y0), (x1, y1), (x0, y1), (x0, y0)])]
    for c in cs.components:
        for p, q in c.segments():
            out.append(LineString([p, q]))
    return out


def detect_regions(cs: ComponentSet, min_region_m2: float = 1.0) -> tuple[Polygon, ...]:
    """Regions enclosed by the walls: noded centre lines clipped to the outline, polygonized.

    Examples
    --------
    A 10 x 6 m outline with one full-height bar at x = 4 m gives rooms of 24 and 36 m²:

    >>> from lib.model import Component
    >>> cs = ComponentSet((0, 0, 10, 6), (Component("a", "bar", 4, 3, 90, (6,)),))
    >>> sorted(round(p.area, 6) for p in detect_regions(cs))
    [24.0, 36.0]
    """
    outline = box(*cs.boundary_m)
    lines = shapely.intersection(MultiLineString(wall_lines(cs)), outline.buffer(1e-9))
    noded = shapely.union_all([lines, outline.exterior])
    polys = shapely.get_parts(shapely.polygonize(shapely.get_parts(noded)))
    polys = [shapely.set_precision(p, 1e-6) for p in polys if p.area >= min_region_m2]
    polys = [p for p in polys if not p.is_empty and p.geom_type == "Polygon"]
    # stable order: by centroid, south-west first
    polys.sort(key=lambda p: (round(p.centroid.y, 6), round(p.centroid.x, 6)))
    return tuple(polys)


def contact_matrix(polys: tuple[Polygon, ...]) -> np.ndarray:
    """Shared boundary length between every pair of regions, m (M x M)."""
    m = len(polys)
    out = np.zeros((m, m))
    if m < 2:
        return out
    arr = np.array(polys, dtype=object)
    tree = shapely.STRtree(arr)
    i, j = tree.query(arr, predicate="intersects")
    keep = i < j
    i, j = i[keep], j[keep]
    if len(i):
        shared = shapely.intersection(shapely.boundary(arr[i]), shapely.boundary(arr[j]))
        lengths = shapely.length(shared)
        out[i, j] = lengths
        out[j, i] = lengths
    return out


# ---------------------------------------------------------------------------------------------
# template fit, eq. 9

def _rectangle(cx: float, cy: float, theta: float, w: float, d: float) -> Polygon:
    c, s = math.cos(theta), math.sin(theta)
    hw, hd = w / 2, d / 2
    loc = np.array([(-hw, -hd), (hw, -hd), (hw, hd), (-hw, hd)])
    pts = np.column_stack([cx + c * loc[:, 0] - s * loc[:, 1], cy + s * loc[:, 0] + c * loc[:, 1]])
    return shapely.polygons(pts)


def _clip_area(ring: list[tuple[float, float]], hw: float, hd: float) -> float:
    """Area of a ring (any simple polygon, already in the rectangle's frame) inside the box
    [-hw, hw] x [-hd, hd]: Sutherland–Hodgman against the four sides, then the shoelace.

    Clipping a non-convex polygon by a convex window can leave zero-width bridges along the
    window's edges; they add no area, so the area is exact.
    """
    pts = ring
    for axis, sign, lim in ((0, 1.0, hw), (0, -1.0, hw), (1, 1.0, hd), (1, -1.0, hd)):
        if not pts:
            return 0.0
        out = []
        prev = pts[-1]
        pv = sign * prev[axis] <= lim
        for cur in pts:
            cv = sign * cur[axis] <= lim
            if cv != pv:
                # crossing point on the line sign * coord = lim
                a0, a1 = sign * prev[axis], sign * cur[axis]
                t = (lim - a0) / (a1 - a0)
                out.append((prev[0] + t * (cur[0] - prev[0]), prev[1] + t * (cur[1] - prev[1])))
            if cv:
                out.append(cur)
            prev, pv = cur, cv
        pts = out
    if len(pts) < 3:
        return 0.0
    acc = 0.0
    x0, y0 = pts[-1]
    for x1, y1 in pts:
        acc += x0 * y1 - x1 * y0
        x0, y0 = x1, y1
    return abs(acc) / 2.0


def overlap_area(rings: tuple[list, list], cx: float, cy: float, theta: float, w: float, d: float) -> float:
    """Area of (exterior minus holes) inside the w x d rectangle centred at (cx, cy), turned θ.

    ``rings`` = (exterior coordinates, [hole coordinates, ...]) as lists of (x, y), m.
    About 20 µs for a room of a dozen vertices, against about 90 µs for building the rectangle
    and calling ``shapely.intersection``; the template fit evaluates it some hundred times.
    """
    c, s = math.cos(theta), math.sin(theta)

    def local(ring):
        return [((x - cx) * c + (y - cy) * s, -(x - cx) * s + (y - cy) * c) for x, y in ring]
    hw, hd = w / 2.0, d / 2.0
    area = _clip_area(local(rings[0]), hw, hd)
    for hole in rings[1]:
        area -= _clip_area(local(hole), hw, hd)
    return area


def _rings(poly: Polygon) -> tuple[list, list]:
    return (list(poly.exterior.coords)[:-1], [list(r.coords)[:-1] for r in poly.interiors])


def _nelder_mead(poly: Polygon, width_m: float, depth_m: float, z0: np.ndarray, step: float,
                 max_evals: int, rel_tol: float) -> tuple[np.ndarray, float]:
    from scipy.optimize import minimize
    scale = math.sqrt(width_m * depth_m)
    rings = _rings(poly)

    def neg(z):
        return -overlap_area(rings, z[0] * scale, z[1] * scale, z[2], width_m, depth_m)

    simplex = z0 + np.array([[0, 0, 0], [step, 0, 0], [0, step, 0], [0, 0, step]])
    res = minimize(neg, z0, method="Nelder-Mead",
                   options={"xatol": 2e-3, "fatol": rel_tol * width_m * depth_m, "maxfev": max_evals,
                            "initial_simplex": simplex})
    return res.x, -float(res.fun)


def fit_template(poly: Polygon, width_m: float, depth_m: float, hint: Optional[tuple[float, float, float]] = None,
                 max_evals: int = 150) -> tuple[Polygon, float, tuple[float, float, float]]:
    """Place a width x depth rectangle to overlap ``poly`` most (eq. 9's m(R, A)).

    Parameters
    ----------
    poly : Polygon
        The room, m.
    width_m, depth_m : float
        The template rectangle, m.
    hint : (x_m, y_m, theta_rad), optional
        A previous placement (warm start after a small move of the walls).
    max_evals : int
        Overlap evaluations per Nelder–Mead start.

    Returns
    -------
    (rectangle, overlap m², (x_m, y_m, theta_rad))

    Examples
    --------
    A 4 x 3 m room and its own template overlap fully (m/A = 1):

    >>> from shapely.geometry import box
    >>> rect, m, _ = fit_template(box(0, 0, 4, 3), 3.0, 4.0)
    >>> round(m, 3)
    12.0
    """
    if poly.is_empty or poly.area <= 0:
        return Polygon(), 0.0, (0.0, 0.0, 0.0)
    scale = math.sqrt(width_m * depth_m)
    full = width_m * depth_m * (1 - 1e-9)
    starts: list[tuple[np.ndarray, float]] = []
    if hint is not None:
        starts.append((np.array([hint[0] / scale, hint[1] / scale, hint[2]]), 0.05, 5e-4))
    else:
        coords = np.asarray(poly.minimum_rotated_rectangle.exterior.coords)
        e = coords[1] - coords[0]
        theta0 = math.atan2(e[1], e[0]) if np.hypot(*e) > 0 else 0.0
        p0 = polylabel(poly, tolerance=0.05 * math.sqrt(poly.area)) if poly.is_valid else poly.centroid
        for th in (theta0, theta0 + math.pi / 2):
            starts.append((np.array([p0.x / scale, p0.y / scale, th]), 0.15, 1e-5))
    best_z, best_m = None, -1.0
    for z0, step, tol in starts:
        z, m = _nelder_mead(poly, width_m, depth_m, z0, step, max_evals, tol)
        if m > best_m:
            best_z, best_m = z, m
        if best_m >= full:
            break
    params = (float(best_z[0] * scale), float(best_z[1] * scale), float(best_z[2]))
    return _rectangle(*params, width_m, depth_m), best_m, params


def template_size(room) -> tuple[float, float]:
    if room.width_m and room.depth_m:
        return float(room.width_m), float(room.depth_m)
    s = math.sqrt(room.area_m2)
    return s, s


# ---------------------------------------------------------------------------------------------
# Algorithm 1

def _perturb(cs: ComponentSet, rng: np.random.Generator, pos_m: float, angle_deg: float, length_m: float,
             which: Optional[int] = None) -> ComponentSet:
    x0, y0, x1, y1 = cs.boundary_m
    comps = list(cs.components)
    idx = range(len(comps)) if which is None else [which]
    for k in idx:
        c = comps[k]
        param = int(rng.integers(3)) if which is not None else -1
        x, y, a, L = c.x_m, c.y_m, c.angle_deg, list(c.lengths_m)
        if param in (-1, 0):
            x = float(np.clip(x + rng.normal(0, pos_m), x0, x1))
            y = float(np.clip(y + rng.normal(0, pos_m), y0, y1))
        if param in (-1, 1):
            a = float((a + rng.normal(0, angle_deg)) % 360.0)
        if param in (-1, 2):
            j = int(rng.integers(len(L)))
            L[j] = float(max(0.3, L[j] + rng.normal(0, length_m)))
        comps[k] = replace(c, x_m=x, y_m=y, angle_deg=a, lengths_m=tuple(L))
    return replace(cs, components=tuple(comps))


def match_deficit(P: np.ndarray, Q: np.ndarray) -> float:
    """How far a region graph Q is from admitting the program's graph P, by necessary conditions.

    A monomorphism P → Q needs N <= M, |E(P)| <= |E(Q)| and, for every k, the k-th largest
    degree of P at most the k-th largest of Q. The deficit is 100 per missing region (plus 50),
    else the edges missing plus the degree shortfalls summed over k. 0 does not promise a
    match; > 0 rules one out, which spares the matching of walls that cannot take the program.

    Examples
    --------
    A star with four leaves cannot go into a path of six nodes (degree 4 against 2):

    >>> import numpy as np
    >>> star = np.zeros((5, 5)); star[0, 1:] = star[1:, 0] = 1
    >>> path = np.diag(np.ones(5), 1); path = path + path.T
    >>> match_deficit(star, path)
    2.0
    """
    n, m = len(P), len(Q)
    if m < n:
        return 100.0 * (n - m) + 50.0
    deg_p = np.sort(np.asarray(P).sum(axis=1))[::-1]
    deg_q = np.sort(np.asarray(Q).sum(axis=1))[::-1][:n]
    return float(np.maximum(deg_p - deg_q, 0).sum() + max(0.0, np.sum(P) / 2 - np.sum(Q) / 2))


class _Evaluator:
    """Template fits cached by polygon, warm-started from the room's last placement, so a move
    refits only the rooms it changed, and quickly."""

    def __init__(self, program: Program):
        self.sizes = [template_size(r) for r in program.rooms]
        self.areas = [r.area_m2 for r in program.rooms]
        self.cache: dict[tuple[int, bytes], tuple[Polygon, float, tuple]] = {}
        self.last: dict[int, tuple[float, float, float]] = {}
        self.last_m: dict[int, float] = {}

    def fit(self, i: int, poly: Polygon, warm: bool = False) -> tuple[Polygon, float, tuple]:
        key = (i, shapely.to_wkb(poly))
        hit = self.cache.get(key)
        if hit is None:
            if len(self.cache) > 20000:
                self.cache.clear()
            hint = self.last.get(i) if warm else None
            hit = fit_template(poly, *self.sizes[i], hint=hint, max_evals=60 if hint else 150)
            if hint is not None and hit[1] < 0.95 * self.last_m.get(i, 0.0):
                # a warm start can stall after a large change of the room; try from scratch too
                cold = fit_template(poly, *self.sizes[i])
                hit = cold if cold[1] > hit[1] else hit
            self.cache[key] = hit
        return hit

    def cost(self, i: int, poly: Polygon, w1: float, w2: float, warm: bool = False) -> float:
        _, m, params = self.fit(i, poly, warm)
        return w1 * abs(poly.area - self.areas[i]) - w2 * m

    def remember(self, i: int, poly: Polygon) -> None:
        hit = self.fit(i, poly)
        self.last[i] = hit[2]
        self.last_m[i] = hit[1]


def synthesize_vector(program: Program, components: ComponentSet, seed: int = 0, iterations: int = 200,
                      target_quality: float = 0.85, w_area: float = 1.0, w_overlap: float = 1.0,
                      t_start: float = 0.02, t_end: float = 0.0005, min_region_m2: float = 1.0,
                      max_rounds: int = 1000, time_limit_s: float = 5.0,
                      progress: Optional[Callable[[float, str], None]] = None,
                      cancel: Optional[threading.Event] = None) -> VectorResult:
    """Algorithm 1: move components, detect regions, match, optimise the geometry (eqs. 9–10).

    Parameters
    ----------
    program : Program
        Rooms with ``area_m2`` and, for the templates, ``width_m`` x ``depth_m``; connections.
    components : ComponentSet
        The initial components and the outline.
    seed : int
        Seed of all random moves.
    iterations : int
        Geometry-annealing moves per round (Algorithm 1's N).
    target_quality : float
        A round succeeds when the mean m/A reaches this.
    w_area, w_overlap : float
        W1 and W2 of eq. 9.
    t_start, t_end : float
        Temperature of eq. 10 at the first and last move, as a fraction of the program's area.
    min_region_m2 : float
        Smaller enclosed regions are slivers and are ignored.
    max_rounds : int
        Rounds of Algorithm 1's outer loop at most.
    time_limit_s : float
        Wall-clock budget, s; the best layout so far is returned.
    progress, cancel
        ``progress(fraction, message)`` and a ``threading.Event``.

    Returns
    -------
    VectorResult
    """
    from .raster import check_program_graph, program_graph
    t0 = time.perf_counter()
    if not isinstance(program, Program):
        raise ValueError(f"expected a Program document, got {type(program).__name__}")
    if not isinstance(components, ComponentSet):
        raise ValueError(f"expected a ComponentSet, got {type(components).__name__}")
    check_program_graph(program)
    names, edges = program_graph(program)
    n = len(names)
    P = np.zeros((n, n))
    for i, j in edges:
        P[i, j] = P[j, i] = 1
    door = program.door_m[0]
    ev = _Evaluator(program)
    total_area = sum(ev.areas)
    rng = np.random.default_rng(seed)
    x0, y0, x1, y1 = components.boundary_m
    span = max(x1 - x0, y1 - y0)

    best = None  # (f, cs, polys, assignment, method, round)
    cs = walk = components
    walk_deficit = None
    rounds = 0
    total_iter = 0
    status_stop = None
    method = "none"
    while rounds < max_rounds:
        if cancel is not None and cancel.is_set():
            status_stop = "cancelled"
            break
        if time.perf_counter() - t0 > time_limit_s:
            break
        if rounds > 0:
            # Algorithm 1's "move segments V": a random walk of one or two components from the
            # current walls, restarted from the given walls every 25 rounds; while the regions
            # cannot take the program (deficit > 0) a step that raises the deficit is undone
            if rounds % 25 == 0:
                walk, walk_deficit = components, None
            step_cs = walk
            for _ in range(int(rng.integers(1, 3))):
                if step_cs.components:
                    step_cs = _perturb(step_cs, rng, 0.08 * span, 5.0, 0.08 * span,
                                       which=int(rng.integers(len(step_cs.components))))
            cs = step_cs
        rounds += 1
        polys = detect_regions(cs, min_region_m2)
        m = len(polys)
        C = contact_matrix(polys) if m >= 2 else np.zeros((m, m))
        Q = (C >= door).astype(float)
        dfc = match_deficit(P, Q)
        if rounds > 1 and walk_deficit is not None and dfc > walk_deficit:
            continue  # the walk stays where it was
        walk, walk_deficit = cs, dfc
        if dfc > 0:
            continue
        areas_r = np.array([p.area for p in polys])
        aff = 0.5 * np.exp(-np.abs(np.log(areas_r[None, :] / np.array(ev.areas)[:, None])))
        budget = max(0.05, min(2.0, time_limit_s - (time.perf_counter() - t0)))
        mres = match_graphs(P, Q, affinity=aff, seed=int(rng.integers(1 << 30)), restarts=4, time_limit_s=budget)
        if not mres.valid:
            continue
        method = mres.method
        assign = list(mres.mapping)
        cost = [ev.cost(i, polys[assign[i]], w_area, w_overlap) for i in range(n)]
        if m <= 40:
            # a second valid map: the exact search trying regions of the closest area first;
            # the geometry starts from whichever costs less by eq. 9
            from .matching import exact_monomorphism
            alt, _ = exact_monomorphism(P, Q, min(t0 + time_limit_s, time.perf_counter() + 0.2), order_key=aff)
            if alt is not None and list(alt) != assign:
                alt_cost = [ev.cost(i, polys[alt[i]], w_area, w_overlap) for i in range(n)]
                if sum(alt_cost) < sum(cost):
                    assign, cost, method = list(alt), alt_cost, "exact"
        for i in range(n):
            ev.remember(i, polys[assign[i]])
        f = sum(cost)
        if best is None or f < best[0]:
            best = (f, cs, polys, tuple(assign), method, rounds)
        # geometry annealing, eq. 10
        temp0, temp1 = t_start * total_area, t_end * total_area
        b = (temp1 / temp0) ** (1.0 / max(iterations - 1, 1))
        temp = temp0
        step = 0.02 * span
        for it in range(iterations):
            # a move costs milliseconds: the clock and the cancel flag are read before each
            if cancel is not None and cancel.is_set():
                status_stop = "cancelled"
                break
            if time.perf_counter() - t0 > time_limit_s:
                break
            if it % 16 == 0:
                if progress is not None:
                    progress(min(0.99, (time.perf_counter() - t0) / time_limit_s),
                             f"round {rounds}: optimising the walls")
            total_iter += 1
            k = int(rng.integers(len(cs.components))) if cs.components else None
            if k is None:
                break
            new_cs = _perturb(cs, rng, step, 4.0, step, which=k)
            new_polys = detect_regions(new_cs, min_region_m2)
            if len(new_polys) < n:
                temp *= b
                continue
            # follow each room to the new region overlapping its old polygon most (a region the
            # move left unchanged is found by its exact coordinates, without an intersection)
            arr = np.array(new_polys, dtype=object)
            same = {shapely.to_wkb(p_): k for k, p_ in enumerate(new_polys)}
            tree = None
            new_assign = []
            for i in range(n):
                old = polys[assign[i]]
                k_same = same.get(shapely.to_wkb(old))
                if k_same is not None:
                    new_assign.append(k_same)
                    continue
                if tree is None:
                    tree = shapely.STRtree(arr)
                cand = tree.query(old, predicate="intersects")
                if len(cand) == 0:
                    break
                ov = shapely.area(shapely.intersection(arr[cand], old))
                new_assign.append(int(cand[int(np.argmax(ov))]))
            if len(new_assign) < n or len(set(new_assign)) < n:
                temp *= b
                continue
            Cn = contact_matrix(new_polys)
            if any(Cn[new_assign[i], new_assign[j]] < door for i, j in edges):
                temp *= b
                continue
            new_cost = [cost[i] if new_polys[new_assign[i]].equals_exact(polys[assign[i]], 1e-9)
                        else ev.cost(i, new_polys[new_assign[i]], w_area, w_overlap, warm=True) for i in range(n)]
            nf = sum(new_cost)
            if nf < f or rng.random() < math.exp(-(nf - f) / temp):
                cs, polys, assign, cost, f = new_cs, new_polys, new_assign, new_cost, nf
                for i in range(n):
                    ev.remember(i, polys[assign[i]])
                if f < best[0]:
                    best = (f, cs, polys, tuple(assign), method, rounds)
            temp *= b
        walk, walk_deficit = cs, 0.0
        quality = _mean_quality(ev, best[2], best[3])
        if quality >= target_quality or status_stop is not None:
            break

    seconds = time.perf_counter() - t0
    if progress is not None:
        progress(1.0, "done")
    if best is None:
        return VectorResult((), status_stop or "no_match", components, detect_regions(components, min_region_m2),
                            0.0, 0.0, "none", rounds, total_iter, seconds)
    f, cs_b, polys_b, assign_b, method_b, _ = best
    rooms = []
    for i, r in enumerate(program.rooms):
        poly = polys_b[assign_b[i]]
        tmpl, m, _ = ev.fit(i, poly)
        w, d = ev.sizes[i]
        rooms.append(VectorRoom(r.name, int(assign_b[i]), poly, float(poly.area), float(r.area_m2), tmpl, float(m),
                                float(m / (w * d)), float(w_area * abs(poly.area - r.area_m2) - w_overlap * m)))
    q = float(np.mean([r.quality for r in rooms]))
    status = "ok" if q >= target_quality else (status_stop or "low_quality")
    return VectorResult(tuple(rooms), status, cs_b, polys_b, float(f), q, method_b, rounds, total_iter, seconds)


def _mean_quality(ev: _Evaluator, polys, assign) -> float:
    qs = []
    for i, u in enumerate(assign):
        w, d = ev.sizes[i]
        qs.append(ev.fit(i, polys[u])[1] / (w * d))
    return float(np.mean(qs))
