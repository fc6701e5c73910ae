"""Region detection in a raster image (Hua 2016, §2.2.2 and §3.1.3; Figs. 4 and 9).

The image is smoothed (Gaussian filter, the paper's pre-processing), segmented by statistical
region merging (SRM, Nock & Nielsen 2004, doi:10.1109/TPAMI.2004.110) or, as a second method,
by OpenCV's graph segmentation (Felzenszwalb–Huttenlocher, ``cv2.ximgproc``); the region
count is then steered to the requested number, the regions touching the image border are
removed (Fig. 4, top right), and each region's outline is smoothed by Gaussian blur and blob
detection (Fig. 9) into a shapely polygon in metres.

Choices where the paper leaves details open
-------------------------------------------
* SRM merge predicate (Nock & Nielsen, eq. 2 with their bound b): regions R, R' merge when for
  every colour channel ``(mean_R - mean_R')² <= b²(R) + b²(R')`` with
  ``b²(R) = g² / (2Q|R|) · (min(g, |R|) ln(1 + |R|) + ln(6 n²))``, g = 256 levels, n pixels.
  Pixel pairs (4-connectivity) are processed by increasing max-channel difference, as in the
  paper. Pairs with difference 0 join exactly as the sequential rule would (two regions of one
  flat colour always pass the predicate), so they are joined up front with a sparse
  connected-components pass. The other levels (difference 1..255; within a level the paper's
  order is free) run in vectorised rounds over a numpy union-find: every pair of the level still
  joining two regions is tested against the current region statistics, a failing pair is
  dropped (SRM tests each pair once), and of the passing pairs each smaller region joins its
  partner through one of its passing pairs (a region may absorb several and be absorbed in the
  same round; the pointers form a forest, resolved by pointer jumping); the passing pairs left
  over are tested again in the next round. This differs from the one-pair-at-a-time loop only
  in that a pair sees the statistics at the start of its round: on the noisy 600 x 400 test
  image 99.9 % of the pixels fall as with the sequential loop (checked in the tests against
  that loop), in 0.2 s instead of 1.1-1.4 s.
* Steering the count: the paper tunes SRM's Q and crops the image. Re-running SRM per trial Q
  costs a full pass each, so SRM runs once with a generous Q (many regions), and the region
  adjacency graph is then merged greedily, most similar mean colours first, until at most
  ``regions`` interior regions remain. Regions smaller than ``min_region_px`` are merged first
  whatever their colour: they are noise, not rooms.
* Regions a person sees (after the count is steered): the Gaussian pre-filter smears each
  colour edge over a few pixels and SRM joins those strips to whichever neighbour passes its
  predicate first, so one tile's region ran along the edges of four tiles. Each pixel within
  ``2 blur_px`` of an edge goes back to the nearby region whose mean colour on the unblurred
  image is closest (:func:`refine_edges`), then what a 5 px disc cannot sweep inside a region,
  and every blob of it but the largest, goes to the nearest region that keeps it
  (:func:`compact_labels`; drawn lines thinner than ``wall_max_m`` are left as they are). Six
  abutting tiles then give six exact rectangles (``tests/irregular/test_irregular_tiles.py``).
* Hand-drawn plans (dark strokes on plain paper, :func:`.linework.is_line_drawing`) are read
  by :func:`.linework.segment_sketch` instead, whatever the method.
* Size: images above ``max_pixels`` (default 600 x 400, the paper's typical input) are
  downscaled with area averaging before segmentation; the metres per working pixel grow by
  the same factor, so areas in m² are unchanged.
* Image axes: pixel (column c, row r) covers x in [c, c+1]·s, y in [H-r-1, H-r]·s metres, so
  y points north (up in the picture), as in the document model.
* Lines: a region nowhere thicker than ``wall_max_m`` (0.5 m) and not touching the border is a
  drawn wall or line, not a room: labelled ``WALL`` (-2), as are the parts of the removed
  border regions that a disc ``wall_max_m`` across cannot sweep (morphological opening): lines
  joined to a frame. The raster step lets rooms touch across walls (but not across the wide
  removed border regions, -1).
* Smoothing (Fig. 9): the region's mask is blurred with a Gaussian of ``smooth_px`` (σ, pixels),
  thresholded at 1/2 and the largest blob kept; its contour becomes the polygon.
"""
from __future__ import annotations

import math
import time
from dataclasses import replace
from typing import Optional

import numpy as np
from shapely.geometry import Polygon

from . import linework
from .images import ImageError
from .regions import DEFAULT_MAX_PIXELS, WALL, Region, SegmentResult, mask_polygon, working_image

DEFAULT_SRM_Q = 64.0
# ---------------------------------------------------------------------------------------------
# sort-based set operations: numpy 2.4's hash-based ``np.unique`` measured 2.7 s on 1.5 M
# int64 values on this machine, a sort and a comparison 0.02 s

def unique_values(x: np.ndarray) -> np.ndarray:
    """Sorted distinct values of a 1-D array."""
    s = np.sort(x, kind="stable")
    if len(s) == 0:
        return s
    return s[np.concatenate(([True], s[1:] != s[:-1]))]


def dense_labels(x: np.ndarray) -> np.ndarray:
    """Each value's rank among the distinct values (``np.unique(x, return_inverse=True)[1]``)."""
    order = np.argsort(x, kind="stable")
    s = x[order]
    step = np.concatenate(([0], (s[1:] != s[:-1]).astype(np.int64)))
    out = np.empty(len(x), np.int64)
    out[order] = np.cumsum(step)
    return out


# ---------------------------------------------------------------------------------------------
# statistical region merging

def _grid_edges(h: int, w: int) -> tuple[np.ndarray, np.ndarray]:
    idx = np.arange(h * w, dtype=np.int64).reshape(h, w)
    a = np.concatenate([idx[:, :-1].ravel(), idx[:-1, :].ravel()])
    b = np.concatenate([idx[:, 1:].ravel(), idx[1:, :].ravel()])
    return a, b


def statistical_region_merging(rgb: np.ndarray, q: float = DEFAULT_SRM_Q) -> np.ndarray:
    """Statistical region merging of an image (Nock & Nielsen 2004).

    Parameters
    ----------
    rgb : numpy.ndarray
        H x W x C uint8 image (C = 1 or 3).
    q : float
        Nock & Nielsen's Q: larger values give more, smaller regions.

    Returns
    -------
    numpy.ndarray
        H x W int32 labels 0..K-1, in raster order of each region's first pixel.

    Examples
    --------
    >>> import numpy as np
    >>> img = np.zeros((4, 6, 3), np.uint8); img[:, 3:] = 200
    >>> statistical_region_merging(img).tolist()[0]
    [0, 0, 0, 1, 1, 1]
    """
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    if rgb.ndim == 2:
        rgb = rgb[:, :, None]
    h, w, c = rgb.shape
    n = h * w
    pix = rgb.reshape(n, c)
    a, b = _grid_edges(h, w)
    img16 = rgb.astype(np.int16)
    # max-channel difference of each 4-neighbour pair, in _grid_edges' order; uint8 so that
    # the stable argsort below is numpy's radix sort
    diff = np.concatenate([np.abs(img16[:, 1:] - img16[:, :-1]).max(axis=2).ravel(),
                           np.abs(img16[1:, :] - img16[:-1, :]).max(axis=2).ravel()]).astype(np.uint8)

    # Zero-difference pairs first, in one vectorised pass (exactly the sequential outcome).
    zero = diff == 0
    graph = coo_matrix((np.ones(int(zero.sum()), np.int8), (a[zero], b[zero])), shape=(n, n))
    ncomp, comp = connected_components(graph, directed=False)
    sizes = np.bincount(comp, minlength=ncomp).astype(np.float64)
    sums = np.stack([np.bincount(comp, weights=pix[:, k].astype(np.float64), minlength=ncomp)
                     for k in range(c)], axis=1)

    keep = ~zero & (comp[a] != comp[b])
    d = diff[keep]
    order = np.argsort(d, kind="stable")
    ea = comp[a[keep]][order]
    eb = comp[b[keep]][order]
    d = d[order]

    g = 256.0
    log_delta = math.log(6.0 * n * n)
    coef = g * g / (2.0 * q)

    def b2(s: np.ndarray) -> np.ndarray:
        return coef / s * (np.minimum(g, s) * np.log1p(s) + log_delta)

    size = sizes
    bsq = b2(size)
    means = [sums[:, k] / size for k in range(c)]
    parent = np.arange(ncomp, dtype=np.int64)

    def roots(x: np.ndarray) -> np.ndarray:
        while True:  # pointer jumping; union by size keeps the trees shallow
            px = parent[x]
            if (px == x).all():
                return x
            x = parent[px]

    winner = np.empty(ncomp, np.int64)
    level_end = np.append(np.searchsorted(d, np.arange(1, 256, dtype=np.uint8)), len(d))  # ends of d = 0..255
    start = 0
    for level in range(256):
        stop = int(level_end[level])
        if stop == start:
            continue
        x, y = ea[start:stop], eb[start:stop]
        start = stop
        while len(x):
            x, y = roots(x), roots(y)
            live = x != y
            x, y = x[live], y[live]
            if not len(x):
                break
            bound = bsq[x] + bsq[y]
            ok = np.ones(len(x), bool)
            for ch in means:  # channel by channel, on 1-D arrays
                dm = ch[x] - ch[y]
                ok &= dm * dm <= bound
            x, y = x[ok], y[ok]  # a failing pair is never tested again
            if not len(x):
                break
            # the smaller region (size, then index) joins the larger; each joins once per round,
            # through one of its passing pairs; the rest wait for the next round
            m = len(x)
            x_big = (size[x] > size[y]) | ((size[x] == size[y]) & (x > y))
            big = np.where(x_big, x, y)
            small = np.where(x_big, y, x)
            winner[small] = np.arange(m)  # one passing pair per smaller region wins the write
            sel = winner[small] == np.arange(m)
            bs, ss = big[sel], small[sel]
            parent[ss] = bs
            r = roots(bs)  # a region may absorb and be absorbed in one round: a forest
            parent[ss] = r
            np.add.at(size, r, size[ss])
            np.add.at(sums, r, sums[ss])
            bsq[r] = b2(size[r])
            for k, ch in enumerate(means):
                ch[r] = sums[r, k] / size[r]
            x, y = x[~sel], y[~sel]

    root = parent
    for _ in range(64):  # full compression, vectorised
        nxt = root[root]
        if np.array_equal(nxt, root):
            break
        root = nxt
    pixel_root = root[comp]
    labels = dense_labels(pixel_root)
    return _relabel_raster_order(labels.reshape(h, w).astype(np.int32))


def _relabel_raster_order(labels: np.ndarray) -> np.ndarray:
    flat = labels.ravel()
    k = int(flat.max()) + 1
    first = np.full(k, len(flat), np.int64)
    np.minimum.at(first, flat, np.arange(len(flat)))
    present = np.nonzero(first < len(flat))[0]
    order = present[np.argsort(first[present], kind="stable")]
    remap = np.empty(k, np.int32)
    remap[order] = np.arange(len(order), dtype=np.int32)
    return remap[labels]


def graph_segmentation(rgb: np.ndarray, k: float = 300.0, sigma: float = 0.5, min_size_px: int = 20) -> np.ndarray:
    """OpenCV ximgproc graph segmentation (Felzenszwalb–Huttenlocher); H x W int32 labels."""
    import cv2
    seg = cv2.ximgproc.segmentation.createGraphSegmentation(sigma=float(sigma), k=float(k), min_size=int(min_size_px))
    labels = seg.processImage(np.ascontiguousarray(rgb[:, :, ::-1]))
    return _relabel_raster_order(labels.astype(np.int32))


# ---------------------------------------------------------------------------------------------
# steering the region count on the region adjacency graph

def region_thickness_px(labels: np.ndarray) -> np.ndarray:
    """Twice the largest distance from a region's pixel to another region, per label (px)."""
    import cv2
    from scipy import ndimage
    inner = np.ones(labels.shape, np.uint8)
    inner[:, :-1][labels[:, :-1] != labels[:, 1:]] = 0
    inner[:, 1:][labels[:, :-1] != labels[:, 1:]] = 0
    inner[:-1, :][labels[:-1, :] != labels[1:, :]] = 0
    inner[1:, :][labels[:-1, :] != labels[1:, :]] = 0
    dist = cv2.distanceTransform(inner, cv2.DIST_L2, 3)
    k = int(labels.max()) + 1
    return 2.0 * (np.asarray(ndimage.maximum(dist, labels, index=np.arange(k)), np.float64) + 0.5)


def merge_regions(labels: np.ndarray, rgb: np.ndarray, max_interior: int, min_region_px: int,
                  min_thickness_px: float = 4.0) -> np.ndarray:
    """Greedy merge of adjacent regions until at most ``max_interior`` regions avoid the border.

    Regions below ``min_region_px`` pixels or thinner than ``min_thickness_px`` (the slivers a
    blurred edge leaves between two colours) are merged first into their most similar
    neighbour; then the pair with the closest mean colours (Euclidean, RGB) merges, one pair
    at a time. Returns labels 0..K-1 in raster order.
    """
    import heapq

    h, w = labels.shape
    k = int(labels.max()) + 1
    flat = labels.ravel()
    pix = rgb.reshape(h * w, -1).astype(np.float64)
    size = np.bincount(flat, minlength=k).astype(np.float64)
    sums = np.stack([np.bincount(flat, weights=pix[:, ch], minlength=k) for ch in range(pix.shape[1])], axis=1)
    border = np.zeros(k, bool)
    border[unique_values(np.concatenate([labels[0], labels[-1], labels[:, 0], labels[:, -1]]))] = True

    a, b = _grid_edges(h, w)
    la, lb = flat[a], flat[b]
    m = la != lb
    lo, hi = np.minimum(la[m], lb[m]).astype(np.int64), np.maximum(la[m], lb[m]).astype(np.int64)
    codes = unique_values(lo * k + hi)
    pairs = np.stack([codes // k, codes % k], axis=1)
    nbrs: list[set] = [set() for _ in range(k)]
    for x, y in pairs.tolist():
        nbrs[x].add(y)
        nbrs[y].add(x)

    parent = list(range(k))
    alive = [True] * k
    version = [0] * k
    size_l = size.tolist()
    sums_l = [list(row) for row in sums.tolist()]
    border_l = border.tolist()
    interior = sum(1 for i in range(k) if not border_l[i])
    thin = (region_thickness_px(labels) < min_thickness_px).tolist()

    def key(x: int, y: int) -> tuple[int, float]:
        small = 0 if (min(size_l[x], size_l[y]) < min_region_px or thin[x] or thin[y]) else 1
        sx, sy = size_l[x], size_l[y]
        d = sum((p / sx - q / sy) ** 2 for p, q in zip(sums_l[x], sums_l[y]))
        return small, d

    heap = []
    for x, y in pairs.tolist():
        s, d = key(x, y)
        heap.append((s, d, x, y, 0, 0))
    heapq.heapify(heap)
    while heap:
        s, d, x, y, vx, vy = heapq.heappop(heap)
        if not (alive[x] and alive[y]) or version[x] != vx or version[y] != vy:
            continue
        if s == 1 and interior <= max_interior:
            break
        if size_l[x] < size_l[y]:
            x, y = y, x
        # merge y into x
        interior -= (not border_l[x]) + (not border_l[y])
        border_l[x] = border_l[x] or border_l[y]
        interior += not border_l[x]
        thin[x] = thin[x] and thin[y]
        size_l[x] += size_l[y]
        sums_l[x] = [p + q for p, q in zip(sums_l[x], sums_l[y])]
        alive[y] = False
        parent[y] = x
        nbrs[x] |= nbrs[y]
        nbrs[x].discard(x)
        nbrs[x].discard(y)
        for z in nbrs[y]:
            if z != x:
                nbrs[z].discard(y)
                nbrs[z].add(x)
        nbrs[y] = set()
        version[x] += 1
        for z in nbrs[x]:
            s2, d2 = key(x, z)
            heapq.heappush(heap, (s2, d2, x, z, version[x], version[z]))

    root = np.array(parent, dtype=np.int64)
    while True:
        nxt = root[root]
        if np.array_equal(nxt, root):
            break
        root = nxt
    return _relabel_raster_order(root[labels].astype(np.int32))


def refine_edges(labels: np.ndarray, rgb: np.ndarray, radius_px: int = 2) -> np.ndarray:
    """Move each pixel within ``radius_px`` of a region edge to the nearby region whose mean
    colour (on the unblurred image) is closest to its own.

    The pre-filter (a Gaussian, §3.1.3) smears a colour edge over a few pixels, and the
    segmentation of the smoothed image then puts the edge anywhere in that band; the unblurred
    colours put it back where it was drawn, so six abutting tiles give six exact rectangles.

    Examples
    --------
    >>> import numpy as np
    >>> img = np.zeros((8, 12, 3), np.uint8); img[:, 6:] = 200
    >>> lab = np.zeros((8, 12), np.int32); lab[:, 8:] = 1   # edge found 2 px too far right
    >>> refine_edges(lab, img)[0].tolist()
    [0, 0, 0, 0, 0, 0, 1, 1, 1, 1, 1, 1]
    """
    import cv2
    k = int(labels.max()) + 1
    h, w = labels.shape
    d = 2 * int(radius_px) + 1
    box = np.ones((d, d), np.uint8)
    lab16 = labels.astype(np.float32)
    band = cv2.dilate(lab16, box) != cv2.erode(lab16, box)
    if not band.any():
        return labels.astype(np.int32)
    img = rgb.astype(np.float32)
    flat = labels.ravel()
    inner = ~band.ravel()
    pix = img.reshape(-1, 3)

    def mean_colours(sel: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        n = np.bincount(flat[sel], minlength=k).astype(np.float64)
        sums = np.stack([np.bincount(flat[sel], weights=pix[sel, ch], minlength=k) for ch in range(3)], axis=1)
        return sums / np.maximum(n, 1.0)[:, None], n

    means, cnt = mean_colours(inner)
    # a drawn line narrower than the band has no inner pixels: its mean is over all of them
    all_means, _ = mean_colours(np.ones(len(flat), bool))
    means[cnt == 0] = all_means[cnt == 0]
    has_core = np.ones(k, bool)
    rows, cols = np.nonzero(band)
    colour = img[rows, cols]
    best = labels[rows, cols].copy()
    best_d = np.where(has_core[best], ((colour - means[best]) ** 2).sum(axis=1), np.inf)
    for dr in range(-radius_px, radius_px + 1):
        for dc in range(-radius_px, radius_px + 1):
            rr, cc = np.clip(rows + dr, 0, h - 1), np.clip(cols + dc, 0, w - 1)
            cand = labels[rr, cc]
            dist = np.where(has_core[cand], ((colour - means[cand]) ** 2).sum(axis=1), np.inf)
            better = dist < best_d - 1e-6
            best[better], best_d[better] = cand[better], dist[better]
    out = labels.astype(np.int32).copy()
    out[rows, cols] = best
    return out


def compact_labels(labels: np.ndarray, radius_px: int = 2, keep: Optional[np.ndarray] = None) -> np.ndarray:
    """Cut the tendrils off regions: what a disc of ``2 radius_px + 1`` px cannot sweep inside a
    region, and every blob of it but the largest, goes to the nearest pixel that stays (pixels
    within ``radius_px`` of the swept core stay: the corners the opening rounds off).

    A blurred colour edge leaves a strip of intermediate colours one or two pixels wide; SRM
    joins such strips to whichever neighbour passes its predicate first, so one region can run
    along the edges of several others (one tile's region spanning four tiles). Those strips are
    what a person does not see as part of the region, and the smoothed outline (Fig. 9) drops
    them too, so rooms must not touch through them.

    Parameters
    ----------
    labels : numpy.ndarray
        H x W int labels 0..K-1.
    radius_px : int
        Radius of the opening disc, pixels.
    keep : numpy.ndarray, optional
        Bool per label: regions to leave as they are (drawn lines, thinner than the disc).

    Returns
    -------
    numpy.ndarray
        H x W int32 labels 0..K'-1 in raster order; each region is one 4-connected blob.

    Examples
    --------
    A 1-pixel tendril of region 0 running 7 px into region 1 goes to region 1 but for its root
    (within ``radius_px`` + 1/2 of region 0's core):

    >>> import numpy as np
    >>> lab = np.zeros((12, 20), np.int32); lab[:, 10:] = 1; lab[6, 10:17] = 0
    >>> out = compact_labels(lab)
    >>> out[6, 8:18].tolist(), bool((out[:, :10] == 0).all())
    ([0, 0, 0, 0, 0, 1, 1, 1, 1, 1], True)
    """
    import cv2
    from scipy import ndimage
    k = int(labels.max()) + 1
    h, w = labels.shape
    d = 2 * int(radius_px) + 1
    disc = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (d, d))
    stays = np.zeros((h, w), bool)
    objects = ndimage.find_objects(labels + 1)
    pad = d + 1
    for lab in range(k):
        sl = objects[lab] if lab < len(objects) else None
        if sl is None:
            continue
        r0, r1 = max(0, sl[0].start - pad), min(h, sl[0].stop + pad)
        c0, c1 = max(0, sl[1].start - pad), min(w, sl[1].stop + pad)
        m = (labels[r0:r1, c0:c1] == lab)
        if keep is not None and keep[lab]:
            stays[r0:r1, c0:c1] |= m
            continue
        # the image edge is not a boundary: replicate it so regions keep their rim there
        core = cv2.morphologyEx(m.astype(np.uint8), cv2.MORPH_OPEN, disc, borderType=cv2.BORDER_REPLICATE) > 0
        core &= m
        if not core.any():
            continue
        n, cc, stats, _ = cv2.connectedComponentsWithStats(core.astype(np.uint8), connectivity=4)
        if n > 2:
            core = cc == 1 + int(np.argmax(stats[1:, cv2.CC_STAT_AREA]))
        # the opening also rounds the region's corners: pixels that close to the core stay
        near = cv2.distanceTransform((~core).astype(np.uint8), cv2.DIST_L2, cv2.DIST_MASK_PRECISE) <= radius_px + 0.5
        stays[r0:r1, c0:c1] |= m & near
    if stays.all() or not stays.any():
        return _relabel_raster_order(labels.astype(np.int32))
    _, (ir, ic) = ndimage.distance_transform_edt(~stays, return_indices=True)
    out = np.where(stays, labels, labels[ir, ic]).astype(np.int32)
    return _relabel_raster_order(out)


# ---------------------------------------------------------------------------------------------
# the public entry

def segment_image(rgb: np.ndarray, regions: int = 20, scale_m_per_px: Optional[float] = None, method: str = "srm",
                  q: float = DEFAULT_SRM_Q, blur_px: float = 1.0, min_region_px: Optional[int] = None,
                  smooth_px: float = 1.5, max_pixels: int = DEFAULT_MAX_PIXELS,
                  remove_border: bool = True, wall_max_m: float = 0.5, program=None,
                  sketch: Optional[bool] = None) -> SegmentResult:
    """Detect up to ``regions`` interior regions of an image (§2.2.2, Fig. 4).

    A hand-drawn plan (dark strokes on light paper, :func:`.linework.is_line_drawing`) is read
    by :func:`.linework.segment_sketch` whatever ``method`` says: its strokes are walls, its
    door gaps are closed, its text and specks ignored; ``notes`` of the result say so.

    Parameters
    ----------
    rgb : numpy.ndarray
        H x W x 3 uint8 RGB image (see :func:`.images.decode_image`).
    regions : int
        Largest number of regions kept; the paper sets it to 2–3 times the number of rooms.
    scale_m_per_px : float, optional
        Size of one input pixel, m; default ``program.scale_m_per_px`` (0.05 without a program).
    method : {"srm", "graph", "sketch"}
        Statistical region merging, OpenCV's graph segmentation, or a hand-drawn plan.
    q : float
        SRM's Q (before the count is steered by merging).
    blur_px : float
        σ of the Gaussian pre-filter, pixels; 0 for none.
    min_region_px : int, optional
        Smaller regions are merged into a neighbour; default 0.2 % of the working image.
    smooth_px : float
        σ of the outline smoothing (Fig. 9), pixels.
    max_pixels : int
        Larger images are downscaled to this many pixels first.
    remove_border : bool
        Drop the regions touching the image border (Fig. 4, top right).
    wall_max_m : float
        Regions nowhere thicker than this (m) are drawn walls or lines, not rooms: dropped.
    program : Program, optional
        The scale (``scale_m_per_px``) and, for sketches, the door width (``door_m[0]``).
    sketch : bool, optional
        Read the image as a hand-drawn plan (True), as colour regions (False), or decide from
        the image (None).

    Returns
    -------
    SegmentResult
    """
    import cv2
    t0 = time.perf_counter()
    if scale_m_per_px is None:
        scale_m_per_px = program.scale_m_per_px if program is not None else 0.05
    if not isinstance(rgb, np.ndarray) or rgb.ndim != 3 or rgb.shape[2] != 3 or rgb.dtype != np.uint8:
        raise ImageError("expected an RGB image (height x width x 3, 8 bits a channel)")
    if rgb.shape[0] < 8 or rgb.shape[1] < 8:
        raise ImageError(f"the image is too small to segment ({rgb.shape[1]} x {rgb.shape[0]} px; at least 8 x 8)")
    if not (isinstance(regions, (int, np.integer)) and 1 <= regions <= 500):
        raise ValueError(f"expected a region count from 1 to 500, got {regions!r}")
    if not (scale_m_per_px > 0 and math.isfinite(scale_m_per_px)):
        raise ValueError(f"expected a positive scale in m per pixel, got {scale_m_per_px!r}")
    if method not in ("srm", "graph", "sketch"):
        raise ValueError(f"expected method 'srm', 'graph' or 'sketch', got {method!r}")
    if method == "sketch" or (sketch is None and linework.is_line_drawing(rgb)) or sketch:
        res = linework.segment_sketch(rgb, program, scale_m_per_px=scale_m_per_px, regions=int(regions),
                                      smooth_px=smooth_px)
        if method != "sketch":
            note = (f"the image looks like a hand-drawn plan, so its strokes were read as walls and "
                    f"{len(res.doors)} gaps as doors")
            res = replace(res, notes=res.notes + (note,))
        return res
    img, scale = working_image(rgb, scale_m_per_px, max_pixels)
    h, w = img.shape[:2]
    pre = cv2.GaussianBlur(img, (0, 0), sigmaX=blur_px) if blur_px > 0 else img
    if min_region_px is None:
        min_region_px = max(4, int(0.002 * h * w))
    raw = statistical_region_merging(pre, q=q) if method == "srm" else graph_segmentation(pre, min_size_px=min_region_px)
    labels = merge_regions(raw, pre, max_interior=int(regions), min_region_px=int(min_region_px))
    # regions a person sees: no tendrils along the edges of others (drawn lines left as they are)
    labels = refine_edges(labels, img, radius_px=max(2, int(math.ceil(2 * blur_px))))
    labels = compact_labels(labels, radius_px=2, keep=region_thickness_px(labels) * scale < wall_max_m)
    if remove_border:
        border = unique_values(np.concatenate([labels[0], labels[-1], labels[:, 0], labels[:, -1]]))
    else:
        border = np.zeros(0, np.int32)
    k = int(labels.max()) + 1
    keep = np.ones(k, bool)
    keep[border] = False
    is_wall = region_thickness_px(labels) * scale < wall_max_m
    is_wall[border] = False
    keep[is_wall] = False
    remap = np.full(k, -1, np.int32)
    remap[is_wall] = WALL
    remap[keep] = np.arange(int(keep.sum()), dtype=np.int32)
    out = remap[labels]
    # thin parts of the removed border regions are drawn lines too (a line network joined to a
    # frame touches the border): what a disc of the wall thickness cannot sweep is a wall
    removed = (out == -1).astype(np.uint8)
    d_px = max(1, int(round(wall_max_m / scale)))
    if removed.any() and d_px >= 2:
        disc = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (d_px, d_px))
        opened = cv2.morphologyEx(removed, cv2.MORPH_OPEN, disc, borderType=cv2.BORDER_REPLICATE)
        out[(removed > 0) & (opened == 0)] = WALL
    counts = np.bincount(out[out >= 0].ravel(), minlength=int(keep.sum()))
    flat = out.ravel()
    pix = img.reshape(-1, 3).astype(np.float64)
    inside = flat >= 0
    sums = np.stack([np.bincount(flat[inside], weights=pix[inside, ch], minlength=len(counts)) for ch in range(3)], 1)
    regs = []
    for i in range(len(counts)):
        poly = mask_polygon(out == i, scale, smooth_px)
        if poly is None or poly.is_empty:
            poly = Polygon()
        mean = tuple(float(v) for v in sums[i] / max(counts[i], 1))
        regs.append(Region(i, poly, float(counts[i]) * scale * scale, int(counts[i]), mean))  # type: ignore[arg-type]
    out.setflags(write=False)  # results are values: a view must not edit them in place
    img = img.copy() if img is rgb else img
    img.setflags(write=False)
    return SegmentResult(out, tuple(regs), float(scale), method, time.perf_counter() - t0, img,
                         input_scale_m_per_px=float(scale_m_per_px))
