"""lib/views/scene3d.py: the 3D view's meshes checked against volumes, counts and bounds computed
independently (scipy's convex hulls, shapely's unions, the openings' own sizes)."""
import pathlib

import numpy as np
import pytest
from scipy.spatial import ConvexHull
from shapely.geometry import box as sbox
from shapely.ops import unary_union

from lib.model import Building, Level, Materials, Opening, Room, load_document
from lib.solvers.masonry.generators import box_block
from lib.solvers.masonry.gradient import analyze_and_gradient
from lib.model import Assembly
from lib.views import plan, plan_scene as pv
from lib.views import scene3d as s3
from lib.views.masonry import (BLOCK_COLOUR, COMPRESSION_COLOUR, CONSTRAINT_COLOURS, SUPPORT_COLOUR,
                               TENSION_COLOUR)

ROOT = pathlib.Path(__file__).resolve().parents[2]
T = 0.25


def _doc(path):
    return load_document((ROOT / path).read_text())


@pytest.fixture(scope="module")
def torus():
    return _doc("examples/assemblies/10_half_torus_576.json")


# -- Masonry ---------------------------------------------------------------------------------------
def test_torus_is_one_mesh_with_a_fan_per_face_and_a_part_per_block(torus):
    m = s3.assembly_mesh(torus)
    assert len(m.parts) == len(torus.blocks) == 577          # 576 voussoirs and the ground
    assert m.n_triangles == sum(len(f) - 2 for b in torus.blocks for f in b.faces)
    # every block here is a hexahedron: 6 quadrilaterals, 12 triangles
    per_block = np.bincount(m.owner, minlength=len(m.parts))
    assert set(per_block.tolist()) == {12}
    assert m.vertices.dtype == np.float32 and m.indices.dtype == np.uint32 and m.colours.dtype == np.uint32
    assert len(m.vertices) == sum(len(b.vertices) for b in torus.blocks)


def test_torus_mesh_encloses_each_block_volume_and_has_its_bounds(torus):
    m = s3.assembly_mesh(torus)
    for k in (0, 1, 200, 576):
        hull = ConvexHull(np.array(torus.blocks[k].vertices))
        # divergence theorem on the outward triangles == the convex block's own volume
        assert m.volume_m3(k) == pytest.approx(hull.volume, rel=1e-5)
    total = sum(ConvexHull(np.array(b.vertices)).volume for b in torus.blocks)
    assert m.volume_m3() == pytest.approx(total, rel=1e-5)
    pts = np.concatenate([np.array(b.vertices) for b in torus.blocks])
    lo, hi = m.bounds()
    assert lo == pytest.approx(tuple(pts.min(0)), abs=1e-5) and hi == pytest.approx(tuple(pts.max(0)), abs=1e-5)


def test_a_click_on_a_triangle_names_its_block(torus):
    m = s3.assembly_mesh(torus)
    first = int(np.nonzero(m.owner == 300)[0][0])
    assert m.part_of_triangle(first).id == torus.blocks[300].id
    assert m.part_of_triangle(m.n_triangles) is None


def test_block_colours_are_the_2d_views_and_change_without_the_geometry(torus):
    cons = frozenset({(torus.blocks[5].id, "fix"), (torus.blocks[7].id, "volume")})
    cols = s3.block_colours(torus, cons)
    assert cols[0] == s3.rgb_int(SUPPORT_COLOUR) and cols[1] == s3.rgb_int(BLOCK_COLOUR)
    assert cols[5] == s3.rgb_int(CONSTRAINT_COLOURS["fix"]) and cols[7] == s3.rgb_int(CONSTRAINT_COLOURS["volume"])
    m = s3.assembly_mesh(torus)
    m2 = m.with_colours(cols)
    assert m2.vertices is m.vertices and m2.indices is m.indices
    assert (m2.colours[m.vertex_owner == 5] == s3.rgb_int(CONSTRAINT_COLOURS["fix"])).all()
    assert (s3.part_colours(m2) == cols).all()
    sel = s3.block_colours(torus, cons, selection=torus.blocks[9].id)
    assert sel[9] != cols[9] and (np.delete(sel, 9) == np.delete(cols, 9)).all()
    with pytest.raises(ValueError, match="577 colours"):
        m.with_colours(cols[:10])


def test_a_box_blocks_outline_is_its_twelve_edges():
    a = Assembly((box_block("g", (-2, -2, -1), (4, 4, 1), support=True), box_block("c", (0, 0, 0), (1, 2, 3))))
    m = s3.assembly_mesh(a)
    pts = s3.part_edges(m, "c")
    assert len(pts) == 24
    lengths = sorted(np.round(np.linalg.norm(pts[1::2] - pts[0::2], axis=1), 6).tolist())
    assert lengths == [1.0] * 4 + [2.0] * 4 + [3.0] * 4
    assert len(s3.block_edges(a, ["c"])) == 24


def _stack(offset):
    """A cube on the ground and a cube on it, pushed ``offset`` m sideways (over 0.5 m it falls)."""
    return Assembly((box_block("ground", (-3, -3, -1), (6, 6, 1), support=True),
                     box_block("a", (0, 0, 0), (1, 1, 1)), box_block("b", (offset, 0, 1), (1, 1, 1))))


def test_overlays_of_a_standing_stack_are_green_interfaces_and_one_arrow_each():
    a = _stack(0.2)
    res, grad = analyze_and_gradient(a)
    assert res.feasible
    ov = s3.assembly_overlays(a, res, grad, selection="b")
    n_if = len(res.interfaces)
    # each interface drawn on both sides: 2 (k - 2) triangles
    assert ov.interfaces.n_triangles == sum(2 * (len(i.points) - 2) for i in res.interfaces)
    assert set(np.unique(ov.interfaces.colours).tolist()) == {s3.rgb_int(COMPRESSION_COLOUR)}
    forces = [x for x in ov.arrows if x.name == "forces"][0]
    assert len(forces.origins) == n_if
    assert not [x for x in ov.arrows if x.name == "gradient"]      # it stands: no gradient drawn
    # the largest resultant is a quarter of the model's radius long, as in 2D
    _, radius = s3.model_radius(a)
    assert np.linalg.norm(forces.vectors, axis=1).max() == pytest.approx(0.25 * radius, rel=1e-5)
    (sel,) = ov.lines
    assert sel.name == "selection" and sel.n_segments == 12


def test_overlays_of_a_falling_stack_show_tension_and_the_gradient():
    a = _stack(0.8)
    res, grad = analyze_and_gradient(a)
    assert not res.feasible
    ov = s3.assembly_overlays(a, res, grad)
    assert s3.rgb_int(TENSION_COLOUR) in set(np.unique(ov.interfaces.colours).tolist())
    g = [x for x in ov.arrows if x.name == "gradient"]
    assert g and np.linalg.norm(g[0].vectors, axis=1).max() == pytest.approx(0.15 * s3.model_radius(a)[1], rel=1e-5)
    none = s3.assembly_overlays(a, res, grad, show_forces=False, show_gradient=False)
    assert none.interfaces is None and none.arrows == ()


# -- Structure -------------------------------------------------------------------------------------
def _box_house(door=(2.0, 0.9, 2.1), window=(6.0, 1.2, 1.2, 0.9), rooms=(), height=3.0, levels=1):
    ops = [Opening("D1", "door", "boundary", "south", door[0], door[1], door[2], 0.0),
           Opening("W1", "window", "boundary", "north", window[0], window[1], window[2], window[3])]
    lv = [Level(f"L{k}", height, (0.0, 0.0, 10.0, 8.0), rooms=tuple(rooms), openings=tuple(ops) if k == 0 else ())
          for k in range(levels)]
    return Building(tuple(lv), Materials(wall_thickness_m=T))


def test_a_box_houses_walls_are_its_perimeter_times_thickness_less_the_openings():
    b = _box_house()
    sc = s3.building_scene(b)
    walls = [k for k, p in enumerate(sc.solid.parts) if p.kind == "wall"]
    assert len(walls) == len(sc.solid.parts)                 # no columns or beams in this document
    perimeter = 2 * (10 + 8)
    openings = 0.9 * 2.1 + 1.2 * 1.2
    assert sc.solid.volume_m3() == pytest.approx(T * (perimeter * 3.0 - openings), rel=1e-6)
    lo, hi = sc.solid.bounds()
    assert lo == pytest.approx((-T / 2, -T / 2, 0.0)) and hi == pytest.approx((10 + T / 2, 8 + T / 2, 3.0))
    # the slab: the envelope, 0.2 m thick, under the storey's top
    assert sc.slabs.volume_m3() == pytest.approx(10 * 8 * s3.SLAB_THICKNESS_M, rel=1e-6)
    assert {p.id for p in sc.solid.parts} == {"boundary"}
    assert {p.side for p in sc.solid.parts} == {"south", "north", "east", "west"}


def test_a_door_leaves_only_its_lintel_and_a_window_its_sill_and_lintel():
    b = _box_house()
    pieces = [p for p in s3.wall_pieces(b.levels[0], T) if p.axis == "x"]
    south = next(p for p in pieces if p.at == 0.0)
    north = next(p for p in pieces if p.at == 8.0)
    spans = s3._opening_spans(b.levels[0])
    door = [bx for bx in s3.wall_boxes(south, T, 0.0, 3.0, spans) if bx[0] >= 2.0 - 1e-9 and bx[3] <= 2.9 + 1e-9]
    assert [(bx[2], bx[5]) for bx in door] == [pytest.approx((2.1, 3.0))]
    win = [bx for bx in s3.wall_boxes(north, T, 0.0, 3.0, spans) if bx[0] >= 6.0 - 1e-9 and bx[3] <= 7.2 + 1e-9]
    assert sorted((round(bx[2], 6), round(bx[5], 6)) for bx in win) == [(0.0, 0.9), (2.1, 3.0)]


@pytest.mark.parametrize("path", ["examples/buildings/01_house_one_storey.json",
                                  "examples/buildings/03_block_four_storey.json",
                                  "examples/buildings/14_building_D.json"])
def test_wall_pieces_tile_the_walls_footprint_without_overlap(path):
    """Σ piece length × t equals the area of the union of every wall line thickened by t (shapely),
    corners, T junctions and crossings included: no square is counted twice or left out."""
    b = _doc(path)
    for lv in b.levels:
        hor, ver = s3.wall_lines(lv)
        shapes = [sbox(a - T / 2, y - T / 2, c + T / 2, y + T / 2) for y, sp in hor.items() for a, c in sp]
        shapes += [sbox(x - T / 2, a - T / 2, x + T / 2, c + T / 2) for x, sp in ver.items() for a, c in sp]
        pieces = s3.wall_pieces(lv, T)
        assert sum((p.hi - p.lo) * T for p in pieces) == pytest.approx(unary_union(shapes).area, rel=1e-9)
        boxes = [sbox(*(p.lo, p.at - T / 2, p.hi, p.at + T / 2) if p.axis == "x" else
                      (p.at - T / 2, p.lo, p.at + T / 2, p.hi)) for p in pieces]
        assert sum(x.area for x in boxes) == pytest.approx(unary_union(boxes).area, rel=1e-9)


def test_storeys_stack_at_their_heights_and_the_envelope_bounds_the_model():
    b = _doc("examples/buildings/03_block_four_storey.json")
    sc = s3.building_scene(b)
    assert list(sc.bases_m) == pytest.approx(np.cumsum([0] + [lv.height_m for lv in b.levels[:-1]]).tolist())
    lo, hi = sc.solid.bounds()
    x0, y0, x1, y1 = plan.scene_bounds(b, margin_m=0.0)
    assert lo == pytest.approx((x0 - T / 2, y0 - T / 2, 0.0), abs=1e-5)
    assert hi == pytest.approx((x1 + T / 2, y1 + T / 2, sum(lv.height_m for lv in b.levels)), abs=1e-5)
    levels = {p.level for p in sc.solid.parts}
    assert levels == set(range(len(b.levels)))


def test_the_building_is_coloured_as_the_plan_colours_its_grid():
    from lib.solvers.structural import check_building
    b = _doc("examples/buildings/15_weak_walls.json")
    result = pv.PlanResult(check=check_building(b))
    sc = s3.building_scene(b, result, "utilisation")
    cols = s3.part_colours(sc.solid)
    checked = 0
    for k, lv in enumerate(b.levels):
        grid, a = pv.shown_grid(result, pv.PlanView(level=k))
        for p, c in zip(sc.solid.parts, cols):
            if p.level != k or p.grid is None:
                continue
            kind, i = p.grid
            ok = (a.beam_feasible if kind == "beam" else a.column_feasible)[i]
            load = (a.beam_load_kN if kind == "beam" else a.column_load_kN)[i]
            cap = (a.beam_capacity_kN if kind == "beam" else a.column_capacity_kN)[i]
            want = pv.FAIL if not ok else pv.utilisation_colour(load / cap if cap else 0.0)
            assert c == s3.rgb_int(want)
            checked += 1
    assert checked > 10
    assert any(c == s3.rgb_int(pv.FAIL) for c in cols)       # the weak walls show red, as on the plan
    # kinds: real columns purple, wall beams orange, as the plan's legend
    kinds = s3.part_colours(s3.building_scene(b, result, "kinds").solid)
    parts = s3.building_scene(b, result, "kinds").solid.parts
    assert any(p.kind == "wall" and c == s3.rgb_int(pv.GRID_WALL) for p, c in zip(parts, kinds))


def test_columns_and_beams_of_the_document_are_drawn_without_a_result():
    from lib.model import Beam, Column
    b = _box_house()
    b = b.with_element(0, "columns", Column("C1", 5.0, 4.0)).with_element(0, "beams", Beam("B1", 0.0, 4.0, 10.0, 4.0))
    sc = s3.building_scene(b)
    col = next(k for k, p in enumerate(sc.solid.parts) if p.id == "C1")
    beam = next(k for k, p in enumerate(sc.solid.parts) if p.id == "B1")
    assert sc.solid.volume_m3(col) == pytest.approx(s3.REAL_COLUMN_SIDE_M ** 2 * 3.0, rel=1e-5)
    assert sc.solid.volume_m3(beam) == pytest.approx(10.0 * s3.BEAM_WIDTH_M * s3.BEAM_DEPTH_M, rel=1e-5)
    assert s3.part_colours(sc.solid)[col] == s3.rgb_int(pv.REAL_COL)
