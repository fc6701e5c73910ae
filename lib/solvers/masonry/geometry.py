"""Block geometry: validation, volume, centroid and face frames, with their derivatives.

Every quantity the equilibrium depends on (weights, centroids, face normals) is computed
here by a formula that stays defined, and differentiable, when a vertex moves off its face
plane: volumes and centroids by a fan triangulation of each face (exact for planar faces,
and for a closed surface independent of the reference point), normals by Newell's method.
The structural gradient (``gradient.py``) chains through these formulas, and the
finite-difference checks in the tests evaluate exactly the same formulas.

Tolerances (a choice; the paper does not give them): a face is planar when no vertex is
farther than 1 % of the face's size from its Newell plane (reshaping keeps planarity within
5e-3 of the block size, §8.1, so optimised models load again), and convex when no turn of
its outline goes the wrong way by more than 1e-9 of its squared size.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

PLANAR_TOL = 1e-2
ZERO_VOLUME_TOL = 1e-9


class GeometryError(ValueError):
    """A block whose geometry cannot be analysed; the message names the block."""


@dataclass(frozen=True)
class BlockShape:
    """One block as arrays: ``vertices`` (n, 3) in metres and ``faces`` as index arrays."""

    id: str
    vertices: np.ndarray
    faces: tuple
    support: bool


def cross(a, b):
    """Cross product of 3-vectors (broadcasting over leading axes), without ``np.cross``'s
    axis handling, which costs ~40 µs per call on small arrays (measured, numpy 2)."""
    a = np.asarray(a, float)
    b = np.asarray(b, float)
    if a.ndim == 1 and b.ndim == 1:       # the common case: plain floats beat array ops
        a0, a1, a2 = a.tolist()
        b0, b1, b2 = b.tolist()
        return np.array([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0])
    out = np.empty(np.broadcast_shapes(a.shape, b.shape))
    out[..., 0] = a[..., 1] * b[..., 2] - a[..., 2] * b[..., 1]
    out[..., 1] = a[..., 2] * b[..., 0] - a[..., 0] * b[..., 2]
    out[..., 2] = a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]
    return out


_NEXT = {}


def next_index(k):
    """Index of the next vertex around a k-gon (cached, read-only)."""
    r = _NEXT.get(k)
    if r is None:
        r = np.r_[1:k, 0]
        r.flags.writeable = False
        _NEXT[k] = r
    return r


def newell_normal(points):
    """Area vector of a polygon (Newell's method): its length is the area in m².

    Examples
    --------
    >>> newell_normal(np.array([[0, 0, 0], [2, 0, 0], [2, 2, 0], [0, 2, 0.]])).tolist()
    [0.0, 0.0, 4.0]
    """
    p = np.asarray(points, float)
    return 0.5 * cross(p, p[next_index(len(p))]).sum(axis=0)


def newell_normal_jacobian(points):
    """d(area vector)/d(points): array (k, 3, 3), ``J[i] @ dp_i`` is the change from vertex i."""
    p = np.asarray(points, float)
    k = len(p)
    diff = 0.5 * (p[np.r_[k - 1, 0:k - 1]] - p[next_index(k)])  # p_{i-1} - p_{i+1}
    return skew(diff)


def skew(a):
    """Cross-product matrices: ``skew(a) @ b == cross(a, b)``; works on (3,) or (k, 3)."""
    a = np.asarray(a, float)
    out = np.zeros(a.shape[:-1] + (3, 3))
    out[..., 0, 1], out[..., 0, 2] = -a[..., 2], a[..., 1]
    out[..., 1, 0], out[..., 1, 2] = a[..., 2], -a[..., 0]
    out[..., 2, 0], out[..., 2, 1] = -a[..., 1], a[..., 0]
    return out


def unit_normal_jacobian(points):
    """Unit normal of a face and its Jacobian (k, 3, 3) with respect to the face's vertices."""
    N = newell_normal(points)
    norm = np.linalg.norm(N)
    n = N / norm
    P = (np.eye(3) - np.outer(n, n)) / norm
    return n, P @ newell_normal_jacobian(points)


_AXES = np.eye(3)
_AXES.flags.writeable = False


def tangent_frame(n):
    """In-plane unit vectors (u, v) for a unit normal n: u = n × a / |n × a|, v = n × u.

    ``a`` is the world axis least aligned with n, so the frame is a smooth function of n
    near any given normal. The friction pyramid (Eq. 3) is aligned with u and v.
    """
    a = _AXES[int(np.argmin(np.abs(n)))]
    c = cross(n, a)
    u = c / np.linalg.norm(c)
    return u, cross(n, u), a


def tangent_frame_jacobian(n, a):
    """du/dn and dv/dn (3 × 3 each) for the frame of :func:`tangent_frame`."""
    c = cross(n, a)
    cn = np.linalg.norm(c)
    u = c / cn
    du = (np.eye(3) - np.outer(u, u)) @ (-skew(a)) / cn
    dv = -skew(u) + skew(n) @ du
    return du, dv


def volume_centroid(vertices, faces):
    """Volume (m³) and centroid (m) of a closed polyhedron by fan-triangulated faces.

    Examples
    --------
    >>> from lib.solvers.masonry.generators import box_block
    >>> b = box_block("b", (0, 0, 0), (2, 3, 4))
    >>> v, c = volume_centroid(np.array(b.vertices), b.faces)
    >>> round(float(v), 12), [round(float(x), 12) for x in c]
    (24.0, [1.0, 1.5, 2.0])
    """
    vol, mom, _, _ = _tets(np.asarray(vertices, float), faces, False)
    return vol, mom / vol


def _fan(faces):
    tri = [(f[0], f[j], f[j + 1]) for f in faces for j in range(1, len(f) - 1)]
    return np.array(tri, dtype=int).reshape(-1, 3)


def _tets(V, faces, grad):
    r = V.mean(axis=0)
    tri = _fan(faces)
    a, b, c = V[tri[:, 0]] - r, V[tri[:, 1]] - r, V[tri[:, 2]] - r
    bc = cross(b, c)
    vt = np.einsum("ij,ij->i", a, bc) / 6.0
    cent = (a + b + c) / 4.0 + r
    vol = vt.sum()
    mom = (vt[:, None] * cent).sum(axis=0)
    if not grad:
        return vol, mom, None, None
    # d vt / d a = (b x c)/6, d vt / d b = (c x a)/6, d vt / d c = (a x b)/6 (r held fixed:
    # the closed-surface sums do not depend on it).
    dva, dvb, dvc = bc / 6.0, cross(c, a) / 6.0, cross(a, b) / 6.0
    n = len(V)
    dvol = np.zeros((n, 3))
    for k, d in enumerate((dva, dvb, dvc)):
        np.add.at(dvol, tri[:, k], d)
    # moment m = sum vt * cent; dm_i/dp_j (3 x 3 per vertex)
    dmom = np.zeros((n, 3, 3))
    eye = np.eye(3)
    for k, d in enumerate((dva, dvb, dvc)):
        block = cent[:, :, None] * d[:, None, :] + vt[:, None, None] * eye[None] / 4.0
        np.add.at(dmom, tri[:, k], block)
    return vol, mom, dvol, dmom


def volume_centroid_jacobian(vertices, faces):
    """Volume, centroid, d volume/d vertices (n, 3) and d centroid/d vertices (n, 3, 3).

    ``dc[i]`` is the 3 × 3 matrix with ``dc[i] @ dp_i`` the centroid's change.
    """
    V = np.asarray(vertices, float)
    vol, mom, dvol, dmom = _tets(V, faces, True)
    c = mom / vol
    dc = (dmom - c[None, :, None] * dvol[:, None, :]) / vol
    return vol, c, dvol, dc


def face_groups(faces):
    """Faces grouped by vertex count: list of (face indices, (F, k) vertex index array)."""
    groups = {}
    for i, f in enumerate(faces):
        groups.setdefault(len(f), []).append(i)
    return [(np.array(ix), np.array([faces[i] for i in ix], dtype=int)) for ix in groups.values()]


def face_area_vectors(V, faces):
    """Newell area vectors (F, 3) of all faces of one block, vectorised per face size (m²)."""
    out = np.empty((len(faces), 3))
    for ix, F in face_groups(faces):
        P = V[F]                                              # (n, k, 3)
        out[ix] = 0.5 * cross(P, np.roll(P, -1, axis=1)).sum(axis=1)
    return out


def _faces_ok(V, faces):
    """True when every face passes :func:`_check_face` (vectorised; the loop names a failure)."""
    for _, F in face_groups(faces):
        P = V[F]
        N = 0.5 * cross(P, np.roll(P, -1, axis=1)).sum(axis=1)
        area = np.linalg.norm(N, axis=1)
        size = np.ptp(P, axis=1).max(axis=1)
        if np.any(area <= 1e-12 * np.maximum(size, 1e-12) ** 2):
            return False
        n = N / area[:, None]
        dist = np.abs(np.einsum("fkj,fj->fk", P - P.mean(axis=1, keepdims=True), n))
        if np.any(dist.max(axis=1) > PLANAR_TOL * size):
            return False
        e = np.roll(P, -1, axis=1) - P
        turn = np.einsum("fkj,fj->fk", cross(e, np.roll(e, -1, axis=1)), n)
        if np.any(turn < -1e-9 * size[:, None] ** 2):
            return False
    return True


def block_shapes(assembly):
    """Validate every block of an Assembly and return :class:`BlockShape` objects.

    Raises :class:`GeometryError` naming the block for non-planar or non-convex faces,
    faces that do not close, zero volume or inside-out orientation.
    """
    out = []
    for blk in assembly.blocks:
        V = np.array(blk.vertices, float)
        faces = tuple(np.array(f, dtype=int) for f in blk.faces)
        if not np.all(np.isfinite(V)):
            raise GeometryError(f"block {blk.id!r}: a vertex coordinate is not a finite number")
        _check_closed(blk.id, faces)
        size = np.ptp(V, axis=0).max()
        if size <= 0:
            raise GeometryError(f"block {blk.id!r} has zero volume (all vertices coincide)")
        if not _faces_ok(V, faces):          # the per-face loop finds and names the face
            for i, f in enumerate(faces):
                _check_face(blk.id, i, V[f])
        vol, _ = volume_centroid(V, faces)
        if abs(vol) <= ZERO_VOLUME_TOL * size ** 3:
            raise GeometryError(f"block {blk.id!r} has zero volume")
        if vol < 0:
            raise GeometryError(f"block {blk.id!r} is inside out: its faces must be counter-clockwise "
                                f"seen from outside")
        out.append(BlockShape(blk.id, V, faces, bool(blk.support)))
    return out


def _check_closed(bid, faces):
    edges = {}
    for f in faces:
        fl = [int(a) for a in f]
        for a, b in zip(fl, fl[1:] + fl[:1]):
            edges[(a, b)] = edges.get((a, b), 0) + 1
    for (a, b), k in edges.items():
        if k != 1 or edges.get((b, a), 0) != 1:
            raise GeometryError(f"block {bid!r}: its faces do not close (edge {a}-{b} is not shared by exactly "
                                f"two faces in opposite directions)")


def _check_face(bid, i, P):
    N = newell_normal(P)
    area = np.linalg.norm(N)
    size = np.ptp(P, axis=0).max()
    if area <= 1e-12 * max(size, 1e-12) ** 2:
        raise GeometryError(f"block {bid!r}: face {i} has zero area")
    n = N / area
    dist = np.abs((P - P.mean(axis=0)) @ n)
    if dist.max() > PLANAR_TOL * size:
        raise GeometryError(f"block {bid!r}: face {i} is not planar (a vertex is {dist.max():.3g} m off its plane)")
    e = P[next_index(len(P))] - P
    turn = cross(e, e[next_index(len(e))]) @ n
    if np.any(turn < -1e-9 * size ** 2):
        raise GeometryError(f"block {bid!r}: face {i} is not convex")
