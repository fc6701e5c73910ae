"""Architectural and structural rules and the iterative consistency check (Steiner et al. 2016, §3.2–3.3).

The rules run in the paper's order, elements that limit others first: boundary, projections
(and the common outline of all levels), rooms, stairs and voids, openings. A rule that is
broken either adjusts the plan (and names the adjusted elements) or, where no automatic fix
exists, returns a :class:`Violation`. After an adjustment the check repeats from the first
rule of that group, the earliest rule the fix can break, until a full pass changes nothing.

Architectural rules: parallel wall, void and stair segments more than 0.8 m apart (closer ones
snap together, the later element's side moving onto the earlier one; an element narrower
than 0.8 m is widened); stair width at most 1.5 m; stair panel lengths at a constant slope;
a void above every stair from the head-room a person needs. Structural rules: boundary
aspect ratio at most 4 and long edge at most 40 m; a room's long side under 8 m; projections
at least 0.2 m apart on the same wall, the same outline on every level, projection area under
0.15 of the floor, never across two boundary edges, never overlapping. Rooms never overlap
rooms, stairs never overlap stairs (reported: which one the user meant to move is unknown).

Choices the paper leaves open:

- The boundary is shortened (its east or north edge moves) when too long or too slender.
- A projection is trimmed to the part outside the boundary and attached to the boundary edge
  it protrudes from most; across a corner its extent along the edge is cut back to the edge.
  Too much projection area is fixed by shortening every projection's depth by one factor.
- The outline of ``reference_level`` (the one being edited, ground floor by default) is
  copied to every other level.
- A room's long side becomes 8 m minus the 0.05 m snap grid (the rule is "shorter than 8 m").
- Stairs rise at riser/tread = 0.175/0.28 m (Blondel's 2R + G = 0.63 m). Panel plan lengths
  are r·h/slope and (1 − r)·h/slope for a landing at ratio r of the storey height h; the
  landing must be at least as deep as the stair is wide. A stair that is too short is
  lengthened at its upper end, or moved back when that end would leave the envelope.
- Stair panel height: each flight must have 3 to 18 risers (EN 1991 practice); a landing
  ratio outside that is the user's choice and is reported, never changed.
- Head-room: 2.0 m clear above the pitch line under a 0.25 m ceiling. The void (on the level
  above, a hole in its floor) must cover the stair's plan from where the stair rises above
  h − 0.25 − 2.0. Missing, it is generated; present but too small, it is reported (void
  size), since enlarging it could cut into the plan above.
- An opening lies on a wall of its level: the envelope's outline or a room's side (the paper
  allows only the envelope; inner doors are what a plan from the Precast tool has). One
  that lies on no wall is reported, not deleted. An opening that runs past its wall after a
  change slides back along it, or is shortened when it is longer than the wall.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Optional

from lib.model import Building, DocumentError, Level, Projection, Void

_EPS = 1e-6


@dataclass(frozen=True)
class Violation:
    """A rule the plan breaks with no automatic fix."""

    rule: str
    element: str
    message: str

    def to_dict(self) -> dict:
        return {"rule": self.rule, "element": self.element, "message": self.message}


@dataclass(frozen=True)
class RuleParams:
    min_distance_m: float = 0.8
    max_stair_width_m: float = 1.5
    max_aspect: float = 4.0
    max_length_m: float = 40.0
    max_room_side_m: float = 8.0
    min_projection_gap_m: float = 0.2
    max_projection_ratio: float = 0.15
    riser_m: float = 0.175
    tread_m: float = 0.28
    headroom_m: float = 2.0
    ceiling_m: float = 0.25
    min_risers: int = 3
    max_risers: int = 18
    snap_m: float = 0.05

    @property
    def slope(self) -> float:
        return self.riser_m / self.tread_m


@dataclass(frozen=True)
class RulesResult:
    building: Building
    violations: tuple[Violation, ...]
    adjusted: tuple[str, ...]
    passes: int


def _rnd(v: float) -> float:
    return round(v, 6) + 0.0


def _set_level(b: Building, k: int, lv: Level) -> Building:
    return b.with_level(k, lv)


def _covers(level: Level, rect) -> bool:
    from shapely.geometry import box
    return level.envelope().buffer(_EPS, join_style=2).covers(box(*rect))


# --------------------------------------------------------------------------- boundary
def rule_boundary(b: Building, p: RuleParams, ref: int):
    lv = b.levels[ref]
    x0, y0, x1, y1 = lv.boundary
    w, d = x1 - x0, y1 - y0
    nw, nd = min(w, p.max_length_m), min(d, p.max_length_m)
    if nw > p.max_aspect * nd:
        nw = p.max_aspect * nd
    if nd > p.max_aspect * nw:
        nd = p.max_aspect * nw
    if abs(nw - w) < _EPS and abs(nd - d) < _EPS:
        return b, set(), []
    new = (x0, y0, _rnd(x0 + nw), _rnd(y0 + nd))
    return _set_level(b, ref, replace(lv, boundary=new)), {lv.id}, []


# --------------------------------------------------------------------------- projections
def _protrusions(r, bd):
    return {"north": r[3] - bd[3], "south": bd[1] - r[1], "east": r[2] - bd[2], "west": bd[0] - r[0]}


def rule_projection_shape(b: Building, p: RuleParams, ref: int):
    """Attach each projection to one boundary edge; never across two edges (or inside)."""
    lv = b.levels[ref]
    bd = lv.boundary
    out, adjusted, removed = [], set(), []
    for pr in lv.projections:
        x0, y0, x1, y1 = pr.rect
        pro = _protrusions(pr.rect, bd)
        side = max(pro, key=pro.get)
        if pro[side] <= _EPS:
            removed.append(pr.id)
            continue
        if side in ("north", "south"):
            x0, x1 = max(x0, bd[0]), min(x1, bd[2])
            y0, y1 = (bd[3], y1) if side == "north" else (y0, bd[1])
        else:
            y0, y1 = max(y0, bd[1]), min(y1, bd[3])
            x0, x1 = (bd[2], x1) if side == "east" else (x0, bd[0])
        if x1 - x0 <= _EPS or y1 - y0 <= _EPS:
            removed.append(pr.id)
            continue
        new = tuple(_rnd(v) for v in (x0, y0, x1, y1))
        if new != tuple(pr.rect):
            adjusted.add(pr.id)
        out.append(replace(pr, rect=new))
    if not adjusted and not removed:
        return b, set(), []
    b = _set_level(b, ref, replace(lv, projections=tuple(out)))
    for pid in removed:
        b = b.without_element(pid)
    return b, adjusted | set(removed), []


def _side_of(r, bd):
    pro = _protrusions(r, bd)
    return max(pro, key=pro.get)


def rule_projection_spacing(b: Building, p: RuleParams, ref: int):
    """Projections on the same wall never overlap and keep 0.2 m apart."""
    lv = b.levels[ref]
    bd = lv.boundary
    by_side: dict = {}
    for k, pr in enumerate(lv.projections):
        by_side.setdefault(_side_of(pr.rect, bd), []).append(k)
    rects = [list(pr.rect) for pr in lv.projections]
    adjusted, violations = set(), []
    for side, ks in by_side.items():
        axis = 0 if side in ("north", "south") else 1
        ks.sort(key=lambda k: rects[k][axis])
        for a, c in zip(ks, ks[1:]):
            need = rects[a][axis + 2] + p.min_projection_gap_m
            if rects[c][axis] < need - _EPS:
                if rects[c][axis + 2] - need < p.min_distance_m:
                    violations.append(Violation("projection_spacing", lv.projections[c].id,
                                                f"projection {lv.projections[c].id} overlaps or is closer than "
                                                f"{p.min_projection_gap_m:g} m to {lv.projections[a].id} and too "
                                                "narrow to move apart"))
                    continue
                rects[c][axis] = _rnd(need)
                adjusted.add(lv.projections[c].id)
    if not adjusted:
        return b, set(), violations
    prs = tuple(replace(pr, rect=tuple(r)) for pr, r in zip(lv.projections, rects))
    return _set_level(b, ref, replace(lv, projections=prs)), adjusted, violations


def rule_projection_area(b: Building, p: RuleParams, ref: int):
    """Projection area below 0.15 of the floor: shorten every projection's depth."""
    lv = b.levels[ref]
    bd = lv.boundary
    B = (bd[2] - bd[0]) * (bd[3] - bd[1])
    P = sum((r.rect[2] - r.rect[0]) * (r.rect[3] - r.rect[1]) for r in lv.projections)
    if P < p.max_projection_ratio * (B + P) - _EPS or P <= 0:
        return b, set(), []
    target = (p.max_projection_ratio - 0.005) * B / (1 - p.max_projection_ratio + 0.005)
    s = target / P
    prs = []
    for pr in lv.projections:
        x0, y0, x1, y1 = pr.rect
        side = _side_of(pr.rect, bd)
        step = p.snap_m

        def short(depth):
            return max(step, math.floor(depth * s / step) * step)
        if side == "north":
            y1 = y0 + short(y1 - y0)
        elif side == "south":
            y0 = y1 - short(y1 - y0)
        elif side == "east":
            x1 = x0 + short(x1 - x0)
        else:
            x0 = x1 - short(x1 - x0)
        prs.append(replace(pr, rect=tuple(_rnd(v) for v in (x0, y0, x1, y1))))
    return (_set_level(b, ref, replace(lv, projections=tuple(prs))), {pr.id for pr in lv.projections}, [])


def rule_same_outline(b: Building, p: RuleParams, ref: int):
    """Every level has the reference level's boundary and projections."""
    src = b.levels[ref]
    want = sorted(tuple(pr.rect) for pr in src.projections)
    adjusted = set()
    for k, lv in enumerate(b.levels):
        if k == ref:
            continue
        if tuple(lv.boundary) == tuple(src.boundary) and sorted(tuple(pr.rect) for pr in lv.projections) == want:
            continue
        prs = []
        mine = list(lv.projections)
        taken = b.ids()
        for j, spr in enumerate(src.projections):
            if j < len(mine):
                prs.append(replace(mine[j], rect=tuple(spr.rect)))
            else:
                n = 1
                while f"{lv.id}_P{n}" in taken:
                    n += 1
                taken.add(f"{lv.id}_P{n}")
                prs.append(Projection(f"{lv.id}_P{n}", tuple(spr.rect)))
        dropped = [pr.id for pr in mine[len(src.projections):]]
        b = _set_level(b, k, replace(lv, boundary=tuple(src.boundary), projections=tuple(prs) + tuple(
            pr for pr in mine[len(src.projections):])))
        for pid in dropped:
            b = b.without_element(pid)
        adjusted |= {lv.id} | {pr.id for pr in prs}
    return b, adjusted, []


# --------------------------------------------------------------------------- rooms
def _clip_to_envelope(level: Level, rect):
    from shapely.geometry import box
    env = level.envelope()
    inter = env.intersection(box(*rect))
    if inter.is_empty or inter.area <= _EPS:
        return None
    bx = inter.bounds
    if _covers(level, bx):
        return tuple(_rnd(v) for v in bx)
    bd = level.boundary
    r = (max(rect[0], bd[0]), max(rect[1], bd[1]), min(rect[2], bd[2]), min(rect[3], bd[3]))
    if r[2] - r[0] <= _EPS or r[3] - r[1] <= _EPS:
        return None
    return tuple(_rnd(v) for v in r)


def _rule_inside(kind: str, rule: str):
    def rule_fn(b: Building, p: RuleParams, ref: int):
        adjusted, violations = set(), []
        for k, lv in enumerate(b.levels):
            items = list(getattr(lv, kind))
            changed = False
            for j, el in enumerate(items):
                if _covers(lv, el.rect):
                    continue
                new = _clip_to_envelope(lv, el.rect)
                if new is None:
                    violations.append(Violation(rule, el.id, f"{kind[:-1]} {el.id} lies outside the building"))
                    continue
                items[j] = replace(el, rect=new)
                adjusted.add(el.id)
                changed = True
            if changed:
                b = _set_level(b, k, replace(lv, **{kind: tuple(items)}))
        return b, adjusted, violations
    rule_fn.__name__ = f"rule_{kind}_inside"
    return rule_fn


def rule_room_size(b: Building, p: RuleParams, ref: int):
    """A room's long side is shorter than 8 m.

    The far side moves in to 8 m less the snap grid, unless that leaves a strip narrower
    than the minimum distance to a parallel wall (the room spans between two walls 8 m or
    more apart): then no shortening helps and the room is reported.
    """
    limit = p.max_room_side_m - p.snap_m
    adjusted, violations = set(), []
    for k, lv in enumerate(b.levels):
        rooms = list(lv.rooms)
        changed = False
        sides = _sides(lv, ("boundary", "rooms"))
        for j, r in enumerate(rooms):
            x0, y0, x1, y1 = r.rect
            for axis in (0, 1):
                lo, hi = (x0, x1) if axis == 0 else (y0, y1)
                if hi - lo < p.max_room_side_m - _EPS:
                    continue
                new_hi = lo + limit
                a, c = (y0, y1) if axis == 0 else (x0, x1)
                line = "v" if axis == 0 else "h"
                blocked = any(t[4] == line and t[3] != r.id and 0 < t[5] - new_hi <= p.min_distance_m + _EPS
                              and min(c, t[7]) - max(a, t[6]) > _EPS for t in sides)
                if blocked:
                    violations.append(Violation("room_size", r.id, f"room {r.id} is {hi - lo:g} m long (rooms stay "
                                                f"under {p.max_room_side_m:g} m) and cannot be shortened without "
                                                "leaving a sliver: split it with a wall"))
                    continue
                if axis == 0:
                    x1 = new_hi
                else:
                    y1 = new_hi
            new = tuple(_rnd(v) for v in (x0, y0, x1, y1))
            if new != tuple(r.rect):
                rooms[j] = replace(r, rect=new)
                adjusted.add(r.id)
                changed = True
        if changed:
            b = _set_level(b, k, replace(lv, rooms=tuple(rooms)))
    return b, adjusted, violations


_ORDER = {"boundary": 0, "projections": 1, "rooms": 2, "stairs": 3, "voids": 4}


def _sides(level: Level, kinds):
    """(rank, kind, index, id, axis, coord, lo, hi, edge) of every side of the given elements."""
    out = []

    def add(rank, kind, j, eid, r):
        x0, y0, x1, y1 = r
        out.extend([(rank, kind, j, eid, "h", y0, x0, x1, 1), (rank, kind, j, eid, "h", y1, x0, x1, 3),
                    (rank, kind, j, eid, "v", x0, y0, y1, 0), (rank, kind, j, eid, "v", x1, y0, y1, 2)])
    if "boundary" in kinds:
        add(0, "boundary", 0, "boundary", level.boundary)
        for j, pr in enumerate(level.projections):
            add(1, "projections", j, pr.id, pr.rect)
    for kind in ("rooms", "stairs", "voids"):
        if kind in kinds:
            for j, el in enumerate(getattr(level, kind)):
                add(_ORDER[kind] * 100 + j, kind, j, el.id, el.rect)
    return out


def _rule_distance(movable: tuple[str, ...], rule: str):
    """Parallel segments closer than 0.8 m snap together; narrower elements are widened."""
    def rule_fn(b: Building, p: RuleParams, ref: int):
        adjusted, violations = set(), []
        d_min = p.min_distance_m
        for k in range(len(b.levels)):
            for _ in range(200):
                lv = b.levels[k]
                sides = _sides(lv, ("boundary", "rooms", "stairs", "voids"))
                move = None
                for s in sides:
                    if s[1] not in movable:
                        continue
                    rank, kind, j, eid, axis, c, lo, hi, edge = s
                    near, aligned = [], False
                    for t in sides:
                        if t[0] >= rank or t[4] != axis or t[3] == eid:
                            continue
                        if min(hi, t[7]) - max(lo, t[6]) <= _EPS:
                            continue
                        dist = abs(t[5] - c)
                        if dist <= _EPS:
                            aligned = True
                        elif dist <= d_min - _EPS:
                            near.append((dist, t[5], t[3]))
                    if not near:
                        continue
                    if aligned:
                        # on one wall and too close to another: no snap satisfies both
                        _, _, other = min(near)
                        v = Violation(rule, eid, f"a side of {kind[:-1]} {eid} is less than {d_min:g} m "
                                      f"from a wall of {other}, and snapping it would leave the wall it is on")
                        if v not in violations:
                            violations.append(v)
                        continue
                    move = (kind, j, edge, min(near)[1])
                    break
                if move is None:
                    break
                kind, j, edge, target = move
                el = getattr(lv, kind)[j]
                r = list(el.rect)
                r[edge] = target
                if kind == "stairs":
                    across = 0 if el.direction in ("+y", "-y") else 1
                    if edge % 2 == across and (r[across + 2] - r[across]) > p.max_stair_width_m + _EPS:
                        # snapping would make the stair too wide: leave a usable gap instead
                        away = d_min + p.snap_m
                        r[edge] = target - away if edge >= 2 else target + away
                if r[2] - r[0] <= _EPS or r[3] - r[1] <= _EPS:
                    violations.append(Violation(rule, el.id, f"{kind[:-1]} {el.id} is squeezed below "
                                                f"{d_min:g} m between parallel walls"))
                    break
                items = list(getattr(lv, kind))
                items[j] = replace(el, rect=tuple(_rnd(v) for v in r))
                b = _set_level(b, k, replace(lv, **{kind: tuple(items)}))
                adjusted.add(el.id)
            # elements narrower than the minimum distance are widened
            lv = b.levels[k]
            for kind in movable:
                items = list(getattr(lv, kind))
                changed = False
                for j, el in enumerate(items):
                    x0, y0, x1, y1 = el.rect
                    if x1 - x0 <= d_min + _EPS:
                        x1 = x0 + d_min + p.snap_m
                    if y1 - y0 <= d_min + _EPS:
                        y1 = y0 + d_min + p.snap_m
                    new = tuple(_rnd(v) for v in (x0, y0, x1, y1))
                    if new != tuple(el.rect):
                        items[j] = replace(el, rect=new)
                        adjusted.add(el.id)
                        changed = True
                if changed:
                    lv = replace(lv, **{kind: tuple(items)})
                    b = _set_level(b, k, lv)
        return b, adjusted, violations
    rule_fn.__name__ = f"rule_{rule}"
    return rule_fn


def _rule_overlap(kind: str, rule: str):
    """Elements of one kind never overlap (two rooms, two stairs): reported, not guessed at."""
    def rule_fn(b: Building, p: RuleParams, ref: int):
        violations = []
        for lv in b.levels:
            items = getattr(lv, kind)
            for i, e in enumerate(items):
                for f in items[i + 1:]:
                    w = min(e.rect[2], f.rect[2]) - max(e.rect[0], f.rect[0])
                    h = min(e.rect[3], f.rect[3]) - max(e.rect[1], f.rect[1])
                    if w > _EPS and h > _EPS:
                        violations.append(Violation(rule, f.id, f"{kind[:-1]} {f.id} overlaps {e.id} by "
                                                    f"{w:.2f} m × {h:.2f} m"))
        return b, set(), violations
    rule_fn.__name__ = f"rule_{rule}"
    return rule_fn


# --------------------------------------------------------------------------- stairs and voids
def rule_stair_width(b: Building, p: RuleParams, ref: int):
    adjusted = set()
    for k, lv in enumerate(b.levels):
        stairs = list(lv.stairs)
        changed = False
        for j, st in enumerate(stairs):
            if st.width_m > p.max_stair_width_m + _EPS:
                x0, y0, x1, y1 = st.rect
                if st.direction in ("+x", "-x"):
                    y1 = y0 + p.max_stair_width_m
                else:
                    x1 = x0 + p.max_stair_width_m
                stairs[j] = replace(st, rect=tuple(_rnd(v) for v in (x0, y0, x1, y1)))
                adjusted.add(st.id)
                changed = True
        if changed:
            b = _set_level(b, k, replace(lv, stairs=tuple(stairs)))
    return b, adjusted, []


def stair_profile(stair, height_m: float, p: RuleParams = RuleParams()):
    """Plan lengths (m) of the lower panel, the landing and the upper panel of a stair.

    Examples
    --------
    >>> from lib.model import Stair
    >>> [round(v, 3) for v in stair_profile(Stair("S", (0, 0, 1.2, 6.0), "+y", 0.5), 3.0)]
    [2.4, 1.2, 2.4]
    """
    l1 = stair.landing_ratio * height_m / p.slope
    l2 = (1 - stair.landing_ratio) * height_m / p.slope
    return l1, stair.run_m - l1 - l2, l2


def required_run_m(stair, height_m: float, p: RuleParams = RuleParams()) -> float:
    """Shortest run (m): both panels at the constant slope and a landing as deep as the stair is wide."""
    return height_m / p.slope + stair.width_m


def _with_run(stair, run: float, start: Optional[float] = None):
    x0, y0, x1, y1 = stair.rect
    if stair.direction == "+y":
        y0 = y0 if start is None else start
        y1 = y0 + run
    elif stair.direction == "-y":
        y1 = y1 if start is None else start
        y0 = y1 - run
    elif stair.direction == "+x":
        x0 = x0 if start is None else start
        x1 = x0 + run
    else:
        x1 = x1 if start is None else start
        x0 = x1 - run
    return replace(stair, rect=tuple(_rnd(v) for v in (x0, y0, x1, y1)))


def rule_stair_length(b: Building, p: RuleParams, ref: int):
    """Panel lengths at a constant slope: lengthen a stair that is too short (or move it back)."""
    adjusted, violations = set(), []
    for k, lv in enumerate(b.levels):
        stairs = list(lv.stairs)
        changed = False
        for j, st in enumerate(stairs):
            need = required_run_m(st, lv.height_m, p)
            if st.run_m >= need - 1e-4:
                continue
            run = math.ceil(need / p.snap_m - 1e-9) * p.snap_m
            cand = _with_run(st, run)
            if not _covers(lv, cand.rect):
                env = lv.envelope().bounds
                limit = {"+y": env[3], "-y": env[1], "+x": env[2], "-x": env[0]}[st.direction]
                sign = 1 if st.direction[0] == "+" else -1
                cand = _with_run(st, run, start=limit - sign * run)
            if not _covers(lv, cand.rect):
                violations.append(Violation("stair_length", st.id,
                                            f"stair {st.id} needs a run of {run:.2f} m for a {lv.height_m:g} m storey "
                                            f"(two panels at {p.riser_m * 100:g}/{p.tread_m * 100:g} cm and a "
                                            f"landing), which does not fit in the building"))
                continue
            stairs[j] = cand
            adjusted.add(st.id)
            changed = True
        if changed:
            b = _set_level(b, k, replace(lv, stairs=tuple(stairs)))
    return b, adjusted, violations


def rule_stair_panel_height(b: Building, p: RuleParams, ref: int):
    """Each flight has between 3 and 18 risers (not fixable: the landing is the user's choice)."""
    violations = []
    for lv in b.levels:
        for st in lv.stairs:
            for name, rise in (("lower", st.landing_ratio * lv.height_m), ("upper", (1 - st.landing_ratio) * lv.height_m)):
                n = math.ceil(rise / p.riser_m - 1e-9)
                if n < p.min_risers or n > p.max_risers:
                    violations.append(Violation("stair_panel_height", st.id,
                                                f"the {name} panel of stair {st.id} rises {rise:.2f} m "
                                                f"({n} risers; {p.min_risers} to {p.max_risers} allowed): move "
                                                "the landing"))
    return b, set(), violations


def headroom_rect(stair, height_m: float, p: RuleParams = RuleParams()):
    """Plan area above a stair that must stay open for head-room (m).

    The pitch line rises at the constant slope, flat over the landing; the ceiling's underside
    is at ``height_m − ceiling_m`` and a person needs ``headroom_m`` above the pitch line.
    """
    l1, landing, l2 = stair_profile(stair, height_m, p)
    z_star = height_m - p.ceiling_m - p.headroom_m
    rise1 = stair.landing_ratio * height_m
    if z_star <= 0:
        s = 0.0
    elif z_star < rise1:
        s = z_star / p.slope
    else:
        s = l1 + max(landing, 0.0) + (z_star - rise1) / p.slope
    s = min(max(s, 0.0), stair.run_m)
    x0, y0, x1, y1 = stair.rect
    r = {"+y": (x0, y0 + s, x1, y1), "-y": (x0, y0, x1, y1 - s),
         "+x": (x0 + s, y0, x1, y1), "-x": (x0, y0, x1 - s, y1)}[stair.direction]
    return tuple(_rnd(v) for v in r)


def rule_stair_void(b: Building, p: RuleParams, ref: int):
    """A void above every stair: generated when missing, reported when too small."""
    adjusted, violations = set(), []
    for k, lv in enumerate(b.levels):
        if k + 1 >= len(b.levels):
            for st in lv.stairs:
                violations.append(Violation("stair_void", st.id, f"stair {st.id} is on the top level and leads "
                                            "nowhere"))
            continue
        up = b.levels[k + 1]
        for st in lv.stairs:
            need = headroom_rect(st, lv.height_m, p)
            if need[2] - need[0] <= _EPS or need[3] - need[1] <= _EPS:
                continue
            touching = [v for v in up.voids if min(v.rect[2], need[2]) - max(v.rect[0], need[0]) > _EPS
                        and min(v.rect[3], need[3]) - max(v.rect[1], need[1]) > _EPS]
            if any(v.rect[0] <= need[0] + 1e-4 and v.rect[1] <= need[1] + 1e-4 and v.rect[2] >= need[2] - 1e-4
                   and v.rect[3] >= need[3] - 1e-4 for v in touching):
                continue
            if touching:
                violations.append(Violation("void_size", touching[0].id,
                                            f"void {touching[0].id} on level {up.id} leaves less than "
                                            f"{p.headroom_m:g} m head-room over stair {st.id}: it must cover "
                                            f"[{', '.join(f'{v:g}' for v in need)}]"))
                continue
            vid = f"{st.id}_void" if f"{st.id}_void" not in b.ids() else b.new_id(f"{st.id}_void")
            b = b.with_element(k + 1, "voids", Void(vid, need))
            up = b.levels[k + 1]
            adjusted.add(vid)
    return b, adjusted, violations


# --------------------------------------------------------------------------- openings
def level_walls(level: Level):
    """Every wall of a level as one shapely geometry: the envelope's outline and every room side.

    Room sides inside the envelope are walls of their level whether or not they bear load
    (a wall present on every level is load-bearing, §4.3; one that stops is a partition).
    """
    from shapely.geometry import LineString
    from shapely.ops import unary_union
    lines = [level.envelope().boundary]
    for r in level.rooms:
        x0, y0, x1, y1 = r.rect
        lines.append(LineString([(x0, y0), (x1, y0), (x1, y1), (x0, y1), (x0, y0)]))
    return unary_union(lines)


def rule_openings(b: Building, p: RuleParams, ref: int):
    """Openings lie on a wall of their level and end within their wall.

    The paper (§3.1) puts openings only in the envelope; a door between two rooms is as
    common, so any wall that exists on the level may take one (the grid cuts a load-bearing
    wall there like an envelope wall, with a lintel and jambs). An opening that runs past
    its wall after a change slides back along the wall when it still fits, else is
    shortened; one whose host side is no wall (a projection's side inside the envelope with
    no room wall on it) is reported.
    """
    from shapely.geometry import LineString
    from lib.model.building import side_segment
    adjusted, violations = set(), []
    for k, lv in enumerate(b.levels):
        ops = list(lv.openings)
        changed = False
        walls = level_walls(lv).buffer(1e-4) if ops else None
        for j, op in enumerate(ops):
            host = lv.host_rect(op.host)
            if host is None:
                continue
            (ax, ay), (bx, by) = side_segment(host, op.side)
            length = abs(bx - ax) + abs(by - ay)
            if op.offset_m + op.width_m > length + _EPS:
                if op.width_m <= length + _EPS:
                    op = replace(op, offset_m=_rnd(max(0.0, length - op.width_m)))
                else:
                    width = length - op.offset_m
                    if width < 0.3:
                        violations.append(Violation("opening_wall", op.id, f"opening {op.id} no longer fits on its "
                                                    f"{length:g} m wall"))
                        continue
                    op = replace(op, width_m=_rnd(width))
                ops[j] = op
                adjusted.add(op.id)
                changed = True
            seg = LineString(op.segment(host))
            if not walls.covers(seg):
                violations.append(Violation("opening_on_wall", op.id, f"opening {op.id} does not lie on a wall: "
                                            f"the {op.side} side of {op.host} is open floor there"))
        if changed:
            b = _set_level(b, k, replace(lv, openings=tuple(ops)))
    return b, adjusted, violations


GROUPS = (
    ("boundary", (rule_boundary,)),
    ("projections", (rule_projection_shape, rule_projection_spacing, rule_projection_area, rule_same_outline)),
    ("rooms", (_rule_inside("rooms", "room_inside"), rule_room_size, _rule_distance(("rooms",), "wall_distance"),
               _rule_overlap("rooms", "room_overlap"))),
    ("stairs and voids", (_rule_inside("stairs", "stair_inside"), rule_stair_width, rule_stair_length,
                          _rule_distance(("stairs", "voids"), "stair_distance"), rule_stair_width,
                          rule_stair_panel_height, rule_stair_void, _rule_overlap("stairs", "stair_overlap"))),
    ("openings", (rule_openings,)),
)


def consistency_check(building: Building, params: RuleParams = RuleParams(), reference_level: int = 0,
                      fix: bool = True, max_passes: int = 20) -> RulesResult:
    """The iterative consistency check of §3.3.

    Parameters
    ----------
    building : Building
    params : RuleParams
    reference_level : int
        Level whose outline the other levels copy.
    fix : bool
        When False, nothing is adjusted and every broken rule that has a fix is reported
        as a violation instead.
    max_passes : int
        Passes over a group before the check gives up on it.

    Returns
    -------
    RulesResult
        The adjusted plan (the input itself if the adjusted plan is not a valid document),
        the violations no fix can remove, and the ids of adjusted elements.
    """
    if not 0 <= reference_level < len(building.levels):
        raise ValueError(f"expected a reference level between 0 and {len(building.levels) - 1}, "
                         f"got {reference_level}")
    b = building
    adjusted: set = set()
    violations: list = []
    passes = 0
    for group, rules in GROUPS:
        for _ in range(max_passes):
            passes += 1
            changed = False
            group_violations = []
            for rule in rules:
                nb, adj, vio = rule(b, params, reference_level)
                group_violations += vio
                if adj:
                    if not fix:
                        for eid in sorted(adj):
                            group_violations.append(Violation(rule.__name__.removeprefix("rule_"), eid,
                                                              f"{eid} breaks the {rule.__name__[5:]} rule"))
                        continue
                    b = nb
                    adjusted |= adj
                    changed = True
                    break           # repeat the group from its first rule
            if not changed:
                violations += group_violations
                break
        else:
            violations.append(Violation("consistency", group, f"the {group} rules did not settle after "
                                        f"{max_passes} passes"))
    seen = set()
    unique = []
    for v in violations:
        if (v.rule, v.element, v.message) not in seen:
            seen.add((v.rule, v.element, v.message))
            unique.append(v)
    if b is not building:
        try:
            b = b.validated()
        except DocumentError as e:
            unique.append(Violation("consistency", e.path, f"the adjusted plan is not valid ({e}); the plan "
                                    "is kept as it was"))
            b = building
            adjusted = set()
    return RulesResult(b, tuple(unique), tuple(sorted(adjusted)), passes)
