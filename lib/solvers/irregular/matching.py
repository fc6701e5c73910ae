"""Subgraph matching of the required connections P into the regions' adjacency Q (Hua 2016, §2.3.2).

Gold and Rangarajan's graduated assignment (doi:10.1109/34.491619; Hua's Algorithm 2) relaxes
the 0/1 match matrix to a doubly stochastic one with a slack row and column (so that the
M - N unmatched regions and, in principle, unmatched rooms have somewhere to go), and anneals
its inverse temperature β:

    Δ_ai = Σ_bj P_ab Q_ij X_bj (+ affinity_ai + λ_ai),   X_ai ← exp(β Δ_ai),
    then alternate row and column normalisation (softassign), β ← β·η.

A match is then read off and **verified**: every edge of P must land on an edge of Q and the
map must be one-to-one (a monomorphism; Q may have extra edges). Only verified matches are
reported as valid.

Choices where the paper leaves details open
-------------------------------------------
* The pseudocode prints Δ_ij ← Σ_kl (P_ik Q_jl) A_ij; the standard form Σ_kl P_ik Q_jl A_kl of
  Gold & Rangarajan (their eq. 2's gradient) is used: A_ij outside the sum would make Δ
  independent of the other assignments.
* Reading off: the argmax of each column (Algorithm 2) can give two rooms the same region, so
  the discrete match is the linear assignment (Hungarian, scipy) maximising Σ X_ai; then
  verified.
* Constants: β0 = 0.5, η = 1.075, β_f = 10, 4 Δ-updates per β (Gold & Rangarajan's values);
  Sinkhorn sweeps until the row sums are within 1 % of 1 (at most 300), in scaling-vector
  form warm-started across updates. Convergence matters: with a fixed 30 sweeps the slack
  entries (tiny at first) stay unbalanced and planted 8-in-20 instances succeed 15 % of the
  time instead of about 80 %. λ uniform in [0, 1e-3) drawn per restart, exp(β(Δ - max Δ)) for overflow safety (a common factor, removed by the normalisation). Slack entries carry
  Δ = 0 (matching to slack earns nothing).
* Restarts (default 8): the first uses the paper's near-zero λ (< 1e-3); the later ones draw
  λ up to 0.2, enough to fall into other local optima (on planted 12-in-30 instances, success
  within 8 starts rises from 40 % to about 65 %); ``affinity`` (e.g. area compatibility of rooms and regions)
  is added to Δ and raises the success rate when nodes differ by attributes.
* Fallback: "The algorithm is guaranteed to yield a valid subgraph if one exists" does not hold
  for graduated assignment (it is a heuristic). When no restart verifies and the instance is
  small (``exact="auto"``: M <= 40), an exact backtracking search over P's nodes in a
  connected order, with candidate sets as bitmasks (neighbour-of-images ∩ degree ≥ ∩ unused),
  decides. It checks the wall clock, unlike networkx's VF2 iterator, which a Voila callback
  could not interrupt; networkx's ``GraphMatcher.subgraph_is_monomorphic`` is the independent
  check in the tests.
"""
from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Optional, Sequence

import numpy as np


@dataclass(frozen=True)
class MatchResult:
    """``mapping[a]`` is the node of Q matched to node a of P (None when there is no candidate).

    ``valid`` is True only for a verified monomorphism. ``method`` is "graduated_assignment",
    "exact" or "none"; ``proved_impossible`` is True when the exact search finished without a
    match (no valid mapping exists).
    """

    mapping: Optional[tuple[int, ...]]
    valid: bool
    method: str
    seconds: float
    restarts: int
    proved_impossible: bool = False


def _as_adjacency(a, name: str) -> np.ndarray:
    try:
        arr = np.asarray(a, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"{name}: expected a square matrix of 0 and 1") from None
    if arr.ndim != 2 or arr.shape[0] != arr.shape[1]:
        raise ValueError(f"{name}: expected a square matrix, got shape {arr.shape}")
    if not np.isin(arr, (0.0, 1.0)).all():
        raise ValueError(f"{name}: expected entries 0 or 1 only")
    if not np.array_equal(arr, arr.T):
        raise ValueError(f"{name}: expected a symmetric matrix (connections have no direction)")
    if np.any(np.diag(arr)):
        raise ValueError(f"{name}: expected zeros on the diagonal (a room does not connect to itself)")
    return arr


def is_valid_mapping(P, Q, mapping: Optional[Sequence[int]]) -> bool:
    """True when ``mapping`` is one-to-one and sends every edge of P onto an edge of Q.

    >>> is_valid_mapping([[0, 1], [1, 0]], [[0, 1, 0], [1, 0, 1], [0, 1, 0]], [2, 1])
    True
    >>> is_valid_mapping([[0, 1], [1, 0]], [[0, 1, 0], [1, 0, 1], [0, 1, 0]], [0, 2])
    False
    """
    P = np.asarray(P)
    Q = np.asarray(Q)
    if mapping is None or len(mapping) != len(P) or any(m is None for m in mapping):
        return False
    t = np.asarray(mapping, dtype=np.int64)
    if len(set(t.tolist())) != len(t) or (len(t) and (t.min() < 0 or t.max() >= len(Q))):
        return False
    a, b = np.nonzero(np.triu(P))
    return bool(np.all(Q[t[a], t[b]] > 0))


def graduated_assignment(P: np.ndarray, Q: np.ndarray, affinity: Optional[np.ndarray] = None,
                         rng: Optional[np.random.Generator] = None, beta0: float = 0.5, beta_f: float = 10.0,
                         eta: float = 1.075, inner: int = 4, sinkhorn: int = 300,
                         lam: float = 1e-3, tol: float = 1e-2) -> np.ndarray:
    """Graduated assignment (Algorithm 2): the final (N+1) x (M+1) soft match, slack last.

    Parameters
    ----------
    P, Q : numpy.ndarray
        N x N and M x M symmetric 0/1 adjacency.
    affinity : numpy.ndarray, optional
        N x M benefit added to Δ (attribute compatibility).
    rng : numpy.random.Generator, optional
        Source of the symmetry-breaking λ.
    beta0, beta_f, eta : float
        Initial and final β, and its growth factor per step.
    inner, sinkhorn : int
        Δ-updates per β step; row/column normalisation sweeps per update.
    lam : float
        Upper bound of the uniform symmetry-breaking noise λ.
    """
    rng = np.random.default_rng(0) if rng is None else rng
    n, m = len(P), len(Q)
    extra = rng.uniform(0.0, lam, size=(n, m))
    if affinity is not None:
        extra = extra + affinity
    X = np.full((n + 1, m + 1), 1.0 / max(m, 1))
    # Sinkhorn in scaling form, X = diag(u) K diag(v), warm-started across updates: the slack
    # entries start tiny and plain alternating normalisation needs hundreds of sweeps
    u = np.ones(n + 1)
    v = np.ones(m + 1)
    K = np.empty((n + 1, m + 1))
    beta = beta0
    while beta < beta_f:
        for _ in range(inner):
            delta = P @ X[:n, :m] @ Q + extra
            top = max(float(delta.max()), 0.0)
            K[:n, :m] = np.exp(beta * (delta - top))
            K[n, :] = np.exp(-beta * top)
            K[:, m] = np.exp(-beta * top)
            for _ in range(sinkhorn):
                u[:n] = 1.0 / (K[:n, :] @ v)
                col = u @ K[:, :m]
                v[:m] = 1.0 / col
                # row sums after this column pass, the convergence measure
                if np.abs(u[:n] * (K[:n, :] @ v) - 1.0).max() < tol:
                    break
            X = u[:, None] * K * v[None, :]
        beta *= eta
    return X


def _discretise(X: np.ndarray, n: int, m: int) -> tuple[int, ...]:
    from scipy.optimize import linear_sum_assignment
    rows, cols = linear_sum_assignment(-X[:n, :m])
    out = [0] * n
    for r, c in zip(rows.tolist(), cols.tolist()):
        out[r] = c
    return tuple(out)


def exact_monomorphism(P: np.ndarray, Q: np.ndarray, deadline: float,
                       order_key: Optional[np.ndarray] = None,
                       conflict: Optional[np.ndarray] = None) -> tuple[Optional[tuple[int, ...]], bool]:
    """Backtracking search for a monomorphism P → Q.

    Returns (mapping or None, finished). ``finished`` False means the deadline
    (``time.perf_counter()`` value) stopped the search undecided. ``order_key`` (N x M, larger is
    tried first) orders each node's candidates, e.g. by area compatibility. ``conflict`` (M x M
    bool, optional) marks nodes of Q that exclude each other (overlapping raster units); by
    default a node excludes only itself.
    """
    n, m = len(P), len(Q)
    if n == 0:
        return (), True
    if n > m:
        return None, True
    deg_p = P.sum(axis=1).astype(int)
    deg_q = Q.sum(axis=1).astype(int)
    q_bits = [sum(1 << j for j in np.nonzero(Q[i])[0].tolist()) for i in range(m)]
    if conflict is None:
        block = [1 << j for j in range(m)]
    else:
        block = [sum(1 << k for k in np.nonzero(conflict[j])[0].tolist()) | (1 << j) for j in range(m)]
    deg_ok = [sum(1 << j for j in range(m) if deg_q[j] >= deg_p[a]) for a in range(n)]
    # connected order: highest degree first, then most already-placed neighbours
    order: list[int] = []
    placed = set()
    while len(order) < n:
        rest = [a for a in range(n) if a not in placed]
        a = max(rest, key=lambda x: (sum(P[x, b] for b in placed), deg_p[x], -x))
        order.append(a)
        placed.add(a)
    prev_nbrs = [[b for b in order[:k] if P[order[k], b]] for k in range(n)]
    pos_of = {a: k for k, a in enumerate(order)}
    image = [-1] * n
    counter = [0]
    timed_out = [False]

    def candidates(k: int, used: int) -> list[int]:
        a = order[k]
        bits = deg_ok[a] & ~used
        for b in prev_nbrs[k]:
            bits &= q_bits[image[pos_of[b]]]
        out = []
        while bits:
            low = bits & -bits
            out.append(low.bit_length() - 1)
            bits ^= low
        if order_key is not None:
            out.sort(key=lambda j: -order_key[a, j])
        return out

    def search(k: int, used: int) -> bool:
        if k == n:
            return True
        counter[0] += 1
        if counter[0] % 2048 == 0 and time.perf_counter() > deadline:
            timed_out[0] = True
            return False
        for j in candidates(k, used):
            image[k] = j
            if search(k + 1, used | block[j]):
                return True
            if timed_out[0]:
                return False
        image[k] = -1
        return False

    ok = search(0, 0)
    if ok:
        mapping = [0] * n
        for k, a in enumerate(order):
            mapping[a] = image[k]
        return tuple(mapping), True
    return None, not timed_out[0]


def match_graphs(P, Q, affinity=None, seed: int = 0, restarts: int = 8, exact: str = "auto",
                 time_limit_s: float = 10.0) -> MatchResult:
    """Match the N-node graph P into the M-node graph Q (Algorithm 2, then verification).

    Parameters
    ----------
    P, Q : array_like
        Symmetric 0/1 adjacency matrices, N x N (required connections) and M x M (regions).
    affinity : array_like, optional
        N x M node benefit added to Δ, e.g. area compatibility; scale about 0–1.
    seed : int
        Seed of the symmetry-breaking noise; restart r uses ``seed + r``.
    restarts : int
        Graduated-assignment attempts before the fallback.
    exact : {"auto", "always", "never"}
        Exact search after failed restarts: on small instances (M <= 40), always, or never.
    time_limit_s : float
        Wall-clock budget for the whole match, s.

    Returns
    -------
    MatchResult
        ``valid`` is True only when the mapping passed :func:`is_valid_mapping`.
    """
    t0 = time.perf_counter()
    P = _as_adjacency(P, "P")
    Q = _as_adjacency(Q, "Q")
    n, m = len(P), len(Q)
    if exact not in ("auto", "always", "never"):
        raise ValueError(f"expected exact 'auto', 'always' or 'never', got {exact!r}")
    if n == 0:
        return MatchResult((), True, "graduated_assignment", time.perf_counter() - t0, 0)
    if n > m:
        return MatchResult(None, False, "none", time.perf_counter() - t0, 0, proved_impossible=True)
    aff = None if affinity is None else np.asarray(affinity, dtype=np.float64)
    if aff is not None and aff.shape != (n, m):
        raise ValueError(f"affinity: expected shape {(n, m)}, got {aff.shape}")
    deadline = t0 + time_limit_s
    best: Optional[tuple[int, ...]] = None
    best_hits = -1
    edges = np.array(np.nonzero(np.triu(P))).T
    used = 0
    for r in range(restarts):
        if time.perf_counter() > deadline:
            break
        used += 1
        X = graduated_assignment(P, Q, aff, np.random.default_rng(seed + r), lam=1e-3 if r == 0 else 0.2)
        mapping = _discretise(X, n, m)
        t = np.asarray(mapping)
        hits = int(Q[t[edges[:, 0]], t[edges[:, 1]]].sum()) if len(edges) else 0
        if hits > best_hits:
            best, best_hits = mapping, hits
        if is_valid_mapping(P, Q, mapping):
            return MatchResult(mapping, True, "graduated_assignment", time.perf_counter() - t0, used)
    if exact == "always" or (exact == "auto" and m <= 40):
        mapping, finished = exact_monomorphism(P, Q, deadline, aff)
        if mapping is not None and is_valid_mapping(P, Q, mapping):
            return MatchResult(mapping, True, "exact", time.perf_counter() - t0, used)
        return MatchResult(best, False, "exact" if finished else "none", time.perf_counter() - t0, used,
                           proved_impossible=finished)
    return MatchResult(best, False, "graduated_assignment", time.perf_counter() - t0, used)
