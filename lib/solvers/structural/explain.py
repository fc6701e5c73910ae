"""Why an element carries what it carries: its load split into parts, its capacity, its path down.

For one column, beam or slab of a level's structural grid (Steiner et al. 2016, §4.4–4.5) this
module lists the parts its load ω is made of and the equation its capacity Ω comes from:

- a **wall beam** or a **real beam** carries the load areas of the slabs beside it (eq. 4: the
  45° split of §4.4, one part per slab, with its area in m² and its polygons for drawing) and
  what the walls of the level above put on it (ω_I: one part per wall beam or wall column above);
- a **column** carries the reactions of the real beams that end on it (eq. 5: each force on a
  beam is shared between its two columns in proportion to its distance from the other one; one
  part per beam) and the column standing on it on the level above (ω_I);
- a **slab** carries its own area times C_ceil.

The parts are the forces :func:`lib.solvers.structural.loads.analyze_grid` sums, from the same
functions (``slab_side_loads``, ``inherited_force_targets``, ``beam_reactions``,
``wall_column_terms``), each named after its source, so they add up to the analysis's ``ω`` (to
rounding, 1e-9 kN); the tests check that on every element of the example buildings.

Choices the paper leaves open:

- ``area_m2`` of every part is its load over C_ceil: the floor area whose weight it is. For a
  slab part it is the load area itself (§4.4's triangles and rectangles on this level); for a
  part from above or through a beam it is the floor area of the levels above (or of the beam's
  slabs) that ends up here. In this model every load is ceiling weight, so the two agree.
- The **path to the ground** follows the load down: a real beam to its two columns, a real
  column to the column it stands on, a wall beam to the beams under it on the level below, a
  wall column to the wall beam its point load lands on (as §4.4's ω_I does), until the ground
  floor, where walls and columns stand on the ground. Grid ids repeat from level to level, so
  the path names ``"L1:b12"`` (level id, element id); it ends with ``"ground"``.
"""
from __future__ import annotations

from typing import Optional, Sequence

from lib.model import Building

from .grid import BEAM_REAL, BEAM_WALL, Grid
from .loads import (MAX_SPAN_M, LevelAnalysis, LineIndex, beam_reactions, carried_loads, inherited_force_targets,
                    slab_side_loads, slab_sides, wall_column_terms)

_EPS = 1e-6
KIND_WORDS = {"wall_beam": "wall beam", "real_beam": "real beam", "wall_column": "wall column",
              "real_column": "real column", "slab": "slab"}


class ExplainError(ValueError):
    """A level or element that does not exist; the message is one plain sentence."""


# ---- load areas of one slab side over one beam (§4.4, Fig. 5a) --------------------------------------
def load_area_polygon(l: float, a: float, s0: float, s1: float):
    """The part of a slab side's load area over [s0, s1], as (s, depth) points.

    The depth from the side is q(s) = min(s, a/2, l − s) (the 45° lines from the corners and the
    slab's mid-line), so the area over [s0, s1] is bounded by the side and that broken line.

    Examples
    --------
    >>> load_area_polygon(8.0, 5.0, 0.0, 8.0)
    [(0.0, 0.0), (8.0, 0.0), (8.0, 0.0), (5.5, 2.5), (2.5, 2.5), (0.0, 0.0)]
    """
    h = a / 2.0

    def q(s):
        return max(min(s, h, l - s), 0.0)

    top = [s1] + [b for b in (l - h, h) if s0 + _EPS < b < s1 - _EPS] + [s0]
    top = sorted(set(top), reverse=True)
    return [(s0, 0.0), (s1, 0.0)] + [(s, q(s)) for s in top]


def _side_frame(rect, side: int):
    """Side ``side`` of :func:`~lib.solvers.structural.loads.slab_sides`, for drawing:
    (origin point, unit vector along it, unit vector into the slab)."""
    x0, y0, x1, y1 = rect
    return (((x0, y0), (1.0, 0.0), (0.0, 1.0)), ((x0, y1), (1.0, 0.0), (0.0, -1.0)),
            ((x0, y0), (0.0, 1.0), (1.0, 0.0)), ((x1, y0), (0.0, 1.0), (-1.0, 0.0)))[side]


# ---- what the level above put on this grid ---------------------------------------------------------
def _above_sources(grid: Grid, above: Optional[Grid], above_analysis: Optional[LevelAnalysis]):
    """A name (``"b12"``, ``"c3"``) and kind for every entry of ``grid.inherited_forces``.

    :func:`lib.solvers.structural.grid.grid_spec` makes the forces from the wall beams, then the
    wall columns, of the level above that carry a load; the same walk names them. A force that
    matches no element there (a grid built from something else) is named None.
    """
    names: list = [None] * len(grid.inherited_forces)
    if above is None or above_analysis is None:
        return names
    loads = carried_loads(above, above_analysis)
    made = []
    for b, w in zip(above.beams, loads["beams"]):
        if b.kind == BEAM_WALL and w > 0:
            made.append(((b.x0, b.y0, b.x1, b.y1), b.id, "wall_beam"))
    for c, w in zip(above.columns, loads["columns"]):
        if c.is_wall and w > 0:
            made.append(((c.x, c.y, c.x, c.y), c.id, "wall_column"))
    by_geometry = {}
    for geo, ident, kind in made:
        by_geometry.setdefault(tuple(round(v, 6) for v in geo), (ident, kind))
    for k, f in enumerate(grid.inherited_forces):
        if k < len(made) and all(abs(p - q) < _EPS for p, q in zip(made[k][0], f[:4])):
            names[k] = made[k][1:]
        else:
            names[k] = by_geometry.get(tuple(round(v, 6) for v in f[:4]))
    return names


def _above_column(above: Optional[Grid], x: float, y: float):
    if above is None:
        return None
    return next((c for c in above.columns if not c.is_wall and abs(c.x - x) < _EPS and abs(c.y - y) < _EPS), None)


# ---- the forces on every beam, by part --------------------------------------------------------------
def beam_forces(grid: Grid, C_ceil_kN_m2: float, above: Optional[Grid] = None,
                above_analysis: Optional[LevelAnalysis] = None):
    """Every force on every beam, with where it comes from: the forces of
    :func:`~lib.solvers.structural.loads.analyze_grid` (``slab_side_loads`` and
    ``inherited_force_targets``), each named.

    Returns
    -------
    forces : list of lists
        ``forces[beam index]`` is a list of ``(part key, kN, position from the beam's start m)``;
        a part key is ``("slab", slab id)`` or ``("above", element id or None, kind)``.
    shapes : dict
        ``{(beam index, slab id): [polygon, ...]}``: the load areas in metres, for drawing.
    to_columns : list
        ``(column index, part key, kN)``: point loads from above that land on no beam.
    """
    index = LineIndex(grid)
    forces = [[] for _ in grid.beams]
    shapes: dict = {}
    for n, side, idx, s0, s1, pieces in slab_side_loads(grid, C_ceil_kN_m2, index):
        slab = grid.slabs[n]
        x0, y0, x1, y1 = slab.rect
        _, lo, hi = slab_sides(slab.rect)[side]
        origin, along, inward = _side_frame(slab.rect, side)
        forces[idx].extend((("slab", slab.id), w, s) for w, s in pieces)
        poly = [(origin[0] + along[0] * s + inward[0] * d, origin[1] + along[1] * s + inward[1] * d)
                for s, d in load_area_polygon(hi - lo, min(x1 - x0, y1 - y0), s0, s1)]
        shapes.setdefault((idx, slab.id), []).append(tuple(poly))
    names = _above_sources(grid, above, above_analysis)
    to_columns = []
    for n, idx, k, w, s in inherited_force_targets(grid, index):
        src = names[n]
        key = ("above", src[0], src[1]) if src else ("above", None, "wall")
        if idx is None:
            to_columns.append((k, key, w))
        else:
            forces[idx].append((key, w, s))
    return forces, shapes, to_columns


# ---- capacities in words (§4.5) ---------------------------------------------------------------------


def capacity_text(kind: str, grid: Grid, k: int, analysis: LevelAnalysis, materials, C_col_kN: float) -> dict:
    """The equation of an element's capacity Ω: its number, symbols, values and words (§4.5)."""
    T = materials.wall_thickness_m
    if kind == "wall_beam":
        b = grid.beams[k]
        cap = analysis.beam_capacity_kN[k]
        return {"equation": "6", "symbols": "Ω = l · T_wall · C_wall",
                "values": f"Ω = {b.length_m:.2f} m × {T:g} m × {materials.C_wall_kN_m2:g} kN/m² = {cap:.1f} kN",
                "words": "a load-bearing wall carries its length times its thickness times the compressive "
                         "strength of its masonry"}
    if kind == "real_beam":
        b = grid.beams[k]
        return {"equation": "5", "symbols": "Ω = 0; l ≤ 8 m",
                "values": f"span l = {b.length_m:.2f} m of at most {MAX_SPAN_M:g} m",
                "words": "a real beam carries nothing itself: it passes every force on it to its two columns "
                         "(eq. 5); its limit is the 8 m span (§4.2)"}
    if kind == "real_column":
        return {"equation": "§4.5", "symbols": "Ω = C_col", "values": f"Ω = {C_col_kN:g} kN",
                "words": "a real column carries the compressive capacity of its concrete section (ACI 318, §4.5)"}
    if kind == "wall_column":
        t = wall_column_terms(grid, k, T)
        beta = analysis.column_beta[k]
        raw = (1 + 0.3 * t["a_l_m"] / t["h_c_m"]) * (1.5 - 1.1 * t["A_b_m2"] / t["A_cf_m2"])
        upper = min(1.25 + t["a_l_m"] / (2 * t["h_c_m"]), 1.5)
        cap = analysis.column_capacity_kN[k]
        return {"equation": "7–8", "symbols": "Ω = β · A_b · C_conc, β = (1 + 0.3 a_l/h_c)(1.5 − 1.1 A_b/A_cf), "
                                              "1 ≤ β ≤ min(1.25 + a_l/(2 h_c), 1.5)",
                "values": (f"a_l = {t['a_l_m']:.2f} m, h_c = {t['h_c_m']:.2f} m, A_b = {t['A_b_m2']:.4f} m², "
                           f"A_cf = {t['A_cf_m2']:.4f} m²: β = {raw:.3f} → {beta:.3f} (1…{upper:.3f}); "
                           f"Ω = {beta:.3f} × {t['A_b_m2']:.4f} m² × {materials.C_concentrate_kN_m2:g} kN/m² = "
                           f"{cap:.1f} kN"),
                "words": ("a beam's load enters the wall on a bearing A_b as wide as the wall is thick and spreads "
                          "at 60° to mid-height (A_cf); β, the enhancement factor, is how much more than the plain "
                          "strength C_conc the wall takes there: more far from its end (a_l)"),
                "beta": beta, **t}
    x0, y0, x1, y1 = grid.slabs[k].rect
    return {"equation": "§4.2", "symbols": "min(side) ≤ 8 m",
            "values": f"shorter side {min(x1 - x0, y1 - y0):.2f} m of at most {MAX_SPAN_M:g} m",
            "words": "a two-way slab on walls and beams spans at most 8 m"}


LOAD_TEXT = {
    "wall_beam": ("4", "ω = Σ w(f) + ω_I", "the ceiling load of the slab areas beside it (the 45° split of §4.4, "
                  "C_ceil per m²) plus what the walls of the level above put on it"),
    "real_beam": ("4", "ω = Σ w(f) + ω_I", "the ceiling load of the slab areas beside it plus what the level "
                  "above puts on it; it passes all of it to its two columns"),
    "real_column": ("5", "ω = Σ ‖p(c_j) − p(f)‖ / l(b_ij) · w(f) + ω_I", "the reactions of the real beams that end "
                    "on it (each force shared in proportion to its distance from the beam's other end) plus the "
                    "column standing on it"),
    "wall_column": ("5", "ω = Σ ‖p(c_j) − p(f)‖ / l(b_ij) · w(f)", "the reactions of the real beams that end on "
                    "it"),
    "slab": ("§4.4", "ω = A · C_ceil", "its area times the ceiling load C_ceil"),
}


# ---- the explanation ------------------------------------------------------------------------------
def _kind_of(grid: Grid, element_id: str):
    for k, c in enumerate(grid.columns):
        if c.id == element_id:
            return ("wall_column" if c.is_wall else "real_column"), k
    for k, b in enumerate(grid.beams):
        if b.id == element_id:
            return ("wall_beam" if b.kind == BEAM_WALL else "real_beam"), k
    for k, s in enumerate(grid.slabs):
        if s.id == element_id:
            return "slab", k
    return None, None


def _part_name(key, above_level_id: str) -> str:
    if key[0] == "slab":
        return key[1]
    if key[0] == "beam":
        return key[1]
    ident, kind = key[1], key[2]
    return f"{above_level_id}:{ident}" if ident else f"{above_level_id} (walls above)"


def explain_grid(grids: Sequence[Grid], analyses: Sequence[LevelAnalysis], level_ids: Sequence[str], k: int,
                 element_id: str, materials, C_col_kN: float) -> dict:
    """Explain one element of the grid of level ``k``, given the grids of every level.

    Parameters
    ----------
    grids, analyses : sequences indexed by level (0 the ground floor)
        The grids and their analyses, the level above's being the one this level's loads come from.
    level_ids : sequence of str
    k : int
    element_id : str
        A grid id (``c3``, ``b12``, ``s0``).
    materials : Materials
    C_col_kN : float
        This level's real column capacity.

    Returns
    -------
    dict
        ``level``, ``element``, ``kind``, ``load_kN``, ``capacity_kN`` (None for a real beam or
        a slab), ``feasible``, ``parts`` (``from``, ``kind`` slab | above | beam, ``kN``,
        ``area_m2``, and for drawing ``shapes`` (polygons, m) or ``at`` (the source's geometry)),
        ``path``, ``load`` and ``capacity`` (equation, symbols, values, words).
    """
    grid, a = grids[k], analyses[k]
    kind, i = _kind_of(grid, element_id)
    if kind is None:
        raise ExplainError(f"level {level_ids[k]} has no column, beam or slab {element_id!r} in its structural "
                           f"grid (its ids are c0–c{len(grid.columns) - 1}, b0–b{len(grid.beams) - 1}, "
                           f"s0–s{len(grid.slabs) - 1})")
    above = grids[k + 1] if k + 1 < len(grids) else None
    above_a = analyses[k + 1] if k + 1 < len(analyses) else None
    above_id = level_ids[k + 1] if k + 1 < len(level_ids) else ""
    C = materials.C_ceil_kN_m2
    forces, shapes, to_columns = beam_forces(grid, C, above, above_a)
    sums: dict = {}
    order: list = []
    at: dict = {}

    def add(key, w):
        if key not in sums:
            sums[key] = 0.0
            order.append(key)
        sums[key] += w

    if kind in ("wall_beam", "real_beam"):
        load = a.beam_load_kN[i]
        cap = a.beam_capacity_kN[i]
        ok = a.beam_feasible[i]
        for key, w, _s in forces[i]:
            add(key, w)
    elif kind in ("wall_column", "real_column"):
        load = a.column_load_kN[i]
        cap = a.column_capacity_kN[i]
        ok = a.column_feasible[i]
        c = grid.columns[i]
        if c.initial_load_kN:
            src = _above_column(above, c.x, c.y)
            key = ("above", src.id if src else None, "real_column")
            add(key, c.initial_load_kN)
            at[key] = (c.x, c.y)
        for col, key, w in to_columns:
            if col == i:
                add(key, w)
        for n, b in enumerate(grid.beams):
            if b.kind != BEAM_REAL or i not in (b.i, b.j):
                continue
            on_beam = sum(w for _, w, _ in forces[n])
            r_i, r_j = beam_reactions(b.length_m, on_beam, sum(w * s for _, w, s in forces[n]))
            share = r_j if b.j == i else r_i
            if b.i == i and b.j == i:        # not in a grid, but never counted twice
                share = on_beam
            key = ("beam", b.id)
            add(key, share)
            at[key] = (b.x0, b.y0, b.x1, b.y1)
    else:
        s = grid.slabs[i]
        load, cap, ok = a.slab_load_kN[i], None, a.slab_feasible[i]
        if not s.is_void:
            add(("slab", s.id), load)
            x0, y0, x1, y1 = s.rect
            shapes[(None, s.id)] = [((x0, y0), (x1, y0), (x1, y1), (x0, y1))]
    parts = []
    for key in order:
        w = sums[key]
        if abs(w) < 1e-12:
            continue
        part = {"from": _part_name(key, above_id), "kind": key[0], "kN": w, "area_m2": w / C if C else None}
        if key[0] == "slab":
            mine = (None,) if kind == "slab" else (i,)
            part["shapes"] = [p for (bi, sid), polys in shapes.items() if sid == key[1] and bi in mine for p in polys]
        elif key[0] == "above":
            part["source_kind"] = key[2]
            part["at"] = _above_geometry(above, key) or at.get(key)
        else:
            part["at"] = at.get(key)
            part["shapes"] = [p for (bi, _), polys in shapes.items() if bi == _beam_index(grid, key[1])
                              for p in polys]
        parts.append(part)
    n_eq, symbols, words = LOAD_TEXT[kind]
    return {"level": level_ids[k], "element": element_id, "kind": kind, "load_kN": float(load),
            "capacity_kN": None if cap is None else float(cap), "feasible": bool(ok), "parts": parts,
            "path": load_path(grids, level_ids, k, kind, i),
            "load": {"equation": n_eq, "symbols": symbols, "words": words},
            "capacity": capacity_text(kind, grid, i, a, materials, C_col_kN)}


def _beam_index(grid: Grid, beam_id: str) -> Optional[int]:
    return next((n for n, b in enumerate(grid.beams) if b.id == beam_id), None)


def _above_geometry(above: Optional[Grid], key):
    if above is None or key[1] is None:
        return None
    for b in above.beams:
        if b.id == key[1]:
            return (b.x0, b.y0, b.x1, b.y1)
    for c in above.columns:
        if c.id == key[1]:
            return (c.x, c.y)
    return None


def load_path(grids: Sequence[Grid], level_ids: Sequence[str], k: int, kind: str, i: int) -> list[str]:
    """The elements the load passes through down to the ground, as ``"L0:b3"``, ending ``"ground"``."""
    out: list[str] = []
    seen = set()
    queue = [(k, kind, i)]
    ground = False
    while queue:
        lv, kd, n = queue.pop(0)
        if (lv, kd, n) in seen:
            continue
        seen.add((lv, kd, n))
        g = grids[lv]
        if kd == "slab":
            el = g.slabs[n]
            out.append(f"{level_ids[lv]}:{el.id}")
            index = LineIndex(g)
            for key, lo, hi in slab_sides(el.rect):
                for _, _, b in index.between(key, lo, hi):
                    queue.append((lv, "wall_beam" if g.beams[b].kind == BEAM_WALL else "real_beam", b))
            continue
        if kd.endswith("beam"):
            b = g.beams[n]
            out.append(f"{level_ids[lv]}:{b.id}")
            if b.kind == BEAM_REAL:
                for c in (b.i, b.j):
                    queue.append((lv, "wall_column" if g.columns[c].is_wall else "real_column", c))
            elif lv == 0:
                ground = True
            else:
                below = grids[lv - 1]
                key, lo, hi = (("h", b.y0), b.x0, b.x1) if b.is_horizontal else (("v", b.x0), b.y0, b.y1)
                for _, _, m in LineIndex(below).between(key, lo, hi):
                    queue.append((lv - 1, "wall_beam" if below.beams[m].kind == BEAM_WALL else "real_beam", m))
            continue
        c = g.columns[n]
        out.append(f"{level_ids[lv]}:{c.id}")
        if lv == 0:
            ground = True
            continue
        below = grids[lv - 1]
        same = next((m for m, d in enumerate(below.columns) if abs(d.x - c.x) < _EPS and abs(d.y - c.y) < _EPS), None)
        if not c.is_wall and same is not None:
            queue.append((lv - 1, "wall_column" if below.columns[same].is_wall else "real_column", same))
            continue
        index = LineIndex(below)
        hits = index.covering(("h", c.y), c.x) + index.covering(("v", c.x), c.y)
        walls = [h for h in hits if below.beams[h[2]].kind == BEAM_WALL]
        if hits:
            m = (walls or hits)[0][2]
            queue.append((lv - 1, "wall_beam" if below.beams[m].kind == BEAM_WALL else "real_beam", m))
        elif same is not None:
            queue.append((lv - 1, "wall_column" if below.columns[same].is_wall else "real_column", same))
    if ground:
        out.append("ground")
    return out


def _level_index(building: Building, level_id) -> int:
    ids = [lv.id for lv in building.levels]
    if level_id in ids:
        return ids.index(level_id)
    text = str(level_id)
    if text.isdigit() and int(text) < len(ids):
        return int(text)
    raise ExplainError(f"the building has no level {level_id!r} (its levels are {', '.join(ids)})")


def explain(building: Building, level_id, element_id: str, check=None) -> dict:
    """Why element ``element_id`` of level ``level_id`` carries its load (see the module docstring).

    Parameters
    ----------
    building : Building
    level_id : str or int
        A level's id (``"L0"``) or index.
    element_id : str
        A grid id as ``python -m lib.solvers.structural check`` prints it (``c3``, ``b12``, ``s0``).
    check : CheckResult, optional
        The structural check of ``building`` (computed when None).

    Returns
    -------
    dict
        See :func:`explain_grid`; ``parts`` add up to ``load_kN``. Raises :class:`ExplainError`
        (a plain sentence) for a level or element that does not exist.

    Examples
    --------
    >>> b = Building.from_json('{"schema": 1, "levels": [{"id": "L0", "height_m": 3, "boundary": [0, 0, 8, 5]}]}')
    >>> out = explain(b, "L0", "b0")
    >>> out["kind"], round(out["load_kN"], 6), [(p["from"], p["area_m2"]) for p in out["parts"]], out["path"]
    ('wall_beam', 343.75, [('s0', 13.75)], ['L0:b0', 'ground'])
    """
    from .analysis import check_building, level_c_col
    k = _level_index(building, level_id)
    r = check if check is not None else check_building(building)
    levels = sorted(r.levels, key=lambda lv: lv.index)
    b = r.building
    return explain_grid([lv.grid for lv in levels], [lv.analysis for lv in levels], [lv.id for lv in b.levels], k,
                        element_id, b.materials, level_c_col(b, k))


def to_json(out: dict) -> dict:
    """The command line's JSON: numbers rounded to 1e-6, drawing geometry left out."""
    def rnd(v):
        return None if v is None else round(float(v), 6)
    parts = [{"from": p["from"], "kind": p["kind"], "kN": rnd(p["kN"]), "area_m2": rnd(p["area_m2"])}
             for p in out["parts"]]
    cap = {k: v for k, v in out["capacity"].items() if isinstance(v, str)}
    return {"level": out["level"], "element": out["element"], "kind": out["kind"], "load_kN": rnd(out["load_kN"]),
            "capacity_kN": rnd(out["capacity_kN"]), "feasible": out["feasible"], "parts": parts,
            "path": out["path"], "load": out["load"], "capacity": cap}
