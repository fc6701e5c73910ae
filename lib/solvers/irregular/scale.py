"""The scale of an image, in metres a pixel, from what a user knows about it.

Areas are only right at the right scale, and a plan photographed or scanned has none of its
own. Two ways a person gives it: the real width the whole image shows, or two points on a
known length (a wall's dimension, a scale bar). The result goes into ``Program.scale_m_per_px``,
which every function of this package reads.
"""
from __future__ import annotations

import math
from typing import Sequence

MIN_SCALE_M_PER_PX = 1e-4   # 0.1 mm a pixel: finer than any scan of a plan
MAX_SCALE_M_PER_PX = 10.0   # 10 m a pixel: coarser than any floor plan


def _finite_positive(value, what: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ValueError(f"expected {what} as a number, got {value!r}")
    v = float(value)
    if not (math.isfinite(v) and v > 0):
        raise ValueError(f"expected {what} to be a positive number, got {value!r}")
    return v


def _checked(scale: float) -> float:
    if not (MIN_SCALE_M_PER_PX <= scale <= MAX_SCALE_M_PER_PX):
        raise ValueError(f"that gives {scale:.3g} m a pixel, outside the {MIN_SCALE_M_PER_PX:g}–"
                         f"{MAX_SCALE_M_PER_PX:g} m a floor plan can have; check the length and the points")
    return scale


def scale_from_width(image_width_px: int, width_m: float) -> float:
    """Metres a pixel of an image whose full width shows ``width_m`` metres.

    Parameters
    ----------
    image_width_px : int
        The image's width, pixels.
    width_m : float
        The real width the image shows, m.

    Returns
    -------
    float
        Scale, m per pixel.

    Raises
    ------
    ValueError
        A width that is not a positive number, or a scale no floor plan has.

    Examples
    --------
    >>> scale_from_width(600, 30.0)
    0.05
    """
    if isinstance(image_width_px, bool) or not isinstance(image_width_px, int) or image_width_px < 1:
        raise ValueError(f"expected the image width as a whole number of pixels, got {image_width_px!r}")
    return _checked(_finite_positive(width_m, "the width in m") / image_width_px)


def scale_from_points(p0_px: Sequence[float], p1_px: Sequence[float], length_m: float) -> float:
    """Metres a pixel from two points ``length_m`` apart in reality.

    Parameters
    ----------
    p0_px, p1_px : (float, float)
        The two points in image pixels (column, row); any pixel axes, only their distance counts.
    length_m : float
        Their real distance, m.

    Returns
    -------
    float
        Scale, m per pixel.

    Raises
    ------
    ValueError
        Points that are not two numbers each, the same point twice, a length that is not a
        positive number, or a scale no floor plan has.

    Examples
    --------
    A 4 m wall drawn from (10, 20) to (90, 80), 100 px long:

    >>> scale_from_points((10, 20), (90, 80), 4.0)
    0.04
    """
    pts = []
    for name, p in (("first", p0_px), ("second", p1_px)):
        try:
            x, y = (float(v) for v in p)
        except (TypeError, ValueError):
            raise ValueError(f"expected the {name} point as two pixel coordinates, got {p!r}") from None
        if not (math.isfinite(x) and math.isfinite(y)):
            raise ValueError(f"expected the {name} point as two finite pixel coordinates, got {p!r}")
        pts.append((x, y))
    d = math.hypot(pts[1][0] - pts[0][0], pts[1][1] - pts[0][1])
    if d < 1.0:
        raise ValueError("the two points are less than a pixel apart; click two points of the known length")
    return _checked(_finite_positive(length_m, "the length in m") / d)
