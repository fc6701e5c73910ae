"""A result agrees with its own polygons (Hua 2016 §2.2.2): six abutting colour tiles give six
rectangles, and the topology a layout reports is the one its returned outlines show."""
import numpy as np
import pytest
from shapely.geometry import box

from lib.model import Program
from lib.solvers.irregular import build_units, segment_image, synthesize_raster

SCALE = 0.05
TILE, MARGIN = 60, 20


def six_tiles():
    """3 x 2 abutting flat tiles, no lines, on a white margin (drawn here, independent of the library)."""
    colours = [(200, 60, 60), (60, 160, 60), (60, 80, 200), (220, 200, 60), (160, 60, 180), (60, 190, 190)]
    img = np.full((2 * TILE + 2 * MARGIN, 3 * TILE + 2 * MARGIN, 3), 255, np.uint8)
    rects = []
    H = img.shape[0]
    for r in range(2):
        for c in range(3):
            y0, x0 = MARGIN + r * TILE, MARGIN + c * TILE
            img[y0:y0 + TILE, x0:x0 + TILE] = colours[3 * r + c]
            # metres, origin at the bottom-left pixel, y up
            rects.append(box(x0 * SCALE, (H - y0 - TILE) * SCALE, (x0 + TILE) * SCALE, (H - y0) * SCALE))
    return img, rects


def shared_edge(p, q, eps=2 * SCALE):
    """Independent measure for axis-parallel outlines: the long side of the strip where the two
    outlines come within eps of each other (a corner touch gives a strip about eps long)."""
    band = p.buffer(eps, join_style="mitre").intersection(q.buffer(eps, join_style="mitre"))
    if band.is_empty:
        return 0.0
    x0, y0, x1, y1 = band.bounds
    return max(x1 - x0, y1 - y0) - 2 * eps


@pytest.mark.parametrize("method", ["srm", "graph"])
def test_six_tiles_give_six_rectangles(method):
    img, rects = six_tiles()
    seg = segment_image(img, regions=12, scale_m_per_px=SCALE, method=method)
    assert len(seg.regions) == 6
    for rect in rects:
        reg = max(seg.regions, key=lambda r: r.polygon.intersection(rect).area)
        # within a pixel or two of the tile: no tendrils along the other tiles' edges
        assert reg.polygon.symmetric_difference(rect).area < 2 * SCALE * rect.length
        assert reg.polygon.hausdorff_distance(rect) < 2.5 * SCALE
        assert reg.area_m2 == pytest.approx(rect.area, rel=0.01)


@pytest.mark.parametrize("method", ["srm", "graph"])
def test_four_cycle_topology_is_what_the_returned_polygons_show(method):
    """A 4-cycle A-B-C-D on the tiles: each reported connection is a shared edge of the returned
    outlines at least a door wide, never a corner touch, and the reported topology error and
    contacts are recounted from the outlines."""
    img, _ = six_tiles()
    seg = segment_image(img, regions=12, scale_m_per_px=SCALE, method=method)
    prog = Program.from_dict({"schema": 1, "type": "program", "scale_m_per_px": SCALE,
                              "rooms": [{"name": n, "area_m2": 9.0} for n in "ABCD"],
                              "adjacency": [["A", "B"], ["B", "C"], ["C", "D"], ["D", "A"]]})
    res = synthesize_raster(seg, prog, seed=0, results=4)
    assert res.status == "ok" and res.layouts
    door = prog.door_m[0]
    for lay in res.layouts:
        poly = {r.name: r.polygon for r in lay.rooms}
        lengths = {(a, b): shared_edge(poly[a], poly[b]) for a, b in prog.adjacency}
        assert lay.topology_error == sum(1 for v in lengths.values() if v < door) == 0
        # a whole tile edge, less the corners the smoothing rounds
        assert all(3.0 - 6 * SCALE < v <= 3.0 + SCALE for v in lengths.values())
        for a, b, length in lay.contacts:
            assert length == pytest.approx(lengths[(a, b)], abs=3 * SCALE)
        for r in lay.rooms:
            assert r.area_m2 == pytest.approx(r.polygon.area)
            assert r.area_error == pytest.approx((r.polygon.area - 9.0) / 9.0)


def test_diagonal_tiles_are_not_adjacent_and_edge_neighbours_are():
    """On the units the annealing uses: whole tiles that meet at a corner point are not
    adjacent, tiles sharing an edge are, exactly as their returned outlines show."""
    img, rects = six_tiles()
    seg = segment_image(img, regions=12, scale_m_per_px=SCALE)
    units = build_units(seg)
    adj = units.adjacency(0.9)
    whole = {}
    for u in np.nonzero(units.split < 0)[0].tolist():
        c = units.polygon(u).centroid
        whole[next(k for k, r in enumerate(rects) if r.contains(c))] = u
    assert sorted(whole) == list(range(6))
    for i in range(6):
        for j in range(i + 1, 6):
            ri, ci, rj, cj = i // 3, i % 3, j // 3, j % 3
            edge = abs(ri - rj) + abs(ci - cj) == 1
            pi, pj = units.polygon(whole[i]), units.polygon(whole[j])
            assert bool(adj[whole[i], whole[j]]) == edge == (shared_edge(pi, pj) >= 0.9), (i, j)


def test_areas_and_coordinates_follow_the_programs_scale():
    """Areas scale with Program.scale_m_per_px squared; outlines are in metres from the image's
    bottom-left pixel, y up (the bottom-left tile starts at the margin)."""
    img, rects = six_tiles()
    seg = segment_image(img, regions=12, program=Program.from_dict(
        {"schema": 1, "type": "program", "rooms": [{"name": "A", "area_m2": 9}], "scale_m_per_px": 0.1}))
    assert sorted(round(r.area_m2, 3) for r in seg.regions) == [36.0] * 6
    bottom_left = min(seg.regions, key=lambda r: (r.polygon.bounds[1], r.polygon.bounds[0]))
    assert bottom_left.polygon.bounds == pytest.approx((MARGIN * 0.1, MARGIN * 0.1, (MARGIN + TILE) * 0.1,
                                                        (MARGIN + TILE) * 0.1), abs=0.1)
    # synthesis reads the scale from the program it is given, not from the segmentation
    seg05 = segment_image(img, regions=12, scale_m_per_px=SCALE)
    prog = Program.from_dict({"schema": 1, "type": "program", "scale_m_per_px": 0.1,
                              "rooms": [{"name": "A", "area_m2": 36.0}, {"name": "B", "area_m2": 36.0}],
                              "adjacency": [["A", "B"]]})
    res = synthesize_raster(seg05, prog, seed=0, results=1, iterations=300)
    assert res.status == "ok"
    assert [round(r.area_m2) for r in res.best.rooms] == [36, 36]
    # a whole 6 m tile edge, less the corners Fig. 9's smoothing rounds (about 2 px at each end)
    assert all(6.0 - 6 * 0.1 < c[2] <= 6.05 for c in res.best.contacts)
