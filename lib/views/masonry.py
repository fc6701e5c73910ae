"""The Masonry view, pure: the tab's state, camera, projection, ``scene(assembly, result, view)``, picking.

A block assembly is drawn on a 2D canvas by an orbit camera: the world is rotated by ``yaw``
about z and ``pitch`` about x, the camera looks along +y' and the screen shows (x', z')
through a :class:`~lib.views.interaction.ViewTransform` (metres to pixels, zoom and pan). Faces
turned away are culled and the others are painted far to near (painter's order), so the
scene is a list of ``lib.views.draw`` primitives **already in pixels**, drawn by the one
backend through :data:`PIXELS` on the canvas, to SVG and to PNG alike.

Picking (:func:`pick`), in this priority: the block face under the pointer that is nearest
to the camera (the last such face in painter's order, which is the one the user sees);
nothing (None) when no face is under it. Supports are picked like any block (the page
refuses to constrain them).

The tab's state lives here too, beside its view: :class:`MasonryState` (document, result, the
run it waits for, the settings a person sets), what it becomes on a click (:func:`clicked`), a
Delete (:func:`constraint_removed`), a new document (:func:`opened`) and an Undo
(:func:`restored`), the settings kept for a reload (:func:`settings_of`, :func:`with_settings`)
and every sentence and panel the tab shows (:func:`info_html`, :func:`analysis_sentence`, ...).

No widgets here: ``tests/views/test_views_masonry.py`` exercises this module directly.
"""
from __future__ import annotations

import html
import math
from dataclasses import dataclass, field, replace

import numpy as np

from lib.views.interaction import ViewTransform
from lib.views.draw import Circle, Poly, Text, hex_rgb, segment

CONSTRAINTS = ("fix", "thickness", "orientation", "volume", "rigid")
CONSTRAINT_COLOURS = {"fix": "#c0392b", "thickness": "#e67e22", "orientation": "#16a085", "volume": "#8e44ad",
                      "rigid": "#2c3e50"}
BLOCK_COLOUR = "#d8c7a8"
SUPPORT_COLOUR = "#8d949c"
TENSION_COLOUR = "#285ae6"
COMPRESSION_COLOUR = "#28aa46"
GRADIENT_COLOUR = "#f1c40f"
TILT_COLOUR = "#d35400"
FORCE_COLOUR = "#111111"
# magenta, apart from every colour the legend gives a meaning: the selection blue it was (#1f6feb) was the
# tension blue's twin, so a selected block read as a joint in tension
SELECTION_COLOUR = "#ff00ff"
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
    tilt: tuple = ()            # (azimuth_deg, tilt_deg, ids of the blocks moving first) of a tilt result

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
        free = [np.array(b.vertices, float) for b in assembly.blocks if not b.support]
        self.free_points = np.concatenate(free) if free else np.zeros((0, 3))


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
        # A support's face is large (the ground plate spans the model), so its centre's depth
        # says nothing of what lies on it: the torus's far half is farther than the plate's
        # centre and was painted under the plate (issue 20 #11). A visible plane hides only
        # what lies behind it: with every free block in front of it (the plate's top seen from
        # above) it is painted first, with every one behind it (seen from below) last.
        for j, f in enumerate(sel):
            if faces.support[bk[f]] and len(faces.free_points):
                unit = n[f] / nn[f]
                side = (faces.free_points - q[f].mean(axis=0)) @ unit
                tol = 1e-6 * (1.0 + np.abs(side).max())
                if side.min() >= -tol:
                    depth[j] = np.inf
                elif side.max() <= tol:
                    depth[j] = -np.inf
        shade = base[bk[sel]] * (0.55 + 0.45 * light)[:, None]
        for j, f in enumerate(sel):
            out.append(Face(S[ix[f]], int(bk[f]), float(depth[j])))
            cols.append(_hex(shade[j]))
    order = sorted(range(len(out)), key=lambda i: -out[i].depth)
    return [out[i] for i in order], [cols[i] for i in order]


def scene(assembly, result, view, arrows=True):
    """Drawing primitives (in pixels) of an assembly, its result and the view state.

    Parameters
    ----------
    assembly : lib.model.Assembly
    result : Analysed or None
        The analysis (interface forces) and gradient to overlay; None draws the blocks only,
        which is what a model whose analysis is still running shows.
    view : MasonryView
    arrows : bool
        False leaves out the resultant and gradient arrows but keeps the joints' colours
        (what the tab draws while orbiting: the colours stay, the frame stays cheap).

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
    centre, radius = model_radius(assembly)

    def to_px(points):
        return screen(view.camera.project(np.atleast_2d(points)))

    if view.tilt:
        # the tilt result: the blocks that move first outlined, gravity drawn as it leans
        azimuth, tilt, moving = view.tilt
        ids = set(moving)
        for f in faces:
            if assembly.blocks[f.block].id in ids:
                prims.append(Poly(tuple(map(tuple, f.points.tolist())), stroke=TILT_COLOUR, width_px=2.5))
        th, ph = math.radians(tilt), math.radians(azimuth)
        g = np.array([math.sin(th) * math.cos(ph), math.sin(th) * math.sin(ph), -math.cos(th)])
        top = np.array(centre) + np.array([0.0, 0.0, 1.1 * radius])
        prims.extend(_arrow(to_px, top, top + 0.6 * radius * g, TILT_COLOUR, 3.0))
        (tx, ty), = to_px(top).tolist()
        prims.append(Text((tx + 8, ty - 6), f"g leans {tilt:.1f}°", TILT_COLOUR, 12))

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
        for i in (analysis.interfaces if len(analysis.interfaces) <= MAX_RESULTANTS and arrows else ()):
            if i.resultant_point is not None:
                p0 = np.array(i.resultant_point)
                prims.extend(_arrow(to_px, p0, p0 + np.array(i.resultant_kN) / rmax * 0.25 * radius, FORCE_COLOUR,
                                    1.5))
    if gradient is not None and arrows and view.show_gradient and not getattr(analysis, "feasible", False):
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


# -- what holds a block, and what holds a model back (issue 16 §3) ---------------------------------
TENSION_SHARE = 1e-3   # a point's tension counts when above this share of the model's weight
FRICTION_LIMIT = 0.99  # friction at or above this share of μ·compression is at its limit (slides)


@dataclass(frozen=True)
class JointForces:
    """One interface of a block, as the block feels it (forces on the selected block, kN)."""

    other: str                 # the block on the other side
    normal_kN: float           # net normal force, compression positive
    friction_kN: float         # magnitude of the summed friction
    friction_use: float        # |summed friction| / (μ · summed compression f_n+): 1 = about to slide
    tension_kN: float          # total tension its force points need
    tension_points: tuple      # force points (m) that need tension
    force_kN: tuple            # the whole force of the joint on this block
    point: object              # centre of its normal forces (m), or None


@dataclass(frozen=True)
class BlockForces:
    """Every joint of a block and how its forces balance the block's weight."""

    block: str
    weight_kN: float
    joints: tuple              # JointForces, largest normal force first
    cable_kN: tuple            # summed force of its cables on it (kN)
    residual_kN: tuple         # weight + joints + cables: zero in equilibrium
    residual_moment_kNm: tuple  # their moment about the block's centroid: zero in equilibrium


def _point_forces(f):
    n = np.array(f.normal)
    u, v = (np.array(t) for t in f.tangents) if f.tangents else (np.zeros(3), np.zeros(3))
    fn = np.array(f.normal_kN)
    ft = np.array(f.friction_kN).reshape(-1, 2)
    return np.array(f.points), fn[:, None] * n + ft[:, :1] * u + ft[:, 1:] * v


def _friction_use(f, friction):
    """The joint's friction against what its compression allows (μ Σ f_n+), as a whole.

    Per point the QP's split of friction is not unique (a lightly pressed point may sit at its
    own limit while the joint is far from sliding), so the joint is judged on its sums.
    """
    _, F = _point_forces(f)
    n = np.array(f.normal)
    tangential = F.sum(0) - (F.sum(0) @ n) * n
    comp = float(np.sum(np.array(f.normal_kN) + np.array(f.tension_kN)))
    return float(np.linalg.norm(tangential) / (friction * comp)) if comp > 1e-12 else 0.0


def block_forces(analysis, block_id, friction=0.7, cable_forces=()):
    """The joints of ``block_id`` in an analysis: what each carries and where it needs tension.

    Parameters
    ----------
    analysis : AnalysisResult
        An optimal analysis (forces of the equilibrium QP, Eq. 5).
    block_id : str
    friction : float
        μ of the assembly (to say how near a joint is to sliding).
    cable_forces : iterable of (point, force_kN), optional
        Cable forces acting on this block.

    Returns
    -------
    BlockForces
        Forces *on* the block: an interface listed as (block, other) pushes the second block
        along its normal, so its force on the first is the opposite.
    """
    k = next((i for i, b in enumerate(analysis.blocks) if b.id == block_id), None)
    if k is None:
        raise KeyError(f"no block {block_id!r} in the analysis")
    blk = analysis.blocks[k]
    c = np.array(blk.centroid)
    weight = np.array([0.0, 0.0, -blk.weight_kN])
    total, moment = weight.copy(), np.zeros(3)
    tol = TENSION_SHARE * max(analysis.total_weight_kN, 1e-9)
    joints = []
    for f in analysis.interfaces:
        if block_id not in f.blocks:
            continue
        sign = 1.0 if f.blocks[1] == block_id else -1.0
        P, F = _point_forces(f)
        F = sign * F
        total += F.sum(0)
        moment += np.cross(P - c, F).sum(0)
        fn = np.array(f.normal_kN)
        t = np.array(f.tension_kN)
        friction_vec = F.sum(0) - sign * fn.sum() * np.array(f.normal)
        joints.append(JointForces(f.blocks[0] if sign > 0 else f.blocks[1], float(fn.sum()),
                                  float(np.linalg.norm(friction_vec)), _friction_use(f, friction),
                                  float(t.sum()), tuple(p for p, x in zip(f.points, t) if x > tol),
                                  tuple(map(float, F.sum(0))), f.resultant_point))
    cab = np.zeros(3)
    for point, force in cable_forces:
        cab += np.array(force)
        moment += np.cross(np.array(point) - c, np.array(force))
    total += cab
    joints.sort(key=lambda j: -abs(j.normal_kN))
    return BlockForces(block_id, blk.weight_kN, tuple(joints), tuple(map(float, cab)), tuple(map(float, total)),
                       tuple(map(float, moment)))


@dataclass(frozen=True)
class HoldingBack:
    """What keeps an infeasible model from standing: the joints that need tension, worst first,
    the blocks they join, and the joints at their friction limit."""

    joints: tuple              # ((block a, block b), tension kN), largest first
    blocks: tuple              # the free blocks of those joints, in the joints' order
    sliding: tuple             # (block a, block b) of joints whose friction is at its limit


def holding_back(analysis, friction=0.7, most=6):
    """The joints and blocks that hold an analysed model back (empty when it stands).

    A joint holds it back when the equilibrium QP (which pays 10⁶ for a kN of tension against 1
    for compression, §3.3) still puts tension on it: no tension-free equilibrium was found
    there. ``most`` bounds the list; joints with under 1 % of the largest tension are left out.
    """
    if analysis is None or analysis.feasible or not analysis.interfaces:
        return HoldingBack((), (), ())
    support = {b.id for b in analysis.blocks if b.support}
    tol = TENSION_SHARE * max(analysis.total_weight_kN, 1e-9)
    ranked = sorted(((f.blocks, float(sum(f.tension_kN))) for f in analysis.interfaces), key=lambda t: -t[1])
    top = ranked[0][1] if ranked else 0.0
    joints = tuple((b, t) for b, t in ranked if t > max(tol, 0.01 * top))[:most]
    blocks = []
    for (a, b), _ in joints:
        for x in (a, b):
            if x not in support and x not in blocks:
                blocks.append(x)
    sliding = []
    for f in analysis.interfaces:
        if f.tangents and _friction_use(f, friction) >= FRICTION_LIMIT:
            sliding.append(f.blocks)
    return HoldingBack(joints, tuple(blocks), tuple(sliding[:most]))


def describe_holding_back(h: HoldingBack) -> str:
    """One sentence naming what holds the model back ("" when nothing does)."""
    if not h.joints:
        return ""
    joints = ", ".join(f"{a}–{b} ({t:.3g} kN)" for (a, b), t in h.joints)
    text = f"Needs tension at {joints}; blocks {', '.join(h.blocks)}"
    if h.sliding:
        text += "; at the friction limit: " + ", ".join(f"{a}–{b}" for a, b in h.sliding)
    return text


def describe_block(bf: BlockForces) -> list:
    """Lines for a selected block: each joint's normal force, friction and tension, then the balance."""
    lines = [f"{bf.block}: weight {bf.weight_kN:.3g} kN, {len(bf.joints)} joint{'s' if len(bf.joints) != 1 else ''}"]

    def kN(x):      # the QP's round-off (1e-9 of the weight) reads as the zero it is
        return f"{0.0 if abs(x) < 1e-6 * max(bf.weight_kN, 1e-12) else x:.3g}"

    for j in bf.joints:
        state = "compression" if j.normal_kN >= 0 else "tension"
        tension = (f", needs {j.tension_kN:.3g} kN of tension at {len(j.tension_points)} "
                   f"point{'s' if len(j.tension_points) != 1 else ''}" if j.tension_points else "")
        slide = " (at its limit: slides)" if j.friction_use >= FRICTION_LIMIT else ""
        lines.append(f"with {j.other}: normal {kN(abs(j.normal_kN))} kN {state}, friction {kN(j.friction_kN)} kN "
                     f"= {j.friction_use:.0%} of μN{slide}{tension}")
    lines.append(f"forces balance the weight to {np.linalg.norm(bf.residual_kN):.2g} kN")
    return lines


# -- the tab's state and what it says (the Masonry page renders these) --------------------------------
MODES = ("inspect",) + CONSTRAINTS
METRICS = ("torque", "tension")
INFO_STYLE = "font-size:13px;line-height:1.35"   # the widgets' 28 px lines would push the panel past 800 px


@dataclass(frozen=True)
class MasonryState:
    """The whole truth of the Masonry tab: the document, its result, the run, the settings.

    ``assembly`` is the document; ``prepared`` its contacts (``prepare(assembly)``, kept for the
    next analysis); ``analysis`` and ``gradient`` its result (None while running, cancelled or
    failed); ``running`` the job the tab waits for (``"Analysis"``, ``"Step"``, ``"Optimize"``,
    ``"Tilt"`` or ``""``) and ``job`` its number (a step or result of another job is not
    taken); ``live`` the infeasibility of the steps a running Step/Optimize accepted so far;
    ``iterations`` the infeasibility per iteration of the reshaping so far; the settings a
    person sets: ``view`` (constraints, selection, forces and gradient shown, the tilt drawn),
    ``mode`` (what a click sets), ``metric``, ``gamma``, ``max_iter``, ``tilt_azimuth_deg`` and
    ``make``, the Make panel's generator and parameters ``(name, ((key, value), ...))`` or
    ``()``; ``camera3d`` the 3D view's camera as the person left it (position, target and up,
    9 numbers in m; ``()``: fitted to the model); ``message`` the tab's last message; ``notice`` said with the analysis's verdict
    when it arrives (a dropped generator); ``png`` the picture of the 3D view the browser sent.
    """

    assembly: object
    prepared: tuple = field(default=None, compare=False, repr=False)
    analysis: object = None
    gradient: object = None
    running: str = ""
    job: int = 0
    live: tuple = ()
    iterations: tuple = ()
    weight_before_kN: float | None = None
    view: MasonryView = MasonryView()
    mode: str = "inspect"
    metric: str = "torque"
    gamma: float = 0.0
    max_iter: int = 10
    tilt_azimuth_deg: float = 0.0
    make: tuple = ()
    camera3d: tuple = ()
    message: str = ""
    message_is_error: bool = False
    notice: str = ""
    png: bytes = field(default=b"", compare=False, repr=False)


def panel_of(assembly, make=()):
    """The Make panel for ``assembly``: its generator's name and parameters, else ``make``."""
    gen = getattr(assembly, "generator", None)
    return (gen.name, tuple(gen.params)) if gen is not None else make


def counted(n: int, word: str) -> str:
    """``n`` and the noun in the number it takes.

    >>> counted(1, "block"), counted(2, "block"), counted(0, "support")
    ('1 block', '2 blocks', '0 supports')
    """
    return f"{n} {word}" if n == 1 else f"{n} {word}s"


def opened(before: MasonryState, doc, note: str = "") -> MasonryState:
    """The state of a new document ``doc`` (Open, Examples, Send, New, Make) shown at once with no
    result: the settings of ``before`` stay, its constraints on blocks ``doc`` has too, the
    camera is fitted to ``doc``; the message says it is being analysed (and ``note``)."""
    ids = {b.id for b in doc.blocks if not b.support}
    try:
        view = replace(before.view, constraints=frozenset(c for c in before.view.constraints if c[0] in ids),
                       selection=None, tilt=()).fitted(doc)
    except (ValueError, TypeError):
        view = before.view
    message = f"Analysing {doc.name or 'the assembly'} ({counted(len(ids), 'block')})" + (f"; {note}" if note else "")
    return MasonryState(doc, None, view=view, mode=before.mode, metric=before.metric, gamma=before.gamma,
                        max_iter=before.max_iter, tilt_azimuth_deg=before.tilt_azimuth_deg,
                        make=panel_of(doc, before.make), message=message + "…", notice=note, png=before.png)


def restored(past: MasonryState, current: MasonryState) -> MasonryState:
    """What Undo or Redo shows: the model of ``past`` with the result and plot it had, and the
    settings of ``current`` (what a click sets, the metric, γ, the iterations, the boxes, the
    azimuth, its constraints on blocks ``past`` has too). Its camera is ``past``'s: the same
    frame after a Step, the other model's frame when a document came back (the 3D view fits it),
    and the 3D camera the person left on it."""
    ids = {b.id for b in past.assembly.blocks if not b.support}
    view = replace(current.view, camera=past.view.camera, transform=past.view.transform, selection=None, tilt=(),
                   constraints=frozenset(c for c in current.view.constraints if c[0] in ids))
    return replace(past, view=view, running="", job=0, live=(), mode=current.mode, metric=current.metric,
                   gamma=current.gamma, max_iter=current.max_iter, tilt_azimuth_deg=current.tilt_azimuth_deg,
                   make=panel_of(past.assembly, current.make), notice="", png=current.png,
                   camera3d=past.camera3d if is_another_model(past, current) else current.camera3d,
                   analysis=past.analysis if past.metric == current.metric else None,
                   gradient=past.gradient if past.metric == current.metric else None,
                   iterations=past.iterations if past.metric == current.metric else ())


def is_another_model(past: MasonryState, current: MasonryState) -> bool:
    """Whether going from ``current`` to ``past`` brings back another model (a document replaced),
    not another version of the same one (a Step): its frame differs."""
    return past.view.camera is not current.view.camera


def clicked(state: MasonryState, k) -> tuple:
    """A click on block ``k`` (its index; None: on nothing): ``(new state, message or None)``.

    The block is selected; unless the mode is "inspect", the mode's constraint is set on it, or
    removed when it has that one already. Supports are ground and take none.
    """
    if k is None:
        return replace(state, view=replace(state.view, selection=None)), None
    blk = state.assembly.blocks[k]
    view = replace(state.view, selection=blk.id)
    if state.mode == "inspect" or blk.support:
        extra = " (support: ground, takes no constraint)" if blk.support and state.mode != "inspect" else ""
        return replace(state, view=view), block_sentence(state, k) + extra
    if view.constraint_of(blk.id) == state.mode:
        return (replace(state, view=view.with_constraint(blk.id, None)),
                f"Block {blk.id}: {state.mode} constraint removed")
    return replace(state, view=view.with_constraint(blk.id, state.mode)), f"Block {blk.id}: {state.mode} constraint set"


def constraint_removed(state: MasonryState) -> tuple:
    """Delete on the view: the selected block's constraint removed, ``(new state, message)``."""
    bid = state.view.selection
    if bid is None:
        return state, "Select a block first (click it), then Delete removes its constraint"
    kind = state.view.constraint_of(bid)
    if kind is None:
        return state, f"Block {bid} has no constraint to remove"
    return replace(state, view=state.view.with_constraint(bid, None)), f"Block {bid}: {kind} constraint removed"


def settings_of(state: MasonryState) -> dict:
    """The settings a person set, as plain JSON data (what a reload shows again besides the
    document): what a click sets, the boxes, the metric, γ, the iterations, the azimuth, the
    constraints, the Make panel and the 3D camera."""
    out = {"mode": state.mode, "show_forces": state.view.show_forces, "show_gradient": state.view.show_gradient,
           "metric": state.metric, "gamma": state.gamma, "max_iter": state.max_iter,
           "tilt_azimuth_deg": state.tilt_azimuth_deg,
           "constraints": sorted([b, k] for b, k in state.view.constraints)}
    if state.make:
        out["make"] = {"name": state.make[0], "params": dict(state.make[1])}
    if state.camera3d:
        out["camera"] = list(state.camera3d)
    return out


def with_settings(state: MasonryState, settings: dict, makers: dict) -> MasonryState:
    """``state`` with the settings of ``settings_of`` (from the browser: untrusted, so each one is
    checked and a bad one is left as it was). ``makers`` are the generators the Make panel knows
    (``lib.solvers.masonry.make.MAKERS``)."""
    s, view = state, state.view
    if settings.get("mode") in MODES:
        s = replace(s, mode=settings["mode"])
    if settings.get("metric") in METRICS:
        s = replace(s, metric=settings["metric"])
    for name in ("show_forces", "show_gradient"):
        if isinstance(settings.get(name), bool):
            view = replace(view, **{name: settings[name]})

    def number(key, lo, hi, kind=float):
        v = settings.get(key)
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or not lo <= v <= hi:
            return None
        return kind(v) if kind is float or float(v) == int(v) else None

    for key, lo, hi, kind in (("gamma", 0.0, 5.0, float), ("max_iter", 1, 60, int),
                              ("tilt_azimuth_deg", 0.0, 360.0, float)):
        v = number(key, lo, hi, kind)
        if v is not None:
            s = replace(s, **{key: v})
    cons = settings.get("constraints")
    if isinstance(cons, list):
        ids = {b.id for b in s.assembly.blocks if not b.support}
        kept, seen = set(), set()
        for c in cons:
            if (isinstance(c, list) and len(c) == 2 and c[0] in ids and c[1] in CONSTRAINTS and c[0] not in seen):
                kept.add((c[0], c[1]))
                seen.add(c[0])
        view = replace(view, constraints=frozenset(kept))
    m = settings.get("make")
    if isinstance(m, dict) and m.get("name") in makers and isinstance(m.get("params"), dict):
        maker = makers[m["name"]]
        try:
            values = tuple((p.key, p.check(m["params"].get(p.key, p.default))) for p in maker.params)
            if set(m["params"]) <= {p.key for p in maker.params}:
                s = replace(s, make=panel_of(s.assembly, (m["name"], values)))
        except ValueError:
            pass
    cam = camera_of(settings.get("camera"))
    if cam:
        s = replace(s, camera3d=cam)
    return replace(s, view=view)


def camera_of(value) -> tuple:
    """A 3D camera (position, target, up: 9 finite numbers, m, the eye away from the target and
    a non-zero up) as a tuple of floats, or ``()`` for anything else.

    >>> camera_of([10, -10, 8, 0, 0, 1, 0, 0, 1]), camera_of([0, 0, 0, 0, 0, 0, 0, 0, 1]), camera_of("x")
    ((10.0, -10.0, 8.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0), (), ())
    """
    if not isinstance(value, (list, tuple)) or len(value) != 9 or not all(
            isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in value):
        return ()
    cam = tuple(float(v) for v in value)
    if np.linalg.norm(np.subtract(cam[:3], cam[3:6])) <= 0 or np.linalg.norm(cam[6:]) <= 0:
        return ()
    return cam


def shown_values(state: MasonryState) -> tuple:
    """The infeasibility the plot shows: while a Step/Optimize runs, the steps it accepted so far
    after the start; else :func:`plot_values`."""
    s = state
    if s.live:
        ok = s.analysis is not None and s.analysis.status == "optimal"
        return (s.iterations or ((s.analysis.value(s.metric),) if ok else ())) + s.live
    return plot_values(s.iterations, s.analysis, s.metric)


def tilted_gravity(assembly, tilt: tuple):
    """Gravity leaning by a tilt result, drawn as an arrow 0.6 of the model's radius long that ends
    at its centre (so the camera fitted to the blocks shows it): ``(start, vector)`` in m.

    ``tilt`` is ``(azimuth_deg, tilt_deg, ids moving first)`` (``MasonryView.tilt``).

    >>> from lib.solvers.masonry.generators import box_block
    >>> start, vec = tilted_gravity(type("A", (), {"blocks": (box_block("b", (0, 0, 0), (2, 2, 2)),)})(),
    ...                             (0.0, 0.0, ()))
    >>> [round(float(v), 6) + 0.0 for v in start + vec], round(float(vec[2]), 6)
    ([1.0, 1.0, 1.0], -1.03923)
    """
    azimuth_deg, tilt_deg, _moving = tilt
    centre, radius = model_radius(assembly)
    th, ph = np.radians(tilt_deg), np.radians(azimuth_deg)
    g = np.array([np.sin(th) * np.cos(ph), np.sin(th) * np.sin(ph), -np.cos(th)])
    return np.asarray(centre, float) - 0.6 * radius * g, 0.6 * radius * g


# -- what the tab says --------------------------------------------------------------------------------
def analysis_sentence(a, r, metric) -> str:
    """The verdict of analysis ``r`` of assembly ``a`` in one sentence."""
    name = a.name or "the assembly"
    if r.status != "optimal":
        return f"{name}: the equilibrium QP did not solve ({r.status}); no forces to show"
    y = r.value(metric)
    if r.feasibility_status != "optimal":
        verdict = f"feasibility undecided (the tension LP ended with {r.feasibility_status})"
    else:
        verdict = "stands" if r.feasible else "does not stand"
    return f"{name}: {verdict}, infeasibility y = {y:.4g} (analysed in {r.seconds:.2f} s)"


def azimuth_words(azimuth_deg: float) -> str:
    """Which way an azimuth points in the model's axes (0° = +x, 90° = +y).

    >>> azimuth_words(90), azimuth_words(180), azimuth_words(45), azimuth_words(300)
    ('+y', '−x', 'between +x and +y', 'between −y and +x')
    """
    a = float(azimuth_deg) % 360.0
    axes = ("+x", "+y", "−x", "−y")
    k, rest = divmod(a, 90.0)
    if min(rest, 90.0 - rest) < 1e-9:
        return axes[int(round(a / 90.0)) % 4]
    return f"between {axes[int(k)]} and {axes[(int(k) + 1) % 4]}"


def tilt_sentence(a, r) -> str:
    """ "T leans 18.4° toward 0° (+x; 0.33 g) before stem topples" from a tilt result."""
    name = a.name or "The assembly"
    toward = f"{r['azimuth_deg']:g}° ({azimuth_words(r['azimuth_deg'])}"
    if r["mode"] == "none":
        return f"{name} stands however far gravity leans toward {toward}; up to 89°)"
    blocks = r["blocks"]
    many = len(blocks) != 1
    verb = {"sliding": "slide" if many else "slides", "toppling": "topple" if many else "topples",
            "mixed": "slide and topple" if many else "slides and topples"}[r["mode"]]
    shown = ", ".join(blocks[:6]) + (f" and {len(blocks) - 6} more" if len(blocks) > 6 else "")
    return (f"{name} leans {r['critical_tilt_deg']:.1f}° toward {toward}; "
            f"{r['critical_acceleration_g']:.2f} g) before {shown or 'it'} {verb}")


def reshape_sentence(label, r, budget) -> str:
    """How a Step or Optimize ended (``r`` its ``ReshapeResult``, ``budget`` its iterations)."""
    text = _reshape_stop_sentence(label, r, budget)
    # the steps' y counts the input's contacts; the model kept is judged on its own (issue 20 #9)
    return f"{text}. Note: {r.note}" if getattr(r, "note", "") else text


def _reshape_stop_sentence(label, r, budget):
    if r.status == "feasible":
        return (f"{label}: the model stands after {counted(r.iterations, 'iteration')} "
                f"(weight {r.weight_before_kN:.4g} → {r.weight_after_kN:.4g} kN)")
    y = f"; infeasibility {r.history[0]:.3g} → {r.history[-1]:.3g}" if len(r.history) > 1 else ""
    if r.status in ("converged", "contacts_changed"):   # the reason gives the numbers already
        y = ""
    if r.status == "max_iter":
        return f"{label}: {r.iterations} of {counted(budget, 'iteration')} done, the model does not stand yet{y}"
    return f"{label} stopped after {r.iterations} of {counted(budget, 'iteration')}: {r.reason}{y}"


def block_sentence(s: MasonryState, k: int) -> str:
    """Block ``k``: its id, volume, weight and constraint."""
    blk = s.assembly.blocks[k]
    text = f"Block {blk.id}{' (support)' if blk.support else ''}"
    if s.analysis is not None and s.analysis.blocks and not blk.support:   # a support's weight is nobody's load
        b = s.analysis.blocks[k]
        text += f": {b.volume_m3:.3g} m³, {b.weight_kN:.3g} kN"
    kind = s.view.constraint_of(blk.id)
    return text + (f", {kind} constraint" if kind else "")


def info_html(s: MasonryState) -> str:
    """The side panel: the model, its verdict, what holds it back, the selected block, the numbers."""
    a, r = s.assembly, s.analysis
    name = html.escape(a.name or "assembly")
    head = (f"<b>{name}</b>: {counted(sum(not b.support for b in a.blocks), 'block')} on "
            f"{counted(sum(b.support for b in a.blocks), 'support')}")
    if r is None:
        state = {"Analysis": "analysing…", "Step": "reshaping…", "Optimize": "reshaping…"}.get(s.running, "no result")
        if s.live:
            state += f" iteration {len(s.live)}: y = {s.live[-1]:.4g}"
        return f"<div class='archistat-masonry-info' style='{INFO_STYLE}'>{head}<br><i>{state}</i></div>"
    if r.status != "optimal":
        return (f"<div class='archistat-masonry-info' style='{INFO_STYLE}'>{head}<br>the equilibrium QP did not "
                f"solve ({r.status})</div>")
    if r.feasibility_status != "optimal":
        verdict = f"<span style='color:#b54708'>undecided ({html.escape(r.feasibility_status)})</span>"
    elif r.feasible:
        verdict = "<span style='color:#1e8449'>stands</span>"
    else:
        verdict = "<span style='color:#c0392b'>does not stand</span>"
    weight = sum(b.weight_kN for b in r.blocks if not b.support)
    before = f"<br>weight before reshaping: {s.weight_before_kN:.4g} kN" if s.weight_before_kN is not None else ""
    least = "—" if r.least_tension_kN is None else f"{r.least_tension_kN:.3g}"
    metric = "y (torque, Eq. 6)" if s.metric == "torque" else "tension energy (2009)"
    running = ""
    if s.running and s.live:
        running = f"<br><i>{s.running.lower()} running… iteration {len(s.live)}: y = {s.live[-1]:.4g}</i>"
    elif s.running:
        running = f"<br><i>{s.running.lower()} running…</i>"
    held = describe_holding_back(holding_back(r, a.friction, most=4)) if r.feasibility_status == "optimal" else ""
    held = f"<br><span class='archistat-masonry-held' style='color:#c0392b'>{html.escape(held)}</span>" if held else ""
    # what the student asked about first (the verdict, what holds it back, the clicked block),
    # then the numbers, so the answer stays within 800 px
    return (f"<div class='archistat-masonry-info' style='{INFO_STYLE}'>{head}: {verdict}{held}{selected_html(s)}"
            f"infeasibility {metric} = <b class='archistat-masonry-y'>{r.value(s.metric):.4g}</b><br>"
            f"max tension: {r.max_tension_kN:.3g} kN · least tension (LP): {least} kN<br>"
            f"weight now: {weight:.4g} kN{before}<br>{len(r.interfaces)} contact face{'s' * (len(r.interfaces) != 1)}, analysed in "
            f"{r.seconds:.2f} s{running}</div>")


def selected_html(s: MasonryState) -> str:
    """The selected block's joints: the force each carries and where it would need tension."""
    bid, r = s.view.selection, s.analysis
    if bid is None or r is None or r.status != "optimal":
        return "<br>"
    try:
        bf = block_forces(r, bid, s.assembly.friction)
    except KeyError:
        return "<br>"
    lines = describe_block(bf)
    if any(b.id == bid and b.support for b in s.assembly.blocks):
        # the ground: its own weight is nobody's load, and its joints need not balance it
        lines[0] = f"{bid} (support): {len(bf.joints)} joint{'s' if len(bf.joints) != 1 else ''}"
        lines[-1] = f"carries {-sum(j.force_kN[2] for j in bf.joints):.4g} kN of what rests on it"
    elif any(bid in (c.start.block, c.end.block) for c in s.assembly.cables):
        # the analysis reports cable forces as a whole, not per cable: what the joints leave is theirs
        lines[-1] = f"its cables carry the rest: {float(np.linalg.norm(bf.residual_kN)):.3g} kN"
    rows = "".join(f"<li>{html.escape(x)}</li>" for x in lines[1:])
    return (f"<div class='archistat-masonry-joints' style='font-size:12px;margin-top:4px'>"
            f"<b>{html.escape(lines[0])}</b><ul style='margin:2px 0 2px 14px;padding:0'>{rows}</ul></div>")


def message_html(s: MasonryState) -> str:
    """The tab's message, in red when it is an error."""
    if not s.message:
        return ""
    colour = "#b42318" if s.message_is_error else "#1d2939"
    return (f"<div class='archistat-masonry-message' style='color:{colour};{INFO_STYLE}'>"
            f"{html.escape(s.message)}</div>")


def legend_html(view: MasonryView) -> str:
    """The colours of the constraints, and of the forces and gradient when they are shown."""
    items = "".join(f"<span style='background:{c};display:inline-block;width:10px;height:10px'></span> {k} "
                    for k, c in CONSTRAINT_COLOURS.items())
    forces = ("<span style='color:#285ae6'>■</span> joint in tension &nbsp;"
              "<span style='color:#28aa46'>■</span> in compression &nbsp;➜ joint resultant<br>"
              if view.show_forces else "")
    grad = (f"<span style='color:{GRADIENT_COLOUR}'>➜</span> how to move vertices to stand better (−∇y)"
            if view.show_gradient else "")
    return f"<div style='font-size:12px'>{items}<br>{forces}{grad}</div>"
