"""Rooms of a hand-drawn floor plan: strokes are walls, the paper between them is rooms.

A photographed or scanned sketch has no colour regions for statistical region merging: dark
wobbly strokes on off-white paper, door gaps that join every room to the next, a text label,
paper grain. :func:`segment_sketch` reads it as a plan:

0. photographs: a phone photograph is read at the colour images' working size (600 x 400
   pixels) unless its strokes would come out thinner than 5 px there; its light is evened out
   by background division (:func:`even_light`: each channel divided by the paper's brightness,
   a closing wider than any stroke), and a drawing turned by 0.5° or more is straightened by
   the dominant direction of its walls (:func:`dominant_angle_deg`, the mean of 4θ over the
   strongest gradients: walls run two ways at right angles) on a canvas that holds the whole
   turned image. Steps 1-4 run on the straightened image; the labels are turned back into the
   image's own frame (nearest pixel) and the doors' ends with them, so regions, rooms and doors
   come back in metres from the image's bottom-left pixel, y up, as for a scan. Generated
   photographs of the shipped sketch (±5°, a shadow across the sheet, blur, JPEG 60-80, up to
   12 MP; ``tests/irregular/test_irregular_photos.py``) give every room at IoU >= 0.98 against
   the flat scan's result; before, the shadowed ones were not taken for drawings at all;
1. ink: the paper's own brightness is estimated by a grey closing wider than any stroke (it
   follows uneven light), and a pixel is ink when it is darker than its paper by more than
   Otsu's threshold on that difference (at least 30 levels, above the grain); the mask's
   edges are smoothed (a Gaussian of 1.2 px cut at 1/2) so outlines do not follow the grain;
2. text and specks: ink blobs whose bounding box is under ``text_max_m`` (0.8 m) on its long
   side are dropped (letters, dots, the bits of a label); wall strokes are longer;
3. door gaps (Hua 2016 needs closed regions, §2.2.2): the strokes are thinned to centre lines
   (``cv2.ximgproc.thinning``); at each stroke end the direction of its last ``0.4 m`` is
   taken. Two ends facing each other (each within 40° of the other's direction) whose clear
   gap is at most ``Program.door_m[0] + 0.3 m`` are bridged, nearest pairs first; an end left
   over is extended along its direction until it meets ink within that gap (a door beside a
   wall it abuts), unless it lies within ``0.75`` stroke widths of a junction: the spurs a
   thinned crossing leaves point anywhere (a true end with a speck beside it still pairs).
   The bridges are drawn as thick as the strokes; each one is a :class:`Door` of the result,
   joining the regions on its two sides. Facing ends further apart (up to 2.5 times the gap)
   are left open and named in the result's notes, so the user learns why two rooms came out
   as one;
4. rooms: the 4-connected paper between the closed strokes; the paper touching the image's
   edge is the outside and is removed as border (-1), pockets under ``min_room_m2`` and the
   ink are walls (``WALL``). Rooms touch across strokes and bridges (``raster.build_units``).

Areas are net: the paper inside a room's strokes, counted in pixels at
``Program.scale_m_per_px``.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Optional

import numpy as np

from .images import ImageError
from .regions import DEFAULT_MAX_PIXELS, WALL, Region, SegmentResult, mask_polygon, working_image

TEXT_MAX_M = 0.8
MIN_ROOM_M2 = 1.0
FACING_DEG = 40.0
DOOR_SLACK_M = 0.3
STRAIGHTEN_MIN_DEG = 0.5
STROKE_MIN_PX = 5.0


@dataclass(frozen=True)
class Door:
    """A stroke gap closed for segmentation: ends in metres (y up), clear width (m), and the
    regions on its two sides (-1 for the outside, the removed border)."""

    start_m: tuple[float, float]
    end_m: tuple[float, float]
    width_m: float
    regions: tuple[int, int]

    @property
    def centre_m(self) -> tuple[float, float]:
        return (0.5 * (self.start_m[0] + self.end_m[0]), 0.5 * (self.start_m[1] + self.end_m[1]))


def grey(rgb: np.ndarray) -> np.ndarray:
    import cv2
    return cv2.cvtColor(np.ascontiguousarray(rgb), cv2.COLOR_RGB2GRAY)


def even_light(rgb: np.ndarray, stroke_max_px: int = 25) -> np.ndarray:
    """The image with its paper made one even white: each channel divided by the paper's own
    brightness there (background division), estimated by a closing wider than any stroke on
    an image a quarter-stroke coarse, smoothed, then brought back to full size.

    A photograph's shadow or light falling off across the sheet then leaves the paper near 240
    everywhere and the strokes as dark against it as where the light was good.
    """
    import cv2
    h, w = rgb.shape[:2]
    f = max(1, int(stroke_max_px // 4))
    small = cv2.resize(np.ascontiguousarray(rgb), (max(1, w // f), max(1, h // f)), interpolation=cv2.INTER_AREA) \
        if f > 1 else np.ascontiguousarray(rgb)
    r = max(2, int(math.ceil(stroke_max_px / f)))
    k = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * r + 1, 2 * r + 1))
    bg = cv2.morphologyEx(small, cv2.MORPH_CLOSE, k, borderType=cv2.BORDER_REPLICATE)
    bg = cv2.GaussianBlur(bg, (0, 0), r)
    if bg.shape[:2] != (h, w):
        bg = cv2.resize(bg, (w, h), interpolation=cv2.INTER_LINEAR)
    out = rgb.astype(np.float32) * (240.0 / np.maximum(bg.astype(np.float32), 1.0))
    return np.clip(out, 0, 255).astype(np.uint8)


def dominant_angle_deg(grey_img: np.ndarray) -> float:
    """The direction of the drawing's walls, modulo 90°, in degrees (-45, 45]: the magnitude-
    weighted mean of four times the strongest 3 % of the image gradients' angles (walls run two
    ways at right angles, so 4θ folds them onto one direction). The angle is as OpenCV counts
    (``cv2.getRotationMatrix2D`` turning by it straightens the drawing).

    Examples
    --------
    A grid of lines turned by 4° counter-clockwise reads -4° (within a tenth of a degree):

    >>> import cv2, numpy as np
    >>> img = np.full((300, 300), 240, np.uint8)
    >>> for k in range(40, 280, 60):
    ...     _ = cv2.line(img, (k, 20), (k, 280), 30, 4); _ = cv2.line(img, (20, k), (280, k), 30, 4)
    >>> turned = cv2.warpAffine(img, cv2.getRotationMatrix2D((150, 150), 4.0, 1.0), (300, 300), borderValue=240)
    >>> round(dominant_angle_deg(turned))
    -4
    """
    import cv2
    g = np.ascontiguousarray(grey_img)
    gx = cv2.Sobel(g, cv2.CV_32F, 1, 0, ksize=3)
    gy = cv2.Sobel(g, cv2.CV_32F, 0, 1, ksize=3)
    mag = np.hypot(gx, gy)
    sel = mag > max(1e-6, float(np.quantile(mag, 0.97)))
    if not sel.any():
        return 0.0
    th = np.arctan2(gy[sel], gx[sel]).astype(np.float64)
    wgt = mag[sel].astype(np.float64)
    return math.degrees(math.atan2(float((wgt * np.sin(4 * th)).sum()), float((wgt * np.cos(4 * th)).sum())) / 4.0)


def ink_mask(rgb: np.ndarray, stroke_max_px: int = 25) -> np.ndarray:
    """Bool mask of the pixels darker than their paper (step 1 of the module notes)."""
    import cv2
    g = cv2.medianBlur(grey(rgb), 3)
    k = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * stroke_max_px + 1, 2 * stroke_max_px + 1))
    paper = cv2.morphologyEx(g, cv2.MORPH_CLOSE, k, borderType=cv2.BORDER_REPLICATE)
    diff = cv2.subtract(paper, g)
    thr, _ = cv2.threshold(diff, 0, 255, cv2.THRESH_BINARY | cv2.THRESH_OTSU)
    return diff > max(30.0, float(thr))


def is_line_drawing(rgb: np.ndarray) -> bool:
    """Whether an image is dark line work on plain paper rather than colour regions.

    True when ink covers 0.2–30 % of it and the rest is light (median grey above 150) and
    unsaturated (under 5 % of it with a chroma above 40 levels).
    """
    small = rgb
    h, w = rgb.shape[:2]
    if h * w > 400_000:
        step = int(math.ceil(math.sqrt(h * w / 400_000)))
        small = rgb[::step, ::step]
    stroke_max = max(8, min(25, min(small.shape[:2]) // 20))
    small = even_light(small, stroke_max)   # a shadow across a photographed sheet is not a colour
    ink = ink_mask(small, stroke_max_px=stroke_max)
    frac = float(ink.mean())
    if not 0.002 <= frac <= 0.30:
        return False
    import cv2
    # chroma of the paper after a light blur: grain is not colour
    rest = cv2.GaussianBlur(small, (0, 0), 1.5)[~ink].astype(np.int16)
    chroma = rest.max(axis=1) - rest.min(axis=1)
    # paper is one light, unsaturated tone: colour fills (a Mondrian's red, blue, yellow) are not
    return bool((chroma > 40).mean() < 0.05 and np.median(rest.mean(axis=1)) > 150)


def _skeleton(ink: np.ndarray) -> np.ndarray:
    import cv2
    return cv2.ximgproc.thinning(ink.astype(np.uint8) * 255, thinningType=cv2.ximgproc.THINNING_GUOHALL) > 0


_NB = [(-1, -1), (-1, 0), (-1, 1), (0, -1), (0, 1), (1, -1), (1, 0), (1, 1)]


def stroke_ends(skel: np.ndarray, walk_px: int, spur_px: int) -> list[tuple[int, int, float, float, bool]]:
    """Ends of the centre lines: (row, col, d_row, d_col, spur), the unit direction pointing
    out of the stroke, estimated over its last ``walk_px`` pixels; ``spur`` when a junction
    comes within ``spur_px`` (the spur of a crossing, or a true end with a speck beside it)."""
    import cv2
    sk = skel.astype(np.uint8)
    deg = cv2.filter2D(sk, -1, np.ones((3, 3), np.float32), borderType=cv2.BORDER_CONSTANT) - sk
    deg = np.where(sk > 0, deg, 0)
    h, w = sk.shape
    out = []
    for r, c in zip(*np.nonzero((deg == 1) & (sk > 0))):
        path = [(int(r), int(c))]
        seen = {path[0]}
        cur = path[0]
        junction = False
        while len(path) <= walk_px:
            nxt = None
            for dr, dc in _NB:
                rr, cc = cur[0] + dr, cur[1] + dc
                if 0 <= rr < h and 0 <= cc < w and sk[rr, cc] and (rr, cc) not in seen:
                    nxt = (rr, cc)
                    break
            if nxt is None:
                break
            if deg[nxt] >= 3:
                junction = True
                break
            seen.add(nxt)
            path.append(nxt)
            cur = nxt
        spur = junction and len(path) < spur_px
        if len(path) < 2:
            continue
        dr, dc = path[0][0] - path[-1][0], path[0][1] - path[-1][1]
        n = math.hypot(dr, dc)
        if n == 0:
            continue
        out.append((int(r), int(c), dr / n, dc / n, bool(spur)))
    return out


def close_gaps(ink: np.ndarray, max_gap_px: float, stroke_px: float, walk_px: int,
               facing_deg: float = FACING_DEG) -> tuple[np.ndarray, list[tuple[tuple[float, float], tuple[float, float], float]]]:
    """Bridge the door gaps of the strokes (step 3 of the module notes).

    Returns
    -------
    (closed, bridges, wide)
        The ink with the bridges drawn in, each bridge as ((row, col), (row, col), clear gap in
        px), and the clear gaps (px) of stroke ends facing each other across more than
        ``max_gap_px`` (up to 2.5 times it), left open.
    """
    import cv2
    skel = _skeleton(ink)
    ends = stroke_ends(skel, walk_px=walk_px, spur_px=int(math.ceil(0.75 * stroke_px)) + 2)
    cos_f = math.cos(math.radians(facing_deg))
    reach = max_gap_px + stroke_px  # centre-line ends sit about half a stroke inside the ink
    cands, far = [], []
    if ends:
        from scipy.spatial import cKDTree
        # only pairs within reach (a noisy photograph has thousands of ends: no all-pairs loop)
        pairs = cKDTree(np.array([(e[0], e[1]) for e in ends], float)).query_pairs(2.5 * reach, output_type="ndarray")
        for i, j in pairs.tolist():
            ri, ci, di_r, di_c, _ = ends[i]
            rj, cj, dj_r, dj_c, _ = ends[j]
            vr, vc = rj - ri, cj - ci
            d = math.hypot(vr, vc)
            if d < 1:
                continue
            if (di_r * vr + di_c * vc) / d >= cos_f and -(dj_r * vr + dj_c * vc) / d >= cos_f:
                (cands if d <= reach else far).append((d, min(i, j), max(i, j)))
    cands.sort()
    used = set()
    bridges = []
    for d, i, j in cands:
        if i in used or j in used:
            continue
        used.update((i, j))
        bridges.append(((float(ends[i][0]), float(ends[i][1])), (float(ends[j][0]), float(ends[j][1])),
                        max(0.0, d - stroke_px)))
    h, w = ink.shape
    for k, (r, c, dr, dc, spur) in enumerate(ends):
        if k in used or spur:
            continue  # a spur is extended only to a facing end (a crossing's spurs point anywhere)
        # leave the own stroke, then look for ink ahead within the gap
        t, inside = 1.0, True
        hit = None
        while t <= reach:
            rr, cc = int(round(r + dr * t)), int(round(c + dc * t))
            if not (0 <= rr < h and 0 <= cc < w):
                break
            if inside:
                inside = bool(ink[rr, cc])
                start_t = t
            elif ink[rr, cc]:
                hit = (float(rr), float(cc))
                break
            t += 0.5
        if hit is not None and not inside:
            clear = t - start_t
            if clear <= max_gap_px:
                bridges.append(((float(r), float(c)), hit, clear))
    closed = ink.astype(np.uint8).copy()
    thick = max(1, int(round(stroke_px)))
    for (r0, c0), (r1, c1), _ in bridges:
        cv2.line(closed, (int(round(c0)), int(round(r0))), (int(round(c1)), int(round(r1))), 1, thickness=thick)
    wide = []
    for d, i, j in sorted(far):
        if i not in used and j not in used:
            used.update((i, j))
            wide.append(d - stroke_px)
    return closed > 0, bridges, wide


def stroke_width_px(ink: np.ndarray, skel: Optional[np.ndarray] = None) -> float:
    """Median stroke width: twice the distance from the centre line to the paper, px."""
    import cv2
    if skel is None:
        skel = _skeleton(ink)
    if not skel.any():
        return 1.0
    d = cv2.distanceTransform(ink.astype(np.uint8), cv2.DIST_L2, 3)
    return float(max(1.0, 2.0 * np.median(d[skel]) - 1.0))


def segment_sketch(rgb: np.ndarray, program=None, scale_m_per_px: Optional[float] = None,
                   door_m: Optional[float] = None, regions: int = 500, smooth_px: float = 1.5,
                   max_pixels: Optional[int] = None, text_max_m: float = TEXT_MAX_M,
                   min_room_m2: float = MIN_ROOM_M2):
    """Rooms of a hand-drawn plan (see the module notes).

    Parameters
    ----------
    rgb : numpy.ndarray
        H x W x 3 uint8 RGB image.
    program : Program, optional
        Gives the scale (``scale_m_per_px``) and the door width (``door_m[0]``); the explicit
        arguments below win when given.
    scale_m_per_px : float, optional
        Size of one input pixel, m (default 0.05 without a program).
    door_m : float, optional
        Door width, m; gaps up to ``door_m + 0.3`` m are closed (default 0.9).
    regions : int
        Largest number of rooms kept (the largest first).
    smooth_px : float
        Outline smoothing (Fig. 9), pixels.
    max_pixels : int, optional
        Larger images are downscaled to this many pixels first; by default 600 x 400, or up to
        four times that where the strokes would come out under ``STROKE_MIN_PX`` (5 px) wide.
    text_max_m : float
        Ink blobs smaller than this on their long side are text or specks, m.
    min_room_m2 : float
        Smaller enclosed paper is a pocket between strokes, not a room, m².

    Returns
    -------
    SegmentResult
        ``method = "sketch"``; ``doors`` lists the closed gaps.
    """
    import cv2
    from shapely.geometry import Polygon

    t0 = time.perf_counter()
    if not isinstance(rgb, np.ndarray) or rgb.ndim != 3 or rgb.shape[2] != 3 or rgb.dtype != np.uint8:
        raise ImageError("expected an RGB image (height x width x 3, 8 bits a channel)")
    if rgb.shape[0] < 8 or rgb.shape[1] < 8:
        raise ImageError(f"the image is too small to segment ({rgb.shape[1]} x {rgb.shape[0]} px; at least 8 x 8)")
    scale_in = scale_m_per_px if scale_m_per_px is not None else (program.scale_m_per_px if program else 0.05)
    door = door_m if door_m is not None else (program.door_m[0] if program else 0.9)
    if not (scale_in > 0 and math.isfinite(scale_in)):
        raise ValueError(f"expected a positive scale in m per pixel, got {scale_in!r}")
    if not (door > 0 and math.isfinite(door)):
        raise ValueError(f"expected a positive door width in m, got {door!r}")
    if max_pixels is None:
        # a phone photograph has millions of pixels the strokes do not need: read it at the
        # colour images' working size unless its strokes would come out thinner than
        # STROKE_MIN_PX there, then at what makes them that wide (at most 4 times the pixels)
        img, scale = working_image(rgb, scale_in, DEFAULT_MAX_PIXELS)
        sm = int(max(8, min(40, round(0.6 / scale))))
        sw = stroke_width_px(ink_mask(even_light(img, sm), sm))
        grow = (STROKE_MIN_PX / sw) ** 2 if sw < STROKE_MIN_PX else 1.0
        max_pixels = int(min(4.0, grow) * DEFAULT_MAX_PIXELS)
    img, scale = working_image(rgb, scale_in, max_pixels)
    h, w = img.shape[:2]
    stroke_max = int(max(8, min(40, round(0.6 / scale))))
    # photographs: paper evened out (a shadow across the sheet, light falling off), then the
    # drawing turned so that its walls run along the pixel rows and columns
    flat = even_light(img, stroke_max)
    angle = dominant_angle_deg(grey(flat))
    M = None
    if abs(angle) >= STRAIGHTEN_MIN_DEG:
        M = cv2.getRotationMatrix2D(((w - 1) / 2.0, (h - 1) / 2.0), angle, 1.0)
        c, s_ = abs(M[0, 0]), abs(M[0, 1])
        w2, h2 = int(math.ceil(w * c + h * s_)), int(math.ceil(h * c + w * s_))   # the whole image stays in
        M[0, 2] += (w2 - 1) / 2.0 - (w - 1) / 2.0
        M[1, 2] += (h2 - 1) / 2.0 - (h - 1) / 2.0
        flat = cv2.warpAffine(flat, M, (w2, h2), flags=cv2.INTER_LINEAR, borderMode=cv2.BORDER_CONSTANT,
                              borderValue=(240, 240, 240))
    hs, ws = flat.shape[:2]
    ink = ink_mask(flat, stroke_max_px=stroke_max)
    ink = cv2.morphologyEx(ink.astype(np.uint8), cv2.MORPH_CLOSE, np.ones((3, 3), np.uint8))
    # the paper's grain makes the strokes' edges ragged by a pixel: smooth them (σ 1.2 px, cut
    # at one half), so that the rooms' outlines follow the stroke, not the grain
    ink = cv2.GaussianBlur(ink.astype(np.float32), (0, 0), 1.2) >= 0.5
    # text and specks: blobs short on their long side
    n, cc, stats, _ = cv2.connectedComponentsWithStats(ink.astype(np.uint8), connectivity=8)
    long_side = np.maximum(stats[:, cv2.CC_STAT_WIDTH], stats[:, cv2.CC_STAT_HEIGHT]) * scale
    keep = long_side >= text_max_m
    keep[0] = False
    ink = keep[cc]
    skel = _skeleton(ink)
    stroke = stroke_width_px(ink, skel)
    closed, bridges, wide = close_gaps(ink, max_gap_px=(door + DOOR_SLACK_M) / scale, stroke_px=stroke,
                                       walk_px=int(max(6, round(0.4 / scale))))
    free = (~closed).astype(np.uint8)
    n, lab = cv2.connectedComponents(free, connectivity=4)
    lab = lab.astype(np.int32) - 1  # -1 on ink
    border = np.unique(np.concatenate([lab[0], lab[-1], lab[:, 0], lab[:, -1]]))
    sizes = np.bincount(lab[lab >= 0].ravel(), minlength=n - 1)
    room = sizes * scale * scale >= min_room_m2
    room[border[border >= 0]] = False
    order = [int(i) for i in np.argsort(-sizes, kind="stable") if room[i]][:int(regions)]
    # rooms in raster order of their first pixel, like the colour segmentations
    flat_lab = lab.ravel()
    paper = np.nonzero(flat_lab >= 0)[0]
    first = np.full(max(n - 1, 1), flat_lab.size, np.int64)
    np.minimum.at(first, flat_lab[paper], paper)
    order.sort(key=lambda i: int(first[i]))
    remap = np.full(max(n - 1, 1), WALL, np.int32)  # paper pockets too small for a room are walls
    remap[border[border >= 0]] = -1
    for new, old in enumerate(order):
        remap[old] = new
    out = np.where(lab >= 0, remap[np.maximum(lab, 0)], WALL).astype(np.int32)
    sides_of = []
    for (r0, c0), (r1, c1), clear in bridges:
        seg = np.zeros((hs, ws), np.uint8)
        cv2.line(seg, (int(round(c0)), int(round(r0))), (int(round(c1)), int(round(r1))), 1,
                 thickness=max(1, int(round(stroke))) + 4)
        near = out[(seg > 0)]
        near = near[near != WALL]
        vals, counts = np.unique(near, return_counts=True)
        sides = [int(v) for v in vals[np.argsort(-counts)][:2]]
        while len(sides) < 2:
            sides.append(-1)
        sides_of.append(tuple(sorted(sides, key=lambda v: (v < 0, v))))
    if M is not None:
        # back into the image's own frame: labels by nearest pixel, door ends by the inverse turn
        inv = cv2.invertAffineTransform(M)
        out = cv2.warpAffine(out.astype(np.float32), inv, (w, h), flags=cv2.INTER_NEAREST,
                             borderMode=cv2.BORDER_CONSTANT, borderValue=-1.0).astype(np.int32)

        def unturn(r, c):
            return (float(inv[1, 0] * c + inv[1, 1] * r + inv[1, 2]), float(inv[0, 0] * c + inv[0, 1] * r + inv[0, 2]))
        bridges = [(unturn(*a), unturn(*b), clear) for a, b, clear in bridges]
    regs = []
    pix = img.reshape(-1, 3).astype(np.float64)
    for i in range(len(order)):
        mask = out == i
        poly = mask_polygon(mask, scale, smooth_px)
        poly = poly if poly is not None else Polygon()
        cnt = int(mask.sum())
        mean = tuple(float(v) for v in pix[mask.ravel()].mean(axis=0)) if cnt else (0.0, 0.0, 0.0)
        regs.append(Region(i, poly, cnt * scale * scale, cnt, mean))  # type: ignore[arg-type]
    doors = [Door(((c0 + 0.5) * scale, (h - r0 - 0.5) * scale), ((c1 + 0.5) * scale, (h - r1 - 0.5) * scale),
                  float(clear * scale), sides)
             for ((r0, c0), (r1, c1), clear), sides in zip(bridges, sides_of)]
    out.setflags(write=False)
    img = img.copy() if img is rgb else img
    img.setflags(write=False)
    notes = ()
    if wide:
        lo, hi = min(wide) * scale, max(wide) * scale
        size = f"{lo:.1f} m" if hi - lo < 0.05 else f"{lo:.1f}–{hi:.1f} m"
        notes = (f"{len(wide)} gap{'s' if len(wide) > 1 else ''} in the walls ({size} wide) "
                 f"{'are' if len(wide) > 1 else 'is'} wider than a door of {door:.2f} m plus "
                 f"{DOOR_SLACK_M:.1f} m and {'were' if len(wide) > 1 else 'was'} left open, so the rooms on "
                 f"both sides are one region; draw the wall or widen the program's door",)
    if M is not None:
        notes += (f"the drawing was turned by {abs(angle):.1f}° and was straightened to read it; the rooms are "
                  f"returned in the image's own frame",)
    return SegmentResult(out, tuple(regs), float(scale), "sketch", time.perf_counter() - t0, img,
                         doors=tuple(doors), notes=notes, input_scale_m_per_px=float(scale_in))
