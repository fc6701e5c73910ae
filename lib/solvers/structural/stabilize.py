"""Stabilization of a level's grid (Steiner et al. 2016, §5, "Stabilization", Fig. 2c–d).

Every slab that contains an unstable element (the slab itself, a beam on its sides or a
column on its boundary) gets a variable real column at its centre, with real beams along
both principal directions to the first wall beam; the grid is rebuilt, analysed again, and
the step repeated until nothing is unstable.

Choices the paper leaves open:

- A column whose beams would land on a door or window moves along the slab to the nearer
  jamb (see :func:`landing_centre`): a column in an opening is no solution.
- A slab whose shorter side is below ``min_slab_m`` (0.8 m, the architectural distance
  rule of §3.2) is not split again: a column there would stand in a gap no person can use.
- When no slab can be split (an overloaded fixed column carrying the floors above, a wall
  column on a stub of wall) or ``max_rounds`` is reached, the step stops and the result
  names the elements that stay unstable, instead of adding columns for ever.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Optional

import numpy as np

from lib.model import Materials

from .grid import _E, _N, _S, _W, Grid, GridSpec, _Blockers, build_grid, ray
from .loads import LevelAnalysis, _LineIndex, analyze_grid

_EPS = 1e-6


@dataclass(frozen=True)
class StabilizeResult:
    grid: Grid
    analysis: LevelAnalysis
    extra_segments: tuple
    rounds: int
    status: str            # "stable", "unstable"
    message: str


def unstable_slabs(grid: Grid, analysis: LevelAnalysis, min_slab_m: float = 0.8) -> list[int]:
    """Indices of the (splittable) slabs that contain an unstable element."""
    index = _LineIndex(grid)
    cx = np.array([c.x for c in grid.columns])
    cy = np.array([c.y for c in grid.columns])
    bad_cols = ~np.array(analysis.column_feasible, bool)
    out = []
    for k, slab in enumerate(grid.slabs):
        if slab.is_void:
            continue
        x0, y0, x1, y1 = slab.rect
        if min(x1 - x0, y1 - y0) < min_slab_m - _EPS:
            continue
        bad = not analysis.slab_feasible[k]
        if not bad and bad_cols.any():
            on = ((cx >= x0 - _EPS) & (cx <= x1 + _EPS) & (cy >= y0 - _EPS) & (cy <= y1 + _EPS))
            bad = bool((on & bad_cols).any())
        if not bad:
            for key, lo, hi in ((("h", y0), x0, x1), (("h", y1), x0, x1), (("v", x0), y0, y1), (("v", x1), y0, y1)):
                if any(not analysis.beam_feasible[idx] for _, _, idx in index.between(key, lo, hi)):
                    bad = True
                    break
        if bad:
            out.append(k)
    return out


def landing_centre(rect, blockers: _Blockers) -> tuple[float, float]:
    """The slab's centre, moved off any opening its beams would land on.

    A beam ending on a lintel would make a column stand in the door or window; the column
    moves instead, parallel to the opening, onto the nearer jamb's line (if that stays inside
    the slab), so that its beam lands on the wall beside the opening.
    """
    x0, y0, x1, y1 = rect
    x, y = (x0 + x1) / 2.0, (y0 + y1) / 2.0
    for dirs, axis in (((_N, _S), 0), ((_E, _W), 1)):
        for d in dirs:
            span = blockers.lands_on_opening(x, y, d)
            if span is None:
                continue
            lo, hi = (x0, x1) if axis == 0 else (y0, y1)
            here = x if axis == 0 else y
            options = [v for v in span if lo + 0.4 < v < hi - 0.4]
            if options:
                new = min(options, key=lambda v: abs(v - here))
                if axis == 0:
                    x = new
                else:
                    y = new
            break
    return x, y


def stabilize_grid(spec: GridSpec, grid: Grid, materials: Materials, C_col_kN: Optional[float] = None,
                   extra_segments=(), max_rounds: int = 12, min_slab_m: float = 0.8,
                   cancel=None, deadline: float = math.inf) -> StabilizeResult:
    """Add columns and beams until the level is stable (§5, Fig. 2c–d).

    Parameters
    ----------
    spec : GridSpec
        What the grid was built from; new beams are added to it.
    grid : Grid
        The initial grid of ``spec``.
    materials : Materials
    C_col_kN : float, optional
        Real column capacity of this level (kN).
    max_rounds : int
        At most this many rounds of splitting.
    min_slab_m : float
        Slabs narrower than this (m) are not split.
    cancel : threading.Event, optional
    deadline : float
        ``time.perf_counter()`` value after which no further round starts.
    """
    extra = list(extra_segments)
    analysis = analyze_grid(grid, materials, C_col_kN)
    rounds = 0
    while not analysis.feasible and rounds < max_rounds:
        if (cancel is not None and cancel.is_set()) or time.perf_counter() > deadline:
            break
        slabs = unstable_slabs(grid, analysis, min_slab_m)
        if not slabs:
            break
        blockers = _Blockers(list(spec.segments) + extra)
        new = []
        for k in slabs:
            x0, y0, x1, y1 = grid.slabs[k].rect
            x, y = landing_centre(grid.slabs[k].rect, blockers)
            for d in (_E, _N, _W, _S):
                r = ray(x, y, d, blockers, "stabilize")
                if r is not None:
                    new.append(r)
        if not new:
            break
        extra += new
        grid = build_grid(spec, extra)
        analysis = analyze_grid(grid, materials, C_col_kN)
        rounds += 1
    if analysis.feasible:
        return StabilizeResult(grid, analysis, tuple(extra), rounds, "stable", "stable")
    bad = [c.id for c, ok in zip(grid.columns, analysis.column_feasible) if not ok]
    bad += [b.id for b, ok in zip(grid.beams, analysis.beam_feasible) if not ok]
    bad += [s.id for s, ok in zip(grid.slabs, analysis.slab_feasible) if not ok]
    msg = (f"no stable grid after {rounds} rounds of added columns; still unstable: "
           f"{', '.join(bad[:8])}{' …' if len(bad) > 8 else ''}")
    return StabilizeResult(grid, analysis, tuple(extra), rounds, "unstable", msg)
