"""Rooms trimmed to their area (lib.solvers.irregular.trim; issue 18 §5: mean area errors of
13-25 %, 44-45 % on the noise image, against a target of 15 % with topology error 0)."""
import itertools

import numpy as np
import pytest
import shapely
from scipy import ndimage

from lib.model import Program
from lib.solvers.irregular import Region, SegmentResult, load_image, segment_image, synthesize_raster
from lib.solvers.irregular.topology import shared_edge_m
from lib.solvers.irregular.trim import trimmed_mask
from lib.widgets.irregular_page import EXAMPLES, IMAGES


def seg_from_labels(labels, scale):
    k = int(labels.max()) + 1
    regs = tuple(Region(i, shapely.Polygon(), float((labels == i).sum()) * scale ** 2, int((labels == i).sum()),
                        (0.0, 0.0, 0.0)) for i in range(k))
    return SegmentResult(labels.astype(np.int32), regs, scale, "given", 0.0, np.zeros(labels.shape + (3,), np.uint8))


def hub_image():
    """A 6 x 7 m region (42 m²) touched by three 3 x 3 m rooms' regions, left, top and right,
    at 0.1 m a pixel: the only region that touches three others."""
    lab = np.full((100, 140), -1)
    lab[30:90, 35:105] = 0      # the hub's region
    lab[30:60, 5:35] = 1        # left
    lab[0:30, 55:85] = 2        # top
    lab[30:60, 105:135] = 3     # right
    return seg_from_labels(lab, 0.1)


def hub_program(hub_m2=9.0):
    return Program.from_dict({"schema": 1, "scale_m_per_px": 0.1, "door_m": [0.9, 2.1],
                              "rooms": [{"name": "Hub", "area_m2": hub_m2}, {"name": "L", "area_m2": 9},
                                        {"name": "T", "area_m2": 9}, {"name": "R", "area_m2": 9}],
                              "adjacency": [["Hub", "L"], ["Hub", "T"], ["Hub", "R"]]})


@pytest.mark.parametrize("hub_m2", [9.0, 16.0])
def test_a_hub_room_in_a_large_region_is_trimmed_to_its_area_and_keeps_its_doors(hub_m2):
    seg = hub_image()
    prog = hub_program(hub_m2)
    whole = synthesize_raster(seg, prog, seed=0, results=1, trim=False).best
    # without the trim the smallest unit touching all three is a split part of about 21 m²
    assert whole.rooms[0].area_m2 > 1.25 * hub_m2 and whole.rooms[0].trimmed_m2 == 0
    res = synthesize_raster(seg, prog, seed=0, results=1)
    assert res.status == "ok"
    lay = res.best
    hub = lay.rooms[0]
    assert hub.area_m2 == pytest.approx(hub_m2, rel=0.05) and hub.polygon.area == pytest.approx(hub.area_m2)
    assert hub.trimmed_m2 > 0.2 * hub.area_m2          # the rest of its unit is left unlabelled
    assert hub.polygon.geom_type == "Polygon" and hub.polygon.is_valid
    region = shapely.box(3.5, 1.0, 10.5, 7.0)          # the hub's region in metres (y up)
    assert hub.polygon.difference(region).area < 0.02 * hub.area_m2
    # every required connection still a door wide on the returned outlines, recounted here
    by = {r.name: r.polygon for r in lay.rooms}
    for a, b in prog.adjacency:
        assert shared_edge_m(by[a], by[b], tol_m=0.2) >= 0.9, (a, b)
    assert lay.topology_error == 0
    assert lay.geometric_cost == pytest.approx(sum(r.cost for r in lay.rooms))


def test_trimmed_mask_is_one_piece_of_the_wished_size_holding_every_contact():
    rng = np.random.default_rng(4)
    for _ in range(20):
        m = np.zeros((60, 80), bool)
        for _ in range(4):   # a blobby region
            r, c, rr, rc = rng.integers(10, 50), rng.integers(10, 70), rng.integers(6, 14), rng.integers(6, 14)
            m[max(0, r - rr):r + rr, max(0, c - rc):c + rc] = True
        m = ndimage.binary_fill_holes(m)
        lab, n = ndimage.label(m)
        m = lab == 1 + int(np.argmax(np.bincount(lab.ravel())[1:]))
        edge = m & ~ndimage.binary_erosion(m)
        er, ec = np.nonzero(edge)
        keep = []
        for k in rng.choice(len(er), size=3, replace=False):
            z = np.zeros_like(m)
            z[max(0, er[k] - 3):er[k] + 4, max(0, ec[k] - 3):ec[k] + 4] = True
            keep.append(z & edge)
        want = int(0.5 * m.sum())
        t = trimmed_mask(m, keep, want, 5)
        assert t is not None and not (t & ~m).any()
        assert t.sum() >= want and (t.sum() == want or t.sum() < 0.8 * m.sum())   # the skeleton may need more
        assert ndimage.label(t, structure=np.ones((3, 3)))[1] == 1            # one piece (8-connected)
        assert all((t & k).any() for k in keep)                                # touching every contact


SHIPPED = [(img, prog) for img in ("01_grid", "02_blobs", "03_mondrian", "04_noise")
           for prog in ("01_program_I", "02_program_II")] + [("05_sketch", "07_program_sketch")]


@pytest.mark.parametrize("image,program", SHIPPED)
def test_shipped_images_give_areas_within_15_percent_and_every_connection(image, program):
    """Issue 18 §5: the best of four layouts, at 2.5 regions a room (the paper: 2-3) as the tab
    and the benchmark segment them."""
    prog = Program.from_json((EXAMPLES / f"{program}.json").read_text())
    seg = segment_image(load_image(IMAGES / f"{image}.png"), regions=int(round(2.5 * len(prog.rooms))), program=prog)
    res = synthesize_raster(seg, prog, seed=0)
    assert res.status == "ok"
    lay = res.best
    assert lay.topology_error == 0 and not lay.missing
    errors = [abs(r.area_m2 - r.desired_area_m2) / r.desired_area_m2 for r in lay.rooms]   # recounted
    assert np.mean(errors) <= 0.15, [f"{r.name} {r.area_m2:.1f}/{r.desired_area_m2:g}" for r in lay.rooms]
    for p, q in itertools.combinations([r.polygon for r in lay.rooms], 2):
        assert p.intersection(q).area < 0.05 * min(p.area, q.area)     # rooms do not overlap
