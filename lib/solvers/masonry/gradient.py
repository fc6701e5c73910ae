"""Analytic structural gradient ∇y (§5–6, Eqs. 9–12).

1. Active set (§5.1) and 2. closed form (Eq. 10) of the equality QP (9): the exact optimum
   of (5) on its active set, :func:`.active_set.closed_form` (shared with ``analysis.py``).
3. Derivative (Eq. 12) by one adjoint solve instead of one solve per parameter: with
   ``ν = E⁻¹b``, ``h = ∂y/∂f`` and ``[H Cᵀ; C 0][g; μ] = [h; 0]``,

       dy = νᵀ dA_eq g − μᵀ dA_eq f + μᵀ db + ½ fᵀ dM f,

   where ``dA_eq`` (force and torque rows of every force point about every centroid),
   ``db`` (block weights, ρ dV) and ``dM`` (hinge arms) are differentiated analytically with
   respect to every vertex: interface normals by Newell's formula, the friction axes as
   functions of the normal, force points by their sources (``interfaces.py``), centroids
   and volumes by the tetrahedra of ``geometry.py``. The friction and bound rows do not
   depend on the geometry (they are written in the interface frame).

``by_block[k][v]`` is ∂y/∂p for block k's own copy of vertex v. The paper's parameters
(in-plane u, v, face translation n, face rotation θ, φ; Eqs. 13–15) are directional
derivatives of it: :func:`face_parameter_derivatives` returns them.

Assumptions (as in the paper): the active set, the minimal-tension vertices and the hinge
lines stay fixed for a differential change; for a single-vertex hinge the hinge direction
is held fixed too. Cable self-weight moments are not differentiated.
"""
from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from .active_set import closed_form
from .analysis import AssemblyError, Cancelled, build, cancelled_result, checkpoint, summarize
from .equilibrium import FN_MINUS, FN_PLUS, FU, FV, OsqpSolver, solve_analysis_qp
from .geometry import cross, tangent_frame, tangent_frame_jacobian, unit_normal_jacobian, volume_centroid_jacobian
from .infeasibility import metric_force_gradient, tension_energy, torque_metric
from .interfaces import VERTEX_A, VERTEX_AB, VERTEX_B, crossing, face_frame


@dataclass(frozen=True)
class GradientResult:
    """``gradient`` (list per block of [dx, dy, dz] per vertex), ``infeasibility``, ``seconds``.

    ``by_block[k][v]``: ∂y/∂p of block k's vertex v, in (kN·m)²/m. ``cables[c]``: the
    derivative with respect to cable c's start and end points. ``metric``: "torque" (Eq. 6)
    or "tension" (Whiting 2009).
    """

    by_block: tuple
    infeasibility: float
    seconds: float
    status: str
    metric: str
    cables: tuple = ()
    forces: np.ndarray | None = None

    @property
    def gradient(self):
        return self.by_block

    def to_dict(self):
        return {"gradient": [[list(v) for v in b] for b in self.by_block], "infeasibility": self.infeasibility,
                "seconds": self.seconds, "status": self.status, "metric": self.metric,
                "cables": [[list(p) for p in c] for c in self.cables]}


def structural_gradient(sys_, x, metric="torque", time_limit_s=None, closed=None):
    """∇y for the geometry of ``sys_`` at the QP solution ``x`` (see module docstring).

    ``closed``: :func:`closed_form`'s output for ``x`` when the caller has it already.
    Returns (y, grads, cable_grads, f) with ``grads[k]`` an (n_k, 3) array per block.
    """
    f, nu, (T, D, At, qp) = closed if closed is not None else closed_form(sys_, x)
    if metric == "torque":
        y, _, _, hg = torque_metric(sys_, f)
        h = metric_force_gradient(sys_, f, hg)
    else:
        y, hg = tension_energy(sys_, f), None
        h = np.zeros_like(f)
        h[FN_MINUS:sys_.n_point_vars:4] = f[FN_MINUS:sys_.n_point_vars:4]
    gz, mu_ = qp.solve(T.T @ h, np.zeros(At.shape[0]))
    g = T @ gz
    return (y,) + _chain(sys_, f, g, nu, mu_, hg) + (f,)


def _chain(sys_, f, g, nu, mu_, hg):
    shapes = sys_.shapes
    nb = len(shapes)
    grads = [np.zeros_like(s.vertices) for s in shapes]
    # entries: a_F, a_M per (column, block)
    e_col, e_blk, e_sgn, e_pt = sys_.ent_col, sys_.ent_block, sys_.ent_sign, sys_.ent_point
    NU = nu.reshape(-1, 6) if len(nu) else np.zeros((0, 6))
    MU = mu_.reshape(-1, 6) if len(mu_) else np.zeros((0, 6))
    fb = sys_.free[e_blk]
    aF = e_sgn[:, None] * (NU[fb, :3] * g[e_col, None] - MU[fb, :3] * f[e_col, None])
    aM = e_sgn[:, None] * (NU[fb, 3:] * g[e_col, None] - MU[fb, 3:] * f[e_col, None])
    d = sys_.col_dir[e_col]
    r = e_pt - sys_.centroids[e_blk]
    g_d = aF + cross(aM, r)
    g_p = cross(d, aM)
    g_c = np.zeros((nb, 3))
    np.add.at(g_c, e_blk, -g_p)

    m = len(sys_.points)
    npv = sys_.n_point_vars
    pt_mask = e_col < npv
    G_point = np.zeros((m, 3))
    np.add.at(G_point, e_col[pt_mask] // 4, g_p[pt_mask])
    kind = e_col[pt_mask] % 4
    pidx = e_col[pt_mask] // 4
    G_n = np.zeros((m, 3))
    G_u = np.zeros((m, 3))
    G_v = np.zeros((m, 3))
    gd = g_d[pt_mask]
    np.add.at(G_n, pidx[kind == FN_PLUS], gd[kind == FN_PLUS])
    np.add.at(G_n, pidx[kind == FN_MINUS], -gd[kind == FN_MINUS])
    np.add.at(G_u, pidx[kind == FU], gd[kind == FU])
    np.add.at(G_v, pidx[kind == FV], gd[kind == FV])

    # hinge arms: ∂y/∂d_i = d_i τ_i²
    if hg is not None:
        _hinge_terms(sys_, hg, G_point)

    # interfaces: normal (with the friction axes) and force points
    for k, iface in enumerate(sys_.interfaces):
        s, e = sys_.iface_start[k], sys_.iface_start[k + 1]
        Va, Vb = shapes[iface.a].vertices, shapes[iface.b].vertices
        fa = shapes[iface.a].faces[iface.face_a]
        n, Jn = unit_normal_jacobian(Va[fa])
        _, _, axis = tangent_frame(n)
        du, dv = tangent_frame_jacobian(n, axis)
        gn = G_n[s:e].sum(0) + du.T @ G_u[s:e].sum(0) + dv.T @ G_v[s:e].sum(0)
        grads[iface.a][fa] += np.einsum("kij,i->kj", Jn, gn)
        _point_sources(iface, Va, Vb, n, G_point[s:e], grads[iface.a], grads[iface.b])

    # centroids and weights
    bw = np.zeros(nb)
    free = sys_.free
    for i in range(nb):
        if free[i] >= 0:
            bw[i] = MU[free[i], 2] * sys_.unit_weight   # b_Fz = ρ V  →  μᵀ db
    for i, s in enumerate(shapes):
        if free[i] < 0 and not np.any(g_c[i]):
            continue
        _, _, dvol, dc = volume_centroid_jacobian(s.vertices, s.faces)
        grads[i] += np.einsum("kij,i->kj", dc, g_c[i]) + bw[i] * dvol
    # cables: direction and attachment points
    cab = []
    for ci, c in enumerate(sys_.cables):
        col = sys_.cable_cols[ci]
        p0, p1 = np.array(c.start.point, float), np.array(c.end.point, float)
        L = np.linalg.norm(p1 - p0)
        ev = (p1 - p0) / L
        P = (np.eye(3) - np.outer(ev, ev)) / L
        g0, g1 = np.zeros(3), np.zeros(3)
        for j in np.nonzero((e_col == col) | (e_col == col + 1))[0]:
            sgn = -1.0 if e_col[j] == col else 1.0
            gev = sgn * g_d[j]
            g1 += P @ gev
            g0 -= P @ gev
            if np.allclose(e_pt[j], p0):
                g0 += g_p[j]
            else:
                g1 += g_p[j]
        cab.append((tuple(map(float, g0)), tuple(map(float, g1))))
    return grads, tuple(cab)


def _hinge_terms(sys_, hg, G_point):
    w = hg.arms * hg.tau ** 2         # ∂y/∂d_i
    P = sys_.points
    for k in np.nonzero(hg.kind)[0]:
        s, e = sys_.iface_start[k], sys_.iface_start[k + 1]
        if hg.kind[k] == 2:
            a, b = hg.q0[k], hg.q1[k]
            ed = P[b] - P[a]
            le = np.linalg.norm(ed)
            for i in range(s, e):
                if w[i] == 0:
                    continue
                rr = P[i] - P[a]
                c = cross(rr, ed)
                cn = np.linalg.norm(c)
                if cn == 0:
                    continue
                ch = c / cn
                dr = cross(ed, ch) / le
                de = cross(ch, rr) / le - hg.arms[i] * ed / le ** 2
                G_point[i] += w[i] * dr
                G_point[a] += w[i] * (-dr - de)
                G_point[b] += w[i] * de
        else:
            q = hg.q0[k]
            dvec = hg.direction[k]
            for i in range(s, e):
                if w[i] == 0:
                    continue
                sg = np.sign((P[i] - P[q]) @ dvec)
                G_point[i] += w[i] * sg * dvec
                G_point[q] -= w[i] * sg * dvec


def _point_sources(iface, Va, Vb, n, G, ga, gb):
    u, v, _ = tangent_frame(n)
    E = np.array([u, v])
    for i, src in enumerate(iface.sources):
        gi = G[i]
        if src[0] == VERTEX_A:
            ga[src[1]] += gi
        elif src[0] == VERTEX_B:
            gb[src[1]] += gi
        elif src[0] == VERTEX_AB:
            ga[src[1]] += 0.5 * gi
            gb[src[2]] += 0.5 * gi
        else:
            _, a0, a1, b0, b1 = src
            A0, A1, B0, B1 = Va[a0], Va[a1], Vb[b0], Vb[b1]
            t, s = crossing(E, A0, A1, B0, B1)
            # p = A0 + t (A1 - A0);  M [dt; ds] = E(-(1-t) dA0 - t dA1 + (1-s) dB0 + s dB1)
            M = np.column_stack([E @ (A1 - A0), -E @ (B1 - B0)])
            gt = gi @ (A1 - A0)                       # ∂y/∂t
            lam = np.linalg.solve(M.T, np.array([gt, 0.0]))   # ∂y/∂(rhs) through t
            w2 = E.T @ lam                             # 3-vector: ∂y/∂(E x) mapped back
            ga[a0] += (1 - t) * gi - (1 - t) * w2
            ga[a1] += t * gi - t * w2
            gb[b0] += (1 - s) * w2
            gb[b1] += s * w2


def gradient(assembly, *, metric="torque", time_limit_s=60.0):
    """Structural gradient of an assembly: ``gradient(a).by_block[k][v] = [dx, dy, dz]``.

    Parameters
    ----------
    assembly : lib.model.Assembly
    metric : {"torque", "tension"}
        Eq. (6) or the tension energy of Whiting et al. (2009).
    time_limit_s : float
        Budget of the QP solve, s.

    Returns
    -------
    GradientResult
    """
    t0 = time.perf_counter()
    sys_ = build(assembly)
    sol = solve_analysis_qp(sys_, time_limit_s=time_limit_s)
    if sol.x is None:
        raise AssemblyError(f"the equilibrium QP did not solve ({sol.status})")
    y, grads, cab, f = structural_gradient(sys_, sol.x, metric)
    out = tuple(tuple(tuple(map(float, p)) for p in gk) for gk in grads)
    return GradientResult(out, float(y), time.perf_counter() - t0, sol.status, metric, cab, f)


def face_parameter_derivatives(assembly, grad):
    """Derivatives along the paper's parameters (Eqs. 13–15) from a vertex gradient.

    Returns per block, per face: ``{"u": [...], "v": [...], "n": float, "theta": float,
    "phi": float}`` — ∂y/∂u_{k,i} = ∇_i y · ê_u, ∂y/∂n_k = Σ_i ∇_i y · ê_n,
    ∂y/∂θ_k = Σ_i ∇_i y · (ê_v × (p_i − c)), ∂y/∂φ_k = Σ_i ∇_i y · (ê_u × (p_i − c)).
    """
    out = []
    for blk, gk in zip(assembly.blocks, grad.by_block):
        V = np.array(blk.vertices, float)
        G = np.array(gk)
        faces = []
        for fc in blk.faces:
            fc = list(fc)
            n, u, v = face_frame(V, fc)
            c = V[fc].mean(0)
            faces.append({"u": [float(G[i] @ u) for i in fc], "v": [float(G[i] @ v) for i in fc],
                          "n": float(sum(G[i] @ n for i in fc)),
                          "theta": float(sum(G[i] @ cross(v, V[i] - c) for i in fc)),
                          "phi": float(sum(G[i] @ cross(u, V[i] - c) for i in fc))})
        out.append(faces)
    return out


def analyze_and_gradient(assembly, *, metric="torque", time_limit_s=60.0, prepared=None, progress=None,
                         cancel=None, on_result=None):
    """``(analyze(a), gradient(a))`` from one QP solve: what the Masonry tab shows.

    Parameters
    ----------
    assembly : lib.model.Assembly
    metric : {"torque", "tension"}
    time_limit_s : float
        Budget of the QP and of the LP, s (each gets what the earlier stages left).
    prepared : (shapes, interfaces), optional
        :func:`analysis.prepare`'s output for this assembly (the tab has it from validating
        the document; detecting the interfaces again would cost 0.7 s on the 576-block torus).
    progress : callable(fraction, message), optional
    cancel : threading.Event, optional
        Polled between the stages (contacts, QP, LP, gradient) and at every LP iteration.
    on_result : callable(AnalysisResult), optional
        Called with the analysis as soon as it is complete, before the gradient is computed
        (the Masonry tab shows the verdict and forces then).

    Returns
    -------
    (AnalysisResult, GradientResult or None)
        The gradient is None when the QP has no solution or the analysis was cancelled
        (then the result's status is "cancelled").
    """
    t0 = time.perf_counter()
    sys_ = None
    try:
        checkpoint(cancel, progress, 0.0, "finding the contact faces")
        sys_ = build(assembly, *(prepared or (None, None)))
        checkpoint(cancel, progress, 0.15, "solving the equilibrium QP")
        sol = solve_analysis_qp(sys_, time_limit_s=time_limit_s, cancel=cancel)
        if sol.status == "cancelled":
            raise Cancelled
        if sol.x is None:
            return summarize(assembly, sys_, None, sol.status, t0), None
        checkpoint(cancel, progress, 0.4, "exact forces")
        t1 = time.perf_counter()
        closed = closed_form(sys_, sol.x)
        tc = time.perf_counter() - t1
        checkpoint(cancel, progress, 0.55, "least-tension LP (feasibility)")
        result = summarize(assembly, sys_, closed[0], sol.status, t0, cancel=cancel,
                           time_limit_s=max(time_limit_s - (time.perf_counter() - t0), 1.0))
        if on_result is not None:
            # the verdict and the forces are complete here; the gradient (a quarter of the time on
            # the 576-block torus) only adds the arrows and Step's direction
            on_result(result)
        checkpoint(cancel, progress, 0.8, "structural gradient")
        t1 = time.perf_counter()
        y, grads, cab, f = structural_gradient(sys_, sol.x, metric, closed=closed)
        tg = time.perf_counter() - t1 + tc
    except Cancelled:
        return cancelled_result(t0, sys_), None
    out = tuple(tuple(tuple(map(float, p)) for p in gk) for gk in grads)
    return result, GradientResult(out, float(y), tg, sol.status, metric, cab, f)
