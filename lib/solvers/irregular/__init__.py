"""Irregular layout synthesis with graphical inputs (Hua 2016, doi:10.1016/j.autcon.2016.09.009).

Two pipelines share one matching and one cost vocabulary:

* raster (§2.2): image → :func:`segment_image` (statistical region merging; a hand-drawn
  plan is read by :func:`segment_sketch`: strokes are walls, door gaps closed) →
  :func:`build_units` (regions and their straight-line splits, eq. 2) →
  :func:`synthesize_raster` (simulated annealing of the map A → R, eqs. 1, 3–8), its
  topology checked on the returned outlines (:func:`missing_connections`);
* vector (§2.3): parametric wall components → :func:`detect_regions` (polygonize) →
  :func:`match_graphs` (Gold–Rangarajan graduated assignment, Algorithm 2) →
  :func:`synthesize_vector` (Algorithm 1 with the template-rectangle cost, eqs. 9–10).

The scale of an image is ``Program.scale_m_per_px`` (from :func:`scale_from_width` or
:func:`scale_from_points`); outlines are in metres from the image's bottom-left pixel, y up.

OpenCV's decoder limit is read once, when cv2 is first imported, so it is set here,
before any module of this package imports cv2 (see :mod:`.images`).
"""
import os

# Uploads are capped far below OpenCV's default of 2**30 pixels (a 20000 x 20000 PNG bomb
# decodes to 2.3 GB); Pillow reads the header first, this is the second fence.
MAX_IMAGE_PIXELS = 4096 * 4096
os.environ.setdefault("OPENCV_IO_MAX_IMAGE_PIXELS", str(MAX_IMAGE_PIXELS))

from .images import ImageError, MAX_IMAGE_BYTES, decode_image, load_image  # noqa: E402
from .matching import MatchResult, is_valid_mapping, match_graphs  # noqa: E402
from .segment import WALL, Region, SegmentResult, segment_image, statistical_region_merging  # noqa: E402
from .linework import Door, is_line_drawing, segment_sketch  # noqa: E402
from .scale import scale_from_points, scale_from_width  # noqa: E402
from .topology import connection_contacts, missing_connections, shared_edge_m  # noqa: E402
from .raster import (RasterLayout, RasterResult, RasterRoom, Units, build_units,  # noqa: E402
                     synthesize_raster)
from .vector import VectorResult, VectorRoom, detect_regions, fit_template, synthesize_vector  # noqa: E402

__all__ = ["Door", "ImageError", "MAX_IMAGE_BYTES", "MAX_IMAGE_PIXELS", "MatchResult",
           "RasterLayout", "RasterResult", "RasterRoom", "Region", "SegmentResult", "Units", "VectorResult",
           "VectorRoom", "WALL", "build_units", "connection_contacts", "decode_image", "detect_regions",
           "fit_template", "is_line_drawing", "is_valid_mapping", "load_image", "match_graphs",
           "missing_connections", "scale_from_points", "scale_from_width", "segment_image", "segment_sketch",
           "shared_edge_m", "statistical_region_merging", "synthesize_raster", "synthesize_vector"]
