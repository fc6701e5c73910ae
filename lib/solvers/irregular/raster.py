"""Layout synthesis on raster regions (Hua 2016, §2.2): splits, costs and annealed assignment.

Pipeline: regions of :func:`.segment.segment_image` → :func:`build_units` (each region whole,
plus the two parts of its six best straight splits, eq. 2; the depth-weighted centre of every
unit, eq. 3; contact lengths between units) → :func:`synthesize_raster` (simulated annealing
of the map A → R minimising F = W_t·T + W_g·G, eqs. 1, 4–8).

Choices where the paper leaves details open
-------------------------------------------
* Eq. 5 prints the numerator ``A_i + Σ_j h_j k exp(...)``; with h = -1 on the region and +1
  elsewhere and eq. 6, that is ``2(A - m_in)``, m_in the kernel's mass on the region: only the
  kernel's mass *outside* the region counts, so a region of any size that contains the kernel
  costs nearly 0 and the denominator |R| + A even rewards size (on the example images the
  corridor of program II took a 41.6 m² region for its 9 m²). Read with |R_i| in place of
  A_i, the numerator is ``|R| + A - 2 m_in``, the kernel-weighted symmetric difference, the
  same reading as eq. 4's below: ``g = 1 - 2 m_in / (|R| + A)``, in [0, 1], e^{-1} for a disc
  of area A either way. This is the default ``cost="gaussian"``; the printed form is
  ``cost="gaussian_printed"`` (it gives Table 3's values above 1, which the default cannot).
* Area: G adds ``w_area · |a(R) - A| / (a(R) + A)`` per room (default w_area = 1), the area
  term of the paper's own vector-mode cost (eq. 9, W1·|a(R) - a(A)|) normalised like eqs. 4-5.
  The shape costs alone change by only ~0.1 between a room of the desired size and one of
  twice it; with the term, half or twice the area costs 1/3 more. Mean |a(R) - A| / A of the
  best layouts on the example images: 0.62 with the printed eq. 5, 0.27 with the symmetric
  reading, 0.23 with the area term (``benchmarks/irregular.py``); what remains comes from the
  images (every cell of the grid image is 10 m², so Living's 19 m² cannot be met) and from
  hub rooms whose many connections only a large region offers.
* Trim (:mod:`.trim`): after the annealing, a room more than 5 % larger than wished keeps the
  part of its unit nearest its required contacts and its deepest point, of the wished area,
  when the outlines still show every required connection; the rest is left unlabelled, as
  the other part of a split is. So that the annealing prefers a unit that can be trimmed to
  one that is too small, the area term of a unit over the wished area counts a quarter
  (``trim.OVERSIZE_WEIGHT``) and one under it counts its relative shortfall (A - a) / A (the
  error a person reads; |a - A| / (a + A) forgave a third-size room at 0.5). A room on one
  part of a split whose other part no room holds may take the whole region, trimmed to its
  area. The layouts are ranked by G of the rooms as returned, each paying its whole area
  term. Sketches are not trimmed (a drawn room is the room). Mean area error of the best of
  four layouts, programs I and II on the four colour images (``benchmarks/irregular.py``,
  seed 0): 13-25 % (44-45 % on the noise image) before, 7-12 % after, topology error 0
  throughout, G about the same (seeds 1-3: 7-15 %, the noise image with program I at 20 %).
* Eq. 4 writes the cost with the "alternative denial" (NAND) of region and circle; taken
  literally NAND is everything outside their intersection, an unbounded set. The normalisation
  by |R| + |Φ| and "the difference between the desired template and the actual room" say the
  symmetric difference is meant: ``g = |R Δ Φ| / (|R| + A) = 1 - 2|R ∩ Φ| / (|R| + A)``, which
  is 0 exactly when the region is the circle and 1 when they are disjoint.
* Eq. 6 fixes only the product k·2πσ² = A. We take k = 1 (the kernel's peak equals the circle's
  indicator), so σ² = A / (2π). A disc-shaped region of area A then costs exactly
  ``1 - 2(1 - e^{-1})A / 2A = e^{-1} ≈ 0.368`` (its kernel mass outside the disc is A·e^{-1}),
  which is why the paper's Table 3 costs sit near 0.3–1. The Gaussian cost is the default so
  that error sums compare with Table 3; ``cost="circle"`` selects eq. 4.
* Eq. 8 prints ``exp(e - e') / (a b^t)``; dividing *outside* the exponential would make uphill
  moves more likely as the temperature falls. The standard Metropolis rule
  ``exp((e - e') / (a b^t))`` is used, with a = ``t_start`` and b chosen so that the temperature
  reaches ``t_end`` at the last iteration.
* Weights and schedule: W_t = 10, W_g = 1, temperature from a = 10 down to 0.3. With W_t = 2
  one missing connection was cheaper than the G a valid layout costs more (G differs by 2-3
  between layouts of program I), so the annealing settled on T = 1 by design; W_t = 10 makes
  every layout with T = 0 beat every layout without. The final temperature 0.3 keeps the
  geometry moving to the end (a valid layout is often reached through a worse G), while a
  missing connection is then never taken (e^-33).
* Moves (the paper names the two kinds, not how they are drawn): a re-assignment (60 %) takes
  one room and draws its new unit among *all* units it may take (free regions, the other part
  of a split whose first part holds a room, its own region's whole and parts) with the
  Boltzmann weights exp(-ΔF / T) at the current temperature (a heat-bath step: eq. 8 applied
  to every candidate at once); a swap (40 %) draws the partner among all other rooms the
  same way. Every unit has the same prior weight, so a region with six splits is offered
  mostly as parts (12 to 1): weighting each region's whole and parts half and half was tried
  and met the topology less often (64 against 71 of 80 seeded runs), parts being what lets two
  rooms share a region and a hub room find its neighbours. While connections are missing,
  half the moves take a room at one end of a missing connection. A third kind of move, the
  ejection (15 %, taken from the swaps' share), lets a room take a unit of a region another
  room holds, the displaced room drawn by the heat bath among the units then free, the pair
  accepted by eq. 8 on its total ΔF: it frees a place beside a hub room that a room not
  needing the hub was holding, which single moves and swaps reach only uphill. Drawing one random unit and
  accepting by Metropolis (the earlier rule) wasted most iterations on occupied or far units.
  From random starts, 1000 iterations reached T = 0 in 11 of 40 seeded runs on the example
  images with the earlier rule and W_t = 2, 13 of 40 with W_t = 10 alone, 28 with the heat-bath
  moves alone, 36 with both, 39 with the ejections too (76 of 80 over seeds 0-9). The batched
  SRM then changed the example regions slightly (its order within a difference level); on
  those, 37 of 40 and 75 of 80 (``benchmarks/irregular.py``).
* T (eq. 1) counts each required connection once (the sum over ordered pairs would count it
  twice and only rescale W_t).
* Adjacency is what the returned outlines show: two units are adjacent when their smoothed
  outlines (Fig. 9) share an edge at least a door wide (``Program.door_m[0]``), measured by
  :func:`.topology.shared_edge_m` (a corner touch counts 0), or when a sketch's drawn door
  joins them (:func:`door_contacts`). Every returned layout's topology error, contacts and
  areas are recounted on its outlines; a layout that the raster said was valid and its
  outlines do not confirm is not returned as valid. The pixel contact below only says which
  pairs can touch: pairs at 1.8 doors or more are taken as adjacent, pairs under 0.6 doors as
  not, the rest are measured on the outlines.
* Pixel contact is measured on the pixel grid as the mean of the crack
  count (4-neighbour pixel pairs across the boundary) and the boundary pixels per side: exact
  for axis-parallel boundaries, +6 % at 45° (crack count alone is +41 %), after the pixels of removed regions narrower than ``wall_gap_m`` are
  given to the nearest unit (drawn lines, ``WALL`` in the labels; not the removed border
  regions, across which rooms do not touch): a dark line in the picture is a wall, and rooms on its two sides
  touch through it.
* A unit is a whole region or one part of a split. Two rooms may take the two parts of the
  same split; parts of different splits of one region overlap and never go to two rooms.
* Splits: 8 directions x 7 offsets (quantiles 0.2–0.8 of the region along the normal); parts
  must be 4-connected; perimeters are crack lengths (the ratio in eq. 2 is scale-free).
* Starts: the paper anneals from an arbitrary map. When the first half of the runs finds no
  layout with topology error 0 (a well-connected room such as a corridor with five neighbours
  is rare among random maps), the remaining runs start from an exact subgraph match of the
  connections into the units' adjacency (overlapping units excluded), the annealing then only
  improving the geometry: the matching idea of §2.3 applied to the raster units.
* Quench: a run that ends with topology error > 0 is finished by steepest descent over all
  single re-assignments and swaps (zero temperature), which often closes the last missing
  connection; the run's best valid layout is polished the same way.
* Only layouts with topology error 0 are returned as results; when none is found, the best
  attempt comes back with ``status = "topology_unsatisfied"`` so the caller can show it as such.
"""
from __future__ import annotations

import math
import threading
import time
from dataclasses import dataclass, field
from typing import Callable, Optional

import numpy as np
from shapely.geometry import Polygon

from lib.model import Program

from .segment import WALL, SegmentResult, mask_polygon, unique_values
from .topology import connection_contacts, shared_edge_m

SPLIT_DIRECTIONS = 8
SPLIT_OFFSETS = 7
SPLITS_KEPT = 6
TRIMMED_W_AREA = 1.5


@dataclass(frozen=True)
class Units:
    """Candidate units of a segmented image: regions and split parts.

    Arrays are indexed by unit. ``split[u]`` is -1 for a whole region, else the index of the
    split (global) whose ``side[u]`` (0 or 1) the unit is. ``contact_m[u, v]`` is the shared
    boundary length in metres. ``pixels[u]`` are flat indices into the labels raster.
    """

    region: np.ndarray
    split: np.ndarray
    side: np.ndarray
    pixels: tuple[np.ndarray, ...]
    area_px: np.ndarray
    center_px: np.ndarray  # (U, 2) column, row of eq. 3's depth-weighted centre
    split_cost: np.ndarray  # eq. 2 of the unit's split (0 for whole regions)
    contact_m: np.ndarray
    conflict: np.ndarray  # (U, U) bool: the two units overlap
    shape: tuple[int, int]
    scale_m_per_px: float
    wall_gap_m: float = 0.5
    polygons: dict = field(default_factory=dict, compare=False)  # outlines made so far, by unit
    smooth_px: float = 1.5

    def polygon(self, u: int) -> Polygon:
        """The unit's outline as returned to the user (Fig. 9, ``smooth_px``), m; made once."""
        poly = self.polygons.get(u)
        if poly is None:
            poly = mask_polygon(self.mask(u), self.scale_m_per_px, self.smooth_px) or Polygon()
            self.polygons[u] = poly
        return poly

    def adjacency(self, door_m: float) -> np.ndarray:
        """(U, U) bool: the two units share an edge of at least ``door_m`` on their outlines.

        The pixel contacts say which pairs can touch; pairs whose pixel contact lies between 0.6 and
        1.8 doors are measured on the outlines (:func:`.topology.shared_edge_m`),
        the measure the returned layout is checked with.
        """
        c = self.contact_m
        adj = c >= 1.8 * door_m
        lo_u, hi_u = np.nonzero(np.triu((c >= 0.6 * door_m) & (c < 1.8 * door_m), 1))
        tol = 2.0 * self.scale_m_per_px
        simple: dict[int, Polygon] = {}  # half a pixel off the outline changes a contact by less

        def outline(u: int) -> Polygon:
            if u not in simple:
                simple[u] = self.polygon(u).simplify(0.5 * self.scale_m_per_px)
            return simple[u]
        for a, b in zip(lo_u.tolist(), hi_u.tolist()):
            adj[a, b] = adj[b, a] = shared_edge_m(outline(a), outline(b), self.wall_gap_m, tol) >= door_m
        return adj

    @property
    def count(self) -> int:
        return len(self.region)

    def mask(self, u: int) -> np.ndarray:
        m = np.zeros(self.shape[0] * self.shape[1], bool)
        m[self.pixels[u]] = True
        return m.reshape(self.shape)


@dataclass(frozen=True)
class RasterRoom:
    """One room of a layout.

    ``cost`` is the room's term of G: ``shape_cost`` (eq. 5 or eq. 4) plus ``w_area`` times
    the area term |a - A| / (a + A), both of the room as returned (after a trim, of the trimmed
    room); ``area_error`` is (a(R) - A) / A, signed (Table 1's desired against actual size);
    ``trimmed_m2`` the area of its unit (or region) it left unlabelled (:mod:`.trim`).
    """

    name: str
    unit: int
    region: int
    part: Optional[tuple[int, int]]  # (split, side) or None for the whole region
    area_m2: float
    desired_area_m2: float
    cost: float
    polygon: Polygon
    shape_cost: float = 0.0
    area_error: float = 0.0
    trimmed_m2: float = 0.0  # area of its unit given back to the unlabelled rest (:mod:`.trim`)


@dataclass(frozen=True)
class RasterLayout:
    """One layout. ``topology_error`` (eq. 1) and ``contacts`` are measured on the rooms'
    polygons as returned (:mod:`.topology`): ``contacts`` holds (room, room, shared edge in m)
    for each required connection, ``missing`` the ones shorter than a door."""

    rooms: tuple[RasterRoom, ...]
    topology_error: int
    geometric_cost: float
    iterations: int
    seed: int
    contacts: tuple[tuple[str, str, float], ...] = ()
    door_m: float = 0.9
    doors: tuple[tuple[str, str, float], ...] = ()  # sketches: (room, room, drawn door's width m, 0 if none)

    @property
    def missing(self) -> tuple[tuple[str, str, float], ...]:
        return tuple(c for c in self.contacts if c[2] < self.door_m)

    @property
    def assignment(self) -> tuple[int, ...]:
        return tuple(r.unit for r in self.rooms)

    @property
    def shape_cost(self) -> float:
        """Σ of the rooms' eq. 5 (or eq. 4) costs: the error sum of Table 3."""
        return float(sum(r.shape_cost for r in self.rooms))

    @property
    def mean_area_error(self) -> float:
        """Mean of |a(R) - A| / A over the rooms."""
        return float(np.mean([abs(r.area_error) for r in self.rooms])) if self.rooms else 0.0


@dataclass(frozen=True)
class RasterResult:
    """Layouts found, best (lowest geometric cost) first.

    ``status`` is "ok" (at least one layout with topology error 0), "topology_unsatisfied"
    (none: ``layouts`` holds the best attempt only) or "cancelled" / "time_limit" when stopped
    before any valid layout.
    """

    layouts: tuple[RasterLayout, ...]
    status: str
    iterations: int
    seconds: float
    iterations_per_s: float

    @property
    def best(self) -> Optional[RasterLayout]:
        return self.layouts[0] if self.layouts else None


# ---------------------------------------------------------------------------------------------
# units

def _crack_perimeter(m: np.ndarray) -> int:
    p = np.pad(m, 1)
    return int(np.count_nonzero(p[:, 1:] != p[:, :-1]) + np.count_nonzero(p[1:, :] != p[:-1, :]))


def _is_connected(m: np.ndarray) -> bool:
    import cv2
    n, _ = cv2.connectedComponents(m.astype(np.uint8), connectivity=4)
    return n == 2


def split_candidates(mask: np.ndarray, keep: int = SPLITS_KEPT, directions: int = SPLIT_DIRECTIONS,
                     offsets: int = SPLIT_OFFSETS) -> list[tuple[float, np.ndarray]]:
    """The ``keep`` best straight splits of a region by eq. 2, c1²/a1 + c2²/a2.

    Parameters
    ----------
    mask : numpy.ndarray
        Boolean mask of the region (any 2-D shape).

    Returns
    -------
    list of (cost, side)
        ``side`` is a boolean mask of part 1 (part 0 is ``mask & ~side``), sorted by cost.

    Examples
    --------
    A 10 x 20 rectangle is best cut across its long side into two 10 x 10 squares:
    eq. 2 gives 40²/100 + 40²/100 = 32.

    >>> import numpy as np
    >>> cost, side = split_candidates(np.ones((10, 20), bool))[0]
    >>> cost, int(side.sum())
    (32.0, 100)
    """
    rows, cols = np.nonzero(mask)
    if len(rows) < 8:
        return []
    r0, c0 = rows.min(), cols.min()
    box = mask[r0:rows.max() + 1, c0:cols.max() + 1]
    rr, cc = rows - r0, cols - c0
    # pixel centres, y up so the angles read like the plan's
    x, y = cc + 0.5, -(rr + 0.5)
    found: dict[bytes, tuple[float, np.ndarray]] = {}
    for k in range(directions):
        th = math.pi * k / directions
        p = x * math.cos(th) + y * math.sin(th)
        for t in np.quantile(p, np.linspace(0.2, 0.8, offsets)):
            s = p > t + 1e-9
            n1 = int(s.sum())
            if n1 == 0 or n1 == len(p):
                continue
            part1 = np.zeros_like(box)
            part1[rr[s], cc[s]] = True
            part0 = box & ~part1
            if not (_is_connected(part1) and _is_connected(part0)):
                continue
            a1, a0 = float(n1), float(len(p) - n1)
            cost = _crack_perimeter(part1) ** 2 / a1 + _crack_perimeter(part0) ** 2 / a0
            key = np.packbits(part1).tobytes()
            if key in found:
                continue
            full = np.zeros(mask.shape, bool)
            full[r0:r0 + box.shape[0], c0:c0 + box.shape[1]] = part1
            found[key] = (cost, full)
    return sorted(found.values(), key=lambda t: t[0])[:keep]


def depth_center(mask: np.ndarray) -> tuple[float, float]:
    """Depth-weighted centre of a region, eq. 3: (Σ d_i x_i / Σ d_i, Σ d_i y_i / Σ d_i).

    d_i is the Euclidean distance of pixel i to the region's boundary (distance transform);
    returns (column, row) in pixel-centre coordinates.

    Examples
    --------
    >>> import numpy as np
    >>> m = np.zeros((9, 13), bool); m[2:7, 3:10] = True
    >>> depth_center(m)
    (6.0, 4.0)
    """
    rows, cols = np.nonzero(mask)
    return _depth_center_pixels(rows, cols)


def _depth_center_pixels(rows: np.ndarray, cols: np.ndarray) -> tuple[float, float]:
    import cv2
    r0, c0 = rows.min(), cols.min()
    box = np.zeros((rows.max() - r0 + 3, cols.max() - c0 + 3), np.uint8)
    box[rows - r0 + 1, cols - c0 + 1] = 1
    d = cv2.distanceTransform(box, cv2.DIST_L2, cv2.DIST_MASK_PRECISE)
    w = d[rows - r0 + 1, cols - c0 + 1].astype(np.float64)
    return float((w * cols).sum() / w.sum()), float((w * rows).sum() / w.sum())


def _grown_labels(labels: np.ndarray, gap_px: float) -> np.ndarray:
    """Flat index of the labelled pixel standing for each pixel: itself, or on a wall pixel
    (``WALL``) the nearest labelled pixel within ``gap_px / 2 + 1`` px; -1 where none."""
    from scipy import ndimage
    h, w = labels.shape
    flat_index = np.arange(h * w).reshape(h, w)
    empty = labels < 0
    wall = labels == WALL
    if not wall.any():
        return np.where(empty, -1, flat_index).ravel()
    dist, (ir, ic) = ndimage.distance_transform_edt(empty, return_indices=True)
    src = (ir * w + ic).astype(np.int64)
    out = np.where(wall & (dist <= gap_px / 2.0 + 1.0), src, -1)
    out = np.where(empty, out, flat_index)
    return out.ravel()


def build_units(seg: SegmentResult, splits_kept: int = SPLITS_KEPT, wall_gap_m: float = 0.5,
                smooth_px: float = 1.5) -> Units:
    """Units (regions and their best split parts) with centres and contact lengths.

    ``contact_m`` is measured on the pixel grid; :meth:`Units.adjacency` decides the doubtful
    pairs on the outlines as they will be returned (smoothed by ``smooth_px``, Fig. 9), so
    that the adjacency the annealing optimises is the one a person sees in the result.

    Parameters
    ----------
    seg : SegmentResult
        The image's regions.
    splits_kept : int
        Splits kept per region (the paper keeps six).
    wall_gap_m : float
        Removed strips at most this wide (m) between two regions count as a shared wall.
    smooth_px : float
        Outline smoothing of the units, pixels.

    Returns
    -------
    Units
    """
    labels = seg.labels
    h, w = labels.shape
    flat = labels.ravel()
    m = len(seg.regions)
    order = np.argsort(flat, kind="stable")
    starts = np.searchsorted(flat[order], np.arange(m + 1))
    region_pixels = [order[starts[i]:starts[i + 1]] for i in range(m)]

    region_l, split_l, side_l, pix_l, cost_l = [], [], [], [], []
    # per-pixel unit membership: column 0 the whole region, column 1+k split k's part
    uid = np.full((h * w, 1 + splits_kept), -1, np.int64)
    n_split = 0
    for r in range(m):
        pix = region_pixels[r]
        if len(pix) == 0:
            continue
        u = len(region_l)
        region_l.append(r), split_l.append(-1), side_l.append(0), pix_l.append(pix), cost_l.append(0.0)
        uid[pix, 0] = u
        rows, cols = np.divmod(pix, w)
        r0, c0 = rows.min(), cols.min()
        sub = np.zeros((rows.max() - r0 + 1, cols.max() - c0 + 1), bool)
        sub[rows - r0, cols - c0] = True
        for k, (cost, side) in enumerate(split_candidates(sub, keep=splits_kept)):
            s1 = side[rows - r0, cols - c0]
            for sd, sel in ((0, ~s1), (1, s1)):
                u = len(region_l)
                region_l.append(r), split_l.append(n_split), side_l.append(sd)
                pix_l.append(pix[sel]), cost_l.append(cost)
                uid[pix[sel], 1 + k] = u
            n_split += 1
    n_units = len(region_l)
    region = np.array(region_l, np.int64)
    split = np.array(split_l, np.int64)
    side = np.array(side_l, np.int64)
    centers = np.zeros((n_units, 2))
    for u in range(n_units):
        rows_u, cols_u = np.divmod(pix_l[u], w)
        centers[u] = _depth_center_pixels(rows_u, cols_u)

    # contact lengths on the grown raster
    scale = seg.scale_m_per_px
    stand = _grown_labels(labels, wall_gap_m / scale)
    member = np.where(stand[:, None] >= 0, uid[np.maximum(stand, 0)], -1)
    idx = np.arange(h * w).reshape(h, w)
    a = np.concatenate([idx[:, :-1].ravel(), idx[:-1, :].ravel()])
    b = np.concatenate([idx[:, 1:].ravel(), idx[1:, :].ravel()])
    ma, mb = member[a], member[b]
    differ = (ma != mb).any(axis=1) & (ma[:, 0] >= 0) & (mb[:, 0] >= 0)
    ma, mb = ma[differ], mb[differ]
    ua = np.repeat(ma, ma.shape[1], axis=1).ravel()
    ub = np.tile(mb, (1, mb.shape[1])).ravel()
    ea = np.repeat(a[differ], ma.shape[1] * ma.shape[1])
    eb = np.repeat(b[differ], ma.shape[1] * ma.shape[1])
    ok = (ua >= 0) & (ub >= 0) & (ua != ub)
    lo, hi = np.minimum(ua[ok], ub[ok]), np.maximum(ua[ok], ub[ok])
    code = lo * n_units + hi
    nn = n_units * n_units
    cracks = np.bincount(code, minlength=nn).astype(np.float64)
    # boundary pixels on each side, each counted once per unit pair
    side_pixels = np.zeros(nn)
    for pix in (ea[ok], eb[ok]):
        uniq = unique_values(pix.astype(np.int64) * nn + code)
        side_pixels += np.bincount(uniq % nn, minlength=nn)
    contact = 0.5 * (cracks + 0.5 * side_pixels).reshape(n_units, n_units)
    contact = (contact + contact.T) * scale

    same_region = region[:, None] == region[None, :]
    complementary = (split[:, None] == split[None, :]) & (split[:, None] >= 0) & (side[:, None] != side[None, :])
    conflict = same_region & ~complementary
    contact[conflict] = 0.0  # overlapping units never hold two rooms; their "contact" is meaningless
    arrays = (region, split, side, np.array([len(p) for p in pix_l], np.float64), centers, np.array(cost_l),
              contact, conflict, *pix_l)
    for arr in arrays:
        arr.setflags(write=False)
    return Units(region, split, side, tuple(pix_l), arrays[3], centers, arrays[5], contact, conflict, (h, w),
                 float(scale), float(wall_gap_m), {}, float(smooth_px))


# ---------------------------------------------------------------------------------------------
# geometric cost, eqs. 4-6

def cost_matrix(units: Units, areas_m2: np.ndarray, cost: str = "gaussian") -> np.ndarray:
    """g(R_u, A_i) for every unit u and room i: (U, N) array.

    ``cost="circle"``: eq. 4 with the symmetric difference, ``1 - 2|R ∩ Φ| / (|R| + A)``, Φ the
    disc of area A at the unit's depth-weighted centre (eq. 3). ``cost="gaussian"``: eq. 5 read
    as the kernel-weighted symmetric difference, ``(|R| + Σ_j h_j k exp(-|v_j - c|² / 2σ²)) / (|R| + A)
    = 1 - 2 m_in / (|R| + A)`` with k = 1 and σ² = A / 2π (eq. 6), m_in the kernel's mass on the
    region's pixels; ``cost="gaussian_printed"``: eq. 5 as printed, A_i in the numerator,
    ``2(A - m_in) / (|R| + A)`` (see the module notes). Areas in pixels.
    """
    if cost not in ("gaussian", "gaussian_printed", "circle"):
        raise ValueError(f"expected cost 'gaussian', 'gaussian_printed' or 'circle', got {cost!r}")
    h, w = units.shape
    a_px = np.asarray(areas_m2, np.float64) / units.scale_m_per_px ** 2
    out = np.empty((units.count, len(a_px)))
    for u in range(units.count):
        rows, cols = np.divmod(units.pixels[u], w)
        d2 = (cols - units.center_px[u, 0]) ** 2 + (rows - units.center_px[u, 1]) ** 2
        r_px = units.area_px[u]
        if cost == "circle":
            srt = np.sort(d2)
            inter = np.searchsorted(srt, a_px / math.pi, side="right")
            out[u] = 1.0 - 2.0 * inter / (r_px + a_px)
        else:
            sig2 = a_px / (2.0 * math.pi)
            # float32 exponentials (2x faster), summed in float64
            m_in = np.exp((d2[:, None] * (-0.5 / sig2[None, :])).astype(np.float32)).sum(axis=0, dtype=np.float64)
            if cost == "gaussian":
                out[u] = 1.0 - 2.0 * m_in / (r_px + a_px)
            else:
                out[u] = 2.0 * (a_px - m_in) / (r_px + a_px)
    return out


def mask_shape_cost(mask: np.ndarray, area_px: float, cost: str = "gaussian") -> float:
    """g of one pixel mask for a room of ``area_px`` pixels, as :func:`cost_matrix` computes it
    for a unit (eq. 3's depth-weighted centre, then eq. 5, eq. 5 as printed, or eq. 4)."""
    rows, cols = np.nonzero(mask)
    cx, cy = _depth_center_pixels(rows, cols)
    d2 = (cols - cx) ** 2 + (rows - cy) ** 2
    r_px = float(len(rows))
    if cost == "circle":
        return float(1.0 - 2.0 * np.count_nonzero(d2 <= area_px / math.pi) / (r_px + area_px))
    m_in = float(np.exp(d2 * (-0.5 / (area_px / (2.0 * math.pi)))).sum())
    if cost == "gaussian":
        return 1.0 - 2.0 * m_in / (r_px + area_px)
    return 2.0 * (area_px - m_in) / (r_px + area_px)


def area_error_matrix(units: Units, areas_m2: np.ndarray) -> np.ndarray:
    """|a(R_u) - A_i| / (a(R_u) + A_i) for every unit u and room i: (U, N) array in [0, 1).

    The area term of eq. 9 (W1·|a(R) - a(A)|), normalised like eqs. 4-5 so that it adds to g
    on the same scale: 0 at the desired area, 1/3 at half or twice of it.
    """
    a = units.area_px[:, None] * units.scale_m_per_px ** 2
    areas = np.asarray(areas_m2, np.float64)[None, :]
    return np.abs(a - areas) / (a + areas)


# ---------------------------------------------------------------------------------------------
# program checks

def program_graph(program: Program) -> tuple[list[str], list[tuple[int, int]]]:
    names = [r.name for r in program.rooms]
    pos = {n: i for i, n in enumerate(names)}
    return names, [(pos[a], pos[b]) for a, b in program.adjacency]


def check_program_graph(program: Program) -> None:
    """Refuse connection graphs no plan can meet: disconnected or not planar."""
    import networkx as nx
    names, edges = program_graph(program)
    g = nx.Graph()
    g.add_nodes_from(range(len(names)))
    g.add_edges_from(edges)
    if len(names) > 1 and not nx.is_connected(g):
        parts = sorted(nx.connected_components(g), key=len, reverse=True)
        lone = sorted(names[i] for part in parts[1:] for i in part)
        raise ValueError(f"the connection graph is not connected: {', '.join(lone)} cannot be reached "
                         f"from {names[min(parts[0])]}; add a connection")
    if not nx.check_planarity(g)[0]:
        raise ValueError("the required connections cannot all be met in one floor (the connection graph is "
                         "not planar); remove a connection")


# ---------------------------------------------------------------------------------------------
# annealing, eqs. 7-8

def _allowed_units(i: int, assign: list, count: np.ndarray, region_u: np.ndarray, region_l: list,
                   comp_l: list) -> np.ndarray:
    """Bool mask of the units room i may take with the other rooms kept: units of regions no
    other room uses, and the other part of a split whose first part holds the region's only
    other room."""
    busy = count.copy()
    busy[region_l[assign[i]]] -= 1
    ok = busy[region_u] == 0
    for j, u in enumerate(assign):
        if j != i:
            c = comp_l[u]
            if c >= 0 and busy[region_l[c]] == 1:
                ok[c] = True
    return ok


def _quench(assign, n, units: Units, adj: np.ndarray, gmat: np.ndarray, edges: list, nbrs: list, w_t: float,
            w_g: float):
    """Steepest descent on F (zero temperature) over every single re-assignment and swap.

    Returns (assignment, topology error, G).
    """
    assign = list(assign)
    region_u = units.region
    region_l = region_u.tolist()
    comp_l = _complements(units).tolist()
    adj_l = adj.tolist()
    g_l = gmat.tolist()
    count = np.bincount(region_u[assign], minlength=int(region_u.max()) + 1)
    while True:
        best = (-1e-12, None)
        for i in range(n):
            old = assign[i]
            ok = _allowed_units(i, assign, count, region_u, region_l, comp_l)
            if nbrs[i]:
                e = w_t * (len(nbrs[i]) - adj[:, [assign[j] for j in nbrs[i]]].sum(axis=1)) + w_g * gmat[:, i]
            else:
                e = w_g * gmat[:, i]
            e = np.where(ok, e, np.inf)
            v = int(np.argmin(e))
            if e[v] - e[old] < best[0]:
                best = (float(e[v] - e[old]), ("move", i, v))
            row_i = adj_l[old]
            for j in range(i + 1, n):
                uj = assign[j]
                row_j = adj_l[uj]
                d_t = 0
                for k in nbrs[i]:
                    if k != j:
                        d_t += row_i[assign[k]] - row_j[assign[k]]
                for k in nbrs[j]:
                    if k != i:
                        d_t += row_j[assign[k]] - row_i[assign[k]]
                d_e = w_t * d_t + w_g * (g_l[uj][i] + g_l[old][j] - g_l[old][i] - g_l[uj][j])
                if d_e < best[0]:
                    best = (d_e, ("swap", i, j))
        if best[1] is None:
            break
        kind, a, b = best[1]
        if kind == "move":
            count[region_l[assign[a]]] -= 1
            count[region_l[b]] += 1
            assign[a] = b
        else:
            assign[a], assign[b] = assign[b], assign[a]
    t_err = sum(1 for i, j in edges if not adj_l[assign[i]][assign[j]])
    return assign, t_err, float(sum(g_l[assign[i]][i] for i in range(n)))


def _anneal_run(assign: list, rng: np.random.Generator, iterations: int, n: int, units: Units, adj: np.ndarray,
                gmat: np.ndarray, edges: list, nbrs: list, w_t: float, w_g: float, t_start: float, t_end: float,
                check: Callable[[int], bool], p_eject: float = 0.0):
    """One annealing run from ``assign`` (eqs. 7-8); see :func:`synthesize_raster` for the moves.

    Returns (last assignment, its topology error, its G, best valid (G, assignment) or None,
    best any (F, T, assignment), iterations done, stopped).
    """
    U = units.count
    region_u = units.region
    region_l = region_u.tolist()
    comp_l = _complements(units).tolist()
    adj_l = adj.tolist()
    g_l = gmat.tolist()
    gcol = [np.ascontiguousarray(gmat[:, i]) for i in range(n)]
    n_reg = int(region_u.max()) + 1 if U else 0
    count = np.zeros(n_reg, np.int64)
    for u in assign:
        count[region_l[u]] += 1
    deg = [len(nb) for nb in nbrs]
    t_err = sum(1 for i, j in edges if not adj_l[assign[i]][assign[j]])
    g_sum = sum(g_l[assign[i]][i] for i in range(n))
    b = (t_end / t_start) ** (1.0 / max(iterations - 1, 1))
    temp = t_start
    rand = rng.random(size=(iterations, 6)).tolist()
    picks = rng.integers(0, 1 << 30, size=(iterations, 2)).tolist()
    best_valid = (g_sum, tuple(assign)) if t_err == 0 else None
    best_any = (w_t * t_err + w_g * g_sum, t_err, tuple(assign))
    done = 0
    stopped = False

    def pick_room(r_focus: float, r_side: float, p0: int) -> int:
        """Half the time (while connections are missing) a room at one end of a missing one."""
        if t_err > 0 and r_focus < 0.5:
            bad = [e for e in edges if not adj_l[assign[e[0]]][assign[e[1]]]]
            return bad[p0 % len(bad)][0 if r_side < 0.5 else 1]
        return p0 % n

    def violations(room: int, assignment) -> Optional[np.ndarray]:
        """Per unit, the room's connections that would be missing if it took that unit."""
        if not nbrs[room]:
            return None
        return deg[room] - adj[:, [assignment[j] for j in nbrs[room]]].sum(axis=1)

    def energy(room: int, assignment) -> np.ndarray:
        """Per unit, the room's share of F = W_t·T + W_g·G if it took that unit (eq. 7)."""
        viol = violations(room, assignment)
        return w_g * gcol[room] if viol is None else w_t * viol + w_g * gcol[room]

    def heat_bath(e: np.ndarray, mask: np.ndarray, r: float) -> int:
        """A unit among ``mask`` drawn with weights exp(−e/T)."""
        e_m = e[mask]
        cum = np.cumsum(np.exp(-(e_m - e_m.min()) / temp))
        k = int(np.searchsorted(cum, r * cum[-1], side="right"))
        return int(np.nonzero(mask)[0][min(k, len(cum) - 1)])

    for it in range(iterations):
        if it % 64 == 0 and check(it):
            stopped = True
            break
        done = it + 1
        r_move, r_focus, r_acc, r_side, r_acc2, r_acc3 = rand[it]
        p0, p1 = picks[it]
        if n > 1 and p_eject > 0 and r_move >= 1.0 - p_eject:
            # ejection: room i takes a unit of a region another room j holds, j is re-placed by
            # the heat bath among the units then free, and the pair of moves passes eq. 8
            i = pick_room(r_focus, r_side, p0)
            old = assign[i]
            r_old = region_l[old]
            holder = {}
            for j, u in enumerate(assign):
                if j != i:
                    holder[region_l[u]] = -1 if region_l[u] in holder else j
            ok = _allowed_units(i, assign, count, region_u, region_l, comp_l)
            single = np.array([holder.get(r, -1) >= 0 and r != r_old for r in range(n_reg)])
            cand = single[region_u] & ~ok
            if cand.any():
                v = heat_bath(energy(i, assign), cand, r_acc)
                j = holder[region_l[v]]
                trial = list(assign)
                trial[i] = v
                count[r_old] -= 1
                count[region_l[v]] += 1
                ok_j = _allowed_units(j, trial, count, region_u, region_l, comp_l)
                ok_j[v] = False
                if ok_j.any():
                    w_ = heat_bath(energy(j, trial), ok_j, r_acc2)
                    trial[j] = w_
                    t_new = sum(1 for a_, b_ in edges if not adj_l[trial[a_]][trial[b_]])
                    g_new = g_sum + g_l[v][i] - g_l[old][i] + g_l[w_][j] - g_l[assign[j]][j]
                    d_e = w_t * (t_new - t_err) + w_g * (g_new - g_sum)
                    if d_e < 0 or r_acc3 < math.exp(-d_e / temp):
                        count[region_l[assign[j]]] -= 1
                        count[region_l[w_]] += 1
                        assign[:] = trial
                        t_err, g_sum = t_new, g_new
                        count_ok = True
                    else:
                        count_ok = False
                else:
                    count_ok = False
                if not count_ok:
                    count[r_old] += 1
                    count[region_l[v]] -= 1
        elif r_move < 0.6 or n == 1:
            # heat-bath re-assignment of one room over every unit it may take
            i = pick_room(r_focus, r_side, p0)
            old = assign[i]
            ok = _allowed_units(i, assign, count, region_u, region_l, comp_l)
            viol = violations(i, assign)
            v = heat_bath(w_g * gcol[i] if viol is None else w_t * viol + w_g * gcol[i], ok, r_acc)
            if v != old:
                if viol is not None:
                    t_err += int(viol[v] - viol[old])
                g_sum += g_l[v][i] - g_l[old][i]
                count[region_l[old]] -= 1
                count[region_l[v]] += 1
                assign[i] = v
        else:
            # heat-bath swap of one room with any other
            i = pick_room(r_focus, r_side, p0)
            ui = assign[i]
            row_i = adj_l[ui]
            d_ts, d_es = [], []
            for j in range(n):
                if j == i:
                    d_ts.append(0)
                    d_es.append(0.0)
                    continue
                uj = assign[j]
                row_j = adj_l[uj]
                d_t = 0
                for k in nbrs[i]:
                    if k != j:
                        uk = assign[k]
                        d_t += row_i[uk] - row_j[uk]
                for k in nbrs[j]:
                    if k != i:
                        uk = assign[k]
                        d_t += row_j[uk] - row_i[uk]
                d_ts.append(d_t)
                d_es.append(w_t * d_t + w_g * (g_l[uj][i] + g_l[ui][j] - g_l[ui][i] - g_l[uj][j]))
            lo = min(d_es)
            wts = [math.exp(-(d - lo) / temp) for d in d_es]
            x = r_acc * sum(wts)
            j = 0
            while j < n - 1 and x > wts[j]:
                x -= wts[j]
                j += 1
            if j != i:
                uj = assign[j]
                assign[i], assign[j] = uj, ui
                t_err += d_ts[j]
                g_sum += g_l[uj][i] + g_l[ui][j] - g_l[ui][i] - g_l[uj][j]
        if t_err == 0 and (best_valid is None or g_sum < best_valid[0] - 1e-12):
            best_valid = (g_sum, tuple(assign))
        f = w_t * t_err + w_g * g_sum
        if f < best_any[0] - 1e-12:
            best_any = (f, t_err, tuple(assign))
        temp *= b
    return assign, t_err, g_sum, best_valid, best_any, done, stopped


def door_contacts(units: Units, doors: tuple) -> dict[tuple[int, int], float]:
    """{(u, v): width_m} for units on the two sides of a drawn door of a sketch.

    A unit is on a door's side when it belongs to one of the door's regions and its outline
    comes within half the widest wall (``wall_gap_m``) plus two pixels of the door's line: a
    split part away from the door does not get it.
    """
    from shapely.geometry import LineString
    out: dict[tuple[int, int], float] = {}
    reach = 0.5 * units.wall_gap_m + 2.0 * units.scale_m_per_px
    for d in doors:
        a, b = d.regions
        if a < 0 or b < 0:
            continue
        line = LineString([d.start_m, d.end_m])
        sides = []
        for r in (a, b):
            sides.append([u for u in np.nonzero(units.region == r)[0].tolist()
                          if units.polygon(u).distance(line) <= reach])
        for u in sides[0]:
            for v in sides[1]:
                w = max(out.get((u, v), 0.0), float(d.width_m))
                out[(u, v)] = out[(v, u)] = w
    return out


def _complements(units: Units) -> np.ndarray:
    """The other part of each split part's split (-1 for whole regions)."""
    out = np.full(units.count, -1, np.int64)
    parts = np.nonzero(units.split >= 0)[0]
    by = {}
    for u in parts.tolist():
        by.setdefault(int(units.split[u]), []).append(u)
    for pair in by.values():
        if len(pair) == 2:
            out[pair[0]], out[pair[1]] = pair[1], pair[0]
    return out


def _room_capacity(units: Units, adj: np.ndarray, u: int) -> int:
    """Most rooms that can touch unit u at once: one per neighbouring region, two where both
    parts of one of its splits touch u."""
    per_region: dict[int, int] = {}
    nb = np.nonzero(adj[u])[0]
    by_split: dict[int, set] = {}
    for v in nb.tolist():
        r = int(units.region[v])
        per_region.setdefault(r, 1)
        if units.split[v] >= 0:
            by_split.setdefault(int(units.split[v]), set()).add(int(units.side[v]))
    for s_, sides in by_split.items():
        if len(sides) == 2:
            per_region[int(units.region[np.nonzero(units.split == s_)[0][0]])] = 2
    return sum(per_region.values())


def _initial_assignment(rng: np.random.Generator, n: int, units: Units) -> Optional[list[int]]:
    """A random assignment without overlaps: whole regions, plus both parts of a split of
    randomly chosen regions when there are more rooms than regions."""
    whole = np.nonzero(units.split < 0)[0]
    splittable = sorted(set(units.region[units.split >= 0].tolist()))
    m = len(whole)
    k = max(0, n - m)
    if k > len(splittable):
        return None
    cut = set(rng.choice(splittable, size=k, replace=False).tolist()) if k else set()
    pool: list[int] = []
    for u in whole.tolist():
        r = int(units.region[u])
        if r in cut:
            splits = sorted(set(units.split[(units.region == r) & (units.split >= 0)].tolist()))
            s = int(rng.choice(splits))
            pool += np.nonzero(units.split == s)[0].tolist()
        else:
            pool.append(u)
    # with k splits there are m + k >= n units; when n <= m pick n whole regions at random
    if k == 0:
        pool = rng.permutation(pool)[:n].tolist()
    else:
        parts = [u for u in pool if units.split[u] >= 0]
        rest = rng.permutation([u for u in pool if units.split[u] < 0]).tolist()
        pool = parts + rest[:n - len(parts)]
    return rng.permutation(pool).tolist()


def synthesize_raster(seg: SegmentResult, program: Program, seed: int = 0, iterations: int = 4000,
                      results: int = 4, restarts: Optional[int] = None, w_topology: float = 10.0,
                      w_geometry: float = 1.0, w_area: Optional[float] = None, cost: str = "gaussian",
                      t_start: float = 10.0,
                      t_end: float = 0.3, units: Optional[Units] = None, smooth_px: float = 1.5,
                      init: str = "auto", quench: bool = True, p_eject: float = 0.15, trim: Optional[bool] = None,
                      time_limit_s: float = 20.0, progress: Optional[Callable[[float, str], None]] = None,
                      cancel: Optional[threading.Event] = None) -> RasterResult:
    """Assign the program's rooms to regions or split parts by simulated annealing (§2.2.2).

    Parameters
    ----------
    seg : SegmentResult
        The regions of the image.
    program : Program
        Rooms (``area_m2``) and required connections.
    seed : int
        Seed of the random moves; run k uses ``seed + k``.
    iterations : int
        Annealing iterations per run. The paper runs about 1000 at about 1 ms each; here one
        costs about 60-100 µs (a heat-bath move weighs every unit), and 1000 from a random
        start reach topology error 0 in most runs on the example images; the default 4000 make
        it nearly certain (``benchmarks/irregular.py``).
    results : int
        Distinct valid layouts wanted.
    restarts : int, optional
        Runs; default ``3 * results``. Stops early once ``results`` layouts are found.
    p_eject : float
        Share of ejection moves (a room takes a unit of a region another room holds, which is
        re-placed); the rest are re-assignments (60 %) and swaps.
    quench : bool
        After each run that ends with topology error > 0, take the best single re-assignment or
        swap while F falls (annealing at zero temperature).
    init : {"auto", "random", "match"}
        Start of each run: a random assignment (the paper), an exact subgraph match of the
        connections into the units' adjacency (topology error 0 from the start, candidates
        tried in order of geometric cost), or "auto": random for the first half of the runs,
        then matched starts if no valid layout has been found.
    w_topology, w_geometry : float
        W_t and W_g of eq. 7.
    w_area : float, optional
        Weight of the area term ``|a(R) - A| / (a(R) + A)`` added to each room's g (0 for the
        paper's shape costs alone); default 1.5 when rooms are trimmed (the term then counts a
        shortfall as (A - a) / A, :func:`.trim.trim_area_term`), else 1.
    cost : {"gaussian", "gaussian_printed", "circle"}
        Eq. 5 read as a symmetric difference (default), eq. 5 as printed, or eq. 4.
    t_start, t_end : float
        Temperature a·b^t of eq. 8 at the first and last iteration.
    units : Units, optional
        Reuse precomputed units of ``seg``.
    smooth_px : float
        Outline smoothing of the rooms (Fig. 9), pixels.
    trim : bool, optional
        Trim a room more than 5 % larger than wished to its area, keeping its required
        connections (:mod:`.trim`); default: yes, except for hand-drawn sketches, whose drawn
        rooms are the rooms.
    time_limit_s : float
        Wall-clock budget, s; the best layouts so far are returned.
    progress, cancel
        ``progress(fraction, message)`` callback and a ``threading.Event``.

    Returns
    -------
    RasterResult

    Notes
    -----
    F(A → R) = W_t Σ P_ij (1 - Q_ij) + W_g Σ g(R_i, A_i) (eq. 7); a move re-assigns one room or
    swaps two, the new unit (or partner) drawn among all allowed ones with weights
    exp((F - F') / (a b^t)) (eq. 8 as a heat-bath step).
    """
    t0 = time.perf_counter()
    if not isinstance(program, Program):
        raise ValueError(f"expected a Program document, got {type(program).__name__}")
    for name, v, lo in (("iterations", iterations, 1), ("results", results, 1)):
        if not isinstance(v, (int, np.integer)) or v < lo:
            raise ValueError(f"expected {name} to be a whole number of at least {lo}, got {v!r}")
    if not time_limit_s > 0:
        raise ValueError(f"expected a positive time limit in s, got {time_limit_s!r}")
    check_program_graph(program)
    names, edges = program_graph(program)
    n = len(names)
    # the program's scale is the scale: regions found at another one are rescaled
    if seg.input_scale_m_per_px and not math.isclose(seg.input_scale_m_per_px, program.scale_m_per_px, rel_tol=1e-9):
        seg = seg.at_scale(program.scale_m_per_px)
        if units is not None and not math.isclose(units.scale_m_per_px, seg.scale_m_per_px, rel_tol=1e-9):
            units = None
    m = len(seg.regions)
    if m == 0:
        raise ValueError("the image gives no regions inside its border; try another image or more regions")
    if n > 2 * m:
        raise ValueError(f"the image gives {m} regions, too few for {n} rooms (each region holds at most two); "
                         f"raise the region count or use another image")
    if units is None:
        units = build_units(seg, smooth_px=smooth_px)
    splittable = len(set(units.region[units.split >= 0].tolist()))
    if n > m + splittable:
        raise ValueError(f"the image gives {m} regions, of which {splittable} can be split: too few for {n} rooms; "
                         f"raise the region count or use another image")
    door = program.door_m[0]
    adj = units.adjacency(door)
    door_uv = door_contacts(units, seg.doors)
    for (u, v) in door_uv:
        adj[u, v] = True
    deg_p = np.bincount(np.array(edges, np.int64).ravel(), minlength=n) if edges else np.zeros(n, int)
    need = int(deg_p.max(initial=0))
    # a unit's capacity is at most its number of neighbours: look at the best-connected first
    by_degree = np.argsort(-adj.sum(axis=1), kind="stable").tolist()
    max_q = 0
    for u in by_degree:
        if adj[u].sum() <= max_q or max_q >= need:
            break
        max_q = max(max_q, _room_capacity(units, adj, u))
    if need > max_q:
        i = int(deg_p.argmax())
        raise ValueError(f"{names[i]} needs {int(deg_p[i])} connections but no region touches more than {max_q} "
                         f"others a door wide; use another image or more regions")
    areas = np.array([r.area_m2 for r in program.rooms])
    shape_cost = cost_matrix(units, areas, cost)
    do_trim = (seg.method != "sketch") if trim is None else bool(trim)
    if w_area is None:
        # with the trim, 1.5: a too-small room is the error left (seed 0 on the shipped images:
        # mean area errors 7-12 % against 9-15 % at 1.0); without it the paper's balance, 1.0
        w_area = TRIMMED_W_AREA if do_trim else 1.0
    from .trim import trim_area_term
    area_term = area_full = area_error_matrix(units, areas)
    if do_trim:
        # a unit too large will be trimmed to the room's area (.trim): its size costs less than
        # the same error under the wished area, which no trim can make up
        from .trim import OVERSIZE_WEIGHT, TRIM_SLACK, trim_area_term
        a_u = units.area_px[:, None] * units.scale_m_per_px ** 2
        area_full = trim_area_term(a_u, areas[None, :])
        area_term = np.where(a_u > areas[None, :] * (1.0 + TRIM_SLACK), OVERSIZE_WEIGHT * area_full, area_full)
    gmat = shape_cost + w_area * area_term if w_area else shape_cost

    U = units.count
    adj_l = adj.tolist()
    g_l = gmat.tolist()
    region_l = units.region.tolist()
    split_l = units.split.tolist()
    side_l = units.side.tolist()
    nbrs = [[] for _ in range(n)]
    for i, j in edges:
        nbrs[i].append(j)
        nbrs[j].append(i)
    restarts = 3 * results if restarts is None else int(restarts)
    if init not in ("auto", "random", "match"):
        raise ValueError(f"expected init 'auto', 'random' or 'match', got {init!r}")
    P = np.zeros((n, n))
    for i, j in edges:
        P[i, j] = P[j, i] = 1

    def topo(assign: list) -> int:
        return sum(1 for i, j in edges if not adj_l[assign[i]][assign[j]])

    found: dict[tuple, tuple[float, int, int]] = {}
    best_any: Optional[tuple[float, int, tuple, int]] = None
    total_iter = 0
    status = "ok"
    stop = None
    def check(run: int, it: int) -> bool:
        nonlocal stop
        if cancel is not None and cancel.is_set():
            stop = "cancelled"
            return True
        if time.perf_counter() - t0 > time_limit_s:
            stop = "time_limit"
            return True
        if progress is not None:
            progress((run + it / iterations) / restarts, f"annealing run {run + 1} of {restarts}")
        return False

    for run in range(restarts):
        rng = np.random.default_rng(seed + run)
        use_match = init == "match" or (init == "auto" and run >= restarts // 2 and not found)
        assign = None
        if use_match:
            from .matching import exact_monomorphism
            # vary the candidate order between runs so matched starts differ
            key = -gmat.T - rng.uniform(0.0, 0.3, size=(n, U))
            deadline = min(t0 + time_limit_s, time.perf_counter() + max(0.2, time_limit_s / (2 * restarts)))
            mapping, _ = exact_monomorphism(P, adj.astype(float), deadline, order_key=key, conflict=units.conflict)
            assign = list(mapping) if mapping is not None else None
        if assign is None:
            assign = _initial_assignment(rng, n, units)
        if assign is None:
            continue
        assign, t_err, g_sum, best_valid, best_r, done, stopped = _anneal_run(
            assign, rng, iterations, n, units, adj, gmat, edges, nbrs, w_topology, w_geometry, t_start, t_end,
            lambda it: check(run, it), p_eject)
        best_run = None if best_valid is None else (None, 0, best_valid[1], best_valid[0])
        if best_any is None or best_r[0] < best_any[0] - 1e-12:
            best_any = (best_r[0], best_r[1], best_r[2], run)
        total_iter += done
        if stop is None and quench:
            # zero-temperature finish (best single re-assignment or swap while F falls) from the
            # last state when it misses a connection, and from the run's best valid layout
            starts = [list(best_run[2])] if best_run is not None else []
            if t_err > 0:
                starts.append(assign)
            for start in starts:
                a_q, t_q, g_q = _quench(start, n, units, adj, gmat, edges, nbrs, w_topology, w_geometry)
                energy = w_topology * t_q + w_geometry * g_q
                if t_q == 0 and (best_run is None or g_q < best_run[3] - 1e-12):
                    best_run = (energy, 0, tuple(a_q), g_q)
                if best_any is None or energy < best_any[0] - 1e-12:
                    best_any = (energy, t_q, tuple(a_q), run)
        if best_run is not None:
            key = best_run[2]
            g_exact = sum(g_l[key[i]][i] for i in range(n))
            if key not in found:
                found[key] = (g_exact, run, done)
        if stop is not None or len(found) >= results:
            break

    seconds = time.perf_counter() - t0

    def layout(assign: tuple, run: int, iters: int) -> RasterLayout:
        rooms = []
        for i, u in enumerate(assign):
            if smooth_px == units.smooth_px:
                poly = units.polygon(u)
            else:
                poly = mask_polygon(units.mask(u), units.scale_m_per_px, smooth_px) or Polygon()
            part = None if split_l[u] < 0 else (int(split_l[u]), int(side_l[u]))
            # the area the user sees is the outline's (the pixel count differs by the smoothing)
            a_m2 = float(poly.area) if not poly.is_empty else float(units.area_px[u] * units.scale_m_per_px ** 2)
            rooms.append(RasterRoom(names[i], int(u), int(region_l[u]), part, a_m2, float(areas[i]),
                                    float(g_l[u][i]), poly, float(shape_cost[u, i]),
                                    (a_m2 - float(areas[i])) / float(areas[i])))
        if do_trim:
            # a room the trim leaves as it is pays its whole area error (the annealing counted a quarter)
            from dataclasses import replace as _replace
            rooms = [_replace(r, cost=r.shape_cost + w_area * float(area_full[r.unit, i])) for i, r in enumerate(rooms)]
            rooms = _trim_rooms(rooms, assign)
        contacts = connection_contacts({r.name: r.polygon for r in rooms}, program, max_gap_m=units.wall_gap_m,
                                       tol_m=2.0 * units.scale_m_per_px)
        through = ()
        if seg.doors:
            unit_of = {r.name: r.unit for r in rooms}
            through = tuple((a, b, float(door_uv.get((unit_of[a], unit_of[b]), 0.0))) for a, b in program.adjacency)
            # a drawn door between two rooms is a connection a person sees, whatever the wall beside it
            contacts = tuple((a, b, max(c, door) if w > 0 else c) for (a, b, c), (_, _, w) in zip(contacts, through))
        t_poly = sum(1 for c in contacts if c[2] < door)
        return RasterLayout(tuple(rooms), t_poly, float(sum(r.cost for r in rooms)),
                            iters, seed + run, contacts, float(door), through)

    def _trim_rooms(rooms: list, assign: tuple) -> list:
        """Rooms more than TRIM_SLACK too large keep the part of their unit nearest their required
        contacts and depth (:func:`.trim.trimmed_mask`), if the outlines still show every one."""
        import cv2
        from dataclasses import replace as _replace
        from .trim import TRIM_GROWTH, TRIM_SLACK, trim_candidates
        sc = units.scale_m_per_px
        masks = [units.mask(u) for u in assign]
        polys = [r.polygon for r in rooms]
        gap_px = int(math.ceil(units.wall_gap_m / sc)) + 1
        kernel = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * gap_px + 1, 2 * gap_px + 1))
        # a room too small on one part of a split whose other part no room holds may take its whole
        # region, to be trimmed to its area below (the other part is unlabelled space of its region)
        source_m2 = [r.area_m2 for r in rooms]
        taken = {}
        for i, u in enumerate(assign):
            if split_l[u] < 0 or rooms[i].area_m2 >= areas[i] * (1.0 - TRIM_SLACK):
                continue
            r_ = int(region_l[u])
            if sum(1 for v in assign if region_l[v] == r_) != 1:
                continue
            whole_u = next(v for v in range(units.count) if region_l[v] == r_ and split_l[v] < 0)
            wp = units.polygon(whole_u)
            if wp.is_empty:
                continue
            taken[i] = (masks[i], polys[i])
            masks[i], polys[i] = units.mask(whole_u), wp
            source_m2[i] = float(wp.area)
        for i in sorted(range(n), key=lambda i: -source_m2[i] / areas[i]):
            if source_m2[i] <= areas[i] * (1.0 + TRIM_SLACK) or polys[i].is_empty:
                if i in taken and source_m2[i] < areas[i] * (1.0 - TRIM_SLACK):
                    masks[i], polys[i] = taken.pop(i)      # the whole region is too small as well
                elif i in taken:                            # the whole region is about its size: take it
                    a_m2 = float(polys[i].area)
                    g = mask_shape_cost(masks[i], areas[i] / sc ** 2, cost)
                    term = w_area * float(trim_area_term(a_m2, areas[i]))
                    ok = all(shared_edge_m(polys[i], polys[j], units.wall_gap_m, 2.0 * sc) >= door for j in nbrs[i])
                    if ok:
                        rooms[i] = _replace(rooms[i], polygon=polys[i], area_m2=a_m2, shape_cost=g, cost=g + term,
                                            area_error=(a_m2 - areas[i]) / areas[i], trimmed_m2=0.0)
                    else:
                        masks[i], polys[i] = taken.pop(i)
                continue
            # each contact as the room's own edge pixels next to the neighbour (a line along the wall,
            # so that a door-wide stretch of it is a door-wide stretch of the wall)
            rim = masks[i] & ~(cv2.erode(masks[i].astype(np.uint8), np.ones((3, 3), np.uint8)) > 0)
            keep = [rim & (cv2.dilate(masks[j].astype(np.uint8), kernel) > 0) for j in nbrs[i]]
            want_px, unit_px = areas[i] / sc ** 2, float(masks[i].sum())
            cut = poly = None
            # the wished area first; where no part of it keeps every door, a little more of the unit
            for grow in TRIM_GROWTH:
                if grow > 1.0 and grow * want_px >= 0.9 * unit_px:
                    break
                for cand in trim_candidates(masks[i], keep, grow * want_px, door / sc):
                    p_ = mask_polygon(cand, sc, smooth_px)
                    if p_ is not None and not p_.is_empty and all(
                            shared_edge_m(p_, polys[j], units.wall_gap_m, 2.0 * sc) >= door for j in nbrs[i]):
                        cut, poly = cand, p_
                        break
                if cut is not None:
                    break
            if cut is None:
                if i in taken:
                    masks[i], polys[i] = taken.pop(i)      # back to its part of the region
                continue
            a_m2 = float(poly.area)
            g = mask_shape_cost(cut, areas[i] / sc ** 2, cost)
            term = w_area * float(trim_area_term(a_m2, areas[i]))
            rooms[i] = _replace(rooms[i], polygon=poly, area_m2=a_m2, shape_cost=g, cost=g + term,
                                area_error=(a_m2 - areas[i]) / areas[i], trimmed_m2=source_m2[i] - a_m2)
            masks[i], polys[i] = cut, poly
        return rooms

    ranked = sorted(found.items(), key=lambda kv: kv[1][0])
    # valid means valid on the returned polygons, whatever the raster contacts said
    layouts = tuple(sorted((lay for lay in (layout(k, run, iters) for k, (_, run, iters) in ranked)
                            if lay.topology_error == 0), key=lambda lay: lay.geometric_cost))[:results]
    if not layouts and found:
        k, (_, run, iters) = ranked[0]
        layouts = (layout(k, run, iters),)
        status = "topology_unsatisfied"
    if not layouts:
        status = stop or "topology_unsatisfied"
        if best_any is not None:
            layouts = (layout(best_any[2], best_any[3], iterations),)
    if progress is not None:
        progress(1.0, "done")
    return RasterResult(layouts, status, total_iter, seconds, total_iter / seconds if seconds > 0 else 0.0)
