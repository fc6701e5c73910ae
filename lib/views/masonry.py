"""The Masonry view, pure: camera, projection, ``scene(assembly, result, view)`` and picking.

A block assembly is drawn on a 2D canvas by an orbit camera: the world is rotated by ``yaw``
about z and ``pitch`` about x, the camera looks along +y' and the screen shows (x', z')
through a :class:`~lib.interaction.ViewTransform` (metres to pixels, zoom and pan). Faces
turned away are culled and the others are painted far to near (painter's order), so the
scene is a list of ``lib.views.draw`` primitives **already in pixels**, drawn by the one
backend through :data:`PIXELS` on the canvas, to SVG and to PNG alike.

Picking (:func:`pick`), in this priority: the block face under the pointer that is nearest
to the camera (the last such face in painter's order, which is the one the user sees);
nothing (None) when no face is under it. Supports are picked like any block (the page
refuses to constrain them).

No widgets here: ``tests/views/test_views_masonry.py`` exercises this module directly.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from lib.interaction import ViewTransform
from lib.views.draw import Circle, Poly, Text, hex_rgb, segment

CONSTRAINTS = ("fix", "thickness", "orientation", "volume", "rigid")
CONSTRAINT_COLOURS = {"fix": "#c0392b", "thickness": "#e67e22", "orientation": "#16a085", "volume": "#8e44ad",
                      "rigid": "#2c3e50"}
BLOCK_COLOUR = "#d8c7a8"
SUPPORT_COLOUR = "#8d949c"
TENSION_COLOUR = "#285ae6"
COMPRESSION_COLOUR = "#28aa46"
GRADIENT_COLOUR = "#f1c40f"
FORCE_COLOUR = "#111111"
SELECTION_COLOUR = "#1f6feb"
EDGE_COLOUR = "#3c3c3c"
BACKGROUND = "#fbfcfe"
MAX_RESULTANTS = 200


class _Pixels:
    """The identity transform: a masonry scene is already in pixels."""

    @staticmethod
    def to_screen(x, y):
        return x, y


PIXELS = _Pixels()


@dataclass(frozen=True)
class Camera:
    """Orbit camera: ``yaw`` about z, then ``pitch`` about x (rad), around ``center`` (m)."""

    yaw: float = -0.6
    pitch: float = 0.35
    center: tuple = (0.0, 0.0, 0.0)

    def rotation(self):
        cy, sy = math.cos(self.yaw), math.sin(self.yaw)
        cp, sp = math.cos(self.pitch), math.sin(self.pitch)
        Rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1.0]])
        Rx = np.array([[1.0, 0, 0], [0, cp, -sp], [0, sp, cp]])
        return Rx @ Rz

    def orbit(self, dx_px, dy_px):
        """The camera after a drag of (dx, dy) px: 0.01 rad per pixel, pitch within ±1.5 rad."""
        pitch = min(max(self.pitch + 0.01 * dy_px, -1.5), 1.5)
        return Camera(self.yaw + 0.01 * dx_px, pitch, self.center)

    def project(self, points):
        """(n, 3) world points (m) to (n, 3) camera coordinates: x' right, y' depth (away), z' up."""
        return (np.asarray(points, float) - np.asarray(self.center)) @ self.rotation().T


@dataclass(frozen=True)
class MasonryView:
    """Everything the scene needs besides the document and the result (the page's view state).

    ``constraints``: frozenset of ``(block_id, kind)`` pairs, ``kind`` one of
    :data:`CONSTRAINTS`, at most one per block; ``selection``: a block id or None.
    """

    camera: Camera = Camera()
    transform: ViewTransform = ViewTransform()
    width_px: int = 720
    height_px: int = 480
    constraints: frozenset = frozenset()
    selection: str | None = None
    show_forces: bool = True
    show_gradient: bool = True

    def constraint_of(self, block_id):
        """The constraint set on a block, or None."""
        return next((k for b, k in self.constraints if b == block_id), None)

    def groups(self):
        """``{kind: sorted block ids}`` for every kind of :data:`CONSTRAINTS` (what ``optimize`` takes)."""
        return {k: sorted(b for b, kk in self.constraints if kk == k) for k in CONSTRAINTS}

    def with_constraint(self, block_id, kind):
        """A view with ``block_id`` in constraint ``kind`` only (None: in none)."""
        if kind is not None and kind not in CONSTRAINTS:
            raise ValueError(f"expected a constraint among {', '.join(CONSTRAINTS)}, got {kind!r}")
        kept = frozenset(c for c in self.constraints if c[0] != block_id)
        return replace(self, constraints=kept | ({(block_id, kind)} if kind is not None else set()))

    def fitted(self, assembly):
        """Camera centred on the model and a transform that shows all of it."""
        c, r = model_radius(assembly)
        return replace(self, camera=replace(self.camera, center=tuple(map(float, c))),
                       transform=ViewTransform.fit((-r, -r, r, r), self.width_px, self.height_px))

    def zoomed(self, factor, about_px=None):
        about = about_px or (self.width_px / 2, self.height_px / 2)
        return replace(self, transform=self.transform.zoomed(factor, about))


@dataclass(frozen=True)
class Analysed:
    """A result as the view draws it: the analysis and gradient of one assembly (either may be None)."""

    analysis: object = None
    gradient: object = None


def model_radius(assembly, free_only=True):
    """Centre (m) and half-diagonal (m) of the bounding box of the free blocks (all if none)."""
    pts = np.concatenate([np.array(b.vertices) for b in assembly.blocks if (not free_only or not b.support)]
                         or [np.array(b.vertices) for b in assembly.blocks])
    c = 0.5 * (pts.min(0) + pts.max(0))
    return c, float(np.linalg.norm(pts.max(0) - pts.min(0)) / 2) or 1.0


class FaceTable:
    """All faces of an assembly as arrays, grouped by vertex count (built once per document)."""

    def __init__(self, assembly):
        self.points = np.concatenate([np.array(b.vertices, float) for b in assembly.blocks])
        offsets = np.cumsum([0] + [len(b.vertices) for b in assembly.blocks])
        groups = {}
        for k, b in enumerate(assembly.blocks):
            for f in b.faces:
                groups.setdefault(len(f), ([], []))
                groups[len(f)][0].append([offsets[k] + i for i in f])
                groups[len(f)][1].append(k)
        self.groups = [(np.array(ix, dtype=int), np.array(bk, dtype=int)) for ix, bk in groups.values()]
        self.support = np.array([b.support for b in assembly.blocks])
        self.ids = [b.id for b in assembly.blocks]


_FACE_CACHE: dict = {}


def face_table(assembly):
    """The :class:`FaceTable` of an assembly, cached for the last few documents (they are immutable)."""
    key = id(assembly)
    hit = _FACE_CACHE.get(key)
    if hit is None or hit[0] is not assembly:
        if len(_FACE_CACHE) > 8:
            _FACE_CACHE.clear()
        hit = _FACE_CACHE[key] = (assembly, FaceTable(assembly))
    return hit[1]


def _screen(transform):
    s, tx, ty = transform.scale_px_per_m, transform.tx_px, transform.ty_px
    return lambda P: np.column_stack([tx + s * P[:, 0], ty - s * P[:, 2]])


def _hex(rgb):
    r, g, b = (int(min(max(round(c), 0), 255)) for c in rgb)
    return f"#{r:02x}{g:02x}{b:02x}"


@dataclass(frozen=True)
class Face:
    """One visible face in pixels: ``points`` (k, 2), the block index, its depth (m, larger is farther)."""

    points: np.ndarray
    block: int
    depth: float


def visible_faces(assembly, view):
    """Faces turned towards the camera, far to near, with their fill colours (painter's order)."""
    faces = face_table(assembly)
    base = np.array([hex_rgb(SUPPORT_COLOUR if s else BLOCK_COLOUR) for s in faces.support], float)
    index = {bid: k for k, bid in enumerate(faces.ids)}
    for bid, kind in view.constraints:
        if bid in index:
            base[index[bid]] = hex_rgb(CONSTRAINT_COLOURS[kind])
    R = view.camera.rotation()
    P = view.camera.project(faces.points)
    S = _screen(view.transform)(P)
    out, cols = [], []
    for ix, bk in faces.groups:
        q = faces.points[ix]                                   # (F, k, 3)
        n = 0.5 * np.cross(q, np.roll(q, -1, axis=1)).sum(axis=1)
        nn = np.linalg.norm(n, axis=1)
        ok = nn > 0
        nc = (n[ok] / nn[ok, None]) @ R.T
        vis = nc[:, 1] < 0                                     # outward normal towards the camera
        sel = np.nonzero(ok)[0][vis]
        light = np.abs(nc[vis, 1]) * 0.7 + np.maximum(nc[vis, 2], 0) * 0.3
        depth = P[ix[sel], 1].mean(axis=1)
        shade = base[bk[sel]] * (0.55 + 0.45 * light)[:, None]
        for j, f in enumerate(sel):
            out.append(Face(S[ix[f]], int(bk[f]), float(depth[j])))
            cols.append(_hex(shade[j]))
    order = sorted(range(len(out)), key=lambda i: -out[i].depth)
    return [out[i] for i in order], [cols[i] for i in order]


def scene(assembly, result, view):
    """Drawing primitives (in pixels) of an assembly, its result and the view state.

    Parameters
    ----------
    assembly : lib.model.Assembly
    result : Analysed or None
        The analysis (interface forces) and gradient to overlay; None draws the blocks only,
        which is what a model whose analysis is still running shows.
    view : MasonryView

    Returns
    -------
    list of lib.views.draw primitives
        Background, faces far to near (constraint colours, shaded by their normal), the
        selected block's outline, then the overlays: interfaces in tension (blue, opacity by
        the tension; none when the model stands) or compression (green), interface resultants (black arrows, up to
        :data:`MAX_RESULTANTS` interfaces: beyond, they hide the model) and, for a model that
        does not stand, the descent direction −∇y at the vertices (yellow arrows, scaled to the
        largest; a standing model's gradient is numerical noise around y ≈ 0).
    """
    W, H = view.width_px, view.height_px
    prims = [Poly(((0, 0), (W, 0), (W, H), (0, H)), fill=BACKGROUND)]
    faces, cols = visible_faces(assembly, view)
    for f, c in zip(faces, cols):
        prims.append(Poly(tuple(map(tuple, f.points.tolist())), fill=c, stroke=EDGE_COLOUR, width_px=0.8))
    if view.selection is not None:
        k = next((i for i, b in enumerate(assembly.blocks) if b.id == view.selection), None)
        for f in faces:
            if f.block == k:
                prims.append(Poly(tuple(map(tuple, f.points.tolist())), stroke=SELECTION_COLOUR, width_px=2.5))
    analysis = getattr(result, "analysis", None)
    gradient = getattr(result, "gradient", None)
    screen = _screen(view.transform)
    _, radius = model_radius(assembly)

    def to_px(points):
        return screen(view.camera.project(np.atleast_2d(points)))

    if analysis is not None and view.show_forces and analysis.interfaces:
        wt = max(analysis.total_weight_kN, 1e-12)
        rmax = max(np.linalg.norm(i.resultant_kN) for i in analysis.interfaces) or 1.0
        tmax = max(analysis.max_tension_kN, 1e-12)
        for i in analysis.interfaces:
            pts = tuple(map(tuple, to_px(np.array(i.points)).tolist()))
            t = max(i.tension_kN)
            # a standing model has an equilibrium without tension (the LP's verdict): the
            # penalty QP's residual pull, about 1e-6 of the weight (FACTS.md), is not shown
            if t > 1e-6 * wt and not analysis.feasible:
                prims.append(Poly(pts, fill=TENSION_COLOUR, alpha=0.35 + 0.6 * min(1.0, t / tmax)))
            else:
                prims.append(Poly(pts, fill=COMPRESSION_COLOUR, alpha=0.45))
        for i in (analysis.interfaces if len(analysis.interfaces) <= MAX_RESULTANTS else ()):
            if i.resultant_point is not None:
                p0 = np.array(i.resultant_point)
                prims.extend(_arrow(to_px, p0, p0 + np.array(i.resultant_kN) / rmax * 0.25 * radius, FORCE_COLOUR,
                                    1.5))
    if gradient is not None and view.show_gradient and not getattr(analysis, "feasible", False):
        G = [np.array(g) for g in gradient.by_block]
        gmax = max((np.abs(g).max() for g in G if g.size), default=0.0)
        if gmax > 0:
            for blk, g in zip(assembly.blocks, G):
                if blk.support:
                    continue
                for v, d in zip(blk.vertices, g):
                    if np.linalg.norm(d) < 0.05 * gmax:
                        continue
                    p0 = np.array(v)
                    prims.extend(_arrow(to_px, p0, p0 - d / gmax * 0.15 * radius, GRADIENT_COLOUR, 2.0))
    return prims


def _arrow(to_px, p0, p1, colour, width_px):
    (x0, y0), (x1, y1) = to_px(np.array([p0, p1])).tolist()
    ang = math.atan2(y1 - y0, x1 - x0)
    head = [(x1 + 7 * math.cos(ang + da), y1 + 7 * math.sin(ang + da)) for da in (2.6, -2.6)]
    return [segment((x0, y0), (x1, y1), colour, width_px),
            Poly((head[0], (x1, y1), head[1]), stroke=colour, width_px=width_px, closed=False)]


def pick(assembly, view, x_px, y_px):
    """Index of the block whose face is under the pixel and nearest the camera; None if none."""
    faces, _ = visible_faces(assembly, view)
    for f in reversed(faces):
        if _inside(f.points, x_px, y_px):
            return f.block
    return None


def _inside(poly, x, y):
    inside = False
    n = len(poly)
    for i in range(n):
        x0, y0 = poly[i]
        x1, y1 = poly[(i + 1) % n]
        if (y0 > y) != (y1 > y):
            if x < x0 + (y - y0) * (x1 - x0) / (y1 - y0):
                inside = not inside
    return inside


def plot_values(iterations, analysis, metric="torque"):
    """The infeasibility series the tab plots: the optimization history, or the current y alone.

    The last value is always the y reported for the current model (``analysis``), so the
    plot and the info panel show the same number; an analysis still running plots nothing.
    """
    if analysis is None or getattr(analysis, "status", "") != "optimal":
        return tuple(iterations)
    y = float(analysis.value(metric))
    if iterations:
        return tuple(iterations[:-1]) + (y,)
    return (y,)


def plot_scene(values, width_px=300, height_px=170):
    """Primitives (pixels) of infeasibility per iteration on a log scale, Fig. 16 style.

    Values of 0 (a model that stands) sit on the bottom line. Labels: the largest and the
    smallest positive value, and the last value next to its point.
    """
    prims = [Poly(((0, 0), (width_px, 0), (width_px, height_px), (0, height_px)), fill="#ffffff")]
    values = [float(v) for v in values if np.isfinite(v)]
    ys = [y for y in values if y > 0]
    if not values:
        prims.append(Text((width_px / 2, height_px / 2), "no result yet", "#8a94a6", 12))
        return prims
    lo, hi = (math.log10(min(ys)), math.log10(max(ys))) if ys else (0.0, 1.0)
    hi = hi if hi > lo else lo + 1
    n = max(len(values) - 1, 1)
    x0, x1, top, bottom = 56.0, width_px - 50.0, 16.0, height_px - 22.0
    pts = []
    for i, y in enumerate(values):
        ly = math.log10(y) if y > 0 else lo
        pts.append((x0 + (x1 - x0) * i / n, bottom - (bottom - top) * (ly - lo) / (hi - lo)))
    prims.append(segment((x0, bottom), (x1, bottom), "#d0d5dd"))
    if len(pts) > 1:
        prims.append(Poly(tuple(pts), stroke="#2c3e50", width_px=2, closed=False))
    for p in pts:
        prims.append(Circle(p, 2.5, fill="#2c3e50"))
    if ys and len(values) > 1 and max(ys) > min(ys):   # one value: its own label says it
        prims.append(Text((28, top), f"{max(ys):.3g}", "#2c3e50", 11))
        if values[-1] != min(ys):
            prims.append(Text((28, bottom), f"{min(ys):.3g}", "#2c3e50", 11))
    prims.append(Text((min(pts[-1][0] + 24, width_px - 22), pts[-1][1]), f"{values[-1]:.3g}", "#c0392b", 11))
    prims.append(Text((width_px / 2, height_px - 8), f"iteration (0 to {len(values) - 1})", "#667085", 10))
    return prims
