"""Rooms trimmed to their area: an assigned region larger than its room gives back the rest.

Hua 2016 (§2.2.2) lets an activity take a detected region or one part of a straight split of
it, and leaves every other region (and the other part) unlabelled. Where the image offers only
regions far larger than a room — a hub room such as a corridor, which must touch five others,
often gets the one large region that does — the room is then far too big (the noise image gave
mean area errors of 44 %). The split idea is taken one step further here: after the annealing,
a room more than ``TRIM_SLACK`` larger than wished keeps only the part of its unit nearest to
what it must keep — a door-wide stretch of its contact with each room it must connect to, and
its deepest point (eq. 3's centre lies near it) — joined by shortest paths through the unit,
and grown from that skeleton by geodesic distance until it holds the wished area. The rest is
left unlabelled, as the other part of a split is.

Choices
-------
* The skeleton is connected by construction (shortest paths inside the unit), and a pixel at
  geodesic distance d from it is reached through pixels at smaller distances, so the trimmed
  room is one connected piece for any area.
* Distances are 8-neighbour (diagonal steps √2), so the room grows as a rounded blob rather
  than a diamond; a compact blob is what eq. 4-5's kernel rewards.
* What a room keeps is tried in this order: straight cuts (the image's pattern stays: a
  rectangle cut straight is a rectangle), the part grown from its deepest point to the nearest
  stretch of each contact, the part grown from the middle of each contact. The first that the
  outlines show with every required connection a door wide (:func:`.topology.shared_edge_m`)
  is kept; where none is, the same at 1.3, 1.7 and 2.2 times the wished area; else the room
  keeps its whole unit (and pays its whole area error). Drawn sketches are not trimmed: a drawn
  room is the room.
"""
from __future__ import annotations

import math
from typing import Optional, Sequence

import numpy as np

TRIM_SLACK = 0.05
OVERSIZE_WEIGHT = 0.25
TRIM_GROWTH = (1.0, 1.3, 1.7, 2.2)   # where no part of the wished area keeps every door: a little more


def trim_area_term(a_m2, want_m2):
    """The area term of a room's cost when rooms are trimmed: over the wished area
    |a - A| / (a + A) (eq. 9's W1 term normalised like eqs. 4-5), under it the relative
    shortfall (A - a) / A, the error a person reads (no trim can make it up).

    >>> float(trim_area_term(20.0, 10.0)), float(trim_area_term(5.0, 10.0))
    (0.3333333333333333, 0.5)
    """
    a, want = np.asarray(a_m2, np.float64), np.asarray(want_m2, np.float64)
    return np.where(a >= want, np.abs(a - want) / (a + want), (want - a) / want)


def _grid_graph(mask: np.ndarray):
    """Sparse 8-neighbour graph of a mask's pixels (weights 1 and √2) and the pixel indices."""
    from scipy.sparse import csr_matrix
    h, w = mask.shape
    idx = -np.ones((h, w), np.int64)
    rr, cc = np.nonzero(mask)
    idx[rr, cc] = np.arange(len(rr))
    rows, cols, wts = [], [], []
    for dr, dc, wt in ((0, 1, 1.0), (1, 0, 1.0), (1, 1, math.sqrt(2.0)), (1, -1, math.sqrt(2.0))):
        # pixel (r, c) and its neighbour (r + dr, c + dc)
        a = idx[0:h - dr, max(0, -dc):w - max(0, dc)]
        b = idx[dr:h, max(0, dc):w - max(0, -dc)]
        ok = (a >= 0) & (b >= 0)
        rows.append(a[ok]), cols.append(b[ok]), wts.append(np.full(int(ok.sum()), wt))
    n = len(rr)
    r = np.concatenate(rows + cols)
    c = np.concatenate(cols + rows)
    v = np.concatenate(wts + wts)
    return csr_matrix((v, (r, c)), shape=(n, n)), rr, cc


def trimmed_mask(mask: np.ndarray, keep: Sequence[np.ndarray], area_px: float, door_px: float,
                 anchor: str = "nearest") -> Optional[np.ndarray]:
    """The part of ``mask`` of about ``area_px`` pixels that a room keeps (see the module notes).

    Parameters
    ----------
    mask : numpy.ndarray
        Bool raster of the room's unit.
    keep : sequence of numpy.ndarray
        Bool rasters, one per required neighbour: the room's pixels that touch that neighbour.
    area_px : float
        The wished area, pixels.
    door_px : float
        A door's width, pixels: the stretch of each contact that is kept.
    anchor : {"nearest", "middle"}
        Keep the stretch of each contact nearest the room's deepest point (joined to it by the
        shortest paths, so the room stays compact), or the stretch in the middle of each contact.

    Returns
    -------
    numpy.ndarray or None
        The trimmed mask; None when a contact is empty (nothing to anchor to).

    Examples
    --------
    A 10 x 40 strip that must keep a contact at its left end, trimmed to 100 pixels, keeps the
    left quarter and its deepest point's side:

    >>> import numpy as np
    >>> m = np.zeros((12, 42), bool); m[1:11, 1:41] = True
    >>> left = np.zeros_like(m); left[1:11, 1] = True
    >>> t = trimmed_mask(m, [left], 100, 4)
    >>> int(t.sum()), bool(t[5, 1]), bool(t[5, 39])
    (100, True, False)
    """
    import cv2
    from scipy.sparse.csgraph import dijkstra
    rows, cols = np.nonzero(mask)
    if len(rows) == 0:
        return None
    r0, r1, c0, c1 = rows.min(), rows.max() + 1, cols.min(), cols.max() + 1
    sub = mask[r0:r1, c0:c1]
    graph, rr, cc = _grid_graph(sub)
    n = len(rr)
    pos = -np.ones(sub.shape, np.int64)
    pos[rr, cc] = np.arange(n)
    contacts = []
    for k in keep:
        kr, kc = np.nonzero(k[r0:r1, c0:c1] & sub)
        if len(kr) == 0:
            return None
        contacts.append((kr, kc))
    depth = cv2.distanceTransform(np.pad(sub, 1).astype(np.uint8), cv2.DIST_L2, 5)[1:-1, 1:-1]
    deepest = pos[np.unravel_index(int(np.argmax(depth)), sub.shape)]
    tree = np.zeros(n, bool)
    if anchor == "middle":
        # a door-wide stretch in the middle of each contact, and the deepest point
        groups = []
        for kr, kc in contacts:
            j = int(np.argmin((kr - kr.mean()) ** 2 + (kc - kc.mean()) ** 2))
            near = (kr - kr[j]) ** 2 + (kc - kc[j]) ** 2 <= (0.5 * door_px) ** 2
            groups.append(pos[kr[near], kc[near]])
        groups.append(np.array([deepest]))
        tree[groups[0]] = True
        rest = groups[1:]
    else:
        # from the deepest point, to the door-wide stretch of each contact nearest to it
        tree[deepest] = True
        rest = [pos[kr, kc] for kr, kc in contacts]
    while True:
        # distances from the skeleton so far (every pixel of it a source)
        dist, pred, _ = dijkstra(graph, directed=False, indices=np.nonzero(tree)[0], return_predecessors=True,
                                 min_only=True)
        if not rest:
            break
        # the nearest group first; its path back to the skeleton joins it
        k = int(np.argmin([dist[g].min() for g in rest]))
        g = rest.pop(k)
        d0 = float(dist[g].min())
        if not np.isfinite(d0):
            return None
        if anchor != "middle":
            # the contact's pixels nearest the skeleton: a stretch running a door's width (and a
            # little more) along the contact from its nearest point
            g = g[dist[g] <= d0 + 1.2 * door_px]
        v = int(g[np.argmin(dist[g])])
        while v >= 0 and not tree[v]:
            tree[v] = True
            v = int(pred[v])
        tree[g] = True
    # the skeleton a few pixels thick (a one-pixel path or contact line would not survive the
    # outline's smoothing, Fig. 9), then grown by geodesic distance to the wished area
    core = np.zeros(sub.shape, np.uint8)
    core[rr[tree], cc[tree]] = 1
    thick = max(2, int(round(0.15 * door_px)))
    core = (cv2.dilate(core, cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * thick + 1, 2 * thick + 1))) > 0) & sub
    tree = core[rr, cc]
    dist = dijkstra(graph, directed=False, indices=np.nonzero(tree)[0], min_only=True)
    order = np.argsort(dist, kind="stable")
    take = order[:max(int(tree.sum()), int(round(area_px)))]
    out = np.zeros_like(mask)
    out[rr[take] + r0, cc[take] + c0] = True
    return out


def crack_perimeter_px(m: np.ndarray) -> int:
    """Perimeter of a mask counted in pixel edges (eq. 2's c; scale-free in c²/a).

    >>> crack_perimeter_px(np.ones((3, 4), bool))
    14
    """
    p = np.pad(m, 1)
    return int(np.count_nonzero(p[:, 1:] != p[:, :-1]) + np.count_nonzero(p[1:, :] != p[:-1, :]))


def straight_cuts(mask: np.ndarray, keep: Sequence[np.ndarray], area_px: float, door_px: float,
                  directions: int = 8) -> list[np.ndarray]:
    """Parts of ``mask`` of ``area_px`` pixels cut off by one straight line (as the paper splits a
    region, eq. 2), that are one piece and still hold a door-wide stretch of every contact in
    ``keep``; best first by eq. 2's c²/a of the part kept.

    Examples
    --------
    A 10 x 40 strip with a contact along its left end, cut to 100 pixels: the left 10 x 10.

    >>> import numpy as np
    >>> m = np.zeros((12, 42), bool); m[1:11, 1:41] = True
    >>> left = np.zeros_like(m); left[1:11, 1] = True
    >>> cut = straight_cuts(m, [left], 100, 4)[0]
    >>> int(cut.sum()), bool(cut[1:11, 1:11].all())
    (100, True)
    """
    import cv2
    rows, cols = np.nonzero(mask)
    want = int(round(area_px))
    if want <= 0 or want >= len(rows):
        return []
    x, y = cols + 0.5, -(rows + 0.5)
    found = {}
    for k in range(2 * directions):   # both sides of each of the directions
        th = math.pi * k / directions
        p = x * math.cos(th) + y * math.sin(th)
        sel = np.argsort(p, kind="stable")[:want]
        part = np.zeros_like(mask)
        part[rows[sel], cols[sel]] = True
        key = part.tobytes()
        if key in found:
            continue
        if cv2.connectedComponents(part.astype(np.uint8), connectivity=4)[0] != 2:
            continue
        ok = True
        for kk in keep:
            kr, kc = np.nonzero(kk & part)
            if len(kr) == 0 or math.hypot(kr.max() - kr.min() + 1, kc.max() - kc.min() + 1) < door_px:
                ok = False
                break
        if ok:
            found[key] = (crack_perimeter_px(part) ** 2 / float(want), part)
    return [part for _, part in sorted(found.values(), key=lambda t: t[0])]


def trim_candidates(mask: np.ndarray, keep: Sequence[np.ndarray], area_px: float, door_px: float):
    """What a room too large may keep, in order of preference: straight cuts (the image's own
    pattern stays: a rectangle cut straight is a rectangle), then the compact part grown from its
    deepest point, then the part grown from the middle of each contact (:func:`trimmed_mask`)."""
    yield from straight_cuts(mask, keep, area_px, door_px)[:6]
    for anchor in ("nearest", "middle"):
        cut = trimmed_mask(mask, keep, area_px, door_px, anchor)
        if cut is not None:
            yield cut
