"""The Precast pipeline and its interactions (Liu et al. 2013, §3, §5.1).

``generate_layout`` runs partition (§4) → proxy optimization (§5.2) → regeneration (§5.3)
→ casting (§6), and when the result still misses connections, §4's swap pass on the
regenerated layout followed by another optimization, regeneration and casting
(:func:`reconnect`). ``move_wall`` and ``swap_rooms`` apply one user interaction (§5.1) and run
the same optimization, regeneration and casting after it.

Choices the paper leaves open:

- **Wall move**: the swept rectangle ``α`` (segment length × offset) passes from one room to
  the other, and the two rooms' target areas follow it (``a'₁ = a₁ + α``, ``a'₂ = a₂ − α``),
  so the optimization keeps the user's intent instead of undoing it. Only interior
  segments move (the outer walls are the outline), and the swept strip must lie inside
  the room that shrinks.
- **Stairs** of a building with several storeys keep their walls (a move would misalign
  them with the other storeys) and cannot be swapped.
- **Minimum room**: a move is refused when the shrinking room would keep less than
  ``max(l_b)/10`` (the optimization's least extent) behind the moved wall, or an area
  below the square of that.
- **Swap**: the two rooms exchange their places; their target areas stay with them. A
  program connection the new layout misses is restored through a neighbouring room: the
  result lists, for every missing pair, the rooms whose doors or open walls join them.
- **Refusals** raise ``ValueError`` with a plain sentence; the caller keeps its layout.
"""
from __future__ import annotations

import threading
import time
from collections import deque
from dataclasses import dataclass, replace
from typing import Callable, Optional

import numpy as np

from lib.model import Program
from .casting import CastingResult, cast_layout
from .layout import (AreaError, Grid, WallSegment, area_error_mean_and_worst, area_errors, cells_to_rects,
                     connection_length_m, missing_adjacencies, wall_segments)
from lib.model.layout import Layout, PlacedRoom
from .partition import impossible_connections, initial_layout
from .proxy import ProxyResult, optimize_proxies
from .regenerate import RegenerationResult, regenerate


@dataclass(frozen=True)
class LayoutResult:
    """A layout after one pipeline run.

    ``layout`` is the final, cast layout; ``start`` the layout the optimization started from
    (the partition, or the layout right after the interaction); ``regeneration.steps`` are
    the stages of Fig. 4; ``routes`` maps each missing connection to the rooms joining it;
    ``impossible`` says, in plain sentences, which storeys' connections no layout can all
    meet (:func:`~lib.solvers.precast.partition.impossible_connections`).
    """

    layout: Layout
    start: Layout
    proxy: Optional[ProxyResult]
    regeneration: Optional[RegenerationResult]
    casting: Optional[CastingResult]
    missing_adjacencies: tuple[tuple[str, str], ...]
    routes: tuple[tuple[str, ...], ...]
    seconds: float
    status: str
    impossible: tuple[str, ...] = ()
    notes: tuple[str, ...] = ()

    @property
    def area_errors(self) -> tuple[AreaError, ...]:
        """Each room's area against its target scaled to the outline."""
        return area_errors(self.layout)

    def building(self, storey_height_m: float = 3.0):
        """The layout as a Building, with the casting's windows and entrance on the outline."""
        from .layout import layout_to_building
        ops = self.casting.openings_optimized if self.casting else ()
        return layout_to_building(self.layout, storey_height_m, openings=ops)

    def walls(self) -> list[WallSegment]:
        return [w for s in range(self.layout.program.storeys) for w in wall_segments(self.layout, s)]

    def to_dict(self) -> dict:
        """The ``layout`` verb's JSON (see the issue's contract), plus the program for re-use."""
        c = self.casting
        prog = self.layout.program
        mean_error, worst = area_error_mean_and_worst(self.area_errors)
        return {
            "rooms": [r.to_dict() for r in self.layout.rooms],
            "walls": [w.to_dict() for w in self.walls()],
            "missing_adjacencies": [list(p) for p in self.missing_adjacencies],
            "impossible": list(self.impossible),
            "routes": [list(r) for r in self.routes],
            "cuts_direct": c.cuts_direct if c else None,
            "cuts_optimized": c.cuts_optimized if c else None,
            "panels": {"widths_m": list(prog.panels_m), "counts": list(c.panels) if c else None,
                       "cut_panels": c.cuts_optimized if c else None,
                       "opening_panels": c.special_panels if c else None},
            "keep_outline": bool(c.keep_outline) if c else False,
            "outline_cuts": c.outline_cuts if c else None,
            "areas": [e.to_dict() for e in self.area_errors],
            "area_error_mean": round(mean_error, 4),
            "area_error_max": round(abs(worst.error), 4),
            "notes": list(self.notes),
            "cost": {"before": self.proxy.cost_before, "after": self.proxy.cost_after} if self.proxy else None,
            "status": self.status,
            "seconds": round(self.seconds, 4),
            "outline_m": list(self.layout.outline_m),
            "program": prog.to_dict(),
            "type": "precast-layout",
        }


def _routes(layout: Layout, missing) -> tuple[tuple[str, ...], ...]:
    """Shortest chains of touching rooms that restore each missing connection."""
    prog = layout.program
    need = prog.door_m[0] + prog.wall_thickness_m - 1e-6
    out = []
    for a, b in missing:
        s = layout.room(a).storey
        graph: dict[int, set] = {}
        for key, L in connection_length_m(layout, s).items():
            if L >= need:
                i, j = tuple(key)
                graph.setdefault(i, set()).add(j)
                graph.setdefault(j, set()).add(i)
        ia, ib = layout.index(a), layout.index(b)
        prev = {ia: None}
        q = deque([ia])
        while q:
            u = q.popleft()
            if u == ib:
                break
            for v in sorted(graph.get(u, ())):
                if v not in prev:
                    prev[v] = u
                    q.append(v)
        if ib in prev:
            path, u = [], ib
            while u is not None:
                path.append(layout.rooms[u].name)
                u = prev[u]
            out.append(tuple(reversed(path)))
        else:
            out.append((a, b))
    return tuple(out)


def _route_pairs(routes) -> set:
    return {frozenset((r[k], r[k + 1])) for r in routes if len(r) > 2 for k in range(len(r) - 1)}


def _cast_with_routes(layout: Layout, keep_outline: bool, time_limit_s: float, cancel, progress) -> CastingResult:
    """Cast with doors along the routes that restore lost connections (§5.1 (ii)).

    The wall traverse may itself take a connection away (a shared wall moved below a door's
    width), so the routes of the cast layout can pass rooms the routes before it did not: the
    layout is cast again with doors on those too (at most twice more), so that every route
    the result names has its doors.
    """
    t0 = time.perf_counter()
    pairs = _route_pairs(_routes(layout, missing_adjacencies(layout)))
    casting = None
    for _ in range(3):
        remaining = max(0.1, time_limit_s - (time.perf_counter() - t0))
        casting = cast_layout(layout, keep_outline=keep_outline, time_limit_s=remaining,
                              extra_doors=tuple(tuple(sorted(p)) for p in sorted(pairs, key=sorted)),
                              cancel=cancel, progress=progress)
        final = casting.layout
        need = _route_pairs(_routes(final, missing_adjacencies(final)))
        doors = {frozenset(op.rooms) for op in casting.openings_optimized if op.kind == "door"}
        if need <= doors or need <= pairs or (cancel is not None and cancel.is_set()):
            break
        pairs |= need
    return casting


def run_pipeline(start: Layout, optimize: bool = True, cast: bool = True, time_limit_s: float = 10.0,
                 cancel: Optional[threading.Event] = None,
                 progress: Optional[Callable[[float, str], None]] = None, t0: Optional[float] = None,
                 keep_outline: bool = False) -> LayoutResult:
    """Optimize, regenerate and cast ``start`` (§5.2, §5.3, §6).

    ``keep_outline`` keeps the outer walls where they are during the casting (the paper lets
    the traverse move them); the casting then says how many cuts that costs.
    """
    t0 = time.perf_counter() if t0 is None else t0

    def sub(lo, hi):
        return (lambda f, m: progress(lo + (hi - lo) * f, m)) if progress else None

    proxy = regen = casting = None
    layout = start
    status = "ok"
    if optimize:
        proxy = optimize_proxies(start, time_limit_s=max(0.1, 0.7 * time_limit_s), cancel=cancel,
                                 progress=sub(0.0, 0.7))
        regen = regenerate(start, proxy.layout)
        layout = regen.layout
        if proxy.status in ("time_limit", "cancelled"):
            status = proxy.status
        if regen.status != "ok":
            status = regen.status
    if cast:
        remaining = max(0.1, time_limit_s - (time.perf_counter() - t0))
        casting = _cast_with_routes(layout, keep_outline, remaining, cancel, sub(0.7, 1.0))
        layout = casting.layout
    missing = tuple(missing_adjacencies(layout))
    impossible = impossible_connections(layout.program) if missing else ()
    return LayoutResult(layout, start, proxy, regen, casting, missing, _routes(layout, missing),
                        time.perf_counter() - t0, status, impossible, layout.program.kind_notes())


def cast_input(result: LayoutResult) -> Layout:
    """The layout a result's casting started from: the regenerated layout (§5.3), or the start
    when the run did not optimize. It holds the rooms' arrangement before §6 moved any wall."""
    return result.regeneration.layout if result.regeneration is not None else result.start


def fit_outline(layout: Layout, outline_m: tuple[float, float]) -> Layout:
    """The same arrangement of rooms on another outline: every x scaled by ``W'/W``, every y by ``H'/H``.

    Every room keeps its neighbours, its place and its share of each side (its rectangles are
    the old ones stretched), so the layout still tiles the outline. This is how an arrangement
    whose outer walls a casting moved (by at most 0.3 m a side, a few per cent) goes back onto
    the outline as drawn.

    Examples
    --------
    >>> from lib.model import Program, ProgramRoom
    >>> p = Program(rooms=(ProgramRoom("a", 6.0), ProgramRoom("b", 6.0)), outline_m=(4.0, 3.0))
    >>> lay = Layout(p, (4.2, 3.0), (PlacedRoom("a", "room", 0, ((0, 0, 2.1, 3),), 6.0),
    ...                              PlacedRoom("b", "room", 0, ((2.1, 0, 4.2, 3),), 6.0)))
    >>> [r.parts for r in fit_outline(lay, (4.0, 3.0)).rooms]
    [((0.0, 0.0, 2.0, 3.0),), ((2.0, 0.0, 4.0, 3.0),)]
    """
    W, H = layout.outline_m
    W1, H1 = float(outline_m[0]), float(outline_m[1])
    if not (np.isfinite(W1) and np.isfinite(H1) and W1 > 0 and H1 > 0):
        raise ValueError(f"expected an outline of two positive lengths in metres, got {outline_m!r}")
    if abs(W1 - W) <= 1e-9 and abs(H1 - H) <= 1e-9:
        return layout
    sx, sy = W1 / W, H1 / H
    # whole micrometres, so that rooms that shared a line still share it exactly
    rooms = tuple(replace(r, parts=tuple((round(x0 * sx, 6), round(y0 * sy, 6), round(x1 * sx, 6), round(y1 * sy, 6))
                                         for x0, y0, x1, y1 in r.parts)) for r in layout.rooms)
    return replace(layout, outline_m=(W1, H1), rooms=rooms)


def recast(result: LayoutResult, keep_outline: bool = False, outline_m: Optional[tuple[float, float]] = None,
           time_limit_s: float = 10.0, cancel: Optional[threading.Event] = None,
           progress: Optional[Callable[[float, str], None]] = None) -> LayoutResult:
    """Cast a result's arrangement again (§6), keeping the outline or letting the outer walls move.

    Nothing is laid out or optimized again: the rooms keep the arrangement of
    :func:`cast_input` (a moved wall, a swap, the room placement), and only the casting runs.
    With ``keep_outline``, the arrangement is first put back onto ``outline_m`` (the outline as
    drawn; default the program's) by :func:`fit_outline`, and the casting keeps the outer walls
    there. The result keeps the optimization and regeneration it came from, so casting it
    again without ``keep_outline`` gives back the layout it had.

    Parameters
    ----------
    result : LayoutResult
        The layout shown.
    keep_outline : bool
        Keep the outer walls on ``outline_m``.
    outline_m : (float, float), optional
        Width and depth (m) to keep; the program's outline when None.
    time_limit_s, cancel, progress
        As for :func:`run_pipeline`.
    """
    t0 = time.perf_counter()
    layout = cast_input(result)
    if keep_outline:
        layout = fit_outline(layout, tuple(outline_m or layout.program.outline_m))
    casting = _cast_with_routes(layout, keep_outline, time_limit_s, cancel, progress)
    final = casting.layout
    missing = tuple(missing_adjacencies(final))
    impossible = impossible_connections(final.program) if missing else ()
    status = casting.status if casting.status in ("time_limit", "cancelled") else result.status
    return replace(result, layout=final, casting=casting, missing_adjacencies=missing,
                   routes=_routes(final, missing), impossible=impossible, status=status,
                   seconds=time.perf_counter() - t0)


def generate_layout(program: Program, optimize: bool = True, cast: bool = True, time_limit_s: float = 10.0,
                    cancel: Optional[threading.Event] = None,
                    progress: Optional[Callable[[float, str], None]] = None, keep_outline: bool = False) -> LayoutResult:
    """A layout for a program: partition, optimization, regeneration, casting.

    Parameters
    ----------
    program : Program
        Rooms (areas in m²), connections, outline (m), storeys, panel widths (m), weights λ.
    optimize, cast : bool
        Run the proxy optimization and regeneration / the casting.
    time_limit_s : float
        Wall-clock budget (s) for the whole run.
    cancel : threading.Event, optional
    progress : callable, optional
        ``progress(fraction, message)``.
    keep_outline : bool
        Keep the outer walls on the program's outline during the casting (cut panels along
        them instead); ``result.casting.outline_cuts`` says what that costs.

    Returns
    -------
    LayoutResult
        ``area_errors`` give each room's area against its target scaled to the outline;
        ``notes`` say how room kinds outside ``ROOM_KINDS`` were read.

    Raises
    ------
    DocumentError
        The program cannot be laid out (areas that do not fit, a graph in pieces).
    """
    t0 = time.perf_counter()
    if progress:
        progress(0.0, "partitioning the outline")
    start = initial_layout(program, time_limit_s=0.4 * time_limit_s)
    result = run_pipeline(start, optimize, cast, time_limit_s, cancel, progress, t0, keep_outline)
    if optimize and result.missing_adjacencies and not (cancel is not None and cancel.is_set()):
        result = reconnect(result, max(0.1, time_limit_s - (time.perf_counter() - t0)), cancel)
    return replace(result, seconds=time.perf_counter() - t0)


def reconnect(result: LayoutResult, time_limit_s: float = 10.0, cancel=None) -> LayoutResult:
    """The paper's swap pass (§4) after regeneration: when the regenerated layout misses
    connections, swap rooms of comparable area (their targets go with them) while that
    meets more of them, then optimize, regenerate and cast again; the result with fewer
    missing connections is kept.
    """
    from .partition import swap_to_connect
    layout = result.regeneration.layout if result.regeneration is not None else result.layout
    program = layout.program
    fixed = frozenset(r.name for r in program.rooms if r.kind == "stair") if program.storeys > 1 else frozenset()
    cand = layout
    for s in range(program.storeys):
        cand = swap_to_connect(cand, s, fixed)
    if len(missing_adjacencies(cand)) >= len(missing_adjacencies(layout)):
        return result
    keep = bool(result.casting is not None and result.casting.keep_outline)
    again = run_pipeline(cand, True, result.casting is not None, time_limit_s, cancel, keep_outline=keep)
    if len(again.missing_adjacencies) < len(result.missing_adjacencies):
        return replace(again, start=result.start)
    return result


def nearest_inner_wall(layout: Layout, storey: int, x_m: float, y_m: float,
                       tolerance_m: float = 0.3) -> Optional[WallSegment]:
    """The interior wall segment nearest a point within ``tolerance_m`` (m), or None."""
    best, dist = None, tolerance_m
    for w in wall_segments(layout, storey):
        if w.is_exterior:
            continue
        px = min(max(x_m, min(w.x0, w.x1)), max(w.x0, w.x1))
        py = min(max(y_m, min(w.y0, w.y1)), max(w.y0, w.y1))
        d = float(np.hypot(px - x_m, py - y_m))
        if d <= dist:
            best, dist = w, d
    return best


def find_segment(layout: Layout, storey: int, x_m: float, y_m: float, tolerance_m: float = 0.3) -> WallSegment:
    """The interior wall segment nearest a point (within ``tolerance_m``)."""
    if not 0 <= storey < layout.program.storeys:
        raise ValueError(f"storey {storey} does not exist (the layout has {layout.program.storeys})")
    best = nearest_inner_wall(layout, storey, x_m, y_m, tolerance_m)
    if best is None:
        raise ValueError(f"no inner wall within {tolerance_m:g} m of ({x_m:g}, {y_m:g}) on storey {storey}")
    return best


def apply_wall_move(layout: Layout, segment: WallSegment, offset_m: float) -> Layout:
    """Move one interior wall segment along its normal by ``offset_m`` (m, + is north/east).

    The swept strip changes hands between the two rooms and their targets follow it, so
    ``area(left) + area(right)`` is unchanged and each changes by exactly the swept area.

    Raises
    ------
    ValueError
        An outer wall, a strip that leaves the shrinking room, or a room shrunk below the
        minimum (module notes).
    """
    if not np.isfinite(offset_m) or offset_m == 0:
        raise ValueError(f"expected a non-zero wall offset in metres, got {offset_m!r}")
    if segment.is_exterior:
        raise ValueError("outer walls follow the outline; change the outline instead")
    s = segment.storey
    horiz = segment.is_horizontal
    c = segment.y0 if horiz else segment.x0
    a0, a1 = (min(segment.x0, segment.x1), max(segment.x0, segment.x1)) if horiz else \
        (min(segment.y0, segment.y1), max(segment.y0, segment.y1))
    gain, lose = (segment.left, segment.right) if offset_m > 0 else (segment.right, segment.left)
    if layout.program.storeys > 1 and "stair" in (layout.rooms[gain].kind, layout.rooms[lose].kind):
        raise ValueError("the stair sits at one place on every storey; its walls cannot move")
    lo, hi = sorted((c, c + offset_m))
    if horiz:
        g = Grid.of(layout, s, extra_xs=(a0, a1), extra_ys=(lo, hi))
    else:
        g = Grid.of(layout, s, extra_xs=(lo, hi), extra_ys=(a0, a1))
    cx = 0.5 * (g.xs[:-1] + g.xs[1:])
    cy = 0.5 * (g.ys[:-1] + g.ys[1:])
    if horiz:
        strip = np.outer((cx > a0) & (cx < a1), (cy > lo) & (cy < hi))
    else:
        strip = np.outer((cx > lo) & (cx < hi), (cy > a0) & (cy < a1))
    names = [r.name for r in layout.rooms]
    if not strip.any() or not (g.labels[strip] == lose).all():
        raise ValueError(f"moving the wall by {offset_m:g} m would cross into other rooms than "
                         f"{names[lose]!r}; move it by less")
    labels = g.labels.copy()
    labels[strip] = gain
    W, H = layout.outline_m
    least = max(W, H) / 10.0
    swept = abs(offset_m) * (a1 - a0)
    lose_room = layout.rooms[lose]
    remaining = lose_room.area_m2 - swept
    # depth the shrinking room keeps behind the new wall, along the normal, over the span
    depth = _depth_behind(labels, g, lose, horiz, c + offset_m, a0, a1, offset_m > 0)
    if remaining < least ** 2 - 1e-9 or depth < least - 1e-9:
        kept = (f"{max(depth, 0.0):.2f} m deep behind the wall" if depth < least - 1e-9
                else f"{max(remaining, 0.0):.2f} m²")
        raise ValueError(f"the move would shrink {names[lose]!r} below the minimum: it would keep {kept}, and a "
                         f"room keeps at least {least:.2f} m (a tenth of the outline's longer side) and "
                         f"{least ** 2:.2f} m²; move the wall the other way or by less")
    rooms = list(layout.rooms)
    for idx, delta in ((gain, swept), (lose, -swept)):
        r = rooms[idx]
        rooms[idx] = PlacedRoom(r.name, r.kind, r.storey, cells_to_rects(labels == idx, g.xs, g.ys),
                                r.target_m2 + delta)
    return layout.with_rooms(rooms)


def _depth_behind(labels, g: Grid, room: int, horiz: bool, wall: float, a0: float, a1: float, forward: bool) -> float:
    cx = 0.5 * (g.xs[:-1] + g.xs[1:])
    cy = 0.5 * (g.ys[:-1] + g.ys[1:])
    along, across = (cx, cy) if horiz else (cy, cx)
    edges = g.ys if horiz else g.xs
    depth = np.inf
    for k in np.nonzero((along > a0) & (along < a1))[0]:
        col = labels[k, :] if horiz else labels[:, k]
        order = np.nonzero(across > wall)[0] if forward else np.nonzero(across < wall)[0][::-1]
        d = 0.0
        for m in order:
            if col[m] != room:
                break
            d += edges[m + 1] - edges[m]
        depth = min(depth, d)
    return float(depth)


def move_wall(layout: Layout, storey: int, x_m: float, y_m: float, offset_m: float, optimize: bool = True,
              cast: bool = True, time_limit_s: float = 10.0, cancel=None, progress=None,
              keep_outline: bool = False) -> LayoutResult:
    """Drag the inner wall nearest ``(x_m, y_m)`` by ``offset_m`` (m) and re-run the pipeline (§5.1 (i))."""
    t0 = time.perf_counter()
    seg = find_segment(layout, storey, x_m, y_m)
    moved = apply_wall_move(layout, seg, offset_m)
    return run_pipeline(moved, optimize, cast, time_limit_s, cancel, progress, t0, keep_outline)


def apply_swap(layout: Layout, a: str, b: str) -> Layout:
    """Exchange the places of rooms ``a`` and ``b`` (their target areas stay with them)."""
    try:
        ia, ib = layout.index(a), layout.index(b)
    except KeyError as e:
        raise ValueError(f"no room named {e.args[0]!r} in the layout") from None
    ra, rb = layout.rooms[ia], layout.rooms[ib]
    if ia == ib:
        raise ValueError("pick two different rooms to swap")
    if ra.storey != rb.storey:
        raise ValueError(f"{a!r} and {b!r} are on different storeys; only rooms of one storey can swap")
    if layout.program.storeys > 1 and "stair" in (ra.kind, rb.kind):
        raise ValueError("the stair sits at one place on every storey and cannot be swapped")
    rooms = list(layout.rooms)
    rooms[ia] = replace(ra, parts=rb.parts)
    rooms[ib] = replace(rb, parts=ra.parts)
    return layout.with_rooms(rooms)


def swap_rooms(layout: Layout, a: str, b: str, optimize: bool = True, cast: bool = True,
               time_limit_s: float = 10.0, cancel=None, progress=None, keep_outline: bool = False) -> LayoutResult:
    """Swap two rooms and re-run the pipeline (§5.1 (ii))."""
    t0 = time.perf_counter()
    return run_pipeline(apply_swap(layout, a, b), optimize, cast, time_limit_s, cancel, progress, t0, keep_outline)


def layout_variations(program: Program, count: int = 3, seed: int = 0, time_limit_s: float = 10.0,
                      cancel=None, progress=None, keep_outline: bool = False) -> list[LayoutResult]:
    """Several design variations of one program (Fig. 6): random swaps of comparable rooms.

    The first variation is the generated layout; each further one swaps a random pair of
    rooms of one storey whose areas are within a factor 1.6 and re-runs the pipeline.
    """
    rng = np.random.default_rng(seed)
    base = generate_layout(program, time_limit_s=time_limit_s / max(1, count), cancel=cancel, keep_outline=keep_outline)
    out = [base]
    tries = 0
    while len(out) < count and tries < 20 * count:
        tries += 1
        if cancel is not None and cancel.is_set():
            break
        s = int(rng.integers(program.storeys))
        idx = [i for i in base.start.storey_rooms(s)
               if not (program.storeys > 1 and base.start.rooms[i].kind == "stair")]
        if len(idx) < 2:
            continue
        i, j = rng.choice(idx, 2, replace=False)
        ri, rj = base.start.rooms[i], base.start.rooms[j]
        if min(ri.target_m2, rj.target_m2) * 1.6 < max(ri.target_m2, rj.target_m2):
            continue
        res = run_pipeline(apply_swap(base.start, ri.name, rj.name), time_limit_s=time_limit_s / max(1, count),
                           cancel=cancel, keep_outline=keep_outline)
        out.append(res)
        if progress:
            progress(len(out) / count, f"variation {len(out)} of {count}")
    return out
