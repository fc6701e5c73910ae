"""Layout regeneration after proxy optimization (Liu et al. 2013, §5.3, Fig. 4).

Optimized proxies may overlap, leave gaps or come off the outline. Regeneration:

1. **Boundary** — a room that touched an outline side before the optimization is
   translated back onto it (Fig. 4(c)); a room that spanned the outline is stretched to
   both sides.
2. **Grid** — the outline is cut into cells by every room vertex; a cell centre covered
   by no room is a gap, by several an overlap.
3. **Gaps** join the closest room across a shared cell side: closeness is the distance
   between the two centres along the normal of that side (Fig. 4(d)).
4. **Overlaps** go to the covering room that keeps its wall count (corners) and gets
   nearest its target area, the others give the cell up (Fig. 4(e)).

Every cell ends with exactly one room, so the result tiles the outline exactly.

Choices the paper leaves open:

- **Snapping**: coordinates closer than ``snap_m`` (0.3 m, half a small panel) are merged
  before the grid is built; a wall jog shorter than that is an optimizer artefact that no
  panel could build, not a design.
- **Gap order**: gap cells are filled in rounds, each round filling the gap cells that
  touch a room; in a tie the room whose corner count does not grow wins.
- **Overlap order**: cells are visited largest first (they matter most to the areas).
- **Stairs** keep their optimized rectangle exactly (they win every overlap and never grow
  into gaps, and their coordinates are not snapped), so the stairs stay aligned on every
  storey.
- **Pieces**: if a room ends in two disconnected pieces, its smaller pieces become gaps
  and are filled again; if a room loses every cell, regeneration returns the layout it
  started from with status ``"fallback"`` (the action is refused rather than a room lost).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.ndimage import label as connected_components

from .layout import cells_to_rects, grid_lines
from lib.model.layout import Layout, PlacedRoom

SNAP_M = 0.3
_TOUCH = 1e-6


@dataclass(frozen=True)
class Step:
    """One stage of Fig. 4: a label and the rooms' rectangles at that stage."""

    label: str
    layout: Layout


@dataclass(frozen=True)
class RegenerationResult:
    layout: Layout
    steps: tuple[Step, ...]
    gap_cells: int
    overlap_cells: int
    status: str


def _snap(values: np.ndarray, fixed: tuple[float, float], snap_m: float) -> dict[float, float]:
    """Map each coordinate to a representative: a cluster holds the values within ``snap_m``
    of its smallest one; a fixed value (outline, stair) represents its cluster."""
    vals = sorted(set(float(v) for v in values) | set(fixed))
    clusters: list[list[float]] = []
    for v in vals:
        if clusters and v - clusters[-1][0] < snap_m:
            clusters[-1].append(v)
        else:
            clusters.append([v])
    out = {}
    for c in clusters:
        rep = next((f for f in fixed if any(abs(f - v) < 1e-12 for v in c)), None)
        if rep is None:
            rep = c[0] if len(c) == 1 else round(float(np.mean(c)), 4)
        for v in c:
            out[v] = rep
    return out


def align_boundary(before: Layout, proxies: Layout) -> Layout:
    """Step 1: put back on the outline every room that was on it before (Fig. 4(c))."""
    W, H = before.outline_m
    rooms = []
    for rb, rp in zip(before.rooms, proxies.rooms):
        bx0, by0, bx1, by1 = rb.rect
        x0, y0, x1, y1 = rp.rect
        west, east = abs(bx0) < _TOUCH, abs(bx1 - W) < _TOUCH
        south, north = abs(by0) < _TOUCH, abs(by1 - H) < _TOUCH
        if west and east:
            x0, x1 = 0.0, W
        elif west:
            x0, x1 = 0.0, x1 - x0
        elif east:
            x0, x1 = W - (x1 - x0), W
        if south and north:
            y0, y1 = 0.0, H
        elif south:
            y0, y1 = 0.0, y1 - y0
        elif north:
            y0, y1 = H - (y1 - y0), H
        x0, x1 = max(0.0, x0), min(W, x1)
        y0, y1 = max(0.0, y0), min(H, y1)
        rooms.append(PlacedRoom(rp.name, rp.kind, rp.storey, ((x0, y0, x1, y1),), rp.target_m2))
    return proxies.with_rooms(rooms)


def _corners_at(mask: np.ndarray, i: int, j: int) -> int:
    """Polygon corners of ``mask`` at the four vertices of cell (i, j)."""
    nx, ny = mask.shape
    total = 0
    for vi in (i, i + 1):
        for vj in (j, j + 1):
            a = mask[vi - 1, vj - 1] if vi > 0 and vj > 0 else False
            b = mask[vi, vj - 1] if vi < nx and vj > 0 else False
            c = mask[vi - 1, vj] if vi > 0 and vj < ny else False
            d = mask[vi, vj] if vi < nx and vj < ny else False
            k = a + b + c + d
            if k in (1, 3):
                total += 1
            elif k == 2 and a == d:
                total += 2
    return total


def corner_delta(mask: np.ndarray, i: int, j: int, value: bool) -> int:
    """Change of the corner count of ``mask`` if cell (i, j) is set to ``value``."""
    before = _corners_at(mask, i, j)
    old = mask[i, j]
    mask[i, j] = value
    after = _corners_at(mask, i, j)
    mask[i, j] = old
    return after - before


def corner_count(mask: np.ndarray) -> int:
    """Corners of the rectilinear region ``mask`` (4 for a rectangle, 6 for an L)."""
    p = np.pad(mask.astype(int), 1)
    a, b, c, d = p[:-1, :-1], p[1:, :-1], p[:-1, 1:], p[1:, 1:]
    k = a + b + c + d
    return int(np.sum((k == 1) | (k == 3)) + 2 * np.sum((k == 2) & (a == d)))


def regenerate(before: Layout, proxies: Layout, snap_m: float = SNAP_M) -> RegenerationResult:
    """Turn optimized proxies into a layout that tiles the outline (§5.3).

    Parameters
    ----------
    before : Layout
        The tiled layout the proxies were optimized from (gives the boundary rooms).
    proxies : Layout
        One rectangle per room, possibly overlapping or with gaps.
    snap_m : float
        Coordinates closer than this (m) are merged.

    Returns
    -------
    RegenerationResult
        ``layout`` tiles the outline on every storey; ``steps`` are Fig. 4's stages.
    """
    W, H = before.outline_m
    aligned = align_boundary(before, proxies)
    steps = [Step("optimized proxies", proxies), Step("boundary aligned", aligned)]
    new_parts: dict[int, tuple] = {}
    gaps_total = overlaps_total = 0
    after_gaps_parts: dict[int, tuple] = {}
    for s in range(before.program.storeys):
        idx = aligned.storey_rooms(s)
        rects = np.array([aligned.rooms[i].rect for i in idx], dtype=float)
        fixed = np.array([aligned.rooms[i].kind == "stair" for i in idx])
        xmap = _snap(np.concatenate([rects[:, 0], rects[:, 2]]),
                     (0.0, W, *rects[fixed][:, 0], *rects[fixed][:, 2]), snap_m)
        ymap = _snap(np.concatenate([rects[:, 1], rects[:, 3]]),
                     (0.0, H, *rects[fixed][:, 1], *rects[fixed][:, 3]), snap_m)
        rects = np.array([[xmap[r[0]], ymap[r[1]], xmap[r[2]], ymap[r[3]]] for r in rects])
        xs = grid_lines([0.0, W, *rects[:, 0], *rects[:, 2]])
        ys = grid_lines([0.0, H, *rects[:, 1], *rects[:, 3]])
        cx, cy = 0.5 * (xs[:-1] + xs[1:]), 0.5 * (ys[:-1] + ys[1:])
        area = np.outer(np.diff(xs), np.diff(ys))
        k = len(idx)
        cover = np.zeros((k, len(cx), len(cy)), dtype=bool)
        for a, r in enumerate(rects):
            cover[a] = np.outer((cx > r[0]) & (cx < r[2]), (cy > r[1]) & (cy < r[3]))
        centres = np.column_stack([0.5 * (rects[:, 0] + rects[:, 2]), 0.5 * (rects[:, 1] + rects[:, 3])])
        targets = np.array([aligned.rooms[i].target_m2 for i in idx])
        gaps_total += int(np.sum(cover.sum(0) == 0))
        overlaps_total += int(np.sum(cover.sum(0) > 1))
        for _ in range(4):
            _fill_gaps(cover, cx, cy, centres, fixed)
            after_gaps = cover.copy()
            _resolve_overlaps(cover, area, targets, fixed)
            if not _drop_stray_pieces(cover):
                break
        else:
            _fill_gaps(cover, cx, cy, centres, fixed)
            after_gaps = cover.copy()
            _resolve_overlaps(cover, area, targets, fixed)
        for a, i in enumerate(idx):
            after_gaps_parts[i] = cells_to_rects(after_gaps[a], xs, ys)
            new_parts[i] = cells_to_rects(cover[a], xs, ys)
    if any(not p for p in new_parts.values()):
        return RegenerationResult(before, tuple(steps), gaps_total, overlaps_total, "fallback")

    def with_parts(parts):
        return before.with_rooms(PlacedRoom(r.name, r.kind, r.storey, parts[i] or r.parts, r.target_m2)
                                 for i, r in enumerate(aligned.rooms))

    steps.append(Step("gaps merged", with_parts(after_gaps_parts)))
    final = with_parts(new_parts)
    steps.append(Step("overlaps merged", final))
    return RegenerationResult(final, tuple(steps), gaps_total, overlaps_total, "ok")


def _fill_gaps(cover: np.ndarray, cx, cy, centres, fixed) -> None:
    k, nx, ny = cover.shape
    while True:
        owned = cover.any(0)
        if owned.all():
            return
        changes = []
        for i, j in zip(*np.nonzero(~owned)):
            best = None
            for di, dj in ((-1, 0), (1, 0), (0, -1), (0, 1)):
                ni, nj = i + di, j + dj
                if not (0 <= ni < nx and 0 <= nj < ny) or not owned[ni, nj]:
                    continue
                for a in np.nonzero(cover[:, ni, nj])[0]:
                    if fixed[a]:
                        continue
                    close = abs(centres[a, 0] - cx[i]) if di else abs(centres[a, 1] - cy[j])
                    grows = corner_delta(cover[a], i, j, True) > 0
                    key = (grows, close, a)
                    if best is None or key < best[0]:
                        best = (key, a)
            if best is not None:
                changes.append((i, j, best[1]))
        if not changes:
            # a storey with no room at all cannot be filled; leave it (caller falls back)
            return
        for i, j, a in changes:
            cover[a, i, j] = True


def _resolve_overlaps(cover: np.ndarray, area: np.ndarray, targets: np.ndarray, fixed) -> None:
    count = cover.sum(0)
    cells = list(zip(*np.nonzero(count > 1)))
    cells.sort(key=lambda c: -area[c])
    room_area = np.tensordot(cover, area, axes=([1, 2], [0, 1]))
    for i, j in cells:
        cands = np.nonzero(cover[:, i, j])[0]
        if len(cands) < 2:
            continue
        best = None
        for a in cands:
            # the overlap is cut out of every covering room and merged into one (§5.3): a is
            # chosen if the merge adds no wall segments (corners) to a and brings a nearest
            # its target; the walls the other rooms gain by losing the cell break ties
            grows = -corner_delta(cover[a], i, j, False) > 0
            others = sum(corner_delta(cover[b], i, j, False) > 0 for b in cands if b != a)
            # how much further from its target a ends by keeping the cell (negative: nearer)
            worse = abs(room_area[a] - targets[a]) - abs(room_area[a] - area[i, j] - targets[a])
            only = all(cover[b].sum() > 1 for b in cands if b != a)
            key = (not fixed[a], not only, grows, worse, others, a)
            if best is None or key < best[0]:
                best = (key, a)
        keep = best[1]
        for b in cands:
            if b != keep:
                cover[b, i, j] = False
                room_area[b] -= area[i, j]


def _drop_stray_pieces(cover: np.ndarray) -> bool:
    """Keep each room's largest 4-connected piece; True if anything was dropped."""
    dropped = False
    for a in range(cover.shape[0]):
        lab, n = connected_components(cover[a])
        if n > 1:
            sizes = np.bincount(lab.ravel())[1:]
            keep = 1 + int(np.argmax(sizes))
            cover[a] &= lab == keep
            dropped = True
    return dropped
