"""Quality metrics of a structural layout (Steiner et al. 2016, §6.3.1, Table 1).

RC, WC, RB: real columns, wall columns and real beams a final grid adds to the level's
initial grid. A column is added when no column of the initial grid stands at its place; a
real beam is added where no beam of the initial grid lies, and a straight run of added beam
counts once even where other beams cross it ("intersected existing beams are not
included"). Columns carried down from the floor above belong to the initial grid of the
level below and are not counted there, as in Table 1 (building D, 3rd floor: RC 0).

M_a…M_d compare the slab splits of an automatic and a manual solution over the same initial
grid. A slab of the initial grid is *split* by a solution when the solution's beams cut it
into more than one slab; its split has a direction (``x`` when cut by beams running north–
south, ``y`` for east–west cuts, ``xy`` for both) and a number of parts per direction.

    M_a = N_a / T_a,  M_b = N_b / T_a,  M_c = N_c / T_c,  M_d = N_d / T_d

T_a: slabs split by the automatic model; N_a = T_c: slabs split by both; N_b: slabs split by
the manual model only; N_c = T_d: slabs split by both in the same direction; N_d: of those,
split into the same numbers of parts. A metric whose denominator is 0 is None (a "-" in
Table 1).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

from .grid import BEAM_REAL, Grid

_EPS = 1e-6


def _key(x, y):
    return (round(x, 4), round(y, 4))


def _beam_intervals(grid: Grid):
    lines: dict = {}
    for b in grid.beams:
        if b.is_horizontal:
            lines.setdefault(("h", round(b.y0, 4)), []).append((b.x0, b.x1))
        else:
            lines.setdefault(("v", round(b.x0, 4)), []).append((b.y0, b.y1))
    return lines


def _covered(lines, key, a, b) -> bool:
    pieces = sorted(lines.get(key, ()))
    at = a
    for p, q in pieces:
        if p <= at + _EPS and q > at:
            at = q
        if at >= b - _EPS:
            return True
    return at >= b - _EPS


def added_members(initial: Grid, final: Grid) -> tuple[list, list]:
    """The real columns and the straight runs of real beam ``final`` adds to ``initial``.

    Returns
    -------
    (list of (x, y), list of (x0, y0, x1, y1))
        Added real columns, and added real beams joined into maximal straight runs (m),
        west to east or south to north; a run goes on through crossings of other beams.
    """
    have = {_key(c.x, c.y) for c in initial.columns}
    cols = [(c.x, c.y) for c in final.columns if not c.is_wall and _key(c.x, c.y) not in have]
    lines = _beam_intervals(initial)
    by_line: dict = {}
    for b in final.beams:
        if b.kind != BEAM_REAL:
            continue
        key, a, c = (("h", round(b.y0, 4)), b.x0, b.x1) if b.is_horizontal else (("v", round(b.x0, 4)), b.y0, b.y1)
        if not _covered(lines, key, a, c):
            by_line.setdefault(key, []).append((a, c, b.y0 if b.is_horizontal else b.x0))
    runs = []
    for key, iv in sorted(by_line.items()):
        iv.sort()
        cur = None
        for a, c, at in iv:
            if cur is None or a > cur[1] + _EPS:
                if cur is not None:
                    runs.append((key[0], cur))
                cur = [a, c, at]
            else:
                cur[1] = max(cur[1], c)
        if cur is not None:
            runs.append((key[0], cur))
    beams = [(a, at, c, at) if axis == "h" else (at, a, at, c) for axis, (a, c, at) in runs]
    return cols, beams


def added_elements(initial: Grid, final: Grid) -> dict:
    """RC, WC, RB of Table 1: what ``final`` adds to ``initial``.

    Returns
    -------
    dict
        ``{"real_columns": RC, "wall_columns": WC, "real_beams": RB}``.
    """
    have = {_key(c.x, c.y) for c in initial.columns}
    wc = sum(1 for c in final.columns if c.is_wall and _key(c.x, c.y) not in have)
    cols, runs = added_members(initial, final)
    return {"real_columns": len(cols), "wall_columns": wc, "real_beams": len(runs)}


def slab_splits(initial: Grid, model: Grid) -> dict:
    """For every initial slab the model splits: (direction, parts in x, parts in y)."""
    out = {}
    for s in initial.slabs:
        if s.is_void:
            continue
        x0, y0, x1, y1 = s.rect
        inner = [t for t in model.slabs if t.rect[0] >= x0 - _EPS and t.rect[2] <= x1 + _EPS
                 and t.rect[1] >= y0 - _EPS and t.rect[3] <= y1 + _EPS]
        if len(inner) <= 1:
            continue
        xcuts = {round(t.rect[0], 4) for t in inner} - {round(x0, 4)}
        ycuts = {round(t.rect[1], 4) for t in inner} - {round(y0, 4)}
        direction = ("x" if xcuts else "") + ("y" if ycuts else "")
        out[_key((x0 + x1) / 2, (y0 + y1) / 2)] = (direction, len(xcuts) + 1, len(ycuts) + 1)
    return out


@dataclass(frozen=True)
class SplitMetrics:
    M_a: Optional[float]
    M_b: Optional[float]
    M_c: Optional[float]
    M_d: Optional[float]
    T_a: int
    N_a: int
    N_b: int
    N_c: int
    N_d: int

    def to_dict(self) -> dict:
        return {k: getattr(self, k) for k in ("M_a", "M_b", "M_c", "M_d", "T_a", "N_a", "N_b", "N_c", "N_d")}


def _ratio(n: int, d: int) -> Optional[float]:
    return None if d == 0 else n / d


def split_metrics(initial: Grid, automatic: Grid, manual: Grid) -> SplitMetrics:
    """M_a, M_b, M_c, M_d of §6.3.1 between an automatic and a manual solution."""
    auto = slab_splits(initial, automatic)
    man = slab_splits(initial, manual)
    both = set(auto) & set(man)
    same_dir = {k for k in both if auto[k][0] == man[k][0]}
    same_parts = {k for k in same_dir if auto[k][1:] == man[k][1:]}
    T_a, N_a, N_b = len(auto), len(both), len(set(man) - set(auto))
    N_c, N_d = len(same_dir), len(same_parts)
    return SplitMetrics(_ratio(N_a, T_a), _ratio(N_b, T_a), _ratio(N_c, N_a), _ratio(N_d, N_c),
                        T_a, N_a, N_b, N_c, N_d)
