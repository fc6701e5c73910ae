"""Constrained reshaping along the structural gradient (§8, Eqs. of §8.1–8.3).

One step moves every free vertex towards ``p0 − s ∇y`` and snaps the result back to valid
masonry by Gauss–Newton on

    ‖p − p0 + Δp‖² + λ1 f_planar + λ2 f_coin + λc Σ (user penalties)

with λ1 = λ2 = λc = 1e4 (residuals are scaled by the model length, so this is unitless).
Choices where the paper is open or specific to quads:

- ``f_planar``: for every face of k ≥ 4 vertices, the k − 3 tetrahedron volumes
  ``det(p1 − p0, p2 − p0, pj − p0)`` (zero exactly when the face is planar) instead of the
  quad angle sum of Liu et al. (2006), which is only necessary, and only for quads.
- ``f_coin``: vertex copies that coincide in the input stay coincident (so shared joints
  stay whole), and every other vertex of a contact polygon stays on the other face's plane
  (the paper's ``ê_nF · (p_G − p_F)``).
- Distances to a plane (coincidence, thickness) are ``(q − g0) · n̂`` with n̂ the unit normal
  of ``(g1 − g0) × (g2 − g0)``, differentiated exactly (the plane may tilt); thickness is
  measured from each vertex of face F to the plane of the opposite face G.
- Orientation penalties use the input normal (a constant), so they are linear in p.
- User penalties: fixed blocks are removed from the variables; thickness, face orientation
  and volume as in §8.2; rigid = thickness + orientation on every pair of opposite faces.
- Driver: the step's largest vertex move starts at 5 % of the mean block size, grows ×1.5
  after a step that lowers y and halves (up to 6 times) after one that does not. An
  accepted step is then doubled along the same direction (up to 4 times) while y keeps
  falling: one gradient per iteration, as y is far from linear over a step (shell of
  Fig. 12: 27 → 0.86 in one step instead of a stall near 19). A step that turns the model
  feasible is bisected 4 times back towards the last infeasible one, so the result is the
  first feasible model along the ray, not an overshoot (Table 3 compares material). It stops
  at 1 % of the initial infeasibility or when the tension LP says feasible, at
  ``max_iter`` or at ``time_limit_s``, returning the best model so far.
- The interfaces (which faces touch, and how each force point is built) are kept from the
  input (the paper's fixed-topology assumption, §6). A cable end on a block moves with the
  block (by the mean displacement of its vertices); cable ends are not optimised.
"""
from __future__ import annotations

import threading
import time
from dataclasses import dataclass, replace

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from lib.model import Assembly

from .equilibrium import FEASIBLE_TENSION, assemble, least_tension, solve_analysis_qp
from .geometry import BlockShape, cross, next_index, volume_centroid, volume_centroid_jacobian
from .gradient import closed_form, structural_gradient
from .infeasibility import tension_energy, torque_metric
from .interfaces import VERTEX_A, VERTEX_AB, VERTEX_B, face_frame

PENALTY = 1e4
EXPANSIONS = 4    # doublings of an accepted step tried along the same direction
BISECTIONS = 4    # halvings of the bracket when a doubling becomes feasible
OWN_CONTACTS_SLACK = 0.01  # a final y this much above the last step's means the contacts changed
LBFGS_PENALTY = 1.0  # 1e-2 lets the iterates leave valid masonry and stalls (arch of Fig. 9, measured)


@dataclass(frozen=True)
class OptimizeResult:
    """``assembly``: the reshaped model; ``history``: infeasibility before each iteration and at the end
    (the last value is ``analysis``'s, see :func:`optimize`)."""

    assembly: Assembly
    history: tuple
    feasible: bool
    iterations: int
    status: str            # a key of STOP_REASONS: why it stopped
    seconds: float
    weight_before_kN: float
    weight_after_kN: float
    planarity_error: float
    coincidence_error: float
    reason: str = ""       # ``status`` in plain words (:func:`stop_reason`)
    max_iter: int = 0
    analysis: object = None   # AnalysisResult of ``assembly`` (None when cancelled)
    gradient: object = None   # GradientResult of ``assembly`` (None when cancelled or no QP solution)
    kept_iteration: int = -1  # the iterate returned (0 = the input), -1 when not checked on own contacts
    own_contacts: tuple = ()  # (iteration, y with that iterate's own contacts) for the iterates checked
    note: str = ""            # why the kept iterate is not the last one, or why the last point rose

    def to_dict(self):
        return {"assembly": self.assembly.to_dict(), "history": list(self.history), "feasible": self.feasible,
                "iterations": self.iterations, "status": self.status, "seconds": self.seconds,
                "weight_before_kN": self.weight_before_kN, "weight_after_kN": self.weight_after_kN,
                "planarity_error": self.planarity_error, "coincidence_error": self.coincidence_error,
                "reason": self.reason, "max_iter": self.max_iter, "kept_iteration": self.kept_iteration,
                "own_contacts": [list(c) for c in self.own_contacts], "note": self.note}


class Layout:
    """Flat vertex vector of all blocks and the penalty structure of one reshaping problem."""

    def __init__(self, shapes, interfaces, fixed=(), thickness=(), orientation=(), volume=(), rigid=()):
        self.shapes = shapes
        self.interfaces = interfaces
        self.offset = np.cumsum([0] + [len(s.vertices) for s in shapes])
        self.p0 = np.concatenate([s.vertices for s in shapes]).ravel()
        self.scale = float(np.mean([np.cbrt(volume_centroid(s.vertices, s.faces)[0]) for s in shapes if not s.support]
                                   or [1.0]))
        ids = {s.id: i for i, s in enumerate(shapes)}
        self.fixed_blocks = {ids[b] for b in fixed} | {i for i, s in enumerate(shapes) if s.support}
        self.thickness = {ids[b] for b in thickness} | {ids[b] for b in rigid}
        self.orientation = {ids[b] for b in orientation} | {ids[b] for b in rigid}
        self.volume = {ids[b] for b in volume}
        nv = len(self.p0)
        free = np.ones(nv, bool)
        for b in self.fixed_blocks:
            free[3 * self.offset[b]:3 * self.offset[b + 1]] = False
        self.free = np.nonzero(free)[0]
        self._coincident_pairs()
        self._opposite = {b: _opposite_faces(shapes[b]) for b in self.thickness}
        self.th0 = {b: [self._thick(self.p0, b, F, G, pairs) for F, G, pairs in self._opposite[b]] for b in self.thickness}
        self.n0 = {b: [face_frame(shapes[b].vertices, f)[0] for f in shapes[b].faces] for b in self.orientation}
        self.v0 = {b: volume_centroid(shapes[b].vertices, shapes[b].faces)[0] for b in self.volume}

    def gid(self, b, v):
        return self.offset[b] + v

    def _coincident_pairs(self):
        pairs, plane = [], []
        for f in self.interfaces:
            A, B = self.shapes[f.a], self.shapes[f.b]
            fa, fb = A.faces[f.face_a], B.faces[f.face_b]
            tol = 1e-6 * self.scale
            used_a, used_b = set(), set()
            for i in fa:
                d = np.linalg.norm(B.vertices[fb] - A.vertices[i], axis=1)
                j = int(np.argmin(d))
                if d[j] <= tol:
                    pairs.append((self.gid(f.a, i), self.gid(f.b, fb[j])))
                    used_a.add(int(i))
                    used_b.add(int(fb[j]))
            srcs = {s[1] for s in f.sources if s[0] in (VERTEX_A, VERTEX_AB)}
            srcb = {s[1] for s in f.sources if s[0] == VERTEX_B} | {s[2] for s in f.sources if s[0] == VERTEX_AB}
            for i in srcs - used_a:
                plane.append((self.gid(f.a, i), f.b, tuple(fb)))
            for j in srcb - used_b:
                plane.append((self.gid(f.b, j), f.a, tuple(fa)))
        self.pairs = pairs
        self.plane = plane

    def vertices(self, p, b):
        return p.reshape(-1, 3)[self.offset[b]:self.offset[b + 1]]

    def _thick(self, p, b, F, G, pairs):
        P = p.reshape(-1, 3)
        g = [self.gid(b, j) for j in G]
        return [float(_plane_distance(P, g, self.gid(b, i), 1.0)[1]) for i, j in pairs]

    # residuals --------------------------------------------------------------
    def residuals(self, p, target):
        rows, cols, vals, res = [], [], [], []

        def add(entries, r, w):
            k = len(res)
            res.append(w * r)
            for c, v in entries:
                rows.extend([k] * 3)
                cols.extend(range(3 * c, 3 * c + 3))
                vals.extend(w * np.asarray(v, float))

        P = p.reshape(-1, 3)
        s = self.scale
        wpen = np.sqrt(PENALTY)
        # planarity
        for b, sh in enumerate(self.shapes):
            if b in self.fixed_blocks:
                continue
            for f in sh.faces:
                if len(f) < 4:
                    continue
                g = [self.gid(b, i) for i in f]
                a0 = P[g[0]]
                A1, A2 = P[g[1]] - a0, P[g[2]] - a0
                for j in range(3, len(f)):
                    A3 = P[g[j]] - a0
                    r = np.dot(A1, cross(A2, A3)) / s ** 3
                    d1, d2, d3 = cross(A2, A3) / s ** 3, cross(A3, A1) / s ** 3, cross(A1, A2) / s ** 3
                    add([(g[0], -(d1 + d2 + d3)), (g[1], d1), (g[2], d2), (g[j], d3)], r, wpen)
        # coincidence
        for i, j in self.pairs:
            for c in range(3):
                k = len(res)
                res.append(wpen * (P[i, c] - P[j, c]) / s)
                rows.extend([k, k])
                cols.extend([3 * i + c, 3 * j + c])
                vals.extend([wpen / s, -wpen / s])
        for q, b, face in self.plane:
            g = [self.gid(b, i) for i in face]
            add(*_plane_distance(P, g, q, s), wpen)
        # thickness
        for b in self.thickness:
            V = self.vertices(p, b)
            for (F, G, pairs), th0 in zip(self._opposite[b], self.th0[b]):
                g = [self.gid(b, j) for j in G]
                for (i, j), t0 in zip(pairs, th0):
                    ent, r = _plane_distance(P, g, self.gid(b, i), s)
                    add(ent, r - t0 / s, wpen)
        # orientation
        for b in self.orientation:
            for f, n0 in zip(self.shapes[b].faces, self.n0[b]):
                g = [self.gid(b, i) for i in f]
                for j in g[1:]:
                    add([(j, n0 / s), (g[0], -n0 / s)], n0 @ (P[j] - P[g[0]]) / s, wpen)
        # volume
        for b in self.volume:
            V = self.vertices(p, b)
            vol, _, dvol, _ = volume_centroid_jacobian(V, self.shapes[b].faces)
            add([(self.gid(b, i), dvol[i] / s ** 3) for i in range(len(V))], (vol - self.v0[b]) / s ** 3, wpen)
        nres = len(res)
        J = sp.csr_matrix((vals, (rows, cols)), shape=(nres, len(p)))
        return np.array(res), J

    def snap(self, p_start, target, iters=12):
        """Gauss–Newton on ‖p − target‖² + penalties over the free coordinates."""
        p = p_start.copy()
        p[self.free] = target[self.free]
        fr = self.free
        s = self.scale
        for _ in range(iters):
            r, J = self.residuals(p, target)
            Jf = J[:, fr]
            rt = (p[fr] - target[fr]) / s
            A = (Jf.T @ Jf + sp.eye(len(fr)) / s ** 2).tocsc()
            g = Jf.T @ r + rt / s
            step = spla.spsolve(A, -g)
            p[fr] += step
            if np.abs(step).max() < 1e-9 * s:
                break
        return p

    def valid(self, p, tol=5e-3):
        """Planar, coincident within ``tol`` of the block size, strictly convex faces
        (every corner turns the same way, with a margin of 1e-3 of the block size), and every
        block keeps a positive volume."""
        plan, coin = self.errors(p)
        if plan > tol or coin > tol:
            return False
        for b, sh in enumerate(self.shapes):
            V = self.vertices(p, b)
            if volume_centroid(V, sh.faces)[0] <= 1e-3 * volume_centroid(sh.vertices, sh.faces)[0]:
                return False
            if b in self.fixed_blocks:
                continue
            # faces stay convex polygons (a folded quad passes the planarity test and the
            # volume test, but the result would not load as an Assembly)
            size = np.ptp(V, axis=0).max()
            for f in sh.faces:
                P = V[f]
                n, _, _ = face_frame(V, f)
                e = P[next_index(len(P))] - P
                if np.any(cross(e, e[next_index(len(e))]) @ n < 1e-3 * size * np.linalg.norm(e, axis=1).min()):
                    return False
        return True

    def errors(self, p):
        P = p.reshape(-1, 3)
        plan = 0.0
        for b, sh in enumerate(self.shapes):
            V = self.vertices(p, b)
            for f in sh.faces:
                n, _, _ = face_frame(V, f)
                plan = max(plan, float(np.abs((V[f] - V[f].mean(0)) @ n).max()))
        coin = max([float(np.linalg.norm(P[i] - P[j])) for i, j in self.pairs] + [0.0])
        for q, b, face in self.plane:
            g = [self.gid(b, i) for i in face]
            n, _, _ = face_frame(P, g)
            coin = max(coin, abs(float(n @ (P[q] - P[g[0]]))))
        return plan / self.scale, coin / self.scale

    def shapes_at(self, p):
        return [BlockShape(s.id, self.vertices(p, b).copy(), s.faces, s.support) for b, s in enumerate(self.shapes)]


def _plane_distance(P, g, q, s):
    """Signed distance / s of point q from the plane through vertices g[0..2], with its gradient entries."""
    a0 = P[g[0]]
    A1, A2, A3 = P[g[1]] - a0, P[g[2]] - a0, P[q] - a0
    c = cross(A1, A2)
    cn = np.linalg.norm(c)
    ch = c / cn
    r = float(A3 @ ch) / s
    w = (A3 - (A3 @ ch) * ch) / (cn * s)          # ∂r/∂c
    d1, d2, d3 = cross(A2, w), cross(w, A1), ch / s
    return [(g[0], -(d1 + d2 + d3)), (g[1], d1), (g[2], d2), (q, d3)], r


def _opposite_faces(shape):
    faces = shape.faces
    V = shape.vertices
    edges = set()
    for f in faces:
        for a, b in zip(f, np.roll(f, -1)):
            edges.add((int(a), int(b)))
            edges.add((int(b), int(a)))
    normals = [face_frame(V, f)[0] for f in faces]
    out, seen = [], set()
    for i, F in enumerate(faces):
        best, bj = -0.5, None
        for j, G in enumerate(faces):
            if j == i or set(F) & set(G):
                continue
            d = normals[i] @ normals[j]
            if d < best:
                best, bj = d, j
        if bj is None or (min(i, bj), max(i, bj)) in seen:
            continue
        seen.add((min(i, bj), max(i, bj)))
        G = faces[bj]
        pairs = []
        for v in F:
            w = [int(g) for g in G if (int(v), int(g)) in edges]
            if w:
                pairs.append((int(v), w[0]))
        if len(pairs) == len(F):
            out.append((F, G, pairs))
    return out


def _evaluate(layout, p, assembly, solver, metric, time_limit_s=30.0, cancel=None):
    """y at vertex vector ``p`` with the input's contacts; returns (y or None, system, forces, solver).

    The QP is the analysis's (Clarabel, :func:`equilibrium.solve_analysis_qp`): OSQP warm
    starts gained little against its 13 s on the 232-block torus (Clarabel: 0.4 s), and
    Clarabel polls ``cancel``. ``solver`` is passed through for callers that keep one.
    """
    shapes = layout.shapes_at(p)
    sys_ = assemble(shapes, layout.interfaces, moved_cables(assembly, layout, p), assembly.unit_weight_kN_m3,
                    assembly.friction)
    sol = solve_analysis_qp(sys_, time_limit_s=max(min(time_limit_s, 30.0), 0.5), cancel=cancel)
    if sol.x is None:
        return None, sys_, None, solver
    f, _, _ = closed_form(sys_, sol.x)
    y = torque_metric(sys_, f)[0] if metric == "torque" else tension_energy(sys_, f)
    return y, sys_, sol.x, solver


STOP_REASONS = {
    "feasible": "the model stands: an equilibrium without tension or sliding exists",
    "converged": "the infeasibility fell below {stop:.0%} of the start ({y0:.3g} to {y:.3g}), the paper's "
                 "stopping rule (§9); the model still needs a little tension to stand",
    "line_search": "no step along the gradient lowers the infeasibility any more (7 step lengths tried, "
                   "each half the last)",
    "constraint_active": "every trial step broke a constraint (a fixed block, planar faces or touching "
                         "contacts), so the constraints hold the shape where it is",
    "no_direction": "the gradient is zero on every vertex that may move: the fixed blocks and constraints "
                    "hold everything that matters",
    "contacts_changed": "the last step stood with the input's contacts, but the result's own contacts "
                        "(detected anew) still need a little tension (y = {y:.3g})",
    "stationary": "L-BFGS reached a local minimum of the infeasibility: no nearby shape is better",
    "max_iter": "the budget of {max_iter} iteration(s) was used up",
    "time_limit": "the time limit of {time_limit_s:.0f} s was reached",
    "cancelled": "it was cancelled",
}


def stop_reason(status, *, y0=float("nan"), y=float("nan"), stop_fraction=0.01, max_iter=0, time_limit_s=0.0):
    """The plain sentence for an :class:`OptimizeResult` status (what the Masonry tab says).

    >>> stop_reason("max_iter", max_iter=10)
    'the budget of 10 iteration(s) was used up'
    """
    return STOP_REASONS.get(status, status).format(stop=stop_fraction, y0=y0, y=y, max_iter=max_iter,
                                                   time_limit_s=time_limit_s)


def optimize(assembly: Assembly, *, fix=(), thickness=(), orientation=(), volume=(), rigid=(), gamma=0.0,
             max_iter=20, time_limit_s=60.0, metric="torque", progress=None, cancel: threading.Event | None = None,
             step_fraction=0.05, method="gradient", stop_fraction=0.01, on_iteration=None):
    """Reshape an assembly along its structural gradient until it stands (§8).

    Parameters
    ----------
    assembly : lib.model.Assembly
    fix, thickness, orientation, volume, rigid : iterable of block ids
        Blocks whose vertices are fixed, whose thickness, face orientations or volume are
        kept, or which may only translate (§8.2).
    gamma : float
        Weight of the volume objective, (kN·m)² per m³ (§8.3: ∇y + γ∇v).
    max_iter : int
    time_limit_s : float
        Wall-clock budget, s; the best model so far is returned.
    metric : {"torque", "tension"}
    progress : callable(fraction, message), optional
    cancel : threading.Event, optional
        Polled before every QP and LP of the line search (and inside the LP): a set event
        returns the best model so far, status "cancelled", without the final analysis.
    on_iteration : callable(iteration, infeasibility), optional
        Called after every accepted step (a live plot, Fig. 16).
    stop_fraction : float
        Stop when y falls to this fraction of the input's (§9: 1 %); 0 runs on to feasibility.
    method : {"gradient", "lbfgs"}
        Snapped gradient steps with step-size control; "lbfgs" continues where they stop
        with L-BFGS (scipy) on ``y/y_start + γ v/v0 + penalties`` and one final
        Gauss–Newton snap (§5.3, Fig. 16).

    Returns
    -------
    OptimizeResult
        ``status`` says why it stopped (``reason`` in words, see :data:`STOP_REASONS`).
        ``analysis`` and ``gradient`` are those of the returned model analysed as a
        document (contacts detected anew, as the Masonry tab analyses it), and
        ``history[-1]`` is that analysis's infeasibility, so the last point of a plot of
        ``history`` is the y reported for the result. The steps themselves keep the
        input's contacts (§6's fixed topology), so a contact that opens or closes during a
        step changes y between the last step and the final analysis (shell of Fig. 12:
        0.175 with the input's 43 contacts, 0.151 with the result's 48).
    """
    from .analysis import AssemblyError, prepare
    from .gradient import analyze_and_gradient
    t0 = time.perf_counter()
    if max_iter < 0 or not np.isfinite(time_limit_s) or time_limit_s <= 0:
        raise AssemblyError("expected max_iter >= 0 and a positive time limit")
    if method not in ("gradient", "lbfgs"):
        raise AssemblyError(f"expected method 'gradient' or 'lbfgs', got {method!r}")
    shapes, interfaces = prepare(assembly)
    ids = {s.id for s in shapes}
    for name, group in (("fix", fix), ("thickness", thickness), ("orientation", orientation), ("volume", volume),
                        ("rigid", rigid)):
        for b in group:
            if b not in ids:
                raise AssemblyError(f"--{name}: no block with id {b!r}")
    layout = Layout(shapes, interfaces, fix, thickness, orientation, volume, rigid)
    p = layout.p0.copy()

    def stopped():
        if cancel is not None and cancel.is_set():
            return "cancelled"
        if time.perf_counter() - t0 > time_limit_s:
            return "time_limit"
        return None

    def feasible_at(sys_):
        return _feasible(sys_, cancel)

    y, sys_, x, solver = _evaluate(layout, p, assembly, None, metric, time_limit_s, cancel)
    if y is None and cancel is not None and cancel.is_set():
        return OptimizeResult(assembly, (), False, 0, "cancelled", time.perf_counter() - t0, float("nan"),
                              float("nan"), 0.0, 0.0, stop_reason("cancelled"), max_iter)
    if y is None:
        raise AssemblyError("the equilibrium QP of the input did not solve")
    weight0 = _weight(sys_)
    y0 = y
    history = [float(y)]
    step = step_fraction * layout.scale
    status = "max_iter"
    feasible = feasible_at(sys_)
    it = 0
    bracket = []
    iterates = [(0, p.copy())]     # every accepted vertex vector, for the own-contacts check below
    while not feasible:
        if y <= stop_fraction * y0 and it > 0:
            status = "converged"
            break
        if it >= max_iter:
            status = "max_iter"
            break
        halt = stopped()
        if halt:
            status = halt
            break
        _, grads, _, _ = structural_gradient(sys_, x, metric)
        G = np.concatenate(grads).ravel()
        if gamma:
            for b, s in enumerate(layout.shapes_at(p)):
                if not s.support:
                    _, _, dvol, _ = volume_centroid_jacobian(s.vertices, s.faces)
                    G[3 * layout.offset[b]:3 * layout.offset[b + 1]] += gamma * dvol.ravel()
        mask = np.zeros_like(G)
        mask[layout.free] = 1.0
        G *= mask
        gmax = np.abs(G.reshape(-1, 3)).max() if G.size else 0.0
        if gmax == 0:
            status = "no_direction"
            break
        accepted, valid_trials, halt = False, 0, None
        for _ in range(7):
            halt = stopped()
            if halt:
                break
            target = p - step * G / gmax
            pn = layout.snap(p, target)
            if not layout.valid(pn):
                step *= 0.5
                continue
            valid_trials += 1
            yn, sn, xn, solver = _evaluate(layout, pn, assembly, solver, metric, cancel=cancel)
            obj_new = yn + gamma * _volume(sn) if yn is not None else np.inf
            if yn is not None and obj_new < y + gamma * _volume(sys_):
                accepted = True
                break
            step *= 0.5
        if halt:
            status = halt
            break
        if not accepted:
            status = "line_search" if valid_trials else "constraint_active"
            break
        # forward expansion along the same direction: the gradient is taken once per
        # iteration, and y usually keeps falling well beyond the first acceptable step
        # (shell of Fig. 12: y falls monotonically from 27 to 0.5 over a 0.2 m move along
        # the first direction, while re-linearising after every 0.03 m move stalls near 19)
        # A doubling that turns the model feasible is bisected back to the shortest feasible
        # step (Table 3 measures the material of the first feasible model, not of an overshoot).
        best_obj, lo = obj_new, 0.0
        for _ in range(0 if feasible_at(sn) else EXPANSIONS):
            if stopped():
                break
            trial = step * 2.0
            pt = layout.snap(p, p - trial * G / gmax)
            if not layout.valid(pt):
                break
            yt, st, xt, solver = _evaluate(layout, pt, assembly, solver, metric, cancel=cancel)
            if yt is None:
                break
            obj_t = yt + gamma * _volume(st)
            if obj_t >= best_obj:
                break
            lo = step
            best_obj, step = obj_t, trial
            pn, yn, sn, xn = pt, yt, st, xt
            if feasible_at(st):
                break
        bracket = []          # feasible points of this step, longest first
        if feasible_at(sn):
            hi = step
            bracket.append((pn, yn, sn, xn))
            for _ in range(BISECTIONS):
                if stopped():
                    break
                mid = 0.5 * (lo + hi)
                pm = layout.snap(p, p - mid * G / gmax)
                ym, sm, xm, solver = _evaluate(layout, pm, assembly, solver, metric, cancel=cancel) if layout.valid(pm) \
                    else (None, None, None, solver)
                if ym is not None and feasible_at(sm):
                    hi, pn, yn, sn, xn = mid, pm, ym, sm, xm
                    bracket.append((pn, yn, sn, xn))
                else:
                    lo = mid
            step = hi
        p, y, sys_, x = pn, yn, sn, xn
        step *= 1.5
        it += 1
        history.append(float(y))
        iterates.append((it, p.copy()))
        if on_iteration is not None:
            on_iteration(it, float(y))
        feasible = feasible_at(sys_)
        if progress is not None:
            progress(min(1.0, it / max(max_iter, 1)), f"iteration {it}: infeasibility {y:.3g}")
    if method == "lbfgs" and not feasible and status in ("line_search", "constraint_active", "max_iter", "converged") \
            and time.perf_counter() - t0 < time_limit_s:
        # Fig. 16: the gradient steps get close, L-BFGS improves further
        p, y, sys_, x, extra, status = _lbfgs(layout, p, assembly, metric, gamma, max(max_iter, 10), t0,
                                              time_limit_s, cancel, progress, history, history[-1], sys_)
        it += extra
        feasible = feasible_at(sys_)
        bracket = []
        iterates.append((it, p.copy()))
    if feasible:
        status = "feasible"
    analysis = grad = None
    # the returned model as the tab will analyse it: its own contacts, its own y. The first
    # feasible point along the last step sits on the edge of feasibility, where contacts
    # detected anew (within the 5e-3 coincidence tolerance) can tip it back; then the longer
    # feasible steps of the same bracket are tried, shortest first.
    candidates = [b[0] for b in reversed(bracket)] if feasible and bracket else [p]
    for k, pc in enumerate(candidates):
        out = _to_assembly(assembly, layout, pc)
        if status == "cancelled":
            break
        if progress is not None:
            progress(1.0, "analysing the result")
        analysis, grad = analyze_and_gradient(out, metric=metric, cancel=cancel,
                                              time_limit_s=max(time_limit_s - (time.perf_counter() - t0), 10.0))
        if analysis.status == "cancelled":
            analysis = grad = None
            status = "cancelled"
            break
        if analysis.feasible or k == len(candidates) - 1:
            break
    p = pc
    if pc is not candidates[0] and bracket:
        sys_ = next(b[2] for b in bracket if b[0] is pc)
    kept, own, note = -1, (), ""
    if (analysis is not None and analysis.status == "optimal" and not analysis.feasible and not bracket
            and len(iterates) > 1):
        # The steps measure y with the input's contacts (§6's fixed topology); the model returned
        # is judged with its own. When its own contacts carry less (a joint that slid off, a
        # face that tilted), y jumps up at the end (cable bridge: 2.72 → 4.57), and an earlier
        # iterate can be the better model. So every iterate, last first, is measured the same
        # way the tab measures a document, within the time left, and the lowest is kept.
        step_y = history[-1]
        last_own = float(analysis.value(metric))
        own = [(iterates[-1][0], last_own)]
        if last_own > step_y * (1 + OWN_CONTACTS_SLACK) + 1e-12:
            budget = t0 + time_limit_s
            for k, pk in reversed(iterates[:-1]):
                if stopped() or time.perf_counter() > budget:
                    break
                yk = _own_contacts_y(assembly, layout, pk, metric, cancel)
                if yk is not None:
                    own.append((k, yk))
        best_k, best_y = min(own, key=lambda t: (t[1], -t[0]))
        kept = best_k
        if best_k != iterates[-1][0]:
            pk = dict(iterates)[best_k]
            cand = _to_assembly(assembly, layout, pk) if best_k else assembly
            a2, g2 = analyze_and_gradient(cand, metric=metric, cancel=cancel,
                                          time_limit_s=max(time_limit_s - (time.perf_counter() - t0), 10.0))
            if a2.status == "optimal":
                out, analysis, grad, p = cand, a2, g2, pk
                sys_ = _evaluate(layout, pk, assembly, None, metric, cancel=cancel)[1]
                feasible = bool(a2.feasible) if a2.feasibility_status == "optimal" else feasible
        if last_own > step_y * (1 + OWN_CONTACTS_SLACK) + 1e-12:
            which = ("the input" if kept == 0 else f"iteration {kept}")
            best_note = (f"{which} is kept: the lowest of the {len(own)} iterate{'s' if len(own) != 1 else ''} measured on their own contacts "
                         f"(y = {float(analysis.value(metric)):.3g})")
            note = (f"the steps measured y = {step_y:.3g} with the input's contacts; detected anew, the last "
                    f"model's own contacts give y = {last_own:.3g}; " + best_note)
        own = tuple(sorted(own))
    if analysis is not None and analysis.status == "optimal":
        history[-1] = float(analysis.value(metric))
        if analysis.feasibility_status == "optimal":
            feasible_before, feasible = feasible, analysis.feasible
            status = "feasible" if feasible else ("contacts_changed" if feasible_before else status)
    plan, coin = layout.errors(p)
    reason = stop_reason(status, y0=history[0], y=history[-1], stop_fraction=stop_fraction, max_iter=max_iter,
                         time_limit_s=time_limit_s)
    return OptimizeResult(out, tuple(history), bool(feasible), it, status, time.perf_counter() - t0, weight0,
                          _weight(sys_), plan, coin, reason, max_iter, analysis, grad, kept, own, note)


def _own_contacts_y(assembly, layout, p, metric, cancel=None):
    """y of the model at ``p`` with its contacts detected anew (as the tab analyses a document), or None."""
    from .analysis import AssemblyError, prepare
    model = _to_assembly(assembly, layout, p)
    try:
        shapes, interfaces = prepare(model)
    except AssemblyError:
        return None
    sys_ = assemble(shapes, interfaces, model.cables, model.unit_weight_kN_m3, model.friction)
    sol = solve_analysis_qp(sys_, cancel=cancel)
    if sol.x is None:
        return None
    f, _, _ = closed_form(sys_, sol.x)
    return float(torque_metric(sys_, f)[0] if metric == "torque" else tension_energy(sys_, f))


def _lbfgs(layout, p0, assembly, metric, gamma, max_iter, t0, time_limit_s, cancel, progress, history, y0, sys0):
    from scipy.optimize import minimize
    fr = layout.free
    v0 = _volume(sys0)
    state = {"best": (y0, p0.copy(), sys0, None), "it": 0, "status": "max_iter"}

    def full(z):
        p = p0.copy()
        p[fr] = z
        return p

    def fun(z):
        p = full(z)
        r, J = layout.residuals(p, p)
        if not layout.valid(p, tol=5e-2):
            # far outside valid masonry: a steep wall that sends the line search back
            return 1e3 * (1.0 + float(r @ r)), (2e3 * (J.T @ r))[fr]
        shapes = layout.shapes_at(p)
        try:
            sys_ = assemble(shapes, layout.interfaces, moved_cables(assembly, layout, p), assembly.unit_weight_kN_m3,
                            assembly.friction)
            sol = solve_analysis_qp(sys_, cancel=cancel)
            if sol.x is None:
                raise ValueError(sol.status)
            y, grads, _, _ = structural_gradient(sys_, sol.x, metric)
        except (ValueError, np.linalg.LinAlgError):
            return 1e3 * (1.0 + float(r @ r)), (2e3 * (J.T @ r))[fr]
        grad = np.concatenate(grads).ravel() / y0
        if gamma:
            for b, sh in enumerate(shapes):
                if not sh.support:
                    _, _, dvol, _ = volume_centroid_jacobian(sh.vertices, sh.faces)
                    grad[3 * layout.offset[b]:3 * layout.offset[b + 1]] += gamma * dvol.ravel() / v0
        val = y / y0 + gamma * _volume(sys_) / v0 + LBFGS_PENALTY * float(r @ r)
        grad += 2 * LBFGS_PENALTY * (J.T @ r)
        if y < state["best"][0] and layout.valid(p):
            state["best"] = (y, p.copy(), sys_, sol.x)
        return val, grad[fr]

    def callback(intermediate_result):
        state["it"] += 1
        history.append(float(state["best"][0]))
        if progress is not None:
            progress(min(1.0, state["it"] / max(max_iter, 1)), f"L-BFGS iteration {state['it']}")
        if state["best"][0] <= 0.01 * y0 or _feasible(state["best"][2]):
            state["status"] = "converged"
            raise StopIteration
        if cancel is not None and cancel.is_set():
            state["status"] = "cancelled"
            raise StopIteration
        if time.perf_counter() - t0 > time_limit_s:
            state["status"] = "time_limit"
            raise StopIteration

    res = minimize(fun, p0[fr], jac=True, method="L-BFGS-B", callback=callback,
             options={"maxiter": max(max_iter, 1), "maxfun": 4 * max(max_iter, 1)})
    if state["status"] == "max_iter":
        # scipy's own stops: a failed line search, or a point where the gradient vanishes
        if "ABNORMAL" in str(res.message).upper():
            state["status"] = "line_search"
        elif res.success:
            state["status"] = "stationary"
    y, p, sys_, x = state["best"]
    pn = layout.snap(p, p)
    yn, sn, xn, _ = _evaluate(layout, pn, assembly, None, metric, cancel=cancel)
    if yn is not None and layout.valid(pn):
        p, y, sys_, x = pn, yn, sn, xn
        history[-1:] = [float(y)] if len(history) > 1 else history[-1:]
    return p, y, sys_, x, state["it"], state["status"]


def _weight(sys_):
    return float(sys_.unit_weight * sys_.volumes[sys_.free >= 0].sum())


def _volume(sys_):
    return float(sys_.volumes[sys_.free >= 0].sum())


def _feasible(sys_, cancel=None):
    least, _ = least_tension(sys_, cancel=cancel)
    return least is not None and least <= FEASIBLE_TENSION * sys_.total_weight


def moved_cables(assembly, layout, p):
    """Cables whose block ends follow their block (by the mean displacement of its vertices)."""
    if not assembly.cables:
        return assembly.cables
    index = {blk.id: b for b, blk in enumerate(assembly.blocks)}
    shift = {}

    def end(e):
        if e.block is None:
            return e
        b = index[e.block]
        if b not in shift:
            shift[b] = layout.vertices(p, b).mean(0) - layout.vertices(layout.p0, b).mean(0)
        return replace(e, point=tuple(float(x) for x in np.array(e.point) + shift[b]))

    return tuple(replace(c, start=end(c.start), end=end(c.end)) for c in assembly.cables)


def _to_assembly(assembly, layout, p):
    blocks = []
    for b, blk in enumerate(assembly.blocks):
        V = layout.vertices(p, b)
        blocks.append(replace(blk, vertices=tuple(tuple(round(float(c), 9) + 0.0 for c in v) for v in V)))
    cables = tuple(replace(c, start=replace(c.start, point=tuple(round(x, 9) for x in c.start.point)),
                           end=replace(c.end, point=tuple(round(x, 9) for x in c.end.point)))
                   for c in moved_cables(assembly, layout, p))
    return replace(assembly, blocks=tuple(blocks), cables=cables)
