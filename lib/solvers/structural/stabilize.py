"""Stabilization of a level's grid (Steiner et al. 2016, §5, "Stabilization", Fig. 2c–d).

Every slab that contains an unstable element (the slab itself, a beam on its sides or a
column on its boundary) gets a variable real column at its centre, with real beams along
both principal directions to the first wall beam; the grid is rebuilt, analysed again, and
the step repeated until nothing is unstable.

Choices the paper leaves open:

- A column whose beams would land on a door or window moves along the slab to the nearer
  jamb (see :func:`landing_centre`): a column in an opening is no solution.
- A slab whose shorter side is below ``min_slab_m`` (2 m) is not split again: its halves would
  be under a metre, a forest of columns no one would build (the architectural distance rule
  of §3.2 is 0.8 m; the look-alikes A–D never split a slab under 2 m).
- Rounds go on while they lower the level's *overload* (:func:`overload`: first the spans
  over 8 m, then the sum of every overloaded element's load over its capacity, less one) at
  least every second round, and
  only while the level has at most ``max_added_columns`` real columns more than its initial
  grid (one per 6 m² of floor by default); an unstable result is the grid of least overload
  met, the initial one when no round lowered it. Columns that do not take load off the unstable elements (a wall that
  already carries more from the floor above than it can bear, a column too weak for any
  share) are not progress, and are not added.
- When no round helps, no slab can be split, or the budget is reached, the step stops and
  the result names the elements that stay unstable (:func:`limits` says what capacity they
  would need), instead of adding columns for ever.
- The rounds are greedy, and a greedy answer is no proof that nothing works: on a 7.5 × 6 m
  storey whose walls bear 15 kN/m they ran past the budget of 7 columns, where a hand design
  of four columns at thirds with beams along its lines passes the check. So before a level
  is called impossible, :func:`search_bay_grids` tries what an engineer tries first: regular
  grids of n_x × n_y bays (no bay under 1.5 m) of real columns where the lines cross and real
  beams along them to the walls, over the whole floor, over its unstable slabs only, and in
  each unstable slab on its own, fewest columns first, within the same budget; a slab that
  lines cross in one direction only gets beams from wall to wall and no column (the loads go
  to the wall columns at their ends, eq. 7). The optimizer (``optimize.optimize_level``)
  merges and lays out the best of them beside the rounds' grid and keeps the one that adds
  fewest real columns, then real beams, then wall columns.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Optional

import numpy as np

from lib.model import Materials

from .grid import EAST, NORTH, SOUTH, WEST, Blockers, Grid, GridSpec, build_grid, columns_in_openings, ray
from .loads import LevelAnalysis, LineIndex, analyze_grid, inherited_beam_loads
from .metrics import added_elements

_EPS = 1e-6


@dataclass(frozen=True)
class StabilizeResult:
    grid: Grid
    analysis: LevelAnalysis
    extra_segments: tuple
    rounds: int
    status: str            # "stable", "unstable"
    message: str
    stopped: str = ""      # why an unstable result stopped: "no progress", "budget", "no slab", …
    # (rounds counts the rounds of the grid returned)
    rounds_tried: int = 0  # rounds built and analysed, kept or not
    max_added_columns: int = 0
    origin: str = "rounds"  # "rounds" (§5's greedy rounds) or "bays n_x × n_y …" (a bay grid)


def overload(grid: Grid, analysis: LevelAnalysis, max_span_m: float = 8.0) -> tuple[float, float]:
    """How far a grid is from stable: (span excess, load excess), compared in that order.

    The span excess sums, over real beams and slabs longer than ``max_span_m``, their span over
    the limit less one: only a support fixes those, and a split is progress whatever it does to
    the loads. The load excess sums ω/Ω − 1 over the overloaded columns and wall beams (a wall
    beam marked infeasible only because a wall column on it is counts through that column):
    those a stronger material could also fix.
    """
    span = load = 0.0
    for w, cap, ok in zip(analysis.column_load_kN, analysis.column_capacity_kN, analysis.column_feasible):
        if not ok:
            load += w / cap - 1.0 if cap > 0 else 1.0
    for b, w, cap, ok in zip(grid.beams, analysis.beam_load_kN, analysis.beam_capacity_kN, analysis.beam_feasible):
        if ok:
            continue
        if cap is None:
            span += max(b.length_m / max_span_m - 1.0, 1e-3)
        elif w > cap * (1 + 1e-9) + 1e-9:
            load += w / cap - 1.0 if cap > 0 else 1.0
    for sl, ok in zip(grid.slabs, analysis.slab_feasible):
        if not ok:
            x0, y0, x1, y1 = sl.rect
            span += max(min(x1 - x0, y1 - y0) / max_span_m - 1.0, 1e-3)
    return span, load


def _lower(a: tuple, b: tuple) -> bool:
    """Whether overload ``a`` is below ``b`` (by more than rounding)."""
    if a[0] < b[0] - 1e-9:
        return True
    return abs(a[0] - b[0]) <= 1e-9 and a[1] < b[1] - 1e-9


def limits(grid: Grid, analysis: LevelAnalysis, materials: Materials, max_span_m: float = 8.0) -> list[dict]:
    """The infeasible elements of a grid and the capacity each would need.

    Returns
    -------
    list of dict
        ``{"level", "id", "element", "load_kN", "capacity_kN", "quantity", "needed", "unit"}``:
        ``element`` is ``"wall"``, ``"column"``, ``"wall column"``, ``"beam"`` or ``"slab"``;
        ``quantity`` the material constant that would make it carry its load —
        ``C_wall_kN_m2`` (ω/(l·T_wall), eq. 6), ``C_col_kN`` (ω, §4.5), ``C_concentrate_kN_m2``
        (ω/(β·A_b), eq. 7) — with ``needed`` in ``unit``; for a span over 8 m (no material
        helps, only a support) ``quantity`` is ``"span_m"`` and ``needed`` the limit. A wall
        also gives ``length_m`` and ``from_above_kN``, the part of its load the walls of the
        floor above bring (which no column on this floor can take off).
    """
    T = materials.wall_thickness_m
    out = []
    above = inherited_beam_loads(grid) if grid.inherited_forces else np.zeros(len(grid.beams))
    for c, w, cap, ok, beta in zip(grid.columns, analysis.column_load_kN, analysis.column_capacity_kN,
                                   analysis.column_feasible, analysis.column_beta):
        if ok:
            continue
        if c.is_wall:
            need = w / ((beta or 1.0) * T * T)
            out.append(dict(id=c.id, element="wall column", load_kN=w, capacity_kN=cap,
                            quantity="C_concentrate_kN_m2", needed=need, unit="kN/m²"))
        else:
            out.append(dict(id=c.id, element="column", load_kN=w, capacity_kN=cap, quantity="C_col_kN",
                            needed=w, unit="kN"))
    for k, (b, w, cap, ok) in enumerate(zip(grid.beams, analysis.beam_load_kN, analysis.beam_capacity_kN,
                                            analysis.beam_feasible)):
        if ok:
            continue
        if cap is None:
            out.append(dict(id=b.id, element="beam", load_kN=w, capacity_kN=None, quantity="span_m",
                            needed=max_span_m, unit="m", span_m=b.length_m))
        elif w > cap * (1 + 1e-9) + 1e-9:
            out.append(dict(id=b.id, element="wall", load_kN=w, capacity_kN=cap, quantity="C_wall_kN_m2",
                            needed=w / (b.length_m * T), unit="kN/m²", from_above_kN=float(above[k]),
                            length_m=b.length_m))
    for sl, ok in zip(grid.slabs, analysis.slab_feasible):
        if not ok:
            x0, y0, x1, y1 = sl.rect
            out.append(dict(id=sl.id, element="slab", load_kN=None, capacity_kN=None, quantity="span_m",
                            needed=max_span_m, unit="m", span_m=min(x1 - x0, y1 - y0),
                            size_m=(x1 - x0, y1 - y0)))
    for item in out:
        item["level"] = grid.level_index
    return out


def unstable_slabs(grid: Grid, analysis: LevelAnalysis, min_slab_m: float = 0.8) -> list[int]:
    """Indices of the (splittable) slabs that contain an unstable element."""
    index = LineIndex(grid)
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


def landing_centre(rect, blockers: Blockers) -> tuple[float, float]:
    """The slab's centre, moved off any opening its beams would land on.

    A beam ending on a lintel would make a column stand in the door or window; the column
    moves instead, parallel to the opening, onto the nearer jamb's line (if that stays inside
    the slab), so that its beam lands on the wall beside the opening.
    """
    x0, y0, x1, y1 = rect
    x, y = (x0 + x1) / 2.0, (y0 + y1) / 2.0
    for dirs, axis in (((NORTH, SOUTH), 0), ((EAST, WEST), 1)):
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


def _ids(items) -> str:
    ids = [it["id"] for it in items]
    if len(ids) <= 4:
        return ", ".join(ids[:-1]) + (" and " if len(ids) > 1 else "") + ids[-1]
    return f"{', '.join(ids[:3])} and {len(ids) - 3} more"


def _g(v: float) -> str:
    return f"{v:.3g}" if abs(v) < 1000 else f"{v:.0f}"


def describe_limits(items, materials: Materials, C_col_kN: Optional[float] = None) -> list[str]:
    """Plain sentences for the infeasible elements of :func:`limits`, one per kind.

    Examples
    --------
    >>> describe_limits([dict(id="s0", element="slab", span_m=9.0, size_m=(12.0, 9.0))], Materials())
    ['slab s0 (12 × 9 m) spans 9 m between its supports, more than the 8 m a 25 cm slab carries (§4.2)']
    """
    T = materials.wall_thickness_m
    C_col = materials.C_col_kN if C_col_kN is None else C_col_kN
    by: dict = {}
    for it in items:
        by.setdefault(it["element"], []).append(it)
    out = []
    if "wall" in by:
        its = by["wall"]
        worst = max(its, key=lambda it: it["needed"])
        q = worst["needed"] * T
        text = (f"{'wall' if len(its) == 1 else 'walls'} {_ids(its)} {'carries' if len(its) == 1 else 'carry'} up to {_g(q)} kN/m, more than the "
                f"{_g(T * materials.C_wall_kN_m2)} kN/m a wall bears (C_wall {_g(materials.C_wall_kN_m2)} kN/m² × "
                f"{_g(T)} m, eq. 6)")
        up = worst.get("from_above_kN", 0.0) * q / worst["load_kN"] if worst["load_kN"] else 0.0
        if up > 1e-6:
            text += f", {_g(up)} kN/m of it from the walls above, which no column on this floor takes off"
        out.append(text)
    if "column" in by:
        its = by["column"]
        out.append(f"{'column' if len(its) == 1 else 'columns'} {_ids(its)} {'carries' if len(its) == 1 else 'carry'} up to "
                   f"{_g(max(it['load_kN'] for it in its))} kN, more than C_col {_g(C_col)} kN")
    if "wall column" in by:
        its = by["wall column"]
        worst = max(its, key=lambda it: it["load_kN"] / it["capacity_kN"])
        out.append(f"{'wall column' if len(its) == 1 else 'wall columns'} {_ids(its)} {'takes' if len(its) == 1 else 'take'} up to "
                   f"{_g(worst['load_kN'])} kN from beams where the wall bears {_g(worst['capacity_kN'])} kN "
                   f"(C_concentrate {_g(materials.C_concentrate_kN_m2)} kN/m², eq. 7)")
    if "beam" in by:
        its = by["beam"]
        out.append(f"{'beam' if len(its) == 1 else 'beams'} {_ids(its)} {'spans' if len(its) == 1 else 'span'} up to "
                   f"{_g(max(it['span_m'] for it in its))} m, more than the 8 m a real beam may span (§4.2)")
    if "slab" in by:
        its = by["slab"]
        if len(its) == 1:
            w, h = its[0]["size_m"]
            out.append(f"slab {its[0]['id']} ({_g(w)} × {_g(h)} m) spans {_g(its[0]['span_m'])} m between its "
                       "supports, more than the 8 m a 25 cm slab carries (§4.2)")
        else:
            out.append(f"slabs {_ids(its)} span up to {_g(max(it['span_m'] for it in its))} m between their "
                       "supports, more than the 8 m a 25 cm slab carries (§4.2)")
    return out


def stabilize_grid(spec: GridSpec, grid: Grid, materials: Materials, C_col_kN: Optional[float] = None,
                   extra_segments=(), max_rounds: int = 12, min_slab_m: float = 2.0,
                   cancel=None, deadline: float = math.inf,
                   max_added_columns: Optional[int] = None) -> StabilizeResult:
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
    max_added_columns : int, optional
        Most real columns the rounds may add (default: one per 6 m² of slab).

    Returns
    -------
    StabilizeResult
        ``status`` "stable", or "unstable" with the grid of least overload found (the initial
        grid when no round lowered it) and ``stopped`` saying why.
    """
    extra = list(extra_segments)
    analysis = analyze_grid(grid, materials, C_col_kN)
    if max_added_columns is None:
        max_added_columns = default_budget(grid)
    n_real0 = sum(not c.is_wall for c in grid.columns)
    best_over = overload(grid, analysis)
    rounds = idle = 0
    patience = 2
    best = (grid, analysis, tuple(extra), 0)
    stopped = "rounds"
    while not analysis.feasible and rounds < max_rounds:
        if cancel is not None and cancel.is_set():
            stopped = "cancelled"
            break
        if time.perf_counter() > deadline:
            stopped = "time limit"
            break
        slabs = unstable_slabs(grid, analysis, min_slab_m)
        if not slabs:
            stopped = "no slab"
            break
        blockers = Blockers(list(spec.segments) + extra)
        new = []
        for k in slabs:
            x, y = landing_centre(grid.slabs[k].rect, blockers)
            for d in (EAST, NORTH, WEST, SOUTH):
                r = ray(x, y, d, blockers, "stabilize")
                if r is not None:
                    new.append(r)
        if not new:
            stopped = "no slab"
            break
        trial = build_grid(spec, extra + new)
        if sum(not c.is_wall for c in trial.columns) - n_real0 > max_added_columns:
            stopped = "budget"
            break
        trial_analysis = analyze_grid(trial, materials, C_col_kN)
        over = overload(trial, trial_analysis)
        extra += new
        grid, analysis = trial, trial_analysis
        rounds += 1
        if _lower(over, best_over) or analysis.feasible:
            best_over, best, idle = over, (grid, analysis, tuple(extra), rounds), 0
        else:
            # a round may trade one excess for another (a split slab leaves a long beam that
            # the next round splits): give it one more round before calling it no progress
            idle += 1
            if idle >= patience:
                stopped = "no progress"
                break
    if analysis.feasible:
        return StabilizeResult(grid, analysis, tuple(extra), rounds, "stable", "stable", rounds_tried=rounds,
                               max_added_columns=max_added_columns)
    tried = rounds + (stopped == "budget")          # the round over the budget was built, then refused
    grid, analysis, extra, rounds = best
    extra = list(extra)
    if rounds == 0 and stopped == "budget":
        stopped = "no progress"      # no round lowered the overload before the budget ran out
    bad = [c.id for c, ok in zip(grid.columns, analysis.column_feasible) if not ok]
    bad += [b.id for b, ok in zip(grid.beams, analysis.beam_feasible) if not ok]
    bad += [s.id for s, ok in zip(grid.slabs, analysis.slab_feasible) if not ok]
    why = {"no progress": "more columns would not take load off them",
           "budget": f"it would take more than {max_added_columns} added columns",
           "no slab": "no slab next to them can be split again",
           "rounds": f"{rounds} rounds of added columns did not reach it",
           "time limit": "the time limit was reached", "cancelled": "cancelled"}[stopped]
    msg = (f"no stable grid ({why}); still unstable: "
           f"{', '.join(bad[:8])}{' …' if len(bad) > 8 else ''}")
    return StabilizeResult(grid, analysis, tuple(extra), rounds, "unstable", msg, stopped, tried, max_added_columns)


# ---------------------------------------------------------------------------------------
# regular bay grids: what an engineer tries before calling a plan impossible
# ---------------------------------------------------------------------------------------
def default_budget(grid: Grid) -> int:
    """Most real columns a level's stabilization may add: one per 6 m² of slab, at least 4."""
    area = sum(s.area_m2 for s in grid.slabs if not s.is_void)
    return max(4, int(area / 6.0))


def added_cost(initial: Grid, grid: Grid) -> tuple[int, int, int]:
    """(real columns, real beams, wall columns) ``grid`` adds to ``initial``: fewer is better,
    in that order (Table 1's RC, RB, WC; the order of the global search)."""
    a = added_elements(initial, grid)
    return a["real_columns"], a["real_beams"], a["wall_columns"]


def _lines_in(lo: float, hi: float, values, gap: float) -> list[float]:
    return [v for v in values if lo + gap - _EPS <= v <= hi - gap + _EPS]


def bay_grid_segments(spec: GridSpec, grid: Grid, nx: int, ny: int, slabs, local: bool,
                      min_gap_m: float = 0.8) -> list:
    """Real beams of a regular grid of ``nx`` × ``ny`` bays, with real columns where they cross.

    ``local``: each slab of ``slabs`` (indices into ``grid.slabs``) is divided into ``nx`` ×
    ``ny`` equal bays of its own; otherwise the lines divide the level's bounding box into
    ``nx`` × ``ny`` equal bays and run through the slabs of ``slabs`` they cross. A line closer
    than ``min_gap_m`` (the architectural distance of §3.2) to a slab's side is left out there.
    Beams run from each crossing to the first wall, as §5's stabilization beams do; a slab
    crossed by lines of one direction only gets beams from wall to wall and no column. A beam
    that would end on a door or window is left out with its column.
    """
    return _bay_grid(spec, grid, nx, ny, slabs, local, min_gap_m, Blockers(list(spec.segments)))[0]


def _bay_grid(spec: GridSpec, grid: Grid, nx: int, ny: int, slabs, local: bool, min_gap_m: float,
              blockers, max_crossings: float = math.inf):
    """(segments, number of crossings off the walls: the real columns the grid adds at least);
    no segments when the crossings are more than ``max_crossings``."""
    live = [grid.slabs[k] for k in slabs if not grid.slabs[k].is_void]
    if not live:
        return [], 0
    bx0 = min(r[0] for r in spec.envelope_rects)
    by0 = min(r[1] for r in spec.envelope_rects)
    bx1 = max(r[2] for r in spec.envelope_rects)
    by1 = max(r[3] for r in spec.envelope_rects)
    gx = [bx0 + (bx1 - bx0) * i / nx for i in range(1, nx)]
    gy = [by0 + (by1 - by0) * j / ny for j in range(1, ny)]
    out = []
    crossings = 0
    plan = []
    for sl in live:
        x0, y0, x1, y1 = sl.rect
        if local:
            xs = [x0 + (x1 - x0) * i / nx for i in range(1, nx)] if (x1 - x0) / nx >= min_gap_m - _EPS else []
            ys = [y0 + (y1 - y0) * j / ny for j in range(1, ny)] if (y1 - y0) / ny >= min_gap_m - _EPS else []
        else:
            xs, ys = _lines_in(x0, x1, gx, min_gap_m), _lines_in(y0, y1, gy, min_gap_m)
        if xs and ys:
            points = [((x, y), (EAST, NORTH, WEST, SOUTH)) for x in xs for y in ys]
        else:
            points = [((x, (y0 + y1) / 2.0), (NORTH, SOUTH)) for x in xs]
            points += [(((x0 + x1) / 2.0, y), (EAST, WEST)) for y in ys]
        plan.append(points)
    if sum(len(dirs) == 4 for points in plan for _, dirs in points) > max_crossings:
        return [], sum(len(dirs) == 4 for points in plan for _, dirs in points)
    for points in plan:
        for (x, y), dirs in points:
            if any(blockers.lands_on_opening(x, y, d) is not None for d in dirs):
                continue
            rays = [ray(x, y, d, blockers, "stabilize") for d in dirs]
            out.extend(r for r in rays if r is not None)
            crossings += len(dirs) == 4
    return out, crossings


@dataclass(frozen=True)
class BaySearch:
    """Stable bay grids found (fewest added elements first) and how many grids were tried."""

    results: tuple[StabilizeResult, ...]
    tried: int
    max_added_columns: int
    stopped: str = "done"     # "done", "time limit", "cancelled"


def search_bay_grids(spec: GridSpec, grid: Grid, materials: Materials, C_col_kN: Optional[float] = None,
                     max_added_columns: Optional[int] = None, min_bay_m: float = 1.5, keep: int = 3,
                     cancel=None, deadline: float = math.inf, max_grids: int = 120,
                     first: bool = False) -> BaySearch:
    """Regular bay grids of real columns and beams at every spacing the budget allows.

    The paper's rounds (§5) put one column in the middle of every unstable slab and repeat:
    greedy, they can run past the budget where a regular grid with fewer columns carries
    the floor (a 7.5 × 6 m room on weak walls: four columns at thirds, where the rounds
    stopped at seven). So, before a level is called impossible, every ``n_x`` × ``n_y`` grid
    of bays no narrower than ``min_bay_m`` is built (:func:`bay_grid_segments`) over the whole
    level and over the unstable slabs only, with the floor's lines and with each slab's own,
    fewest columns first, and analysed; a grid that adds more than ``max_added_columns`` real
    columns is not analysed (it is not counted as tried either).

    Returns
    -------
    BaySearch
        ``results``: up to ``keep`` stable grids, fewest added (RC, RB, WC) first, as
        :class:`StabilizeResult` with ``origin`` naming the grid; ``tried``: grids analysed.
        With ``first``, the search ends at the first stable grid (whether the level can be
        stabilized at all: the material bisection asks nothing more of its lowest level); it is
        the one a full search meets first, since the bound is the budget until one is found.
    """
    if max_added_columns is None:
        max_added_columns = default_budget(grid)
    analysis = analyze_grid(grid, materials, C_col_kN)
    n_real0 = sum(not c.is_wall for c in grid.columns)
    every = [k for k, sl in enumerate(grid.slabs) if not sl.is_void]
    bad = unstable_slabs(grid, analysis, min_bay_m) if not analysis.feasible else []
    bx0 = min(r[0] for r in spec.envelope_rects)
    by0 = min(r[1] for r in spec.envelope_rects)
    W = max(r[2] for r in spec.envelope_rects) - bx0
    H = max(r[3] for r in spec.envelope_rects) - by0
    sizes = [(nx, ny) for nx in range(1, max(1, int(W / min_bay_m + _EPS)) + 1)
             for ny in range(1, max(1, int(H / min_bay_m + _EPS)) + 1) if (nx, ny) != (1, 1)]
    sizes.sort(key=lambda n: ((n[0] - 1) * (n[1] - 1), n[0] + n[1], n))
    scopes = [("the floor", every, False)]
    if bad and set(bad) != set(every):
        scopes.append(("the unstable slabs", bad, False))
    if bad:
        scopes.append(("each unstable slab", bad, True))
    blockers = Blockers(list(spec.segments))
    found: list = []
    seen: set = set()
    tried = 0
    stopped = "done"
    for nx, ny in sizes:
        for name, slabs, local in scopes:
            if cancel is not None and cancel.is_set():
                stopped = "cancelled"
                break
            if time.perf_counter() > deadline:
                stopped = "time limit"
                break
            if tried >= max_grids:
                break
            # every crossing off the walls is a real column: past the budget, or past the real
            # columns of the ``keep``-th best grid found, a grid cannot be among those kept
            bound = max_added_columns if len(found) < keep else sorted(f[0] for f in found)[keep - 1][0]
            segs, crossings = _bay_grid(spec, grid, nx, ny, slabs, local, min(0.8, min_bay_m), blockers, bound)
            if not segs or crossings > bound:
                continue
            sig = tuple(sorted({(round(g.x0, 6), round(g.y0, 6), round(g.x1, 6), round(g.y1, 6)) for g in segs}))
            if sig in seen:
                continue
            seen.add(sig)
            trial = build_grid(spec, segs)
            if (sum(not c.is_wall for c in trial.columns) - n_real0 > max_added_columns
                    or len(trial.diagnostics) > len(grid.diagnostics)):
                continue
            if columns_in_openings(trial):
                continue
            tried += 1
            a = analyze_grid(trial, materials, C_col_kN)
            if a.feasible:
                origin = f"bays {nx} × {ny} over {name}"
                found.append((added_cost(grid, trial), tried, StabilizeResult(
                    trial, a, tuple(segs), 0, "stable", "stable", rounds_tried=0,
                    max_added_columns=max_added_columns, origin=origin)))
                if first:
                    break
        if stopped != "done" or tried >= max_grids or (first and found):
            break
    found.sort(key=lambda item: item[:2])
    return BaySearch(tuple(r for _, _, r in found[:keep]), tried, max_added_columns, stopped)
