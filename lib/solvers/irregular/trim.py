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
* A trim is kept only when the outlines still show every required connection of the room a
  door wide (:func:`.topology.shared_edge_m`); otherwise the room keeps its whole unit. Drawn
  sketches are not trimmed: a drawn room is the room.
"""
from __future__ import annotations

import math
from typing import Optional, Sequence

import numpy as np

TRIM_SLACK = 0.05
OVERSIZE_WEIGHT = 0.25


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


def trimmed_mask(mask: np.ndarray, keep: Sequence[np.ndarray], area_px: float, door_px: float) -> Optional[np.ndarray]:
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
    groups = []
    for k in keep:
        ks = k[r0:r1, c0:c1] & sub
        kr, kc = np.nonzero(ks)
        if len(kr) == 0:
            return None
        cr, cc_ = kr.mean(), kc.mean()
        j = int(np.argmin((kr - cr) ** 2 + (kc - cc_) ** 2))   # the contact pixel nearest its middle
        near = (kr - kr[j]) ** 2 + (kc - kc[j]) ** 2 <= (0.5 * door_px) ** 2
        groups.append(pos[kr[near], kc[near]])
    depth = cv2.distanceTransform(np.pad(sub, 1).astype(np.uint8), cv2.DIST_L2, 5)[1:-1, 1:-1]
    groups.append(np.array([pos[np.unravel_index(int(np.argmax(depth)), sub.shape)]]))
    tree = np.zeros(n, bool)
    tree[groups[0]] = True
    rest = groups[1:]
    while True:
        # distances from the skeleton so far (every pixel of it a source)
        dist, pred, _ = dijkstra(graph, directed=False, indices=np.nonzero(tree)[0], return_predecessors=True,
                                 min_only=True)
        if not rest:
            break
        # the nearest group first; its path back to the skeleton joins it
        k = int(np.argmin([dist[g].min() for g in rest]))
        g = rest.pop(k)
        if not np.isfinite(dist[g].min()):
            return None
        v = int(g[np.argmin(dist[g])])
        while v >= 0 and not tree[v]:
            tree[v] = True
            v = int(pred[v])
        tree[g] = True
    order = np.argsort(dist, kind="stable")
    take = order[:max(int(tree.sum()), int(round(area_px)))]
    out = np.zeros_like(mask)
    out[rr[take] + r0, cc[take] + c0] = True
    return out
