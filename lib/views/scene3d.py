"""3D scenes as arrays, pure: a block assembly or a building in, triangle meshes and line sets out.

What the browser's WebGL view (``lib.widgets.view3d``) draws, and nothing else: no widgets, no
camera, no pixels. The browser orbits, pans and zooms on its own; the kernel sends these arrays
only when the document or the result changes, and colours alone (:func:`assembly_colours`,
:attr:`Mesh.colours`) when only the colouring changes.

- Masonry (Whiting et al. 2012): :func:`assembly_mesh` merges every block into one mesh (one
  draw call for the 576-block torus), coloured as the 2D view colours blocks
  (``lib.views.masonry``: block, support and constraint colours); :func:`assembly_overlays` gives
  the interfaces in tension or compression (a translucent mesh), the interface resultants and the
  descent direction −∇y (arrows), and the selected block's edges.
- Structure (Steiner et al. 2016): :func:`building_mesh` stacks the storeys at their heights:
  walls (the envelope's outline and the rooms' sides) with their doors and windows cut out, the
  slabs, real and wall columns and real beams, coloured by kinds, utilisation ω/Ω or FE load over
  tributary load with the plan's colour functions (``lib.views.plan``), so a wall in 3D has the
  colour of the wall beam the plan draws on it.

Every triangle knows what it belongs to (:attr:`Mesh.owner` into :attr:`Mesh.parts`), so a
click in the browser (a triangle index) names a block or an element.

Units: metres, z up, as the documents. Colours: ``0xRRGGBB`` integers (what WebGL libraries
take per vertex).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Optional

import numpy as np

from lib.views.draw import hex_rgb
from lib.views.masonry import (BLOCK_COLOUR, COMPRESSION_COLOUR, CONSTRAINT_COLOURS, EDGE_COLOUR, FORCE_COLOUR,
                               GRADIENT_COLOUR, MAX_RESULTANTS, SELECTION_COLOUR, SUPPORT_COLOUR, TENSION_COLOUR,
                               model_radius)

# -- colours ---------------------------------------------------------------------------------------


def rgb_int(colour: str) -> int:
    """``"#rrggbb"`` as the integer ``0xRRGGBB``.

    >>> hex(rgb_int("#1f6feb"))
    '0x1f6feb'
    """
    r, g, b = hex_rgb(colour)
    return (int(r) << 16) | (int(g) << 8) | int(b)


def mix(colour: str, other: str, t: float) -> str:
    """``colour`` moved a share ``t`` toward ``other`` (both ``#rrggbb``)."""
    a, b = np.array(hex_rgb(colour), float), np.array(hex_rgb(other), float)
    r, g, bb = (int(round(x)) for x in a + (b - a) * t)
    return f"#{r:02x}{g:02x}{bb:02x}"


# -- geometry containers ---------------------------------------------------------------------------


@dataclass(frozen=True)
class Part:
    """What a group of triangles is: ``kind`` (``"block"``, ``"wall"``, ``"column"``, ``"beam"``,
    ``"slab"``), the level (None for blocks), the document's id of the element (a block id; for a
    wall, the plan rectangle whose side it is: ``"boundary"``, a projection or a room; a real
    column's or beam's own id) and, for a member of the structural grid, its ``(kind, index)`` in
    the level's grid (what the plan's ``PlanView.target`` holds)."""

    kind: str
    id: str
    level: Optional[int] = None
    grid: Optional[tuple] = None
    side: Optional[str] = None


@dataclass(frozen=True, eq=False)
class Mesh:
    """Triangles: ``vertices`` (n, 3) float32 m, ``indices`` (m, 3) uint32 counter-clockwise seen
    from outside, ``colours`` (n,) uint32 ``0xRRGGBB`` per vertex, ``owner`` (m,) int32: the part of
    each triangle, ``parts`` the :class:`Part` list, ``vertex_owner`` (n,) int32 likewise per vertex
    (a vertex belongs to one part: parts share none, so a part's colour is its vertices')."""

    vertices: np.ndarray
    indices: np.ndarray
    colours: np.ndarray
    owner: np.ndarray
    vertex_owner: np.ndarray
    parts: tuple = ()

    @property
    def n_triangles(self) -> int:
        return int(len(self.indices))

    def volume_m3(self, part: Optional[int] = None) -> float:
        """Enclosed volume by the divergence theorem (Σ v0·(v1×v2)/6 over the triangles), of the
        whole mesh or of one part: exact for closed, outward-oriented surfaces."""
        tri = self.indices if part is None else self.indices[self.owner == part]
        v = self.vertices.astype(float)[tri]
        return float(np.einsum("ij,ij->i", v[:, 0], np.cross(v[:, 1], v[:, 2])).sum() / 6.0)

    def area_m2(self) -> float:
        v = self.vertices.astype(float)[self.indices]
        return float(0.5 * np.linalg.norm(np.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0]), axis=1).sum())

    def bounds(self):
        """((xmin, ymin, zmin), (xmax, ymax, zmax)) of the vertices (m)."""
        v = self.vertices.astype(float)
        return tuple(map(float, v.min(0))), tuple(map(float, v.max(0)))

    def part_of_triangle(self, k: int) -> Optional[Part]:
        """The part a triangle index (what a click in the browser reports) belongs to."""
        if 0 <= k < len(self.owner):
            return self.parts[int(self.owner[k])]
        return None

    def with_colours(self, part_colours) -> "Mesh":
        """The same geometry with one colour (``0xRRGGBB``) per part."""
        return Mesh(self.vertices, self.indices, vertex_colours(self, part_colours), self.owner,
                    self.vertex_owner, self.parts)


def vertex_colours(mesh: Mesh, part_colours) -> np.ndarray:
    """Per-vertex colours (uint32) from one ``0xRRGGBB`` per part."""
    pc = np.asarray(part_colours, dtype=np.uint32)
    if len(pc) != len(mesh.parts):
        raise ValueError(f"expected {len(mesh.parts)} colours, one per part, got {len(pc)}")
    return pc[mesh.vertex_owner] if len(mesh.vertex_owner) else np.zeros(0, np.uint32)


@dataclass(frozen=True, eq=False)
class Lines:
    """Line segments: ``points`` (2k, 3) float32 m, segment i from ``points[2i]`` to
    ``points[2i+1]``; one ``colour`` and a width in pixels."""

    name: str
    points: np.ndarray
    colour: int
    width_px: float = 1.5

    @property
    def n_segments(self) -> int:
        return len(self.points) // 2


@dataclass(frozen=True, eq=False)
class Arrows:
    """Arrows: ``origins`` (k, 3) and ``vectors`` (k, 3) in metres, one ``colour``."""

    name: str
    origins: np.ndarray
    vectors: np.ndarray
    colour: int


@dataclass(frozen=True, eq=False)
class Overlays:
    """What is drawn over the blocks: a translucent mesh of interfaces (tension blue, compression
    green, as the 2D view), resultant and gradient arrows and line sets (the selection's edges)."""

    interfaces: Optional[Mesh] = None
    arrows: tuple = ()
    lines: tuple = ()


def _merge(pieces, parts) -> Mesh:
    """One mesh from ``(vertices (n, 3), triangles (m, 3), part index, 0xRRGGBB)`` pieces."""
    verts, tris, owner, vowner, cols = [], [], [], [], []
    base = 0
    for V, T, p, colour in pieces:
        V = np.asarray(V, float).reshape(-1, 3)
        T = np.asarray(T, np.int64).reshape(-1, 3)
        verts.append(V)
        tris.append(T + base)
        owner.append(np.full(len(T), p, np.int32))
        vowner.append(np.full(len(V), p, np.int32))
        cols.append(np.full(len(V), colour, np.uint32))
        base += len(V)
    if not verts:
        z = np.zeros((0, 3))
        return Mesh(z.astype(np.float32), np.zeros((0, 3), np.uint32), np.zeros(0, np.uint32),
                    np.zeros(0, np.int32), np.zeros(0, np.int32), tuple(parts))
    return Mesh(np.concatenate(verts).astype(np.float32), np.concatenate(tris).astype(np.uint32),
                np.concatenate(cols), np.concatenate(owner), np.concatenate(vowner), tuple(parts))


def fan_triangles(faces) -> np.ndarray:
    """Triangles (m, 3) of convex polygon faces, each a fan from its first vertex: a face of k
    vertices gives k − 2 triangles, wound as the face (counter-clockwise from outside)."""
    out = [(f[0], f[i], f[i + 1]) for f in faces for i in range(1, len(f) - 1)]
    return np.array(out, np.int64).reshape(-1, 3)


# -- Masonry -----------------------------------------------------------------------------------------


def block_colours(assembly, constraints=frozenset(), selection: Optional[str] = None) -> np.ndarray:
    """One ``0xRRGGBB`` per block, as ``lib.views.masonry`` fills them: supports grey, blocks sand,
    a constrained block in its constraint's colour; the selected block lightened toward the
    selection magenta (its edges are drawn too, :func:`assembly_overlays`)."""
    kinds = dict(constraints)
    out = []
    for b in assembly.blocks:
        c = SUPPORT_COLOUR if b.support else BLOCK_COLOUR
        if b.id in kinds:
            c = CONSTRAINT_COLOURS[kinds[b.id]]
        if selection is not None and b.id == selection:
            c = mix(c, SELECTION_COLOUR, 0.55)
        out.append(rgb_int(c))
    return np.array(out, np.uint32)


def assembly_mesh(assembly, block_colours_=None) -> Mesh:
    """Every block of an assembly in one mesh (one draw call), a part per block.

    Parameters
    ----------
    assembly : lib.model.Assembly
    block_colours_ : sequence of int, optional
        ``0xRRGGBB`` per block (default :func:`block_colours`, no constraint, no selection).

    Returns
    -------
    Mesh
        A block's faces as fans of triangles (a face of k vertices gives k − 2), on the block's
        own vertices (no vertex is shared between blocks, so a block's colour is its own).
    """
    cols = block_colours(assembly) if block_colours_ is None else np.asarray(block_colours_, np.uint32)
    if len(cols) != len(assembly.blocks):
        raise ValueError(f"expected {len(assembly.blocks)} block colours, got {len(cols)}")
    parts = [Part("block", b.id) for b in assembly.blocks]
    pieces = [(np.array(b.vertices, float), fan_triangles(b.faces), k, int(cols[k]))
              for k, b in enumerate(assembly.blocks)]
    return _merge(pieces, parts)


def block_edges(assembly, block_ids=None) -> np.ndarray:
    """(2k, 3) end points of the edges of the blocks named (all by default), each edge once."""
    want = None if block_ids is None else set(block_ids)
    pts = []
    for b in assembly.blocks:
        if want is not None and b.id not in want:
            continue
        V = np.array(b.vertices, float)
        seen = set()
        for f in b.faces:
            for i in range(len(f)):
                a, c = f[i], f[(i + 1) % len(f)]
                key = (min(a, c), max(a, c))
                if key not in seen:
                    seen.add(key)
                    pts += [V[a], V[c]]
    return np.array(pts, np.float32).reshape(-1, 3)


def assembly_edges(assembly, lift: float = 0.004) -> np.ndarray:
    """(2k, 3) end points of every block's edges, each pushed out from its block's centroid by
    ``lift`` of the block's size, so that a line drawn with depth testing lies just in front of
    the faces it borders (on them, half of it would hide in them): the joints the 2D view
    outlines."""
    pts = []
    for b in assembly.blocks:
        V = np.array(b.vertices, float)
        c = V.mean(axis=0)
        size = float(np.linalg.norm(V.max(0) - V.min(0))) or 1.0
        d = V - c
        n = np.linalg.norm(d, axis=1, keepdims=True)
        V = V + lift * size * d / np.where(n > 0, n, 1)
        seen = set()
        for f in b.faces:
            for i in range(len(f)):
                a, e = f[i], f[(i + 1) % len(f)]
                if (min(a, e), max(a, e)) not in seen:
                    seen.add((min(a, e), max(a, e)))
                    pts += [V[a], V[e]]
    return np.array(pts, np.float32).reshape(-1, 3)


def assembly_overlays(assembly, analysis=None, gradient=None, selection: Optional[str] = None,
                      show_forces: bool = True, show_gradient: bool = True) -> Overlays:
    """What the 2D view draws over the blocks, in 3D.

    Parameters
    ----------
    assembly : lib.model.Assembly
    analysis : AnalysisResult, optional
        Interfaces: translucent polygons, blue (in tension, only when the model does not stand;
        a standing model's QP residual of about 1e-6 of the weight is not tension) or green, and
        their resultants as black arrows (a quarter of the model's radius for the largest; up to
        :data:`lib.views.masonry.MAX_RESULTANTS` interfaces, beyond which they hide the model).
    gradient : GradientResult, optional
        For a model that does not stand, −∇y at the vertices (yellow arrows, 0.15 of the radius
        for the largest; components under 5 % of the largest are left out), as in 2D.
    selection : str, optional
        A block id: its edges in the selection magenta.

    Returns
    -------
    Overlays
    """
    _, radius = model_radius(assembly)
    interfaces, arrows, lines = None, [], []
    if analysis is not None and show_forces and getattr(analysis, "interfaces", None):
        wt = max(analysis.total_weight_kN, 1e-12)
        pieces, parts = [], []
        for k, i in enumerate(analysis.interfaces):
            P = np.array(i.points, float)
            if len(P) < 3:
                continue
            t = max(i.tension_kN)
            tense = t > 1e-6 * wt and not analysis.feasible
            n = np.array(i.normal, float)
            # both sides, lifted off the faces they lie on so that they are not hidden in them
            faces = [list(range(len(P))), list(range(len(P)))[::-1]]
            off = 0.004 * radius
            for sgn, f in zip((1.0, -1.0), faces):
                V = P + sgn * off * n
                if _fan_normal(V, f) @ n * sgn < 0:
                    f = f[::-1]
                pieces.append((V, fan_triangles([f]), len(parts), rgb_int(TENSION_COLOUR if tense
                                                                            else COMPRESSION_COLOUR)))
            parts.append(Part("interface", "–".join(i.blocks)))
        if pieces:
            interfaces = _merge(pieces, parts)
        if len(analysis.interfaces) <= MAX_RESULTANTS:
            rmax = max(np.linalg.norm(i.resultant_kN) for i in analysis.interfaces) or 1.0
            o, v = [], []
            for i in analysis.interfaces:
                if i.resultant_point is not None:
                    o.append(i.resultant_point)
                    v.append(np.array(i.resultant_kN, float) / rmax * 0.25 * radius)
            if o:
                arrows.append(Arrows("forces", np.array(o, np.float32), np.array(v, np.float32),
                                     rgb_int(FORCE_COLOUR)))
    if gradient is not None and show_gradient and not getattr(analysis, "feasible", False):
        G = [np.array(g, float) for g in gradient.by_block]
        gmax = max((np.abs(g).max() for g in G if g.size), default=0.0)
        if gmax > 0:
            o, v = [], []
            for blk, g in zip(assembly.blocks, G):
                if blk.support:
                    continue
                for p, d in zip(blk.vertices, g):
                    if np.linalg.norm(d) >= 0.05 * gmax:
                        o.append(p)
                        v.append(-d / gmax * 0.15 * radius)
            if o:
                arrows.append(Arrows("gradient", np.array(o, np.float32), np.array(v, np.float32),
                                     rgb_int(GRADIENT_COLOUR)))
    if selection is not None and any(b.id == selection for b in assembly.blocks):
        lines.append(Lines("selection", block_edges(assembly, [selection]), rgb_int(SELECTION_COLOUR), 3.0))
    return Overlays(interfaces, tuple(arrows), tuple(lines))


def _fan_normal(V, f):
    q = V[f]
    return 0.5 * np.cross(q, np.roll(q, -1, axis=0)).sum(axis=0)


EDGE_RGB = rgb_int(EDGE_COLOUR)


def mix_int(colour: int, other: int, t: float) -> int:
    """``mix`` for ``0xRRGGBB`` integers."""
    return rgb_int(mix(f"#{colour:06x}", f"#{other:06x}", t))


def part_colours(mesh: Mesh) -> np.ndarray:
    """One colour per part, read back from the mesh's vertex colours (a part's vertices share one)."""
    out = np.zeros(len(mesh.parts), np.uint32)
    out[mesh.vertex_owner] = mesh.colours
    return out


def selected_parts(mesh: Mesh, ident: Optional[str] = None, level: Optional[int] = None,
                   grid: Optional[tuple] = None) -> list:
    """Indices of the parts a selection names: by the structural grid's ``(kind, index)`` on
    ``level`` (what the plan's ``PlanView.target`` holds), else by document id (on ``level`` if
    given: the boundary's id is the same on every storey)."""
    if grid is not None:
        return [k for k, p in enumerate(mesh.parts) if p.grid == tuple(grid) and p.level == level]
    if ident is None:
        return []
    return [k for k, p in enumerate(mesh.parts) if p.id == ident and (level is None or p.level == level)]


def part_edges(mesh: Mesh, ident: Optional[str] = None, level: Optional[int] = None, grid: Optional[tuple] = None,
               parts=None) -> np.ndarray:
    """(2k, 3) end points of the outline of the parts :func:`selected_parts` names (or of the
    part indices ``parts``): the triangle edges that are not shared by two coplanar triangles of
    the same parts, so a box's outline is its 12 edges and not its faces' diagonals."""
    want = list(parts) if parts is not None else selected_parts(mesh, ident, level, grid)
    if not want:
        return np.zeros((0, 3), np.float32)
    sel = np.isin(mesh.owner, want)
    tris = mesh.indices[sel].astype(np.int64)
    V = mesh.vertices.astype(float)
    # vertices of a part are keyed by position, so faces of one box (own vertices each) connect
    key = {}
    canon = np.array([key.setdefault(tuple(np.round(V[i], 6)), len(key)) for i in range(len(V))]) \
        if len(V) < 200000 else np.arange(len(V))
    t = canon[tris]
    n = np.cross(V[tris[:, 1]] - V[tris[:, 0]], V[tris[:, 2]] - V[tris[:, 0]])
    nn = np.linalg.norm(n, axis=1, keepdims=True)
    n = n / np.where(nn > 0, nn, 1)
    edges: dict = {}
    for k, (a, b, c) in enumerate(t):
        for u, v in ((a, b), (b, c), (c, a)):
            edges.setdefault((min(u, v), max(u, v)), []).append(k)
    inv = {}
    for i, c in enumerate(canon):
        inv.setdefault(c, i)
    pts = []
    for (u, v), ks in edges.items():
        if len(ks) == 2 and abs(float(n[ks[0]] @ n[ks[1]])) > 1 - 1e-6 and float(n[ks[0]] @ n[ks[1]]) > 0:
            continue           # a diagonal inside a flat face
        pts += [V[inv[u]], V[inv[v]]]
    return np.array(pts, np.float32).reshape(-1, 3)


# -- Structure -------------------------------------------------------------------------------------

SLAB_THICKNESS_M = 0.2        # drawn under each storey's top: the floor of the storey above
REAL_COLUMN_SIDE_M = 0.3
WALL_COLUMN_PROUD_M = 0.04    # a wall column stands this much out of its wall, so that it shows
BEAM_WIDTH_M = 0.2
BEAM_DEPTH_M = 0.3
PARTITION_SHARE = 0.68        # a wall with no wall beam on it: the plan's wall colour, lightened


def box(x0, y0, z0, x1, y1, z1):
    """(8, 3) vertices and (12, 3) outward triangles of an axis-aligned box."""
    V = np.array([[x0, y0, z0], [x1, y0, z0], [x1, y1, z0], [x0, y1, z0],
                  [x0, y0, z1], [x1, y0, z1], [x1, y1, z1], [x0, y1, z1]], float)
    quads = [(0, 3, 2, 1), (4, 5, 6, 7), (0, 1, 5, 4), (1, 2, 6, 5), (2, 3, 7, 6), (3, 0, 4, 7)]
    return V, fan_triangles(quads)


def extrude(polygon, z0, z1):
    """Vertices and outward triangles of a shapely polygon (holes allowed) extruded from z0 to z1."""
    import shapely
    from shapely.geometry.polygon import orient
    poly = orient(polygon, 1.0)
    tris = [np.array(t.exterior.coords)[:3] for t in shapely.constrained_delaunay_triangles(poly).geoms]
    V, T = [], []
    for t in tris:
        if (t[1][0] - t[0][0]) * (t[2][1] - t[0][1]) - (t[1][1] - t[0][1]) * (t[2][0] - t[0][0]) < 0:
            t = t[::-1]
        b = len(V)
        V += [(x, y, z1) for x, y in t]
        T.append((b, b + 1, b + 2))
        b = len(V)
        V += [(x, y, z0) for x, y in t[::-1]]
        T.append((b, b + 1, b + 2))
    for ring in (poly.exterior, *poly.interiors):
        c = np.array(ring.coords)[:-1]
        for i in range(len(c)):
            p, q = c[i], c[(i + 1) % len(c)]
            b = len(V)
            V += [(p[0], p[1], z0), (q[0], q[1], z0), (q[0], q[1], z1), (p[0], p[1], z1)]
            T += [(b, b + 1, b + 2), (b, b + 2, b + 3)]
    return np.array(V, float).reshape(-1, 3), np.array(T, np.int64).reshape(-1, 3)


def level_bases_m(building) -> list:
    """Height of each storey's floor above the ground floor's (m): the storeys stacked."""
    out, z = [], 0.0
    for lv in building.levels:
        out.append(z)
        z += lv.height_m
    return out


def _union(intervals, tol=1e-6):
    out = []
    for a, b in sorted(intervals):
        if out and a <= out[-1][1] + tol:
            out[-1][1] = max(out[-1][1], b)
        else:
            out.append([a, b])
    return [tuple(x) for x in out]


def wall_lines(level):
    """The walls of a level as merged axis-aligned segments: ``(horizontal, vertical)``, each a
    dict ``{line coordinate: [(lo, hi), ...]}`` — the envelope's outline (boundary ∪
    projections; a projection's side inside the boundary is no wall) and every room's sides."""
    hor: dict = {}
    ver: dict = {}
    env = level.envelope()
    polys = list(getattr(env, "geoms", [env]))

    def add(p, q):
        (x0, y0), (x1, y1) = p, q
        if abs(y0 - y1) < 1e-9 and abs(x0 - x1) > 1e-9:
            hor.setdefault(round(y0, 6), []).append((min(x0, x1), max(x0, x1)))
        elif abs(x0 - x1) < 1e-9 and abs(y0 - y1) > 1e-9:
            ver.setdefault(round(x0, 6), []).append((min(y0, y1), max(y0, y1)))

    for poly in polys:
        for ring in (poly.exterior, *poly.interiors):
            c = list(ring.coords)
            for p, q in zip(c, c[1:]):
                add(p, q)
    for room in level.rooms:
        x0, y0, x1, y1 = room.rect
        for p, q in (((x0, y0), (x1, y0)), ((x1, y0), (x1, y1)), ((x0, y1), (x1, y1)), ((x0, y0), (x0, y1))):
            add(p, q)
    return ({k: _union(v) for k, v in hor.items()}, {k: _union(v) for k, v in ver.items()})


@dataclass(frozen=True)
class WallPiece:
    """A straight piece of wall between two nodes of the wall graph, with its drawn extent.

    ``axis`` "x" (running east) or "y" (north), ``at`` its line's other coordinate, ``a`` < ``b``
    the nodes along it, ``lo`` < ``hi`` the extent drawn (the nodes ± half the thickness: a node's
    t × t square belongs to exactly one of the pieces that meet there)."""

    axis: str
    at: float
    a: float
    b: float
    lo: float
    hi: float


def wall_pieces(level, thickness_m: float, split_at=()):
    """Wall pieces of a level whose boxes tile the walls' footprint without overlap.

    Every segment of :func:`wall_lines` is split at every node (its ends, the crossings and
    junctions with the other direction, and the points ``split_at``, e.g. the grid's columns).
    At each node the square of side t goes to one piece, the first of east, west, north, south
    that meets there; that piece runs t/2 past the node and the others stop t/2 short of it. A
    box of perimeter P with walls of thickness t centred on it then has a footprint of P · t.
    """
    hor, ver = wall_lines(level)
    t2 = thickness_m / 2
    pts = {(round(float(x), 6), round(float(y), 6)) for x, y in split_at}
    nodes_h = {y: set() for y in hor}
    nodes_v = {x: set() for x in ver}
    for y, spans in hor.items():
        for a, b in spans:
            nodes_h[y] |= {a, b}
    for x, spans in ver.items():
        for a, b in spans:
            nodes_v[x] |= {a, b}
    for y, hs in hor.items():
        for x, vs in ver.items():
            if any(a - 1e-6 <= x <= b + 1e-6 for a, b in hs) and any(a - 1e-6 <= y <= b + 1e-6 for a, b in vs):
                nodes_h[y].add(x)
                nodes_v[x].add(y)
    for x, y in pts:
        if y in hor and any(a - 1e-6 <= x <= b + 1e-6 for a, b in hor[y]):
            nodes_h[y].add(x)
        if x in ver and any(a - 1e-6 <= y <= b + 1e-6 for a, b in ver[x]):
            nodes_v[x].add(y)
    raw = []
    for y, spans in hor.items():
        for a, b in spans:
            cuts = sorted(s for s in nodes_h[y] if a - 1e-6 <= s <= b + 1e-6)
            raw += [("x", y, p, q) for p, q in zip(cuts, cuts[1:]) if q - p > 1e-6]
    for x, spans in ver.items():
        for a, b in spans:
            cuts = sorted(s for s in nodes_v[x] if a - 1e-6 <= s <= b + 1e-6)
            raw += [("y", x, p, q) for p, q in zip(cuts, cuts[1:]) if q - p > 1e-6]
    # who meets at each node: direction -> piece index
    meet: dict = {}
    for k, (axis, at, p, q) in enumerate(raw):
        for end, d in ((p, "E" if axis == "x" else "N"), (q, "W" if axis == "x" else "S")):
            node = (round(end, 6), round(at, 6)) if axis == "x" else (round(at, 6), round(end, 6))
            meet.setdefault(node, {})[d] = k
    owner = {node: next(ds[d] for d in "EWNS" if d in ds) for node, ds in meet.items()}
    out = []
    for k, (axis, at, p, q) in enumerate(raw):
        na = (round(p, 6), round(at, 6)) if axis == "x" else (round(at, 6), round(p, 6))
        nb = (round(q, 6), round(at, 6)) if axis == "x" else (round(at, 6), round(q, 6))
        lo = p - t2 if owner[na] == k else p + t2
        hi = q + t2 if owner[nb] == k else q - t2
        if hi - lo > 1e-9:
            out.append(WallPiece(axis, float(at), float(p), float(q), float(lo), float(hi)))
    return out


def _opening_spans(level):
    """(axis, line coordinate, s0, s1, sill, head) of every door and window of a level (m)."""
    out = []
    for op in level.openings:
        host = level.host_rect(op.host)
        if host is None:
            continue
        (ax, ay), (bx, by) = op.segment(host)
        if abs(ay - by) < 1e-9:
            out.append(("x", round(ay, 6), min(ax, bx), max(ax, bx), op.sill_m, op.sill_m + op.height_m))
        else:
            out.append(("y", round(ax, 6), min(ay, by), max(ay, by), op.sill_m, op.sill_m + op.height_m))
    return out


def wall_boxes(piece: WallPiece, thickness_m: float, z0: float, height_m: float, openings=()):
    """Boxes (x0, y0, z0, x1, y1, z1) of one wall piece with its openings cut out.

    Openings ``(axis, at, s0, s1, sill, head)`` on the piece's line cut the piece where they
    overlap its nodes' span; along the wall the piece is split at every opening's edge, and each
    part keeps the heights that no opening over it takes (the sill under a window, the lintel
    over it; nothing of a door but the lintel).
    """
    t2 = thickness_m / 2
    holes = [(max(s0, piece.lo), min(s1, piece.hi), sill, head) for axis, at, s0, s1, sill, head in openings
             if axis == piece.axis and abs(at - piece.at) < 1e-6 and min(s1, piece.b) - max(s0, piece.a) > 1e-9]
    cuts = sorted({piece.lo, piece.hi, *[h[0] for h in holes], *[h[1] for h in holes]})
    out = []
    for s, e in zip(cuts, cuts[1:]):
        if e - s < 1e-9:
            continue
        zs = [(0.0, height_m)]
        for a, b, sill, head in holes:
            if a <= s + 1e-9 and b >= e - 1e-9:
                zs = [piece_z for z in zs for piece_z in ((z[0], min(z[1], sill)), (max(z[0], head), z[1]))
                      if piece_z[1] - piece_z[0] > 1e-9]
        for za, zb in zs:
            if piece.axis == "x":
                out.append((s, piece.at - t2, z0 + za, e, piece.at + t2, z0 + zb))
            else:
                out.append((piece.at - t2, s, z0 + za, piece.at + t2, e, z0 + zb))
    return out


def _host_of(level, piece: WallPiece):
    """The plan rectangle whose side a wall piece lies on (``"boundary"``, a projection, a room)
    and that side."""
    m = (piece.a + piece.b) / 2
    x, y = (m, piece.at) if piece.axis == "x" else (piece.at, m)
    for host, r in [("boundary", level.boundary), *[(p.id, p.rect) for p in level.projections],
                    *[(rm.id, rm.rect) for rm in level.rooms]]:
        x0, y0, x1, y1 = r
        if piece.axis == "x" and x0 - 1e-6 <= x <= x1 + 1e-6:
            if abs(y - y0) < 1e-6:
                return host, "south"
            if abs(y - y1) < 1e-6:
                return host, "north"
        if piece.axis == "y" and y0 - 1e-6 <= y <= y1 + 1e-6:
            if abs(x - x0) < 1e-6:
                return host, "west"
            if abs(x - x1) < 1e-6:
                return host, "east"
    return "boundary", None


@dataclass(frozen=True, eq=False)
class BuildingScene:
    """A building in 3D: ``solid`` (walls, columns, beams: opaque) and ``slabs`` (drawn
    translucent, so the storeys below show through)."""

    solid: Mesh
    slabs: Mesh
    bases_m: tuple = field(default=())


def building_scene(building, result=None, colouring: str = "kinds", stage: str = "laid out") -> BuildingScene:
    """Every storey of a building at its height, coloured as the plan colours its grid.

    Parameters
    ----------
    building : lib.model.Building
    result : lib.views.plan.PlanResult, optional
        The structural grids (Steiner §4) and their analyses; without one the document's own
        columns and beams are drawn, in the plan's kind colours, and the slabs are the envelope
        less the voids of the storey above.
    colouring : str
        ``"kinds"``, ``"utilisation"`` (ω/Ω) or ``"fe"`` (FE load over tributary load).
    stage : str
        The optimization stage shown, as ``PlanView.stage``.

    Returns
    -------
    BuildingScene
        A wall piece with a wall beam of the grid on it has that beam's colour; one without
        (a partition) the plan's wall colour lightened; real and wall columns and real beams
        their own colours; slabs blue, or red where infeasible.
    """
    from lib.views import plan_scene as pv

    t = building.materials.wall_thickness_m
    bases = level_bases_m(building)
    solid, solid_parts, slab, slab_parts = [], [], [], []
    partition = rgb_int(mix(pv.WALL, "#ffffff", PARTITION_SHARE))
    for k, lv in enumerate(building.levels):
        z0, h = bases[k], lv.height_m
        view = pv.PlanView(level=k, colour=colouring, stage=stage)
        grid, a = pv.shown_grid(result, view) if result is not None else (None, None)
        ratios = pv.fe_ratios(result.fe, k) if (result is not None and colouring == "fe") else {}
        columns = [] if grid is None else list(zip(grid.columns, a.column_load_kN, a.column_capacity_kN,
                                                   a.column_feasible))
        beams = [] if grid is None else list(zip(grid.beams, a.beam_load_kN, a.beam_capacity_kN, a.beam_feasible))
        # walls, split at the grid's columns so a piece carries at most one wall beam
        openings = _opening_spans(lv)
        for piece in wall_pieces(lv, t, [(c.x, c.y) for c, *_ in columns]):
            m = (piece.a + piece.b) / 2
            colour, grid_ref = partition, None
            for j, (bm, w, cap, ok) in enumerate(beams):
                if bm.kind != "wall":
                    continue
                on = (piece.axis == "x" and abs(bm.y0 - piece.at) < 1e-6 and abs(bm.y1 - piece.at) < 1e-6
                      and min(bm.x0, bm.x1) - 1e-6 <= m <= max(bm.x0, bm.x1) + 1e-6) or \
                     (piece.axis == "y" and abs(bm.x0 - piece.at) < 1e-6 and abs(bm.x1 - piece.at) < 1e-6
                      and min(bm.y0, bm.y1) - 1e-6 <= m <= max(bm.y0, bm.y1) + 1e-6)
                if on:
                    colour = rgb_int(pv._member_colour(view, "beam", ok, w, cap, ratios.get(bm.id), True))
                    grid_ref = ("beam", j)
                    break
            host, side = _host_of(lv, piece)
            p = len(solid_parts)
            solid_parts.append(Part("wall", host, k, grid_ref, side))
            for bx in wall_boxes(piece, t, z0, h, openings):
                solid.append((*box(*bx), p, colour))
        # columns and beams: the grid's, or the document's own without a result
        if grid is None:
            for c in lv.columns:
                s = REAL_COLUMN_SIDE_M / 2
                solid_parts.append(Part("column", c.id, k))
                solid.append((*box(c.x - s, c.y - s, z0, c.x + s, c.y + s, z0 + h), len(solid_parts) - 1,
                              rgb_int(pv.REAL_COL)))
            for bm in lv.beams:
                solid_parts.append(Part("beam", bm.id, k))
                solid.append((*box(*_beam_box(bm.x0, bm.y0, bm.x1, bm.y1, z0 + h - SLAB_THICKNESS_M)),
                              len(solid_parts) - 1, rgb_int(pv.REAL_BEAM)))
        for i, (c, w, cap, ok) in enumerate(columns):
            s = (t / 2 + WALL_COLUMN_PROUD_M) if c.is_wall else REAL_COLUMN_SIDE_M / 2
            colour = rgb_int(pv._member_colour(view, "column", ok, w, cap, ratios.get(c.id), c.is_wall))
            solid_parts.append(Part("column", c.id, k, ("column", i)))
            solid.append((*box(c.x - s, c.y - s, z0, c.x + s, c.y + s, z0 + h), len(solid_parts) - 1, colour))
        for j, (bm, w, cap, ok) in enumerate(beams):
            if bm.kind == "wall":
                continue            # it is the wall under it, coloured as the beam
            colour = rgb_int(pv._member_colour(view, "beam", ok, w, cap, ratios.get(bm.id), False))
            solid_parts.append(Part("beam", bm.id, k, ("beam", j)))
            solid.append((*box(*_beam_box(bm.x0, bm.y0, bm.x1, bm.y1, z0 + h - SLAB_THICKNESS_M)),
                          len(solid_parts) - 1, colour))
        # slabs at the top of the storey
        top = z0 + h
        if grid is not None:
            for i, (s, ok) in enumerate(zip(grid.slabs, a.slab_feasible)):
                if s.is_void:
                    continue
                slab_parts.append(Part("slab", s.id, k, ("slab", i)))
                slab.append((*box(s.rect[0], s.rect[1], top - SLAB_THICKNESS_M, s.rect[2], s.rect[3], top),
                             len(slab_parts) - 1, rgb_int(pv.SLAB if ok else pv.FAIL)))
        else:
            from shapely.geometry import box as sbox
            from shapely.ops import unary_union
            area = lv.envelope()
            above = building.levels[k + 1] if k + 1 < len(building.levels) else None
            if above is not None and above.voids:
                area = area.difference(unary_union([sbox(*v.rect) for v in above.voids]))
            for i, poly in enumerate(getattr(area, "geoms", [area])):
                if poly.area > 1e-9:
                    slab_parts.append(Part("slab", f"{lv.id}-slab{i}", k))
                    slab.append((*extrude(poly, top - SLAB_THICKNESS_M, top), len(slab_parts) - 1,
                                 rgb_int(pv.SLAB)))
    return BuildingScene(_merge(solid, solid_parts), _merge(slab, slab_parts), tuple(bases))


def _beam_box(x0, y0, x1, y1, top_m):
    w = BEAM_WIDTH_M / 2
    xa, xb, ya, yb = min(x0, x1), max(x0, x1), min(y0, y1), max(y0, y1)
    if abs(y1 - y0) < 1e-9:
        return xa, ya - w, top_m - BEAM_DEPTH_M, xb, yb + w, top_m
    return xa - w, ya, top_m - BEAM_DEPTH_M, xb + w, yb, top_m


def building_mesh(building, result=None, colouring: str = "kinds", stage: str = "laid out") -> Mesh:
    """The opaque part of :func:`building_scene` (walls, columns, beams) as one mesh."""
    return building_scene(building, result, colouring, stage).solid


def fit_camera(bounds, fov_deg: float = 45.0, azimuth_deg: float = -115.0, elevation_deg: float = 28.0,
               margin: float = 1.08):
    """A camera that shows a whole box: ``[position, target, up]`` (9 numbers, m; z up).

    The camera looks at the box's centre from ``azimuth_deg`` (0 = from +x, −90 = from −y, the
    south) and ``elevation_deg`` above the horizon, at the distance where the bounding sphere
    fills the vertical field of view ``fov_deg`` (times ``margin``).
    """
    lo, hi = (np.asarray(b, float) for b in bounds)
    c = (lo + hi) / 2
    r = max(float(np.linalg.norm(hi - lo) / 2), 1e-3)
    d = margin * r / np.sin(np.radians(fov_deg) / 2)
    az, el = np.radians(azimuth_deg), np.radians(elevation_deg)
    eye = c + d * np.array([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)])
    return [*map(float, eye), *map(float, c), 0.0, 0.0, 1.0]
