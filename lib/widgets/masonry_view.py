"""3D scene of a block assembly for a 2D canvas: orbit camera, painter's order, picking.

Pure numpy (no widgets), so the projection and the hit test are tested directly. The
camera looks along +y' after rotating the world by ``yaw`` about z and ``pitch`` about x;
the screen shows (x', z') through the canvas base's ``ViewTransform`` (metres → px), so the
base's zoom, pan and fit work unchanged.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

CONSTRAINT_COLOURS = {"fix": "#c0392b", "thickness": "#e67e22", "orientation": "#16a085", "volume": "#8e44ad",
                      "rigid": "#2c3e50"}
BLOCK_COLOUR = "#d8c7a8"
SUPPORT_COLOUR = "#8d949c"
TENSION_COLOUR = (40, 90, 230)
COMPRESSION_COLOUR = (40, 170, 70)
GRADIENT_COLOUR = "#f1c40f"
FORCE_COLOUR = "#111111"


@dataclass(frozen=True)
class Camera:
    yaw: float = -0.6      # rad
    pitch: float = 0.35    # rad
    center: tuple = (0.0, 0.0, 0.0)

    def rotation(self):
        cy, sy = math.cos(self.yaw), math.sin(self.yaw)
        cp, sp = math.cos(self.pitch), math.sin(self.pitch)
        Rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1.0]])
        Rx = np.array([[1.0, 0, 0], [0, cp, -sp], [0, sp, cp]])
        return Rx @ Rz

    def orbit(self, dx_px, dy_px):
        pitch = min(max(self.pitch + 0.01 * dy_px, -1.5), 1.5)
        return Camera(self.yaw + 0.01 * dx_px, pitch, self.center)

    def project(self, points):
        """(n, 3) world points → (n, 3) camera coords: x' right, y' depth (away), z' up."""
        return (np.asarray(points, float) - np.asarray(self.center)) @ self.rotation().T


@dataclass
class Scene:
    """Polygons in painter's order (far first) with their block, and overlay primitives."""

    polygons: list = field(default_factory=list)     # (screen pts (k, 2), fill hex, block index)
    interfaces: list = field(default_factory=list)   # (screen pts, rgb, alpha)
    arrows: list = field(default_factory=list)       # (x0, y0, x1, y1, colour)


def model_radius(assembly, free_only=True):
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


def _hex_rgb(h):
    return np.array([int(h[i:i + 2], 16) for i in (1, 3, 5)], float)


def build_scene(assembly, camera, to_screen, constraints=None, analysis=None, gradient=None, show_forces=True,
                show_gradient=True, faces=None):
    """Everything the canvas draws, in screen pixels.

    ``to_screen`` is the canvas base's ``ViewTransform`` (vectorised here) or any callable
    ``(x', z') -> (x_px, y_px)``. ``faces`` is a cached :class:`FaceTable`.
    """
    constraints = constraints or {}
    faces = faces or FaceTable(assembly)
    screen = _screen_fn(to_screen)
    base = np.tile(_hex_rgb(BLOCK_COLOUR), (len(assembly.blocks), 1))
    base[faces.support] = _hex_rgb(SUPPORT_COLOUR)
    index = {bid: k for k, bid in enumerate(faces.ids)}
    for kind in ("fix", "thickness", "orientation", "volume", "rigid"):
        for bid in constraints.get(kind, ()):
            if bid in index:
                base[index[bid]] = _hex_rgb(CONSTRAINT_COLOURS[kind])
    R = camera.rotation()
    P = camera.project(faces.points)
    S = screen(P[:, 0], P[:, 2])
    depth, polys, cols, blocks = [], [], [], []
    for ix, bk in faces.groups:
        q = faces.points[ix]                                   # (F, k, 3)
        n = 0.5 * np.cross(q, np.roll(q, -1, axis=1)).sum(axis=1)
        nn = np.linalg.norm(n, axis=1)
        ok = nn > 0
        nc = (n[ok] / nn[ok, None]) @ R.T
        vis = nc[:, 1] < 0
        sel = np.nonzero(ok)[0][vis]
        light = np.abs(nc[vis, 1]) * 0.7 + np.maximum(nc[vis, 2], 0) * 0.3
        depth.append(P[ix[sel], 1].mean(axis=1))
        polys.extend(S[ix[sel]])
        cols.append(base[bk[sel]] * (0.55 + 0.45 * light)[:, None])
        blocks.append(bk[sel])
    scene = Scene()
    if polys:
        depth = np.concatenate(depth)
        cols = np.concatenate(cols)
        blocks = np.concatenate(blocks)
        order = np.argsort(-depth, kind="stable")
        scene.polygons = [(polys[i], "#%02x%02x%02x" % tuple(int(c) for c in cols[i]), int(blocks[i])) for i in order]
    if analysis is not None and show_forces and analysis.interfaces:
        W = max(analysis.total_weight_kN, 1e-12)
        rmax = max(np.linalg.norm(i.resultant_kN) for i in analysis.interfaces) or 1.0
        _, radius = model_radius(assembly)
        for i in analysis.interfaces:
            Pi = camera.project(np.array(i.points))
            scr = screen(Pi[:, 0], Pi[:, 2])
            t = max(i.tension_kN)
            if t > 1e-6 * W:
                alpha = 0.35 + 0.6 * min(1.0, t / max(analysis.max_tension_kN, 1e-12))
                scene.interfaces.append((scr, TENSION_COLOUR, alpha))
            else:
                scene.interfaces.append((scr, COMPRESSION_COLOUR, 0.45))
            if i.resultant_point is not None:
                p0 = np.array(i.resultant_point)
                p1 = p0 + np.array(i.resultant_kN) / rmax * 0.25 * radius
                scene.arrows.append(_arrow(camera, screen, p0, p1, FORCE_COLOUR))
    if gradient is not None and show_gradient:
        G = [np.array(g) for g in gradient.by_block]
        gmax = max((np.abs(g).max() for g in G if g.size), default=0.0)
        if gmax > 0:
            _, radius = model_radius(assembly)
            for blk, g in zip(assembly.blocks, G):
                if blk.support:
                    continue
                for v, d in zip(blk.vertices, g):
                    if np.linalg.norm(d) < 0.05 * gmax:
                        continue
                    p0 = np.array(v)
                    scene.arrows.append(_arrow(camera, screen, p0, p0 - d / gmax * 0.15 * radius, GRADIENT_COLOUR))
    return scene


def _screen_fn(to_screen):
    if hasattr(to_screen, "scale_px_per_m"):
        t = to_screen
        return lambda x, z: np.column_stack([t.tx_px + t.scale_px_per_m * np.asarray(x),
                                             t.ty_px - t.scale_px_per_m * np.asarray(z)])
    return lambda x, z: np.array([to_screen(a, b) for a, b in zip(np.atleast_1d(x), np.atleast_1d(z))], float)


def _arrow(camera, screen, p0, p1, colour):
    a, b = camera.project(np.array([p0, p1]))
    (x0, y0), (x1, y1) = screen(np.array([a[0], b[0]]), np.array([a[2], b[2]]))
    return (float(x0), float(y0), float(x1), float(y1), colour)


def pick(scene, x_px, y_px):
    """Index of the block whose visible face is under the pixel, front-most first; None if none."""
    for scr, _, k in reversed(scene.polygons):
        if _inside(scr, x_px, y_px):
            return k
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


def scene_svg(scene, width_px, height_px):
    """The scene as SVG text (Export)."""
    out = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{width_px}" height="{height_px}" '
           f'viewBox="0 0 {width_px} {height_px}"><rect width="100%" height="100%" fill="#fbfcfe"/>']
    for scr, col, _ in scene.polygons:
        pts = " ".join(f"{x:.1f},{y:.1f}" for x, y in scr)
        out.append(f'<polygon points="{pts}" fill="{col}" stroke="#333" stroke-width="0.6"/>')
    for scr, rgb, a in scene.interfaces:
        pts = " ".join(f"{x:.1f},{y:.1f}" for x, y in scr)
        out.append(f'<polygon points="{pts}" fill="rgb{tuple(rgb)}" fill-opacity="{a:.2f}"/>')
    for x0, y0, x1, y1, col in scene.arrows:
        out.append(f'<line x1="{x0:.1f}" y1="{y0:.1f}" x2="{x1:.1f}" y2="{y1:.1f}" stroke="{col}" stroke-width="2"/>')
    out.append("</svg>")
    return "\n".join(out)
