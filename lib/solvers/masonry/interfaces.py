"""Contact interfaces between blocks (§3.1, Fig. 2).

Two faces touch when they face each other (normals opposite within 1°) and lie in one plane
(within 5e-3 of the smaller block's size, the reshaping tolerance of §8.1). Their contact
polygon is the intersection of the two faces, computed by shapely in the plane of the first
block's face; its vertices are the force points. Convex faces give one convex polygon per
face pair; a face touching several faces gives several interfaces.

Each force point remembers where it comes from, so that it can be rebuilt from moved vertices
and differentiated (``gradient.py``) without rerunning the intersection: a vertex of face A,
a vertex of face B, a vertex both share (the midpoint of the two copies, so both copies
count), or the crossing of an edge of A with an edge of B. The interface frame is the unit
normal of A's face (pointing from block A into block B) and the in-plane axes of
:func:`geometry.tangent_frame`.

Blocks marked ``support`` are ground: interfaces between two supports are dropped.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import shapely

from .geometry import GeometryError, face_area_vectors, newell_normal, tangent_frame

ANGLE_TOL_COS = np.cos(np.radians(1.0))
PLANE_TOL = 5e-3
AREA_TOL = 1e-6

VERTEX_A, VERTEX_B, VERTEX_AB, CROSSING = 0, 1, 2, 3


@dataclass(frozen=True)
class Interface:
    """One contact polygon between block ``a`` and block ``b`` (indices into the assembly).

    ``sources[i]`` says how force point i is built: ``(VERTEX_A, ia)``, ``(VERTEX_B, ib)``,
    ``(VERTEX_AB, ia, ib)`` or ``(CROSSING, a0, a1, b0, b1)`` with vertex indices of the
    two blocks. ``face_a`` / ``face_b`` are face indices.
    """

    a: int
    b: int
    face_a: int
    face_b: int
    sources: tuple


def face_frame(V, face):
    """Unit normal (out of the block) and in-plane axes (u, v) of a face."""
    N = newell_normal(V[face])
    n = N / np.linalg.norm(N)
    u, v, _ = tangent_frame(n)
    return n, u, v


def contact_points(shapes, iface):
    """Force-point positions (k, 3) in metres and the crossing parameters ``t`` (k,)."""
    Va, Vb = shapes[iface.a].vertices, shapes[iface.b].vertices
    n, u, v = face_frame(Va, shapes[iface.a].faces[iface.face_a])
    E = np.array([u, v])
    pts = np.empty((len(iface.sources), 3))
    ts = np.zeros(len(iface.sources))
    for i, s in enumerate(iface.sources):
        if s[0] == VERTEX_A:
            pts[i] = Va[s[1]]
        elif s[0] == VERTEX_B:
            pts[i] = Vb[s[1]]
        elif s[0] == VERTEX_AB:
            pts[i] = 0.5 * (Va[s[1]] + Vb[s[2]])
        else:
            t, _ = crossing(E, Va[s[1]], Va[s[2]], Vb[s[3]], Vb[s[4]])
            pts[i] = Va[s[1]] + t * (Va[s[2]] - Va[s[1]])
            ts[i] = t
    return pts, ts


def crossing(E, a0, a1, b0, b1):
    """Parameters (t, s) with a0 + t (a1 - a0) = b0 + s (b1 - b0), projected by the rows of E."""
    da, db = E @ (a1 - a0), E @ (b1 - b0)
    M = np.column_stack([da, -db])
    t, s = np.linalg.solve(M, E @ (b0 - a0))
    return t, s


def _size(V):
    return float(np.ptp(V, axis=0).max())


def detect_interfaces(shapes):
    """All contact interfaces of a list of :class:`geometry.BlockShape` (see module docstring)."""
    nb = len(shapes)
    lo = np.array([s.vertices.min(axis=0) for s in shapes])
    hi = np.array([s.vertices.max(axis=0) for s in shapes])
    size = np.array([_size(s.vertices) for s in shapes])
    pad = PLANE_TOL * size
    normals, offsets = [], []
    for s in shapes:
        N = face_area_vectors(s.vertices, s.faces)
        ns = N / np.linalg.norm(N, axis=1)[:, None]
        centres = np.array([s.vertices[f].mean(axis=0) for f in s.faces])
        normals.append(ns)
        offsets.append(np.einsum("ij,ij->i", ns, centres))
    out = []
    order = np.argsort(lo[:, 0])
    for ii in range(nb):
        i = order[ii]
        for jj in range(ii + 1, nb):
            j = order[jj]
            if lo[j, 0] > hi[i, 0] + pad[i] + pad[j]:
                break
            p = pad[i] + pad[j]
            if np.any(lo[j] > hi[i] + p) or np.any(lo[i] > hi[j] + p):
                continue
            if shapes[i].support and shapes[j].support:
                continue
            a, b = (i, j) if i < j else (j, i)
            out.extend(_pair_interfaces(shapes, a, b, normals, offsets, min(size[a], size[b])))
    out.sort(key=lambda f: (f.a, f.b, f.face_a, f.face_b))
    return out


def _pair_interfaces(shapes, a, b, normals, offsets, size):
    tol = PLANE_TOL * size
    dots = normals[a] @ normals[b].T
    found = []
    for fa, fb in zip(*np.nonzero(dots < -ANGLE_TOL_COS)):
        if abs(offsets[a][fa] + offsets[b][fb]) > tol:
            continue
        found.extend(_face_contact(shapes, a, b, int(fa), int(fb), size))
    return found


def _face_contact(shapes, a, b, fa, fb, size):
    Va, Vb = shapes[a].vertices, shapes[b].vertices
    ia, ib = shapes[a].faces[fa], shapes[b].faces[fb]
    n, u, v = face_frame(Va, ia)
    E = np.array([u, v])
    o = Va[ia].mean(axis=0)
    A2 = (Va[ia] - o) @ E.T
    B2 = (Vb[ib] - o) @ E.T
    pa, pb = shapely.Polygon(A2), shapely.Polygon(B2)
    inter = pa.intersection(pb)
    min_area = AREA_TOL * min(pa.area, pb.area)
    polys = [g for g in getattr(inter, "geoms", [inter]) if isinstance(g, shapely.Polygon) and g.area > min_area]
    match = 1e-6 * size + 1e-12
    out = []
    for poly in polys:
        poly = shapely.orient_polygons(poly) if hasattr(shapely, "orient_polygons") else shapely.geometry.polygon.orient(poly)
        coords = np.array(poly.exterior.coords)[:-1]
        coords = _drop_collinear(coords, match)
        sources = []
        for q in coords:
            da = np.linalg.norm(A2 - q, axis=1)
            db = np.linalg.norm(B2 - q, axis=1)
            ka, kb = int(np.argmin(da)), int(np.argmin(db))
            if da[ka] <= 1e3 * match and db[kb] <= 1e3 * match:
                sources.append((VERTEX_AB, int(ia[ka]), int(ib[kb])))
            elif da[ka] <= 1e3 * match:
                sources.append((VERTEX_A, int(ia[ka])))
            elif db[kb] <= 1e3 * match:
                sources.append((VERTEX_B, int(ib[kb])))
            else:
                sources.append(_find_crossing(A2, B2, ia, ib, q, size))
        out.append(Interface(a, b, fa, fb, tuple(sources)))
    return out


def _drop_collinear(coords, tol):
    keep = []
    k = len(coords)
    for i in range(k):
        p0, p1, p2 = coords[i - 1], coords[i], coords[(i + 1) % k]
        d1, d2 = p1 - p0, p2 - p1
        if np.linalg.norm(d1) <= tol:
            continue
        if abs(d1[0] * d2[1] - d1[1] * d2[0]) <= tol * (np.linalg.norm(d1) + np.linalg.norm(d2)):
            continue
        keep.append(p1)
    return np.array(keep)


def _find_crossing(A2, B2, ia, ib, q, size):
    best, pick = np.inf, None
    na, nb = len(A2), len(B2)
    for i in range(na):
        a0, a1 = A2[i], A2[(i + 1) % na]
        for j in range(nb):
            b0, b1 = B2[j], B2[(j + 1) % nb]
            M = np.column_stack([a1 - a0, b0 - b1])
            if abs(np.linalg.det(M)) < 1e-14 * size ** 2:
                continue
            t, s = np.linalg.solve(M, b0 - a0)
            if -1e-9 <= t <= 1 + 1e-9 and -1e-9 <= s <= 1 + 1e-9:
                d = np.linalg.norm(a0 + t * (a1 - a0) - q)
                if d < best:
                    best, pick = d, (CROSSING, int(ia[i]), int(ia[(i + 1) % na]), int(ib[j]), int(ib[(j + 1) % nb]))
    if pick is None or best > 1e-4 * size:
        raise GeometryError("a contact polygon vertex could not be traced to the blocks' edges")
    return pick
