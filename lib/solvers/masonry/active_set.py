"""The exact optimum of the equilibrium QP (5) on its active set (§5.1, Eqs. 9–10).

OSQP stops at a first-order tolerance; the active-set closed form turns its answer into the
exact optimum. ``analysis.py`` refines every analysis with it and ``gradient.py``
differentiates through it (Eq. 12), so both import it from here.

1. Active set (§5.1): from the QP solution, the lower bounds ``f_n± = 0`` and the friction
   rows ``|f_u|, |f_v| = mu f_n+`` that hold with equality (within 1e-7 of the total weight).
   Active bounds remove their variable; an active friction row replaces ``f_u`` by
   ``± mu f_n+``. What is left is ``min ½ zᵀ D z  s.t.  Ã z = b`` with D diagonal and
   ``Ã = A_eq T`` — the equality QP (9) with ``C = [A_eq; Ã_fr; Ĩ_lb]`` eliminated.
2. Closed form (Eq. 10): ``z* = D⁻¹Ãᵀ(ÃD⁻¹Ãᵀ)⁻¹b``. Up to 100 rows by a pivoted QR of
   ``D^-½ Ãᵀ`` (Trefethen & Bau ch. 19; the paper's choice), whose pivots also find and drop
   linearly dependent rows; beyond, by a sparse LU of the quasi-definite augmented system
   ``[D Ãᵀ; Ã -εI]`` (ε = 1e-12 of the largest entry), which handles dependent rows the
   same way and is the stable sparse alternative to the normal equations. (Dense QR is
   threaded BLAS: on a loaded 2-core machine the 144-row shell took 0.25–2.3 s by QR against
   0.1 s by the sparse LU, measured; both paths give the same gradient, see the tests.)
"""
from __future__ import annotations

import numpy as np
import scipy.linalg as la
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from .equilibrium import FN_PLUS, FU, FV

ACTIVE_TOL = 1e-7
DENSE_ROWS = 100


def active_set(sys_, x, tol=ACTIVE_TOL):
    """Active bounds (columns) and active friction rows of solution ``x`` (§5.1)."""
    eps = tol * sys_.total_weight
    lb = sys_.lb_cols[x[sys_.lb_cols] <= eps]
    fr = np.nonzero(sys_.A_fr @ x >= -eps)[0]
    return lb, fr


def reduction(sys_, lb, fr):
    """Map T (f = T z) and the diagonal D = Tᵀ H T of the equality QP (9)."""
    nvar = sys_.n_vars
    fixed = np.zeros(nvar, bool)
    fixed[lb] = True
    target = np.arange(nvar)           # f_j = coef_j * z[target_j]
    coef = np.ones(nvar)
    mu = sys_.friction
    for r in fr:
        p, kind = divmod(int(r), 4)
        col = 4 * p + (FU if kind < 2 else FV)
        base = 4 * p + FN_PLUS
        if fixed[base]:
            fixed[col] = True
        elif target[col] == col:
            target[col] = base
            coef[col] = mu if kind % 2 == 0 else -mu
    # a friction variable pinned to a fixed f_n+ is zero
    moved = target != np.arange(nvar)
    fixed[moved & fixed[target]] = True
    free_cols = np.nonzero(~fixed & ~moved)[0]
    zindex = -np.ones(nvar, dtype=int)
    zindex[free_cols] = np.arange(len(free_cols))
    rows = np.nonzero(~fixed)[0]
    T = sp.csr_matrix((coef[rows], (rows, zindex[target[rows]])), shape=(nvar, len(free_cols)))
    D = np.asarray((T.T @ sp.diags(sys_.H) @ T).diagonal()).ravel()
    return T, D


class EqualityQP:
    """Solver of ``[D Ãᵀ; Ã 0]`` systems for the reduced equality QP (see module docstring)."""

    def __init__(self, At, D):
        self.At, self.D = At.tocsc(), D
        m, nz = At.shape
        self.m = m
        self.dense = m <= DENSE_ROWS and nz * m <= 1e7
        if self.dense:
            B = (At.T.toarray() / np.sqrt(D)[:, None])          # nz × m
            Q, R, piv = la.qr(B, mode="economic", pivoting=True, overwrite_a=True, check_finite=False)
            d = np.abs(np.diag(R))
            r = int((d > 1e-10 * d.max()).sum()) if len(d) else 0
            # B[:, piv[:r]] = Q[:, :r] R[:r, :r]: the independent rows and their factor at once
            self.rank, self.keep = r, piv[:r]
            self.Q, self.R = Q[:, :r], R[:r, :r]
        else:
            eps = 1e-12 * max(abs(At).max(), 1.0)
            K = sp.bmat([[sp.diags(D), At.T], [At, -eps * sp.eye(m)]], format="csc")
            self.lu = spla.splu(K)
            self.rank, self.keep = m, np.arange(m)

    def solve(self, rhs_z, rhs_c):
        """Solve ``D z + Ãᵀ λ = rhs_z, Ã z = rhs_c``; returns (z, λ)."""
        if self.dense:
            k = self.keep
            # λ_k = E⁻¹(Ã D⁻¹ rhs_z − rhs_c) with E = RᵀR, z = D⁻¹(rhs_z − Ãᵀλ)
            s = self.Q.T @ (rhs_z / np.sqrt(self.D))            # = R⁻ᵀ Ã_k D⁻¹ rhs_z … in QR form
            t = la.solve_triangular(self.R, rhs_c[k], trans="T")
            lam_k = la.solve_triangular(self.R, s - t)
            lam = np.zeros(self.m)
            lam[k] = lam_k
            z = (rhs_z - self.At[k].T @ lam_k) / self.D
            return z, lam
        sol = self.lu.solve(np.concatenate([rhs_z, rhs_c]))
        for _ in range(2):   # iterative refinement against the unregularised system
            z, lam = sol[:len(self.D)], sol[len(self.D):]
            r1 = rhs_z - self.D * z - self.At.T @ lam
            r2 = rhs_c - self.At @ z
            sol = sol + self.lu.solve(np.concatenate([r1, r2]))
        return sol[:len(self.D)], sol[len(self.D):]


def closed_form(sys_, x, refine=20):
    """Equality-QP solution (Eq. 10) for the active set of ``x``; returns (f, ν, ctx).

    The active set read from a first-order solver's answer can be off by a few nearly
    active constraints. Up to ``refine`` primal-dual active-set passes (Hintermüller, Ito
    & Kunisch 2002) then check the KKT conditions of (5) at the closed-form point — bounds
    and friction rows satisfied, multipliers of the active ones non-negative — adding
    violated constraints and releasing those with negative multipliers, so the result is
    the exact optimum of (5) and the gradient belongs to its true active set.
    """
    lb, fr = active_set(sys_, x)
    eps = ACTIVE_TOL * sys_.total_weight
    for _ in range(max(refine, 0) + 1):
        T, D = reduction(sys_, lb, fr)
        At = (sys_.A_eq @ T).tocsr()
        qp = EqualityQP(At, D)
        z, lam = qp.solve(np.zeros(len(D)), -sys_.w)
        f = T @ z
        if not refine:
            break
        new_lb, new_fr = _kkt_update(sys_, f, -lam, lb, fr, eps)
        if np.array_equal(new_lb, lb) and np.array_equal(new_fr, fr):
            break
        lb, fr = new_lb, new_fr
    return f, -lam, (T, D, At, qp)


def _kkt_update(sys_, f, nu, lb, fr, eps):
    """One primal-dual active-set pass for (5); returns the new (bounds, friction rows)."""
    r = sys_.H * f - sys_.A_eq.T @ nu           # = E_lbᵀ μ_lb − A_frᵀ μ_fr at a KKT point
    act_lb = np.zeros(sys_.n_vars, bool)
    act_lb[lb] = True
    act_fr = np.zeros(sys_.A_fr.shape[0], bool)
    act_fr[fr] = True
    # friction multipliers from the friction variables: row 4i+0/2 has +1, row 4i+1/3 has −1
    m = sys_.n_point_vars // 4
    mu_fr = np.zeros(4 * m)
    ru, rv = r[FU:sys_.n_point_vars:4], r[FV:sys_.n_point_vars:4]
    mu_fr[0::4], mu_fr[1::4], mu_fr[2::4], mu_fr[3::4] = -ru, ru, -rv, rv
    # bound multipliers: the residual of f_n+ less the friction rows' share, of f_n- as is
    mu_lb = r.copy()
    share = sys_.friction * (mu_fr[0::4] * act_fr[0::4] + mu_fr[1::4] * act_fr[1::4]
                             + mu_fr[2::4] * act_fr[2::4] + mu_fr[3::4] * act_fr[3::4])
    mu_lb[FN_PLUS:sys_.n_point_vars:4] += share
    degenerate = np.zeros(sys_.n_vars, bool)
    degenerate[FN_PLUS:sys_.n_point_vars:4] = act_lb[FN_PLUS:sys_.n_point_vars:4] & (
        act_fr.reshape(-1, 4).any(axis=1) if m else np.zeros(0, bool))
    primal_fr = sys_.A_fr @ f
    act_fr_new = act_fr.copy()
    act_fr_new[primal_fr > eps] = True
    release_fr = act_fr & (mu_fr < -eps) & ~np.repeat(degenerate[FN_PLUS:sys_.n_point_vars:4], 4)
    act_fr_new[release_fr] = False
    act_lb_new = act_lb.copy()
    cols = sys_.lb_cols
    act_lb_new[cols[f[cols] < -eps]] = True
    release = act_lb & (mu_lb < -eps) & ~degenerate
    act_lb_new[release] = False
    return np.nonzero(act_lb_new)[0], np.nonzero(act_fr_new)[0]
