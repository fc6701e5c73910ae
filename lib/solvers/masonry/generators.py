"""Parameterized block models: the paper's figures and a few classical test cases.

Every generator returns a :class:`lib.model.Assembly` (metres, kN/m³). The paper gives the
models only as pictures; the dimensions here are choices that reproduce what each figure
shows (infeasible where the figure's input is infeasible) and are parameters.

Blocks are convex hexahedra built by :func:`hexahedron` from eight corners: a bottom quad
and the top quad above it, both listed counter-clockwise seen from above (from the "top"
side); the orientation is checked and flipped if needed.
"""
from __future__ import annotations

import math

import numpy as np

from lib.model import Assembly, Block, Cable, CableEnd

HEX_FACES = ((0, 3, 2, 1), (4, 5, 6, 7), (0, 1, 5, 4), (1, 2, 6, 5), (2, 3, 7, 6), (3, 0, 4, 7))


def _r(x, nd=9):
    v = round(float(x), nd)
    return 0.0 if v == 0 else v


def hexahedron(block_id, corners, support=False):
    """A six-faced block from 8 corners (bottom quad, then top quad; see module docstring)."""
    from .geometry import volume_centroid
    V = np.array(corners, float)
    vol, _ = volume_centroid(V, [np.array(f) for f in HEX_FACES])
    faces = HEX_FACES if vol > 0 else tuple(tuple(reversed(f)) for f in HEX_FACES)
    return Block(block_id, tuple(tuple(_r(x) for x in p) for p in V), faces, support)


def box_block(block_id, lo, size, support=False):
    """Axis-aligned box with corner ``lo`` and edge lengths ``size`` (m)."""
    x0, y0, z0 = lo
    dx, dy, dz = size
    b = [(x0, y0, z0), (x0 + dx, y0, z0), (x0 + dx, y0 + dy, z0), (x0, y0 + dy, z0)]
    return hexahedron(block_id, b + [(x, y, z0 + dz) for x, y, _ in b], support)


def _assembly(blocks, name, cables=(), unit_weight=20.0, friction=0.7):
    return Assembly(tuple(blocks), tuple(cables), unit_weight, friction, name)


def t_shape(bar_left_m=-1.0, bar_right_m=1.2, stem_width_m=0.6, depth_m=0.5, unit_weight=20.0, stem_height_m=1.0,
            stem_support=1):
    """Two-block T of Figs. 3 and 7: a bar on a stem.

    The stem spans x in [0, stem_width_m]; the bar spans [bar_left_m, bar_right_m]. With the
    defaults the bar's centroid (x = 0.1) lies inside the stem, a feasible T; move
    ``bar_left_m`` left of ``-bar_right_m`` to put it outside and open the joint. With
    ``stem_support=0`` the stem is a free block on a ground slab (a tall stem keeps the
    pair's centroid over its base, so only the upper joint opens).
    """
    stem = box_block("stem", (0, 0, 0), (stem_width_m, depth_m, stem_height_m), support=bool(stem_support))
    bar = box_block("bar", (bar_left_m, 0, stem_height_m), (bar_right_m - bar_left_m, depth_m, 0.3))
    blocks = [stem, bar]
    if not stem_support:
        blocks.insert(0, box_block("ground", (bar_left_m - 1, -0.5, -0.3), (bar_right_m - bar_left_m + 2,
                                                                            depth_m + 1, 0.3), support=True))
    return _assembly(blocks, "T (Fig. 3)", unit_weight=unit_weight)


def arch_voussoirs(n, radius_m, thickness_m, depth_m=0.5, prefix="v", z0_m=0.0, x0_m=0.0):
    """Blocks of a semicircular arch of ``n`` voussoirs (centre-line radius, springing at z0)."""
    ri, ro = radius_m - thickness_m / 2, radius_m + thickness_m / 2
    out = []
    for i in range(n):
        a0, a1 = math.pi * (1 - i / n), math.pi * (1 - (i + 1) / n)
        q = [(x0_m + r * math.cos(a), z0_m + r * math.sin(a)) for r, a in ((ri, a0), (ro, a0), (ro, a1), (ri, a1))]
        bottom = [(x, 0.0, z) for x, z in q]
        top = [(x, depth_m, z) for x, z in q]
        out.append(hexahedron(f"{prefix}{i}", bottom + top))
    return out


def semicircular_arch(n=12, radius_m=5.0, thickness_m=1.0, depth_m=0.5, friction=0.7):
    """Semicircular arch of ``n`` voussoirs standing on a ground slab (the support)."""
    span = radius_m + thickness_m
    ground = box_block("ground", (-span - 0.5, -0.1, -0.5), (2 * span + 1.0, depth_m + 0.2, 0.5), support=True)
    return _assembly([ground] + arch_voussoirs(n, radius_m, thickness_m, depth_m), f"arch of {n} voussoirs",
                     friction=friction)


def arch_on_columns(voussoirs=6, radius_m=2.0, thickness_m=0.4, column_blocks=3, column_height_m=3.0,
                    column_width_m=0.4, depth_m=0.4):
    """Arch balanced on two columns (Fig. 9): infeasible with the default slender columns."""
    blocks = [box_block("ground", (-radius_m - 3, -0.5, -0.5), (2 * radius_m + 6, depth_m + 1.0, 0.5), support=True)]
    h = column_height_m / column_blocks
    for side, xc in (("L", -radius_m), ("R", radius_m)):
        for k in range(column_blocks):
            blocks.append(box_block(f"col{side}{k}", (xc - column_width_m / 2, 0, k * h),
                                    (column_width_m, depth_m, h)))
    blocks += arch_voussoirs(voussoirs, radius_m, thickness_m, depth_m, z0_m=column_height_m)
    return _assembly(blocks, "arch on two columns (Fig. 9)")


def harmonic_stack(n=4, length_m=1.0, factor=1.0, height_m=0.2, depth_m=0.5):
    """n identical blocks overhanging a table edge (x = 0) by ``factor`` × the harmonic offsets.

    Block k from the top sticks out ``length/(2k)`` beyond the block below (the bottom one
    beyond the table), so the top block overhangs the edge by ``factor · L/2 · H_n``. With
    ``factor = 1`` every joint's resultant is exactly on its edge.
    """
    table = box_block("table", (-2 * length_m, -0.1, -0.5), (2 * length_m, depth_m + 0.2, 0.5), support=True)
    blocks = [table]
    right = 0.0
    rights = []
    for k in range(n, 0, -1):           # bottom block is k = n
        right += factor * length_m / (2 * k)
        rights.append(right)
    for i, r in enumerate(rights):       # i = 0 is the bottom block
        blocks.append(box_block(f"b{i}", (r - length_m, 0, i * height_m), (length_m, depth_m, height_m)))
    return _assembly(blocks, f"harmonic stack of {n} (x{factor:g})", friction=0.7)


def stack(n=8, length_m=1.0, offset_m=0.17, height_m=0.25, depth_m=0.5):
    """Stack of ``n`` identical blocks each shifted ``offset_m`` right (Fig. 10).

    Infeasible: the centroid of the seven upper blocks lies 4 × 0.17 = 0.68 m right of the
    bottom block's centre, past its edge (0.5 m). Yet with top and bottom fixed a feasible
    rigid rearrangement exists (the top may overhang the bottom by L/2 · H_7 = 1.30 m, more
    than 7 × 0.17 m), as in Fig. 10.
    """
    blocks = [box_block("ground", (-1.0, -0.2, -0.3), (length_m + n * offset_m + 2.0, depth_m + 0.4, 0.3), support=True)]
    for i in range(n):
        blocks.append(box_block(f"s{i}", (i * offset_m, 0, i * height_m), (length_m, depth_m, height_m)))
    return _assembly(blocks, f"stack of {n} (Fig. 10)")


def shell(rows=8, columns=3, radius_m=3.0, thickness_m=0.25, bulge=0.25, depth_m=0.6):
    """Shell of ``rows`` × ``columns`` blocks (Fig. 12): an arch profile bulging over its left support."""
    blocks = [box_block("ground", (-radius_m - 2, -0.3, -0.4), (2 * radius_m + 4, columns * depth_m + 0.6, 0.4),
                        support=True)]

    def rad(a):  # a from pi (left springing) to 0; bulge outwards near the left support
        return radius_m * (1.0 + bulge * math.sin(2 * a - math.pi)) if a > math.pi / 2 else radius_m

    for c in range(columns):
        y0, y1 = c * depth_m, (c + 1) * depth_m
        for i in range(rows):
            a0, a1 = math.pi * (1 - i / rows), math.pi * (1 - (i + 1) / rows)
            q = []
            for r_off, a in ((-0.5, a0), (0.5, a0), (0.5, a1), (-0.5, a1)):
                R = rad(a) + r_off * thickness_m
                q.append((R * math.cos(a), R * math.sin(a)))
            blocks.append(hexahedron(f"r{i}c{c}", [(x, y0, z) for x, z in q] + [(x, y1, z) for x, z in q]))
    return _assembly(blocks, "shell (Fig. 12)")


def slabs_on_columns(levels=3, column_m=0.3, slab_m=0.2, storey_m=1.5, span_m=4.0, overhang_m=6.0, depth_m=2.0):
    """Slabs on columns (Fig. 13): three base columns and slabs overhanging to the right."""
    blocks = [box_block("ground", (-2, -1, -0.4), (span_m + overhang_m + 4, depth_m + 2, 0.4), support=True)]
    z = 0.0
    xs = [0.0, span_m / 2 - column_m / 2, span_m - column_m]
    for lev in range(levels):
        for k, x in enumerate(xs):
            blocks.append(box_block(f"c{lev}_{k}", (x, depth_m / 2 - column_m / 2, z), (column_m, column_m, storey_m)))
        z += storey_m
        blocks.append(box_block(f"slab{lev}", (0.0, 0.0, z), (span_m + overhang_m * (lev + 1) / levels, depth_m, slab_m)))
        z += slab_m
    return _assembly(blocks, "slabs on columns (Fig. 13)")


TORUS_PRESETS = {232: (16, 16, 3), 400: (24, 18, 4), 576: (28, 22, 5)}


def half_torus(blocks=232, major_m=6.0, minor_m=2.5, thickness_m=0.35, doors=4, door_width=2, door_rows=None):
    """Half torus (a ring vault) with doors (Fig. 14): ``blocks`` of 232, 400 or 576.

    ``major × minor`` segments around the ring and over the tube; each of ``doors`` doors
    removes ``door_width × door_rows`` blocks on the outer side, from the ground up.
    """
    if blocks in TORUS_PRESETS:
        n_major, n_minor, rows = TORUS_PRESETS[blocks]
    else:
        raise ValueError(f"expected blocks in {sorted(TORUS_PRESETS)}, got {blocks}")
    if door_rows is not None:
        rows = door_rows
    removed = set()
    for d in range(doors):
        start = d * n_major // doors
        for w in range(door_width):
            for j in range(rows):
                removed.add(((start + w) % n_major, j))
    out = [box_block("ground", (-major_m - minor_m - 1, -major_m - minor_m - 1, -0.5),
                     (2 * (major_m + minor_m + 1),) * 2 + (0.5,), support=True)]
    ri, ro = minor_m - thickness_m / 2, minor_m + thickness_m / 2
    for i in range(n_major):
        p0, p1 = 2 * math.pi * i / n_major, 2 * math.pi * (i + 1) / n_major
        for j in range(n_minor):
            if (i, j) in removed:
                continue
            t0, t1 = math.pi * j / n_minor, math.pi * (j + 1) / n_minor  # 0 = outer springing

            def pt(rho, th, ph):
                r = major_m + rho * math.cos(th)
                return (r * math.cos(ph), r * math.sin(ph), rho * math.sin(th))

            bottom = [pt(ri, t0, p0), pt(ro, t0, p0), pt(ro, t0, p1), pt(ri, t0, p1)]
            top = [pt(ri, t1, p0), pt(ro, t1, p0), pt(ro, t1, p1), pt(ri, t1, p1)]
            out.append(hexahedron(f"t{i}_{j}", bottom + top))
    return _assembly(out, f"half torus, {len(out) - 1} blocks (Fig. 14)")


def prism(block_id, polygon_xz, y0, y1, support=False):
    """A block extruded along y from a convex polygon in the xz plane (listed either way round)."""
    from .geometry import volume_centroid
    k = len(polygon_xz)
    V = [(x, y0, z) for x, z in polygon_xz] + [(x, y1, z) for x, z in polygon_xz]
    faces = [tuple(range(k - 1, -1, -1)), tuple(range(k, 2 * k))]
    faces += [(i, (i + 1) % k, k + (i + 1) % k, k + i) for i in range(k)]
    vol, _ = volume_centroid(np.array(V, float), [np.array(f) for f in faces])
    if vol < 0:
        faces = [tuple(reversed(f)) for f in faces]
    return Block(block_id, tuple(tuple(_r(c) for c in p) for p in V), tuple(faces), support)


def barrel_vault(voussoirs=8, segments=3, radius_m=3.0, thickness_m=0.3, wall_height_m=3.0, wall_m=0.4,
                 pier_m=0.6, gap_m=1.2, pier_height_m=2.0, flyer_m=0.35, segment_m=1.0):
    """Barrel vault on walls with flying buttresses (Fig. 15).

    Each wall segment is propped by a flying buttress: a sloping five-sided strut whose
    vertical end bears on the wall's outer face (from 0.5 m above the pier top, over
    ``2 · flyer_m``) and whose horizontal foot rests on a free-standing pier ``gap_m``
    outside the wall.
    """
    seg = segment_m
    blocks = [box_block("ground", (-radius_m - gap_m - pier_m - 2, -1, -0.4),
                        (2 * (radius_m + gap_m + pier_m + 2), segments * seg + 2, 0.4), support=True)]
    h = wall_height_m
    for s in range(segments):
        y0, y1 = s * seg, (s + 1) * seg
        for side, sgn in (("L", -1), ("R", 1)):
            xc = sgn * radius_m
            blocks.append(box_block(f"wall{side}{s}", (xc - wall_m / 2, y0, 0), (wall_m, seg, h)))
            xw = xc + sgn * wall_m / 2                       # the wall's outer face
            x_in = xw + sgn * gap_m                          # pier's face towards the wall
            x_out = x_in + sgn * pier_m
            blocks.append(box_block(f"pier{side}{s}", (min(x_in, x_out), y0 + 0.2, 0),
                                    (pier_m, seg - 0.4, pier_height_m)))
            zp = pier_height_m
            zw0, zw1 = zp + 0.5, min(zp + 0.5 + 2 * flyer_m, 0.95 * h)
            poly = [(x_out, zp), (x_in, zp), (xw, zw0), (xw, zw1), (x_out, zp + flyer_m)]
            blocks.append(prism(f"flyer{side}{s}", poly, y0 + 0.2, y1 - 0.2))
        for b in arch_voussoirs(voussoirs, radius_m, thickness_m, seg, prefix=f"a{s}_", z0_m=h):
            V = tuple((x, y + y0, z) for x, y, z in b.vertices)
            blocks.append(Block(b.id, V, b.faces, False))
    return _assembly(blocks, "barrel vault with flying buttresses (Fig. 15)")


def brick_wall(rows=6, bricks=8, brick_m=(0.4, 0.2, 0.15)):
    """Running-bond wall of bricks on a ground slab."""
    L, D, Hh = brick_m
    blocks = [box_block("ground", (-1, -0.5, -0.3), (bricks * L + 2, D + 1, 0.3), support=True)]
    for r in range(rows):
        x = 0.0 if r % 2 == 0 else -L / 2
        pieces = []
        if r % 2:
            pieces.append((0.0, L / 2))
            x = L / 2
        while x + L <= bricks * L + 1e-9:
            pieces.append((x, L))
            x += L
        if r % 2:
            pieces.append((x, bricks * L - x))
        for k, (x0, w) in enumerate(pieces):
            if w > 1e-9:
                blocks.append(box_block(f"k{r}_{k}", (x0, 0, r * Hh), (w, D, Hh)))
    return _assembly(blocks, f"brick wall {rows} x {bricks}")


def cable_bridge(span_m=6.0, deck_blocks=6, tower_m=4.0, deck_m=0.3, width_m=1.5, both_edges=0):
    """Cable-stayed deck (Fig. 1): deck blocks cantilevered from a tower, hung by cables.

    With the default ``both_edges=0`` the stays hold only the deck's south edge, so every
    block would twist about the deck axis: infeasible, as the figure's input. ``both_edges=1``
    stays both edges and stands.
    """
    blocks = [box_block("ground", (-3, -2, -0.5), (span_m + 6, width_m + 4, 0.5), support=True),
              box_block("abutL", (-1, 0, 0), (1, width_m, 1.0), support=True)]
    L = span_m / deck_blocks
    for i in range(deck_blocks):
        blocks.append(box_block(f"deck{i}", (i * L, 0, 1.0 - deck_m), (L, width_m, deck_m)))
    blocks.append(box_block("tower", (-1, 0, 1.0), (1, width_m, tower_m), support=True))
    cables = []
    for i in range(deck_blocks):
        for y in ((0.0, width_m) if both_edges else (0.0,)):
            cables.append(Cable(f"c{i}_{'s' if y == 0 else 'n'}",
                                CableEnd((-0.5, y + (0.1 if y == 0 else -0.1), 1.0 + tower_m - 0.2), "tower"),
                                CableEnd(((i + 0.5) * L, y, 1.0), f"deck{i}"), 0.05))
    return _assembly(blocks, "cable bridge (Fig. 1)", cables=cables)


MODELS = {
    "t": t_shape, "arch": semicircular_arch, "arch_on_columns": arch_on_columns, "stack": stack,
    "harmonic_stack": harmonic_stack, "shell": shell, "slabs": slabs_on_columns, "torus": half_torus,
    "barrel_vault": barrel_vault, "wall": brick_wall, "cable_bridge": cable_bridge,
}


EXAMPLES = (
    ("01_t_shape", "t", {"bar_left_m": -2.0}),
    ("02_arch_12_voussoirs", "arch", {}),
    ("03_arch_on_columns", "arch_on_columns", {}),
    ("04_stack_of_eight", "stack", {}),
    ("05_harmonic_stack", "harmonic_stack", {"n": 4, "factor": 0.99}),
    ("06_shell", "shell", {}),
    ("07_slabs_on_columns", "slabs", {"overhang_m": 6.0}),
    ("08_half_torus_232", "torus", {"blocks": 232}),
    ("09_half_torus_400", "torus", {"blocks": 400}),
    ("10_half_torus_576", "torus", {"blocks": 576}),
    ("11_barrel_vault", "barrel_vault", {}),
    ("12_cable_bridge", "cable_bridge", {}),
    ("13_brick_wall", "wall", {}),
)


def compact_json(assembly):
    """The assembly's JSON with one block per line (valid for ``Assembly.from_json``)."""
    import json
    d = assembly.to_dict()
    head = {k: v for k, v in d.items() if k not in ("blocks", "cables")}
    lines = ["{" + json.dumps(head, allow_nan=False)[1:-1] + ","]
    lines.append(' "blocks": [')
    lines.append(",\n".join("  " + json.dumps(b, allow_nan=False, separators=(",", ":")) for b in d["blocks"]))
    lines.append(' ],')
    lines.append(' "cables": [' + ",\n".join(json.dumps(c, allow_nan=False, separators=(",", ":")) for c in d["cables"]) + ']')
    lines.append("}")
    return "\n".join(lines) + "\n"


def write_examples(folder="examples/assemblies"):
    """Write every model of :data:`EXAMPLES` to ``folder`` as ``NN_name.json``."""
    import os
    os.makedirs(folder, exist_ok=True)
    for name, model, kw in EXAMPLES:
        with open(os.path.join(folder, name + ".json"), "w", encoding="utf-8") as fh:
            fh.write(compact_json(MODELS[model](**kw)))


def pointed_arch_voussoirs(n, span_m, thickness_m, offset_fraction=0.25, depth_m=0.5, prefix="v", z0_m=0.0,
                           x0_m=0.0):
    """Blocks of a pointed arch of ``n`` voussoirs (``n`` even: the crown is a vertical joint).

    Each half is an arc whose centre lies ``offset_fraction · span`` past the middle on the
    other side (0 gives the semicircle, 0.5 the equilateral arch), radius ``span/2 + offset``
    on the centre line; the half's last voussoir is cut by the vertical crown plane x = x0.
    """
    if n < 2 or n % 2:
        raise ValueError(f"a pointed arch meets at a crown joint: it needs an even number of voussoirs, got {n}")
    e = offset_fraction * span_m
    R = span_m / 2 + e
    ri, ro = R - thickness_m / 2, R + thickness_m / 2
    if ri <= e:
        raise ValueError("the pointed arch is thicker than its arcs allow (the inner arcs would not meet): "
                         "make it thinner or less pointed")
    half = n // 2
    out = []
    for side, sgn in (("L", 1), ("R", -1)):
        c = sgn * e                     # the left half's centre is right of the middle, and vice versa
        a_start = math.pi if sgn > 0 else 0.0
        a_apex = math.acos(-c / R)      # where the centre line meets x = 0
        for i in range(half):
            a0 = a_start + (a_apex - a_start) * i / half
            a1 = a_start + (a_apex - a_start) * (i + 1) / half
            pts = [(c + ri * math.cos(a0), ri * math.sin(a0)), (c + ro * math.cos(a0), ro * math.sin(a0))]
            if i == half - 1:           # the crown voussoir ends on the vertical joint x = 0
                pts += [(0.0, math.sqrt(ro ** 2 - c ** 2)), (0.0, math.sqrt(ri ** 2 - c ** 2))]
            else:
                pts += [(c + ro * math.cos(a1), ro * math.sin(a1)), (c + ri * math.cos(a1), ri * math.sin(a1))]
            k = i if sgn > 0 else n - 1 - i
            out.append(prism(f"{prefix}{k}", [(x0_m + x, z0_m + z) for x, z in pts], 0.0, depth_m))
    out.sort(key=lambda b: int(b.id[len(prefix):]))
    return out


def dome(meridians=16, rings=8, radius_m=5.0, thickness_m=0.5, friction=0.7):
    """Hemispherical dome of ``meridians × rings`` voussoirs and a crown plug, on a ground slab.

    Block (i, j) lies between azimuths 2πi/m and 2π(i+1)/m and elevations θ_j, θ_(j+1) with
    θ_k = k · 90° / (rings + 1), inner and outer radius ``radius ∓ thickness/2`` (centre-line
    radius ``radius_m``). Its eight corners lie on two meridian planes and two cones, so every
    face is planar (each is an isosceles trapezoid) and neighbours share faces exactly. The
    last 90°/(rings + 1) is one plug: the frustum between the inner and the outer ring at
    θ_rings (its sides are the top ring's bed joints), as a crown stone.
    """
    if meridians < 3 or rings < 1:
        raise ValueError("a dome needs at least 3 meridians and 1 ring")
    if not 0 < thickness_m < radius_m:
        raise ValueError("the dome's thickness must be positive and less than its radius")
    ri, ro = radius_m - thickness_m / 2, radius_m + thickness_m / 2
    blocks = [box_block("ground", (-ro - 1, -ro - 1, -0.5), (2 * ro + 2, 2 * ro + 2, 0.5), support=True)]

    def pt(r, th, ph):
        return (r * math.cos(th) * math.cos(ph), r * math.cos(th) * math.sin(ph), r * math.sin(th))

    th = [k * (math.pi / 2) / (rings + 1) for k in range(rings + 1)]
    for j in range(rings):
        for i in range(meridians):
            p0, p1 = 2 * math.pi * i / meridians, 2 * math.pi * (i + 1) / meridians
            bottom = [pt(ri, th[j], p0), pt(ro, th[j], p0), pt(ro, th[j], p1), pt(ri, th[j], p1)]
            top = [pt(ri, th[j + 1], p0), pt(ro, th[j + 1], p0), pt(ro, th[j + 1], p1), pt(ri, th[j + 1], p1)]
            blocks.append(hexahedron(f"d{j}_{i}", bottom + top))
    t = th[-1]
    inner = [pt(ri, t, 2 * math.pi * i / meridians) for i in range(meridians)]
    outer = [pt(ro, t, 2 * math.pi * i / meridians) for i in range(meridians)]
    V = inner + outer
    m = meridians
    faces = [tuple(range(m - 1, -1, -1)), tuple(range(m, 2 * m))]
    faces += [(i, (i + 1) % m, m + (i + 1) % m, m + i) for i in range(m)]
    from .geometry import volume_centroid
    vol, _ = volume_centroid(np.array(V, float), [np.array(f) for f in faces])
    if vol < 0:
        faces = [tuple(reversed(f)) for f in faces]
    blocks.append(Block("crown", tuple(tuple(_r(c) for c in p) for p in V), tuple(faces), False))
    return _assembly(blocks, f"dome {meridians} x {rings}", friction=friction)


def wall_with_openings(rows=8, bricks=10, brick_m=(0.4, 0.2, 0.15), bond="running", openings=1,
                       opening_bricks=2, opening_rows=4, friction=0.7):
    """A brick wall on a ground slab with ``openings`` openings spread along it, each under a lintel.

    ``bond`` "running" offsets every other course by half a brick (half bricks at its ends);
    "stack" puts brick on brick. Each opening is ``opening_bricks`` bricks wide and
    ``opening_rows`` courses high from the ground, centred in its share of the wall and
    aligned to the half-brick grid; the course above it holds one lintel block reaching half
    a brick past each side (a wall with an opening and no lintel is no wall).
    """
    L, D, H = brick_m
    if bond not in ("running", "stack"):
        raise ValueError(f"bond is 'running' or 'stack', got {bond!r}")
    if rows < 1 or bricks < 1:
        raise ValueError("a wall needs at least one course of one brick")
    width = bricks * L
    holes = []                  # (x0, x1) of each opening, on the half-brick grid
    if openings and opening_bricks > 0 and opening_rows > 0:
        if opening_rows >= rows:
            raise ValueError(f"an opening of {opening_rows} courses leaves no course above it for the lintel "
                             f"(the wall has {rows}): make it lower or the wall taller")
        share = width / openings
        for k in range(openings):
            mid = share * (k + 0.5)
            x0 = round((mid - opening_bricks * L / 2) / (L / 2)) * (L / 2)
            holes.append((x0, x0 + opening_bricks * L))
        edges = [0.0] + [x for h in holes for x in (h[0] - L / 2, h[1] + L / 2)] + [width]
        if any(b - a < -1e-9 for a, b in zip(edges, edges[1:])):
            raise ValueError(f"{openings} openings of {opening_bricks} bricks do not fit in a wall of {bricks} "
                             "bricks with half a brick of wall on each side of every lintel")
    blocks = [box_block("ground", (-1, -0.5, -0.3), (width + 2, D + 1, 0.3), support=True)]
    for r in range(rows):
        cuts = {0.0, width}
        x = L / 2 if (bond == "running" and r % 2) else L
        while x < width - 1e-9:
            cuts.add(round(x, 9))
            x += L
        gaps = []               # x-ranges taken by an opening (below its top) or by its lintel
        lintels = []
        for x0, x1 in holes:
            if r < opening_rows:
                gaps.append((x0, x1))
                cuts.update((x0, x1))
            elif r == opening_rows:
                a, b = max(x0 - L / 2, 0.0), min(x1 + L / 2, width)
                lintels.append((a, b))
                gaps.append((a, b))
                cuts.update((a, b))
        xs = sorted(cuts)
        k = 0
        for a, b in zip(xs, xs[1:]):
            if b - a < 1e-9 or any(g0 - 1e-9 <= a and b <= g1 + 1e-9 for g0, g1 in gaps):
                continue
            blocks.append(box_block(f"k{r}_{k}", (a, 0, r * H), (b - a, D, H)))
            k += 1
        for n, (a, b) in enumerate(lintels):
            blocks.append(box_block(f"lintel{n}", (a, 0, r * H), (b - a, D, H)))
    return _assembly(blocks, f"wall {rows} x {bricks}" + (f", {len(holes)} opening{'s' if len(holes) != 1 else ''}" if holes else ""),
                     friction=friction)
