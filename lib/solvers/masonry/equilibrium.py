"""Static equilibrium of rigid blocks and the penalty QP (§3, Eqs. 1–5).

The pieces are named as in the paper:

- ``A_eq`` (Eq. 1): six rows per free block, force and torque balance about its centroid.
  A force point on the interface from block a to block b carries four variables
  ``[f_n+, f_n-, f_u, f_v]`` (Eq. 4); the force on b is ``(f_n+ - f_n-) n + f_u u + f_v v``
  and the force on a is its opposite. Supports are ground and have no rows.
- ``w``: block weights, volume × unit weight (kN), acting at the centroid: ``A_eq f = -w``.
- ``A_fr`` (Eq. 3): the friction pyramid ``|f_u|, |f_v| <= mu f_n+``, four rows per point.
  It bounds friction by the *compression* variable: a point that must slide can only do so
  by carrying compression and tension at once, which the tension weight prices, so sliding
  shows up in the same metric as opening (the paper's Fig. 7(c) relies on this).
- ``I_lb``: ``f_n+, f_n- >= 0``.
- ``H`` (§3.3): diagonal weights 1 on compression and friction, 1e6 on tension.

Cables (§7) add two variables each (compression ``f_t+``, weighted 1e6, and tension
``f_t-``, weighted 1) acting along the cable on the blocks at its ends; their self-weight
``rho_c L`` goes half to each end. Blocks hanging from cables get three virtual torques,
weighted 1e6, so that an equilibrium always exists (Fig. 8).

The QP is solved by OSQP directly on the sparse matrices (warm-startable) and, as the
readable reference, by CVXPY. ``feasible`` is decided separately by a linear program that
minimises total tension alone (Clarabel; HiGHS as the fallback): with a 1e6 tension weight
the penalty solution keeps a tension floor near 1e-6 of the weight even when a tension-free
equilibrium exists.

References
----------
Whiting, Shin, Wang, Ochsendorf, Durand (2012), Structural optimization of 3D masonry
buildings, ACM TOG 31(6) 159, doi:10.1145/2366145.2366178.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp

from .geometry import cross, volume_centroid
from .interfaces import contact_points, face_frame

W_COMPRESSION = 1.0
W_TENSION = 1e6
W_FRICTION = 1.0
W_VIRTUAL_TORQUE = 1e6
FEASIBLE_TENSION = 1e-6  # least total tension / total weight below which "feasible"

FN_PLUS, FN_MINUS, FU, FV = 0, 1, 2, 3
QP_TOL = 1e-10       # Clarabel's gap and feasibility tolerances for the analysis QP


@dataclass
class System:
    """The assembled QP of Eq. (5) for one geometry (kept internal; arrays are not copied)."""

    shapes: list
    interfaces: list
    friction: float
    unit_weight: float
    free: np.ndarray            # block index -> row block (6 rows) or -1 for supports
    volumes: np.ndarray         # (nb,) m³
    centroids: np.ndarray       # (nb, 3) m
    points: np.ndarray          # (m, 3) force points, m
    point_iface: np.ndarray     # (m,) interface index of each point
    iface_start: np.ndarray     # (ni + 1,) first point of each interface
    normals: np.ndarray         # (m, 3) interface normal at each point (from a into b)
    us: np.ndarray
    vs: np.ndarray
    n_point_vars: int
    cables: list
    cable_cols: np.ndarray      # (nc,) column of each cable's f_t+ (f_t- follows)
    torque_blocks: np.ndarray   # blocks with virtual torques
    torque_cols: np.ndarray     # first of three columns for each of them
    # column entries: force direction d[col] on block blk with sign at point pt
    col_dir: np.ndarray
    ent_col: np.ndarray
    ent_block: np.ndarray
    ent_sign: np.ndarray
    ent_point: np.ndarray
    A_eq: sp.csc_matrix
    w: np.ndarray               # (6F,) weights in the sign of Eq. (1): A_eq f + w = 0
    A_fr: sp.csr_matrix
    H: np.ndarray               # diagonal
    lb_cols: np.ndarray         # columns with a lower bound 0
    total_weight: float
    extra: dict = field(default_factory=dict)

    @property
    def n_vars(self):
        return len(self.H)


def assemble(shapes, interfaces, cables=(), unit_weight=20.0, friction=0.7):
    """Build the matrices of Eq. (5) for blocks ``shapes`` touching at ``interfaces``."""
    nb = len(shapes)
    free = -np.ones(nb, dtype=int)
    k = 0
    for i, s in enumerate(shapes):
        if not s.support:
            free[i] = k
            k += 1
    vols = np.empty(nb)
    cents = np.empty((nb, 3))
    for i, s in enumerate(shapes):
        vols[i], cents[i] = volume_centroid(s.vertices, s.faces)
    pts, pif, starts, ns, us, vs = [], [], [0], [], [], []
    for j, f in enumerate(interfaces):
        p, _ = contact_points(shapes, f)
        n, u, v = face_frame(shapes[f.a].vertices, shapes[f.a].faces[f.face_a])
        pts.append(p)
        pif.append(np.full(len(p), j))
        ns.append(np.tile(n, (len(p), 1)))
        us.append(np.tile(u, (len(p), 1)))
        vs.append(np.tile(v, (len(p), 1)))
        starts.append(starts[-1] + len(p))
    m = starts[-1]
    cat = (lambda L: np.concatenate(L)) if m else (lambda L: np.zeros((0, 3)))
    points = cat(pts)
    normals, uu, vv = cat(ns), cat(us), cat(vs)
    point_iface = np.concatenate(pif) if m else np.zeros(0, int)
    a_of = np.array([interfaces[j].a for j in point_iface], dtype=int)
    b_of = np.array([interfaces[j].b for j in point_iface], dtype=int)

    nvp = 4 * m
    col_dir = np.zeros((nvp, 3))
    col_dir[FN_PLUS::4] = normals
    col_dir[FN_MINUS::4] = -normals
    col_dir[FU::4] = uu
    col_dir[FV::4] = vv
    cols = np.arange(nvp)
    pidx = cols // 4
    ent_col = [cols, cols]
    ent_block = [b_of[pidx], a_of[pidx]]
    ent_sign = [np.ones(nvp), -np.ones(nvp)]
    ent_point = [points[pidx], points[pidx]]
    H = np.tile([W_COMPRESSION, W_TENSION, W_FRICTION, W_FRICTION], m).astype(float)
    lb = [cols[FN_PLUS::4], cols[FN_MINUS::4]]

    # cables: f_t+ (compression, penalised) and f_t- (tension)
    index = {s.id: i for i, s in enumerate(shapes)}
    cable_cols, hung = [], set()
    dirs = []
    ncol = nvp
    for c in cables:
        p0, p1 = np.array(c.start.point, float), np.array(c.end.point, float)
        L = np.linalg.norm(p1 - p0)
        e = (p1 - p0) / L
        bs = index[c.start.block] if c.start.block is not None else -1
        be = index[c.end.block] if c.end.block is not None else -1
        cable_cols.append(ncol)
        for col, sign in ((ncol, -1.0), (ncol + 1, 1.0)):  # f_t+ pushes, f_t- pulls
            dirs.append(sign * e)
            ent_col.append(np.array([col, col]))
            ent_block.append(np.array([bs, be]))
            ent_sign.append(np.array([1.0, -1.0]))
            ent_point.append(np.array([p0, p1]))
        H = np.concatenate([H, [W_TENSION, W_COMPRESSION]])
        lb.append(np.array([ncol, ncol + 1]))
        ncol += 2
        for bidx in (bs, be):
            if bidx >= 0 and free[bidx] >= 0:
                hung.add(bidx)
    col_dir = np.vstack([col_dir] + [d[None] for d in dirs]) if dirs else col_dir
    torque_blocks = np.array(sorted(hung), dtype=int)
    torque_cols = ncol + 3 * np.arange(len(torque_blocks))
    H = np.concatenate([H, np.full(3 * len(torque_blocks), W_VIRTUAL_TORQUE)])

    ent_col = np.concatenate(ent_col)
    ent_block = np.concatenate(ent_block)
    ent_sign = np.concatenate(ent_sign)
    ent_point = np.concatenate(ent_point)
    keep = (ent_block >= 0)
    keep[keep] = free[ent_block[keep]] >= 0
    ent_col, ent_block, ent_sign, ent_point = ent_col[keep], ent_block[keep], ent_sign[keep], ent_point[keep]

    nvar = len(H)
    A_eq = _a_eq(free, cents, col_dir, ent_col, ent_block, ent_sign, ent_point, torque_blocks, torque_cols,
                 k, nvar)
    fb = free >= 0
    w = _gravity_wrench(free, vols, cents, index, cables, unit_weight, DOWN)
    A_fr = _a_fr(m, friction, nvar)
    total = float(unit_weight * vols[fb].sum() + sum(c.weight_kN_m * np.linalg.norm(
        np.subtract(c.end.point, c.start.point)) for c in cables))
    return System(shapes, list(interfaces), friction, unit_weight, free, vols, cents, points, point_iface,
                  np.array(starts), normals, uu, vv, nvp, list(cables), np.array(cable_cols, dtype=int),
                  torque_blocks, torque_cols, col_dir, ent_col, ent_block, ent_sign, ent_point, A_eq, w, A_fr, H,
                  np.concatenate(lb) if lb else np.zeros(0, int), total)


DOWN = (0.0, 0.0, -1.0)


def _gravity_wrench(free, vols, cents, index, cables, unit_weight, g):
    """The load wrench ``w`` (6 per free block, ``A_eq f + w = 0``) of gravity along the unit vector ``g``.

    Self-weight acts at the centroid (no torque about it); a cable's self-weight goes half to
    the block at each end, at the end's point.
    """
    g = np.asarray(g, float)
    w = np.zeros((int((free >= 0).sum()), 6))
    fb = free >= 0
    w[free[fb], :3] = (unit_weight * vols[fb])[:, None] * g
    for c in cables:
        p0, p1 = np.array(c.start.point, float), np.array(c.end.point, float)
        half = 0.5 * c.weight_kN_m * np.linalg.norm(p1 - p0)
        for end, p in ((c.start, p0), (c.end, p1)):
            bidx = index[end.block] if end.block is not None else -1
            if bidx >= 0 and free[bidx] >= 0:
                fg = half * g
                w[free[bidx], :3] += fg
                w[free[bidx], 3:] += cross(p - cents[bidx], fg)
    return w.reshape(-1)


def gravity_load(sys_, g):
    """``sys_.w`` for gravity along the unit vector ``g`` instead of straight down.

    The same assembly under gravity turned toward the side: the contacts, ``A_eq`` and the
    friction rows do not change, only this vector does (the tilting table, ``tilt.py``).
    """
    index = {s.id: i for i, s in enumerate(sys_.shapes)}
    return _gravity_wrench(sys_.free, sys_.volumes, sys_.centroids, index, sys_.cables, sys_.unit_weight, g)


def with_friction(sys_, friction):
    """``sys_`` with another friction coefficient (only the friction pyramid's rows change)."""
    from dataclasses import replace
    return replace(sys_, friction=friction, A_fr=_a_fr(len(sys_.points), friction, sys_.n_vars))


def _a_eq(free, cents, col_dir, ent_col, ent_block, ent_sign, ent_point, torque_blocks, torque_cols, k, nvar):
    d = col_dir[ent_col] * ent_sign[:, None]
    r = ent_point - cents[ent_block]
    t = cross(r, d)
    row0 = 6 * free[ent_block]
    rows = np.concatenate([row0 + i for i in range(6)])
    colz = np.tile(ent_col, 6)
    vals = np.concatenate([d[:, 0], d[:, 1], d[:, 2], t[:, 0], t[:, 1], t[:, 2]])
    if len(torque_blocks):
        tr = np.concatenate([6 * free[torque_blocks] + 3 + i for i in range(3)])
        tc = np.concatenate([torque_cols + i for i in range(3)])
        rows = np.concatenate([rows, tr])
        colz = np.concatenate([colz, tc])
        vals = np.concatenate([vals, np.ones(len(tr))])
    return sp.csc_matrix((vals, (rows, colz)), shape=(6 * k, nvar))


def _a_fr(m, mu, nvar):
    i = np.arange(m)
    rows = np.concatenate([4 * i, 4 * i, 4 * i + 1, 4 * i + 1, 4 * i + 2, 4 * i + 2, 4 * i + 3, 4 * i + 3])
    cols = np.concatenate([4 * i + FU, 4 * i + FN_PLUS, 4 * i + FU, 4 * i + FN_PLUS,
                           4 * i + FV, 4 * i + FN_PLUS, 4 * i + FV, 4 * i + FN_PLUS])
    vals = np.concatenate([np.ones(m), -mu * np.ones(m), -np.ones(m), -mu * np.ones(m),
                           np.ones(m), -mu * np.ones(m), -np.ones(m), -mu * np.ones(m)])
    return sp.csr_matrix((vals, (rows, cols)), shape=(4 * m, nvar))


@dataclass(frozen=True)
class ForceSolution:
    """Forces (kN, in the variable order of :class:`System`) and their solver's verdict."""

    x: np.ndarray
    status: str          # "optimal", "no_equilibrium", "user_limit", "inaccurate", "error"
    solver_status: str
    y: np.ndarray | None = None   # OSQP multipliers of [A_eq; A_fr; I_lb] rows


def _constraint_matrix(sys_):
    nvar = sys_.n_vars
    I_lb = sp.csr_matrix((np.ones(len(sys_.lb_cols)), (np.arange(len(sys_.lb_cols)), sys_.lb_cols)),
                         shape=(len(sys_.lb_cols), nvar))
    A = sp.vstack([sys_.A_eq, sys_.A_fr, I_lb], format="csc")
    b = -sys_.w / _scale(sys_)
    l = np.concatenate([b, -np.inf * np.ones(sys_.A_fr.shape[0]), np.zeros(len(sys_.lb_cols))])
    u = np.concatenate([b, np.zeros(sys_.A_fr.shape[0]), np.inf * np.ones(len(sys_.lb_cols))])
    return A, l, u


def _scale(sys_):
    return max(sys_.total_weight, 1e-12)


class OsqpSolver:
    """The penalty QP (5) in OSQP, set up once and re-solved warm when only values change.

    Ruiz scaling is off (``scaling=0``): with the 1e6 tension weight it slows OSQP down by
    two orders of magnitude on infeasible models (shell of Fig. 12: 65,000 iterations
    against 200), measured with OSQP 1.1.3.
    """

    def __init__(self, sys_, eps=1e-7, max_iter=100000, time_limit_s=30.0):
        import osqp
        self._pattern = None
        self.sys = sys_
        A, l, u = _constraint_matrix(sys_)
        A.sort_indices()   # update(Ax=...) later must list values in this same order
        P = sp.diags(sys_.H, format="csc")
        self.solver = osqp.OSQP()
        self.solver.setup(P, np.zeros(sys_.n_vars), A, l, u, verbose=False, eps_abs=eps, eps_rel=eps,
                          polishing=True, max_iter=max_iter, time_limit=time_limit_s, warm_starting=True,
                          eps_prim_inf=1e-9, eps_dual_inf=1e-9, scaling=0, rho=0.1, adaptive_rho=True)
        self._A = A

    def update(self, sys_):
        """Swap in the matrices of a new geometry with the same interfaces (same sparsity)."""
        A, l, u = _constraint_matrix(sys_)
        A.sort_indices()
        if A.nnz != self._A.nnz or not (np.array_equal(A.indices, self._A.indices)
                                        and np.array_equal(A.indptr, self._A.indptr)):
            return False
        self.solver.update(Ax=A.data, l=l, u=u)
        self.sys = sys_
        self._A = A
        return True

    def solve(self):
        r = self.solver.solve(raise_error=False)
        st = r.info.status
        scale = _scale(self.sys)
        mapped = {"solved": "optimal", "primal infeasible": "no_equilibrium",
                  "solved inaccurate": "inaccurate", "maximum iterations reached": "user_limit",
                  "run time limit reached": "user_limit"}.get(st, "error")
        x = None if r.x is None or mapped not in ("optimal",) else np.asarray(r.x) * scale
        y = None if r.y is None or mapped != "optimal" else np.asarray(r.y)
        return ForceSolution(x, mapped, st, y)


class ClarabelSolver:
    """The penalty QP (5) by Clarabel's interior point, called directly (one solve, no warm start).

    What an analysis uses: on the half tori of Fig. 14 it is 2–10× faster than OSQP
    (576 blocks: 0.5 s against 0.95 s; 232 blocks: 0.4 s against 3.8 s), and its answer
    gives the same exact optimum after the closed-form refinement of ``gradient.closed_form``
    (measured on every example in ``examples/assemblies``). OSQP stays in the reshaping
    loop, where the same sparsity is re-solved warm. ``cancel`` is polled at every
    iteration; an interrupted or time-limited solve returns no forces.
    """

    def __init__(self, sys_, time_limit_s=30.0, cancel=None):
        self.sys = sys_
        self.time_limit_s = time_limit_s
        self.cancel = cancel

    def solve(self):
        import clarabel
        sys_ = self.sys
        scale = _scale(sys_)
        n, lb = sys_.n_vars, sys_.lb_cols
        I_lb = sp.csr_matrix((-np.ones(len(lb)), (np.arange(len(lb)), lb)), shape=(len(lb), n))
        A = sp.vstack([sys_.A_eq, sys_.A_fr, I_lb], format="csc")
        b = np.concatenate([-sys_.w / scale, np.zeros(sys_.A_fr.shape[0] + len(lb))])
        cones = [clarabel.ZeroConeT(sys_.A_eq.shape[0]), clarabel.NonnegativeConeT(sys_.A_fr.shape[0] + len(lb))]
        settings = clarabel.DefaultSettings()
        settings.verbose = False
        settings.time_limit = float(max(self.time_limit_s, 1e-3))
        # tolerances 1e-10 (default 1e-8): the active set read from the answer (§5.1) must
        # be the one of the exact optimum, or the gradient is that of a neighbouring active
        # set (3 % off the central differences on the arch of Fig. 9 at 1e-8, exact at 1e-10;
        # the torus of 576 blocks takes a few more iterations)
        settings.tol_gap_abs = settings.tol_gap_rel = settings.tol_feas = QP_TOL
        solver = clarabel.DefaultSolver(sp.diags(sys_.H, format="csc"), np.zeros(n), A, b, cones, settings)
        if self.cancel is not None:
            cancel = self.cancel
            solver.set_termination_callback(lambda _info: cancel.is_set())
        sol = solver.solve()
        raw = str(sol.status)
        status = _CLARABEL_STATUS.get(raw, "error")
        x = np.asarray(sol.x) * scale if status == "optimal" else None
        return ForceSolution(x, status, raw)


def solve_analysis_qp(sys_, time_limit_s=30.0, cancel=None):
    """Penalty QP (5) for one analysis: Clarabel, then OSQP if Clarabel fails numerically.

    A time limit, a cancel or a proven infeasibility are final; any other failure
    ("inaccurate", "error") is retried by :class:`OsqpSolver` with the same budget.
    """
    sol = ClarabelSolver(sys_, time_limit_s, cancel).solve()
    if sol.status in ("optimal", "user_limit", "cancelled", "no_equilibrium"):
        return sol
    return OsqpSolver(sys_, time_limit_s=time_limit_s).solve()


def solve_osqp(sys_, **kw):
    """Penalty QP (5) by OSQP; see :class:`OsqpSolver`."""
    return OsqpSolver(sys_, **kw).solve()


def solve_cvxpy(sys_, solver="CLARABEL"):
    """Penalty QP (5) written in CVXPY, the readable reference for :func:`solve_osqp`.

    Notes
    -----
    ``min ½ fᵀ H f  s.t.  A_eq f = -w,  A_fr f <= 0,  f_n± >= 0`` (Eq. 5).
    """
    import cvxpy as cp
    scale = _scale(sys_)
    f = cp.Variable(sys_.n_vars)
    cons = [sys_.A_eq @ f == -sys_.w / scale, sys_.A_fr @ f <= 0, f[sys_.lb_cols] >= 0]
    prob = cp.Problem(cp.Minimize(0.5 * cp.sum(cp.multiply(sys_.H, cp.square(f)))), cons)
    try:
        prob.solve(solver=solver)
    except cp.SolverError as exc:
        return ForceSolution(None, "error", str(exc))
    status = {cp.OPTIMAL: "optimal", cp.INFEASIBLE: "no_equilibrium", cp.USER_LIMIT: "user_limit",
              cp.OPTIMAL_INACCURATE: "inaccurate"}.get(prob.status, "error")
    x = f.value * scale if status == "optimal" else None
    return ForceSolution(x, status, prob.status)


def _tension_lp(sys_):
    """The least-tension LP as data: ``min cᵀx  s.t.  A_eq x = b_eq,  A_fr x <= 0,  x[lb] >= 0``.

    Costs 1 on every f_n- and cable compression f_t+; virtual torques enter as ``|tau|``,
    split into ``tau+ - tau-`` (the extra columns follow the system's). Right-hand sides are
    in units of the total weight (``_scale``), as in the QP.
    """
    scale = _scale(sys_)
    nvar = sys_.n_vars
    c = np.zeros(nvar)
    c[FN_MINUS:sys_.n_point_vars:4] = 1.0
    c[sys_.cable_cols] = 1.0
    lb = sys_.lb_cols
    A_eq, A_fr = sys_.A_eq, sys_.A_fr
    nt = 3 * len(sys_.torque_blocks)
    if nt:
        tcols = np.concatenate([sys_.torque_cols + i for i in range(3)])
        A_eq = sp.hstack([A_eq, -A_eq[:, tcols]], format="csc")
        A_fr = sp.hstack([A_fr, sp.csr_matrix((A_fr.shape[0], nt))], format="csr")
        c = np.concatenate([c, np.ones(nt)])
        c[tcols] = 1.0
        lb = np.concatenate([lb, tcols, nvar + np.arange(nt)])
    return c, A_eq, -sys_.w / scale, A_fr, lb, scale


# Clarabel's verdicts (clarabel.SolverStatus names) mapped to ours. Only "Solved" is a
# solution; "AlmostSolved" and the limits return an iterate that is not one (as cvxpy's
# user_limit, FACTS.md), so they fall back to HiGHS or report their status.
_CLARABEL_STATUS = {"Solved": "optimal", "AlmostSolved": "inaccurate", "PrimalInfeasible": "no_equilibrium",
                    "AlmostPrimalInfeasible": "no_equilibrium", "DualInfeasible": "error",
                    "AlmostDualInfeasible": "error", "MaxIterations": "user_limit", "MaxTime": "user_limit",
                    "CallbackTerminated": "cancelled", "NumericalError": "error",
                    "InsufficientProgress": "error", "Unsolved": "error"}


def least_tension(sys_, time_limit_s=60.0, cancel=None):
    """Least total tension (kN) over all equilibria: LP min Σ f_n- (+ cable compression, |virtual torque|).

    Returns ``(value_kN or None, status)`` with status "optimal", "no_equilibrium",
    "user_limit" (time limit), "cancelled" (``cancel`` was set) or "error".

    Notes
    -----
    Solved by Clarabel's interior-point method called directly on the sparse matrices
    (0.8 s on the 576-block half torus, 18 432 variables, against 17.7 s by HiGHS's
    interior point through ``scipy.optimize.linprog`` and over 120 s by its dual simplex;
    measured on this stack, FACTS.md). Clarabel polls ``cancel`` at every iteration through
    its termination callback. An interior point stops within its tolerance of the bounds,
    so an optimum of 0 comes back as about -1e-7 of the total weight: the value is clipped
    at 0 (it is a sum of non-negative forces). When Clarabel does not return a solution
    for another reason than the time limit or ``cancel``, HiGHS (:func:`least_tension_highs`)
    is asked instead, so a numerical failure never reads as "infeasible".
    """
    import time
    import clarabel
    t0 = time.perf_counter()
    c, A_eq, b_eq, A_fr, lb, scale = _tension_lp(sys_)
    n = len(c)
    I_lb = sp.csr_matrix((-np.ones(len(lb)), (np.arange(len(lb)), lb)), shape=(len(lb), n))
    A = sp.vstack([A_eq, A_fr, I_lb], format="csc")
    b = np.concatenate([b_eq, np.zeros(A_fr.shape[0] + len(lb))])
    cones = [clarabel.ZeroConeT(A_eq.shape[0]), clarabel.NonnegativeConeT(A_fr.shape[0] + len(lb))]
    settings = clarabel.DefaultSettings()
    settings.verbose = False
    settings.time_limit = float(max(time_limit_s, 1e-3))
    solver = clarabel.DefaultSolver(sp.csc_matrix((n, n)), c, A, b, cones, settings)
    if cancel is not None:
        solver.set_termination_callback(lambda _info: cancel.is_set())
    sol = solver.solve()
    status = _CLARABEL_STATUS.get(str(sol.status), "error")
    if status == "optimal":
        return max(float(sol.obj_val), 0.0) * scale, "optimal"
    if status in ("user_limit", "cancelled", "no_equilibrium"):
        return None, status
    return least_tension_highs(sys_, time_limit_s=max(time_limit_s - (time.perf_counter() - t0), 1.0))


def largest_lateral_load(sys_, lateral, t_max, cancel=None, time_limit_s=60.0):
    """The largest ``t`` for which self-weight straight down plus ``t`` times it along ``lateral``
    has an equilibrium without tension: one LP (Clarabel).

    ``max t  s.t.  A_eq f + t w(lateral) = −w(down),  A_fr f <= 0,  f_n+ >= 0,  0 <= t <= t_max``,
    over the forces the least-tension LP does not price: no f_n-, no cable compression, no
    virtual torque (those columns are left out). Gravity tilted by θ is ``cos θ`` times down
    plus ``tan θ`` times lateral, and the forces scale with it (the constraints are cones), so
    ``atan(t)`` is the steepest lean that stands (``tilt.py``).

    Parameters
    ----------
    sys_ : System
    lateral : (3,) unit vector, horizontal
    t_max : float
        The cap (the LP is unbounded for a model that stands under any lean).

    Returns
    -------
    (t or None, status)
        status "optimal", "no_equilibrium" (it does not stand even at t = 0), "user_limit",
        "cancelled" or "error".
    """
    import clarabel
    scale = _scale(sys_)
    n = sys_.n_vars
    priced = np.zeros(n, bool)
    priced[FN_MINUS:sys_.n_point_vars:4] = True
    priced[sys_.cable_cols] = True
    for i in range(3):
        priced[sys_.torque_cols + i] = True
    keep = np.flatnonzero(~priced)
    new_index = -np.ones(n, int)
    new_index[keep] = np.arange(len(keep))
    lb = new_index[sys_.lb_cols]
    lb = lb[lb >= 0]
    nk = len(keep) + 1                      # the kept forces, then t
    w_lateral = gravity_load(sys_, lateral) / scale
    w_down = gravity_load(sys_, DOWN) / scale
    A_eq = sp.hstack([sys_.A_eq[:, keep], sp.csc_matrix(w_lateral[:, None])], format="csc")
    A_fr = sp.hstack([sys_.A_fr[:, keep], sp.csc_matrix((sys_.A_fr.shape[0], 1))], format="csc")
    rows = np.arange(len(lb) + 2)           # -f[lb] <= 0, -t <= 0, t <= t_max
    bounds = sp.csc_matrix((np.concatenate([-np.ones(len(lb)), [-1.0, 1.0]]),
                            (rows, np.concatenate([lb, [nk - 1, nk - 1]]))), shape=(len(rows), nk))
    A = sp.vstack([A_eq, A_fr, bounds], format="csc")
    b = np.concatenate([-w_down, np.zeros(A_fr.shape[0] + len(lb) + 1), [float(t_max)]])
    cones = [clarabel.ZeroConeT(A_eq.shape[0]), clarabel.NonnegativeConeT(A_fr.shape[0] + len(rows))]
    q = np.zeros(nk)
    q[-1] = -1.0
    settings = clarabel.DefaultSettings()
    settings.verbose = False
    settings.time_limit = float(max(time_limit_s, 1e-3))
    solver = clarabel.DefaultSolver(sp.csc_matrix((nk, nk)), q, A, b, cones, settings)
    if cancel is not None:
        solver.set_termination_callback(lambda _info: cancel.is_set())
    sol = solver.solve()
    status = _CLARABEL_STATUS.get(str(sol.status), "error")
    if status != "optimal":
        return None, status
    return float(np.clip(sol.x[-1], 0.0, t_max)), "optimal"


def least_tension_highs(sys_, time_limit_s=60.0):
    """:func:`least_tension` by HiGHS's interior-point method (``scipy.optimize.linprog``).

    The reference and the fallback: 20× slower than Clarabel on the half torus of Fig. 14.
    """
    from scipy.optimize import linprog
    c, A_eq, b_eq, A_fr, lb, scale = _tension_lp(sys_)
    lo = np.full(len(c), -np.inf)
    lo[lb] = 0.0
    res = linprog(c, A_ub=A_fr if A_fr.shape[0] else None, b_ub=np.zeros(A_fr.shape[0]) if A_fr.shape[0] else None,
                  A_eq=A_eq, b_eq=b_eq, bounds=np.column_stack([lo, np.full(len(lo), np.inf)]),
                  method="highs-ipm", options={"time_limit": time_limit_s})
    if res.status == 0:
        return float(res.fun) * scale, "optimal"
    if res.status == 2:
        return None, "no_equilibrium"
    if res.status == 1:
        return None, "user_limit"
    return None, "error"
