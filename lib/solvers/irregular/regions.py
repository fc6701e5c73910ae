"""What the segmenters return, and the outline of a pixel mask (Hua 2016, §2.2.2, Fig. 9).

:func:`.segment.segment_image` (colour regions) and :func:`.linework.segment_sketch` (a
hand-drawn plan, which ``segment_image`` hands sketches to) both label the pixels of a working
image and outline each region; both import the result types and the outline from here, so
neither imports the other's internals.

* Image axes: pixel (column c, row r) covers x in [c, c+1]·s, y in [H-r-1, H-r]·s metres, so
  y points north (up in the picture), as in the document model.
* Smoothing (Fig. 9): the region's mask is blurred with a Gaussian of ``smooth_px`` (σ, pixels),
  thresholded at 1/2 and the largest blob kept; its contour becomes the polygon.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Optional

import numpy as np
import shapely
from shapely.geometry import Polygon

WALL = -2  # label of drawn lines and walls; -1 marks the removed border regions
DEFAULT_MAX_PIXELS = 600 * 400


@dataclass(frozen=True)
class Region:
    """One detected region.

    ``index`` is the value of the region in :attr:`SegmentResult.labels`; ``polygon`` is the
    smoothed outline in metres; ``area_m2`` counts the region's pixels (not the smoothed outline).
    """

    index: int
    polygon: Polygon
    area_m2: float
    pixels: int
    mean_rgb: tuple[float, float, float]


@dataclass(frozen=True)
class SegmentResult:
    """Regions of an image.

    ``labels`` (H x W int32) holds the region index of each working pixel, -1 where a region
    touching the border was removed, -2 (``WALL``) on drawn lines too thin to be rooms.
    ``scale_m_per_px`` is the size of one working pixel. Coordinates are metres with the
    origin at the bottom-left corner of the image, y up.
    """

    labels: np.ndarray
    regions: tuple[Region, ...]
    scale_m_per_px: float
    method: str
    seconds: float
    image: np.ndarray  # the working RGB image (after downscaling), for display
    doors: tuple = ()  # closed stroke gaps of a sketch (:class:`.linework.Door`)
    notes: tuple[str, ...] = ()  # plain sentences about choices made (e.g. read as a sketch)
    input_scale_m_per_px: float = 0.0  # the scale of the input image's pixels (0: not recorded)

    def at_scale(self, input_scale_m_per_px: float) -> "SegmentResult":
        """The same regions at another input scale: outlines, areas and doors rescaled (m).

        Examples
        --------
        >>> import numpy as np
        >>> from lib.solvers.irregular.segment import segment_image
        >>> img = np.full((40, 60, 3), 250, np.uint8); img[10:30, 10:50] = (200, 40, 40)
        >>> seg = segment_image(img, regions=3, scale_m_per_px=0.05)
        >>> round(seg.regions[0].area_m2, 2), round(seg.at_scale(0.1).regions[0].area_m2, 2)
        (2.0, 8.0)
        """
        from shapely import affinity
        if not (input_scale_m_per_px > 0 and math.isfinite(input_scale_m_per_px)):
            raise ValueError(f"expected a positive scale in m per pixel, got {input_scale_m_per_px!r}")
        base = self.input_scale_m_per_px or self.scale_m_per_px
        f = input_scale_m_per_px / base
        if f == 1.0:
            return self
        regs = tuple(replace(r, polygon=affinity.scale(r.polygon, f, f, origin=(0, 0)), area_m2=r.area_m2 * f * f)
                     for r in self.regions)
        doors = tuple(replace(d, start_m=(d.start_m[0] * f, d.start_m[1] * f), end_m=(d.end_m[0] * f, d.end_m[1] * f),
                              width_m=d.width_m * f) for d in self.doors)
        return replace(self, regions=regs, doors=doors, scale_m_per_px=self.scale_m_per_px * f,
                       input_scale_m_per_px=input_scale_m_per_px)

    @property
    def shape(self) -> tuple[int, int]:
        return self.labels.shape  # type: ignore[return-value]


# ---------------------------------------------------------------------------------------------
# outlines

def pixel_to_metres(cols: np.ndarray, rows: np.ndarray, height_px: int, scale_m_per_px: float):
    """Pixel-corner coordinates (column, row from the top) to metres, y up."""
    return cols * scale_m_per_px, (height_px - rows) * scale_m_per_px


def mask_polygon(mask: np.ndarray, scale_m_per_px: float, smooth_px: float = 1.5) -> Optional[Polygon]:
    """Smoothed outline of a boolean mask as a shapely polygon in metres (Fig. 9).

    Gaussian blur of σ = ``smooth_px`` pixels, threshold 1/2, the largest blob kept (holes
    dropped: a room is one outline). ``smooth_px = 0`` traces the raw pixel boundary. Returns
    None for an empty mask.
    """
    import cv2
    if not mask.any():
        return None
    height = mask.shape[0]
    # work on the mask's bounding box (the blur reaches less than ``pad`` beyond it)
    rows_any, cols_any = np.nonzero(mask.any(axis=1))[0], np.nonzero(mask.any(axis=0))[0]
    r0, c0 = int(rows_any[0]), int(cols_any[0])
    mask = mask[r0:int(rows_any[-1]) + 1, c0:int(cols_any[-1]) + 1]
    h, w = mask.shape
    pad = int(math.ceil(3 * smooth_px)) + 2
    m = np.zeros((h + 2 * pad, w + 2 * pad), np.uint8)
    m[pad:pad + h, pad:pad + w] = mask
    if smooth_px > 0:
        # supersample 2x so the smoothed contour is not locked onto the pixel lattice
        big = cv2.resize(m * 255, None, fx=2, fy=2, interpolation=cv2.INTER_NEAREST).astype(np.float32)
        blurred = cv2.GaussianBlur(big, (0, 0), sigmaX=2 * smooth_px)
        bw = (blurred >= 127.5).astype(np.uint8)
        factor = 2.0
    else:
        bw = cv2.resize(m, None, fx=2, fy=2, interpolation=cv2.INTER_NEAREST)
        factor = 2.0
    # contours run through the centres of the outermost (super)pixels: grow by half a pixel
    half = 0.5 / factor * scale_m_per_px
    contours, _ = cv2.findContours(bw, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE)
    best = None
    for cnt in contours:
        if len(cnt) < 3:
            continue
        pts = cnt[:, 0, :].astype(np.float64)
        cols = (pts[:, 0] + 0.5) / factor - pad + c0
        rows = (pts[:, 1] + 0.5) / factor - pad + r0
        x, y = pixel_to_metres(cols, rows, height, scale_m_per_px)
        poly = shapely.make_valid(Polygon(np.column_stack([x, y])))
        if poly.is_empty:
            continue
        if poly.geom_type != "Polygon":
            parts = [g for g in getattr(poly, "geoms", []) if g.geom_type == "Polygon"]
            if not parts:
                continue
            poly = max(parts, key=lambda g: g.area)
        if best is None or poly.area > best.area:
            best = poly
    if best is None:
        return None
    best = Polygon(best.exterior).buffer(half, join_style="mitre", mitre_limit=2.0)
    if best.geom_type != "Polygon":
        best = max(getattr(best, "geoms", [best]), key=lambda g: g.area)
    best = Polygon(best.exterior).simplify(0.25 * scale_m_per_px, preserve_topology=True)
    return shapely.set_precision(best, 1e-4) if best.is_valid else best


def working_image(rgb: np.ndarray, scale_m_per_px: float, max_pixels: int = DEFAULT_MAX_PIXELS):
    """Downscale ``rgb`` to at most ``max_pixels`` (area averaging); returns (image, m per px)."""
    import cv2
    h, w = rgb.shape[:2]
    if h * w <= max_pixels:
        return rgb, scale_m_per_px
    f = math.sqrt(max_pixels / (h * w))
    nw, nh = max(1, int(w * f)), max(1, int(h * f))
    small = cv2.resize(rgb, (nw, nh), interpolation=cv2.INTER_AREA)
    return small, scale_m_per_px * w / nw
