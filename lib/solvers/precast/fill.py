"""Filling one wall layer with precast panels (Liu et al. 2013, §6 (i)).

The paper fills a layer of length ``s`` with panels of widths ``w_1..w_m`` by a knapsack
dynamic program and keeps the fill whose total width ``s_w = Σ n_j w_j`` is closest to
``s``. We solve the bounded form used by the contract: the largest ``s_w ≤ s`` (a layer
cannot be longer than its wall), then, among those, the fewest panels. The leftover
``s − s_w`` is cast by cutting one panel (it is always narrower than the narrowest panel,
or one more panel would fit).

Widths are converted to whole millimetres and divided by their greatest common divisor,
so the DP table has ``s / gcd`` entries (40 for a 12 m wall with 0.3 m modules) and no
float drift can make 1.2 m + 0.6 m differ from 1.8 m.

:func:`fill_layer_milp` solves the same problem as an integer program with HiGHS
(``scipy.optimize.milp``), and :func:`fill_layers_shared_milp` extends it to a panel
inventory shared by many layers, which the DP cannot express.
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from math import gcd
from typing import Optional, Sequence

import numpy as np

UNREACHABLE = np.iinfo(np.int32).max // 2


def to_mm(length_m: float) -> int:
    """Metres to whole millimetres (round half away from zero)."""
    return int(np.floor(abs(length_m) * 1000.0 + 0.5)) * (1 if length_m >= 0 else -1)


def panels_mm(panels_m: Sequence[float]) -> tuple[int, ...]:
    """Panel widths in mm, validated: positive whole millimetres."""
    if len(panels_m) == 0:
        raise ValueError("expected at least one panel width, got none")
    out = []
    for w in panels_m:
        if not np.isfinite(w) or w <= 0:
            raise ValueError(f"expected positive panel widths in metres, got {w!r}")
        mm = to_mm(w)
        if mm <= 0:
            raise ValueError(f"panel width {w!r} m is below one millimetre")
        out.append(mm)
    return tuple(out)


@dataclass(frozen=True)
class Fill:
    """The panels of one layer: ``counts[j]`` panels of width ``panels_m[j]``.

    ``filled_m`` is ``Σ counts·widths`` and ``gap_m = length − filled ≥ 0`` (m), both exact
    to the millimetre; ``is_cut`` says whether the gap needs a cut panel.
    """

    length_m: float
    panels_m: tuple[float, ...]
    counts: tuple[int, ...]
    filled_mm: int
    gap_mm: int

    @property
    def filled_m(self) -> float:
        return self.filled_mm / 1000.0

    @property
    def gap_m(self) -> float:
        return self.gap_mm / 1000.0

    @property
    def is_cut(self) -> bool:
        return self.gap_mm > 0

    @property
    def panel_count(self) -> int:
        return int(sum(self.counts)) + (1 if self.is_cut else 0)

    def to_dict(self) -> dict:
        return {"counts": list(self.counts), "filled_m": self.filled_m, "gap_m": self.gap_m}


@lru_cache(maxsize=64)
def _table(widths_mm: tuple[int, ...], n_units: int) -> tuple[np.ndarray, np.ndarray, int]:
    """DP over lengths in gcd units: fewest panels ``best[k]`` reaching exactly k units, and
    the panel index ``last[k]`` of one optimal fill (−1: unreachable)."""
    g = 0
    for w in widths_mm:
        g = gcd(g, w)
    units = [w // g for w in widths_mm]
    best = np.full(n_units + 1, UNREACHABLE, dtype=np.int64)
    last = np.full(n_units + 1, -1, dtype=np.int64)
    best[0] = 0
    # Unbounded knapsack by increasing length; per length, the panel order given breaks
    # ties, so the answer is deterministic.
    for k in range(1, n_units + 1):
        b, arg = UNREACHABLE, -1
        for j, u in enumerate(units):
            if u <= k and best[k - u] + 1 < b:
                b, arg = best[k - u] + 1, j
        best[k], last[k] = b, arg
    best.setflags(write=False)
    last.setflags(write=False)
    return best, last, g


class Filler:
    """Repeated DP fills for one panel library, sharing one table (grown on demand)."""

    def __init__(self, panels_m: Sequence[float]):
        self.panels_m = tuple(float(w) for w in panels_m)
        self.widths_mm = panels_mm(self.panels_m)
        self._units = 0
        self._grow(64)

    def _grow(self, n_units: int) -> None:
        if n_units > self._units:
            self._units = max(n_units, 2 * self._units)
            self.best, self.last, self.g = _table(self.widths_mm, self._units)

    def is_fillable_mm(self, length_mm: int) -> bool:
        if length_mm < 0:
            return False
        if length_mm % self.g:
            return False
        self._grow(length_mm // self.g)
        return bool(self.best[length_mm // self.g] < UNREACHABLE)

    def best_mm(self, length_mm: int) -> int:
        """Largest exactly fillable length ≤ ``length_mm`` (0 if none)."""
        if length_mm <= 0:
            return 0
        k = length_mm // self.g
        self._grow(k)
        while self.best[k] >= UNREACHABLE:
            k -= 1
        return int(k * self.g)

    def next_fillable_mm(self, length_mm: int) -> int:
        """Smallest exactly fillable length ≥ ``length_mm``."""
        k = max(0, -(-length_mm // self.g))
        self._grow(k + max(self.widths_mm) // self.g + 1)
        while self.best[k] >= UNREACHABLE:
            k += 1
            self._grow(k + 1)
        return int(k * self.g)

    def fill_mm(self, length_mm: int) -> Fill:
        filled = self.best_mm(length_mm)
        counts = [0] * len(self.widths_mm)
        k = filled // self.g
        while k > 0:
            j = int(self.last[k])
            counts[j] += 1
            k -= self.widths_mm[j] // self.g
        return Fill(length_mm / 1000.0, self.panels_m, tuple(counts), filled, max(0, length_mm - filled))

    def fill(self, length_m: float) -> Fill:
        return self.fill_mm(to_mm(length_m))


def fill_layer(length_m: float, panels_m: Sequence[float]) -> Fill:
    """Best fill of one layer by dynamic programming (§6 (i)).

    Parameters
    ----------
    length_m : float
        Layer length (m), ≥ 0.
    panels_m : sequence of float
        Panel widths (m), each a positive whole number of millimetres.

    Returns
    -------
    Fill
        The largest total width not above the length, then the fewest panels.

    Examples
    --------
    >>> f = fill_layer(4.0, [0.6, 0.9, 1.2])
    >>> f.filled_m, f.gap_m, sum(f.counts)
    (3.9, 0.1, 4)
    >>> fill_layer(1.8, [1.2, 0.6]).counts
    (1, 1)
    """
    if not np.isfinite(length_m) or length_m < 0:
        raise ValueError(f"expected a layer length of at least 0 m, got {length_m!r}")
    return Filler(panels_m).fill(length_m)


def fill_layer_milp(length_m: float, panels_m: Sequence[float], time_limit_s: float = 10.0) -> Fill:
    """The same fill as :func:`fill_layer` as an integer program (HiGHS).

    Notes
    -----
    ``max Σ w_j n_j·(N+1) − Σ n_j`` subject to ``Σ w_j n_j ≤ L`` (mm), ``n_j ∈ ℕ``, where
    ``N = L // min w`` bounds the panel count, so the filled width dominates and the count
    breaks ties — the lexicographic order of the DP in one objective.
    """
    from scipy.optimize import Bounds, LinearConstraint, milp
    widths = np.array(panels_mm(panels_m), dtype=float)
    L = to_mm(length_m)
    if L < 0:
        raise ValueError(f"expected a layer length of at least 0 m, got {length_m!r}")
    N = L // int(widths.min()) + 1
    c = -(widths * (N + 1) - 1.0)
    res = milp(c, constraints=[LinearConstraint(widths[None, :], -np.inf, L)], integrality=np.ones(len(widths)),
               bounds=Bounds(0, N), options={"time_limit": time_limit_s, "mip_rel_gap": 0.0})
    if res.status != 0 or res.x is None:
        raise RuntimeError(f"the integer program did not finish: {res.message}")
    counts = tuple(int(round(v)) for v in res.x)
    filled = int(sum(n * w for n, w in zip(counts, widths)))
    return Fill(L / 1000.0, tuple(float(w) for w in panels_m), counts, filled, L - filled)


@dataclass(frozen=True)
class SharedFill:
    """Fills of many layers from one panel inventory (exact, HiGHS)."""

    counts: tuple[tuple[int, ...], ...]
    is_cut: tuple[bool, ...]
    cuts: int
    status: str


def fill_layers_shared_milp(lengths_m: Sequence[float], panels_m: Sequence[float],
                            inventory: Optional[Sequence[int]] = None, time_limit_s: float = 10.0) -> SharedFill:
    """Fewest cut layers when all layers draw on one stock of panels.

    Parameters
    ----------
    lengths_m : sequence of float
        Layer lengths (m).
    panels_m : sequence of float
        Panel widths (m).
    inventory : sequence of int, optional
        Panels of each width available (None: unlimited, which reproduces the DP's cut count).
    time_limit_s : float
        HiGHS wall-clock budget (s).

    Notes
    -----
    Binary ``y_p`` marks layer p as exactly filled: ``L_p − w_max < Σ_j w_j n_pj ≤ L_p`` (a
    cut layer needs one cut panel, no more) and ``Σ_j w_j n_pj ≥ L_p·y_p``;
    ``Σ_p n_pj ≤ inventory_j``. Maximise ``Σ y_p``, then (with a weight below one over all
    panels) use the fewest panels. Leftovers of cut layers are cast from cut panels that
    are not drawn from the inventory. A stock too small to leave every leftover under one
    panel makes the problem infeasible (``RuntimeError``).
    """
    from scipy.optimize import Bounds, LinearConstraint, milp
    from scipy.sparse import lil_matrix
    widths = np.array(panels_mm(panels_m), dtype=float)
    L = np.array([to_mm(v) for v in lengths_m], dtype=float)
    P, m = len(L), len(widths)
    if P == 0:
        return SharedFill((), (), 0, "optimal")
    nvar = P * m + P
    ub_counts = np.repeat(np.floor(L / widths.min()), m)
    c = np.zeros(nvar)
    c[P * m:] = -1.0
    c[:P * m] = 1.0 / (ub_counts.sum() + 1.0)   # fewer panels, never at the price of a cut
    wmax = float(widths.max())
    A = lil_matrix((2 * P + (m if inventory is not None else 0), nvar))
    # row p: the panels fit and leave less than one (widest) cut panel: L − wmax < Σ w n ≤ L
    lo = list(np.maximum(L - wmax + 1.0, 0.0)) + [0.0] * P
    hi = list(L) + [np.inf] * P
    for p in range(P):
        A[p, p * m:(p + 1) * m] = widths
        A[P + p, p * m:(p + 1) * m] = widths
        A[P + p, P * m + p] = -L[p]
    if inventory is not None:
        if len(inventory) != m:
            raise ValueError(f"expected {m} inventory counts (one per panel width), got {len(inventory)}")
        for j in range(m):
            A[2 * P + j, [p * m + j for p in range(P)]] = 1.0
            lo.append(-np.inf)
            hi.append(float(inventory[j]))
    ub = np.concatenate([ub_counts, np.ones(P)])
    res = milp(c, constraints=[LinearConstraint(A.tocsr(), lo, hi)], integrality=np.ones(nvar),
               bounds=Bounds(0, ub), options={"time_limit": time_limit_s, "mip_rel_gap": 0.0})
    if res.x is None:
        raise RuntimeError(f"the integer program found no fill: {res.message}")
    status = "optimal" if res.status == 0 else "time_limit"
    x = np.round(res.x).astype(int)
    counts = tuple(tuple(int(v) for v in x[p * m:(p + 1) * m]) for p in range(P))
    cut = tuple(bool(int(L[p]) - int(sum(n * w for n, w in zip(counts[p], widths))) > 0) for p in range(P))
    return SharedFill(counts, cut, int(sum(cut)), status)
