"""A Structure plan as masonry blocks (issue 17 §1): ``python -m lib.solvers.masonry from-building``.

Every wall of a level (the envelope's outline, boundary and projections, and every room side
inside it: Steiner's walls are all load-bearing) becomes blocks of the wall's thickness
(``materials.wall_thickness_m``) and the storey's height, centred on the plan's line, in the
model's axes (metres, x east, y north, z up, the ground floor's base at z = 0).

Choices, each tested:

- Walls along x own the corner squares: an x-wall that meets a y-wall at its end runs T/2
  past the meeting point, two x-wall pieces split at a junction meet on the other wall's
  centre line, and a y-wall piece stops T/2 short of an x-wall it meets; a free end stops at
  the line's end. So every square of wall is filled once: the blocks' volume is the walls'
  footprint (the union of the wall strips) × height, less the openings.
- Walls are split at corners and junctions (every point where another wall meets or crosses
  the line) and around openings.
- Around an opening: the lintel spans it and bears ``BEARING_M`` (0.2 m, or half the wall
  left beside it, whichever is less) on each side; under the bearings stand jambs as high
  as the opening's top; a window has a sill block under it; between openings and junctions,
  piers run the storey's full height. Ids say what each block is:
  ``{level}_{wall}_{pier|jamb|lintel|sill}{k}``.
- ``--all`` stacks the storeys (each on the one below; where walls above have no wall below,
  they have nothing to stand on unless slabs are given); ``--slabs T`` puts on each storey a
  slab block T thick over the boundary and one over each projection (the parts outside the
  boundary), each reaching the walls' outer faces, and the next storey stands on it.
- The ground is one support block under everything.
"""
from __future__ import annotations

from collections import defaultdict

from lib.model import Assembly, Building

from .generators import box_block

BEARING_M = 0.2
_EPS = 1e-9


def _merge(intervals):
    out = []
    for a, b in sorted(intervals):
        if out and a <= out[-1][1] + 1e-9:
            out[-1][1] = max(out[-1][1], b)
        else:
            out.append([a, b])
    return [tuple(x) for x in out]


def wall_lines(level):
    """The level's walls as merged intervals: ``{("x", y): [(x0, x1), ...], ("y", x): [(y0, y1), ...]}``."""
    segs = defaultdict(list)
    env = level.envelope()
    polys = getattr(env, "geoms", [env])
    for poly in polys:
        for ring in [poly.exterior, *poly.interiors]:
            pts = list(ring.coords)
            for (xa, ya), (xb, yb) in zip(pts, pts[1:]):
                if abs(ya - yb) < _EPS and abs(xa - xb) > _EPS:
                    segs[("x", round(ya, 9))].append((min(xa, xb), max(xa, xb)))
                elif abs(xa - xb) < _EPS and abs(ya - yb) > _EPS:
                    segs[("y", round(xa, 9))].append((min(ya, yb), max(ya, yb)))
    for room in level.rooms:
        x0, y0, x1, y1 = room.rect
        segs[("x", round(y0, 9))].append((x0, x1))
        segs[("x", round(y1, 9))].append((x0, x1))
        segs[("y", round(x0, 9))].append((y0, y1))
        segs[("y", round(x1, 9))].append((y0, y1))
    return {k: _merge(v) for k, v in segs.items()}


def _openings_on(level, axis, coord):
    """(a, b, kind, bottom, top) of the openings on the wall line ``(axis, coord)``."""
    out = []
    for o in level.openings:
        host = level.host_rect(o.host)
        if host is None:
            continue
        (ax, ay), (bx, by) = o.segment(host)
        if axis == "x" and abs(ay - by) < _EPS and abs(ay - coord) < 1e-6:
            a, b = ax, bx
        elif axis == "y" and abs(ax - bx) < _EPS and abs(ax - coord) < 1e-6:
            a, b = ay, by
        else:
            continue
        bottom = 0.0 if o.kind == "door" else o.sill_m
        out.append((a, b, o.kind, bottom, min(bottom + o.height_m, level.height_m), o.id))
    return sorted(out)


def level_blocks(level, thickness_m, z0_m=0.0, prefix=None):
    """The blocks of one level's walls, from z0 to z0 + the storey height (see module docstring)."""
    T, H = thickness_m, level.height_m
    prefix = prefix or level.id
    lines = wall_lines(level)
    on_line = {("x", c): [iv for iv in ivs] for (ax, c), ivs in lines.items() if ax == "x"}
    on_line.update({("y", c): [iv for iv in ivs] for (ax, c), ivs in lines.items() if ax == "y"})

    def crossing(axis, coord, s):
        """Whether a wall of the other direction passes through or ends at the point s on this line."""
        other = "y" if axis == "x" else "x"
        for (ax, c), ivs in on_line.items():
            if ax == other and abs(c - s) < 1e-6 and any(a - 1e-6 <= coord <= b + 1e-6 for a, b in ivs):
                return True
        return False

    blocks, stats = [], defaultdict(int)
    n_wall = 0
    for (axis, coord), ivs in sorted(lines.items()):
        for a0, a1 in ivs:
            # split at junctions: the other direction's walls meeting or crossing this one
            cuts = {a0, a1}
            other = "y" if axis == "x" else "x"
            for (ax, c), ivs2 in on_line.items():
                if ax == other and a0 + 1e-6 < c < a1 - 1e-6 and any(p - 1e-6 <= coord <= q + 1e-6 for p, q in ivs2):
                    cuts.add(c)
            cuts = sorted(cuts)
            for s0, s1 in zip(cuts, cuts[1:]):
                n_wall += 1
                wid = f"w{n_wall}"
                j0, j1 = crossing(axis, coord, s0), crossing(axis, coord, s1)
                if axis == "x":
                    # only a line's own ends reach over the corner square; at a cut inside the
                    # line the two pieces meet at the other wall's centre line and share its square
                    e0 = s0 - T / 2 if j0 and s0 == a0 else s0
                    e1 = s1 + T / 2 if j1 and s1 == a1 else s1
                else:
                    e0 = s0 + T / 2 if j0 else s0
                    e1 = s1 - T / 2 if j1 else s1
                ops = [o for o in _openings_on(level, axis, coord) if o[0] >= s0 - 1e-6 and o[1] <= s1 + 1e-6]
                pieces = _pieces(e0, e1, ops, H)
                for kind, (p0, p1), (z_lo, z_hi) in pieces:
                    stats[kind] += 1
                    bid = f"{prefix}_{wid}_{kind}{stats[kind]}"
                    if axis == "x":
                        lo, size = (p0, coord - T / 2, z0_m + z_lo), (p1 - p0, T, z_hi - z_lo)
                    else:
                        lo, size = (coord - T / 2, p0, z0_m + z_lo), (T, p1 - p0, z_hi - z_lo)
                    blocks.append(box_block(bid, lo, size))
    return blocks, dict(stats)


def _pieces(e0, e1, openings, H):
    """(kind, (s0, s1), (z0, z1)) along one wall piece from e0 to e1 with its openings."""
    out = []
    cursor = e0
    ops = [o for o in openings if o[1] - o[0] > _EPS]
    for i, (a, b, kind, bottom, top, _oid) in enumerate(ops):
        a, b = max(a, e0), min(b, e1)
        nxt = ops[i + 1][0] if i + 1 < len(ops) else e1
        left = min(BEARING_M, (a - cursor) / 2)
        right = min(BEARING_M, (nxt - b) / 2)
        if a - left - cursor > _EPS:
            out.append(("pier", (cursor, a - left), (0.0, H)))
        if left > _EPS:
            out.append(("jamb", (a - left, a), (0.0, top)))
        if bottom > _EPS:
            out.append(("sill", (a, b), (0.0, bottom)))
        if H - top > _EPS:
            out.append(("lintel", (a - left, b + right), (top, H)))
        if right > _EPS:
            out.append(("jamb", (b, b + right), (0.0, top)))
        cursor = b + right
    if e1 - cursor > _EPS:
        out.append(("pier", (cursor, e1), (0.0, H)))
    return out


def _slab_blocks(level, T, z, thickness_m, prefix):
    from shapely.geometry import box
    x0, y0, x1, y1 = level.boundary
    main = box(x0 - T / 2, y0 - T / 2, x1 + T / 2, y1 + T / 2)
    out = [box_block(f"{prefix}_slab", (x0 - T / 2, y0 - T / 2, z), (x1 - x0 + T, y1 - y0 + T, thickness_m))]
    for p in level.projections:
        px0, py0, px1, py1 = p.rect
        part = box(px0 - T / 2, py0 - T / 2, px1 + T / 2, py1 + T / 2).difference(main)
        if part.is_empty:
            continue
        bx0, by0, bx1, by1 = part.bounds
        if abs(part.area - (bx1 - bx0) * (by1 - by0)) > 1e-6:
            raise ValueError(f"projection {p.id!r} overlaps the boundary in an L: its slab is not one block")
        out.append(box_block(f"{prefix}_slab_{p.id}", (bx0, by0, z), (bx1 - bx0, by1 - by0, thickness_m)))
    return out


def from_building(building: Building, level: str | None = None, all_levels: bool = False,
                  slabs_m: float | None = None) -> Assembly:
    """The assembly of one level (``level``, the ground floor by default) or of every storey.

    Raises ValueError naming the level when it is not in the building, and for a slab
    thickness that is not positive.
    """
    T = building.materials.wall_thickness_m
    if slabs_m is not None and not slabs_m > 0:
        raise ValueError(f"--slabs: expected a positive thickness in metres, got {slabs_m:g}")
    if all_levels:
        levels = list(building.levels)
    else:
        ids = [lv.id for lv in building.levels]
        lid = level or ids[0]
        if lid not in ids:
            raise ValueError(f"no level {lid!r} in the building (levels: {', '.join(ids)})")
        levels = [building.levels[ids.index(lid)]]
    blocks, z = [], 0.0
    for lv in levels:
        bl, _ = level_blocks(lv, T, z)
        blocks += bl
        z += lv.height_m
        if slabs_m:
            blocks += _slab_blocks(lv, T, z, slabs_m, lv.id)
            z += slabs_m
    xs = [v[0] for b in blocks for v in b.vertices]
    ys = [v[1] for b in blocks for v in b.vertices]
    ground = box_block("ground", (min(xs) - 1, min(ys) - 1, -0.5), (max(xs) - min(xs) + 2, max(ys) - min(ys) + 2, 0.5),
                       support=True)
    what = "all storeys" if all_levels else levels[0].id
    name = f"{building.name or 'building'}: {what} as masonry blocks"
    return Assembly((ground, *blocks), (), 20.0, 0.7, name)
