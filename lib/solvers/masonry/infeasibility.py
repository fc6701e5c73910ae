"""Torque-based measure of infeasibility (§4, Eqs. 6–8) and the older tension energy.

On each interface k the tension forces ``t_i = f_n-`` of the penalty solution are split into
a uniform part ``f_min,k = min_i t_i`` (non-zero only when the whole joint pulls) and a torque
part ``tau_i = t_i - f_min,k``. With ``d_i`` the arm of vertex i about the hinge line,

    y_uniform = ½ Σ_k #verts_k · f_min,k²                     (Eq. 7, kN²)
    y_torque  = ½ Σ_i (d_i · tau_i)²                          (Eq. 8, (kN·m)²)
    y = α · y_uniform + y_torque                              (Eq. 6)

Choices where the paper is open:

- Eq. (8) weights by ``D_torque``; we use ``d_i²`` so that ``y_torque`` has the units
  (kN·m)² the paper states and is invariant when a joint is stretched (tension falls as
  1/arm, Fig. 3(b)); with ``d_i`` it would still fall.
- α = ℓ², with ℓ the mean cube root of the free blocks' volumes, "set for the scale of the
  model": a uniform pull f over a joint weighs like a torque f·ℓ.
- Vertices within 1 % of the joint's largest tension (plus 1e-12 of the total weight) of
  ``f_min`` count as minimal. The hinge is a discrete choice, so y jumps where it changes;
  a 1 % band keeps it from flipping between an edge and a single vertex under the small
  moves of reshaping (with 1e-6 the shell of Fig. 12 stalls after one step; measured). Two or more minimal vertices: the hinge is the line through the
  two farthest apart. One: the line through it, in the joint's plane, about which a rigid
  rotation best explains the torque tensions (least squares ``τ_i ≈ r_i · w``, hinge
  perpendicular to w). It turns into the edge hinge continuously as a second vertex's
  tension falls to the minimum (the direction towards the tension centre did not: on the
  shell of Fig. 12 a joint with tensions (0.70, 0.009, 0, 0.71) kN got arms 0.6 m instead of
  0.1 m, and y jumped by 30× when the 1 % band was crossed).
- Cable compression (α-weighted, kN²) and virtual torques ((kN·m)²) add ``½ x²`` terms, so
  cable structures that cannot balance count as infeasible too (§7).

The older metric of Whiting et al. (2009) is the tension energy ``½ Σ_i t_i²`` (kN²).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .equilibrium import FN_MINUS
from .geometry import cross

HINGE_TOL = 1e-2


@dataclass
class Hinges:
    """What the metric needs to be differentiated (``gradient.py``)."""

    alpha: float
    arms: np.ndarray          # (m,) d_i
    tau: np.ndarray           # (m,) torque tensions
    min_vertex: np.ndarray    # (ni,) point index of f_min per interface
    fmin: np.ndarray          # (ni,)
    kind: np.ndarray          # (ni,) 0: no torque tension, 1: single vertex, 2: edge
    q0: np.ndarray            # (ni,) point indices defining the hinge (q1 = -1 for a single vertex)
    q1: np.ndarray
    direction: np.ndarray     # (ni, 3) hinge normal for single-vertex hinges


def model_alpha(sys_):
    """α of Eq. (6): (mean cube root of free-block volume)², in m²."""
    free = sys_.free >= 0
    return float(np.mean(np.cbrt(sys_.volumes[free])) ** 2) if free.any() else 1.0


def tension_energy(sys_, x):
    """Whiting et al. (2009) infeasibility: ½ Σ (f_n-)², kN²."""
    t = x[FN_MINUS:sys_.n_point_vars:4]
    return 0.5 * float(t @ t)


def hinges(sys_, x, alpha=None):
    """Split the tensions of solution ``x`` into uniform and torque parts (see module docstring)."""
    alpha = model_alpha(sys_) if alpha is None else alpha
    t = x[FN_MINUS:sys_.n_point_vars:4]
    P = sys_.points
    ni = len(sys_.interfaces)
    arms = np.zeros(len(t))
    tau = np.zeros(len(t))
    mv = np.zeros(ni, dtype=int)
    fmin = np.zeros(ni)
    kind = np.zeros(ni, dtype=int)
    q0 = -np.ones(ni, dtype=int)
    q1 = -np.ones(ni, dtype=int)
    direction = np.zeros((ni, 3))
    floor = 1e-12 * sys_.total_weight
    for k in range(ni):
        s, e = sys_.iface_start[k], sys_.iface_start[k + 1]
        if e == s:             # a contact that shrank to nothing carries no force point
            mv[k] = -1
            continue
        tk = t[s:e]
        j = int(np.argmin(tk))
        mv[k], fmin[k] = s + j, tk[j]
        tau[s:e] = tk - tk[j]
        tol = HINGE_TOL * tk.max() + floor
        if tau[s:e].max() <= tol:
            continue
        S = np.nonzero(tau[s:e] <= tol)[0]
        pk = P[s:e]
        dmat = np.linalg.norm(pk[S][:, None] - pk[S][None], axis=2) if len(S) >= 2 else np.zeros((1, 1))
        # minimal vertices that coincide (a force point on a vertex of both faces) make no line
        if dmat.max() > 1e-9 * np.ptp(pk, axis=0).max():
            a, b = np.unravel_index(np.argmax(dmat), dmat.shape)
            a, b = S[a], S[b]
            kind[k], q0[k], q1[k] = 2, s + a, s + b
            ed = pk[b] - pk[a]
            arms[s:e] = np.linalg.norm(cross(pk - pk[a], ed), axis=1) / np.linalg.norm(ed)
        else:
            dvec = _rotation_direction(pk - pk[j], tau[s:e], sys_.normals[s])
            nrm = np.linalg.norm(dvec)
            if nrm <= 0:
                continue
            dvec /= nrm
            kind[k], q0[k], direction[k] = 1, s + j, dvec
            arms[s:e] = np.abs((pk - pk[j]) @ dvec)
    return Hinges(alpha, arms, tau, mv, fmin, kind, q0, q1, direction)


def _rotation_direction(r, tau, n):
    """In-plane w minimising Σ (τ_i − r_i·w)²: the tension of a rigid rotation about a line
    through the minimal vertex, τ_i = |w| · arm_i, fitted to the torque tensions."""
    u = np.array([1.0, 0.0, 0.0]) if abs(n[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    u -= (u @ n) * n
    u /= np.linalg.norm(u)
    v = cross(n, u)
    R = np.stack([r @ u, r @ v], axis=1)
    w, *_ = np.linalg.lstsq(R, tau, rcond=None)
    return w[0] * u + w[1] * v


def interface_counts(sys_):
    return np.diff(sys_.iface_start)


def torque_metric(sys_, x, alpha=None):
    """y of Eq. (6) for forces ``x``; returns (y, y_uniform, y_torque, hinges)."""
    h = hinges(sys_, x, alpha)
    counts = interface_counts(sys_)
    y_uniform = 0.5 * float(counts @ (h.fmin ** 2))
    y_torque = 0.5 * float(((h.arms * h.tau) ** 2).sum())
    y = h.alpha * y_uniform + y_torque + _extra(sys_, x, h.alpha)
    return y, y_uniform, y_torque, h


def _extra(sys_, x, alpha):
    out = 0.0
    if len(sys_.cable_cols):
        c = x[sys_.cable_cols]
        out += 0.5 * alpha * float(c @ c)
    if len(sys_.torque_cols):
        cols = np.concatenate([sys_.torque_cols + i for i in range(3)])
        out += 0.5 * float(x[cols] @ x[cols])
    return out


def metric_force_gradient(sys_, x, h):
    """∂y/∂x with hinges and minimal vertices held fixed (H_min and arms constant, §5.2)."""
    g = np.zeros_like(x)
    counts = interface_counts(sys_)
    wt = h.arms ** 2 * h.tau
    gt = wt.copy()
    # tau_i = t_i - t_min: the minimal vertex collects minus the others' pull
    has = counts > 0           # reduceat gives the next segment's first element for an empty one
    sums = np.add.reduceat(wt, sys_.iface_start[:-1][has]) if len(wt) else np.zeros(0)
    gt[h.min_vertex[has]] -= sums
    gt[h.min_vertex[has]] += h.alpha * counts[has] * h.fmin[has]
    g[FN_MINUS:sys_.n_point_vars:4] = gt
    if len(sys_.cable_cols):
        g[sys_.cable_cols] = h.alpha * x[sys_.cable_cols]
    if len(sys_.torque_cols):
        cols = np.concatenate([sys_.torque_cols + i for i in range(3)])
        g[cols] = x[cols]
    return g
