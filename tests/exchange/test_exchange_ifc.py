"""IFC4 models read back with IfcOpenShell: structure, counts, names, elevations, dimensions, validity."""
import numpy as np
import pytest

from lib.exchange import export
from lib.exchange.geometry import level_elevations_m
from lib.exchange.ifc import validation_errors

from .conftest import BUILDINGS, ROOT, box_building, load_building, read_ifc


@pytest.fixture(scope="module")
def models():
    out = {}
    for path in BUILDINGS:
        b = load_building(path)
        out[path.stem] = (b, export(b, "ifc"))
    return out


def qto(element, name):
    import ifcopenshell.util.element
    return ifcopenshell.util.element.get_psets(element, qtos_only=True)[name]


def bounds(element):
    """World-coordinate bounding box of an element's body, by IfcOpenShell's geometry kernel."""
    import ifcopenshell.geom
    settings = ifcopenshell.geom.settings()
    settings.set("use-world-coords", True)
    shape = ifcopenshell.geom.create_shape(settings, element)
    v = np.array(shape.geometry.verts).reshape(-1, 3)
    return v.min(axis=0), v.max(axis=0)


def storey_of(element):
    for rel in getattr(element, "ContainedInStructure", None) or ():
        return rel.RelatingStructure
    for rel in element.Decomposes or ():   # spaces are parts of their storey
        return rel.RelatingObject
    return None


def test_box_has_four_walls_of_its_thickness_and_height():
    """The 8 × 5 m box at 0.25 m, 3 m high: four walls, 0.25 m wide and 3 m high; the
    kernel's solids span 8 × 5 × 3 m together, and the walls' volume is 6.25 m² × 3 m."""
    f = read_ifc(export(box_building(), "ifc"))
    walls = f.by_type("IfcWall")
    assert len(walls) == 4
    lo = np.min([bounds(w)[0] for w in walls], axis=0)
    hi = np.max([bounds(w)[1] for w in walls], axis=0)
    assert lo == pytest.approx([0, 0, 0], abs=1e-6) and hi == pytest.approx([8, 5, 3], abs=1e-6)
    for w in walls:
        q = qto(w, "Qto_WallBaseQuantities")
        assert q["Width"] == pytest.approx(0.25) and q["Height"] == pytest.approx(3.0)
        (x0, y0, _), (x1, y1, _) = bounds(w)
        assert min(x1 - x0, y1 - y0) == pytest.approx(0.25, abs=1e-6)
        assert max(x1 - x0, y1 - y0) == pytest.approx(q["Length"], abs=1e-6)
    assert sorted(round(qto(w, "Qto_WallBaseQuantities")["Length"], 6) for w in walls) == [4.5, 4.5, 8.0, 8.0]
    usages = [a.RelatingMaterial for w in walls for a in w.HasAssociations if a.is_a("IfcRelAssociatesMaterial")]
    assert len(usages) == 4
    for u in usages:   # a layer of the wall thickness straddling each wall's axis
        assert u.is_a("IfcMaterialLayerSetUsage") and u.LayerSetDirection == "AXIS2"
        assert u.ForLayerSet.MaterialLayers[0].LayerThickness == pytest.approx(0.25)
        assert u.OffsetFromReferenceLine == pytest.approx(-0.125)
    for w in walls:
        axis = next(r for r in w.Representation.Representations if r.RepresentationIdentifier == "Axis")
        (a,), (b,) = [p.Coordinates[:1] for p in axis.Items[0].Points]
        assert b - a == pytest.approx(qto(w, "Qto_WallBaseQuantities")["Length"])
    assert validation_errors(export(box_building(), "ifc")) == []


def test_one_storey_house_walls_by_hand():
    """House 01: the envelope's 8 edges (a 12 × 9 m box with a 4 × 1.2 m projection on the
    north; the north wall is split in two by it) and 4 interior walls = 12 walls."""
    b = load_building(ROOT / "examples" / "buildings" / "01_house_one_storey.json")
    f = read_ifc(export(b, "ifc"))
    walls = f.by_type("IfcWall")
    assert len(walls) == 12
    import ifcopenshell.util.element as ue
    external = [w for w in walls if ue.get_psets(w)["Pset_WallCommon"]["IsExternal"]]
    assert len(external) == 8


@pytest.mark.parametrize("path", BUILDINGS, ids=lambda p: p.stem)
def test_counts_names_and_elevations_read_back(models, path):
    b, data = models[path.stem]
    f = read_ifc(data)
    assert f.schema == "IFC4"
    assert len(f.by_type("IfcProject")) == len(f.by_type("IfcSite")) == len(f.by_type("IfcBuilding")) == 1
    storeys = f.by_type("IfcBuildingStorey")
    assert [s.Name for s in storeys] == [lv.id for lv in b.levels]
    assert [s.Elevation for s in storeys] == pytest.approx(level_elevations_m(b), abs=1e-9)
    by_storey = {s.Name: s for s in storeys}
    for s, lv in zip(storeys, b.levels):  # the storey's placement is at its elevation too
        assert s.ObjectPlacement.RelativePlacement.Location.Coordinates[2] == pytest.approx(s.Elevation)
        assert qto(s, "Qto_BuildingStoreyBaseQuantities")["GrossHeight"] == pytest.approx(lv.height_m)
        assert s.Decomposes[0].RelatingObject.is_a("IfcBuilding")
    spaces = f.by_type("IfcSpace")
    assert len(spaces) == sum(len(lv.rooms) for lv in b.levels)
    for lv in b.levels:
        mine = {s.Name: s for s in spaces if storey_of(s) == by_storey[lv.id]}
        assert set(mine) == {r.id for r in lv.rooms}
        for r in lv.rooms:
            x0, y0, x1, y1 = r.rect
            assert mine[r.id].LongName == (r.name or r.id)
            assert qto(mine[r.id], "Qto_SpaceBaseQuantities")["GrossFloorArea"] == pytest.approx((x1 - x0) * (y1 - y0), abs=1e-6)
        kinds = {"door": "IfcDoor", "window": "IfcWindow"}
        for kind, cls in kinds.items():
            elements = {e.Name: e for e in f.by_type(cls) if storey_of(e) == by_storey[lv.id]}
            ops = {op.id: op for op in lv.openings if op.kind == kind}
            assert set(elements) == set(ops)
            for name, e in elements.items():
                assert e.OverallWidth == pytest.approx(ops[name].width_m)
                assert e.OverallHeight == pytest.approx(ops[name].height_m)
                opening = e.FillsVoids[0].RelatingOpeningElement        # filled opening …
                wall = opening.VoidsElements[0].RelatingBuildingElement   # … voiding a wall
                assert wall.is_a("IfcWall") and storey_of(wall) == by_storey[lv.id]
        walls = [w for w in f.by_type("IfcWall") if storey_of(w) == by_storey[lv.id]]
        assert walls
        for w in walls:
            q = qto(w, "Qto_WallBaseQuantities")
            assert q["Width"] == pytest.approx(b.materials.wall_thickness_m)
            assert q["Height"] == pytest.approx(lv.height_m)
        slabs = [s for s in f.by_type("IfcSlab") if storey_of(s) == by_storey[lv.id]]
        roof = ["ROOF"] if lv is b.levels[-1] else []
        assert sorted(s.PredefinedType for s in slabs) == sorted(
            ["BASESLAB" if lv is b.levels[0] else "FLOOR"] + roof)
        assert len([s for s in f.by_type("IfcStair") if storey_of(s) == by_storey[lv.id]]) == len(lv.stairs)


@pytest.mark.parametrize("path", BUILDINGS, ids=lambda p: p.stem)
def test_validate_passes(models, path):
    assert validation_errors(models[path.stem][1]) == []


def test_validate_with_express_rules_passes(models):
    """The full check (schema where-rules too) on the two-storey house, stairs and void included."""
    assert validation_errors(models["02_house_two_storey"][1], express_rules=True) == []


def test_geometry_of_doors_stairs_and_storeys(models):
    """The kernel puts each element where the plan has it: a door from its offset and sill,
    the stair inside its rectangle from the floor of its storey, the upper floor's slab
    0.2 m thick under its elevation of 2.9 m."""
    b, data = models["02_house_two_storey"]
    f = read_ifc(data)
    door = next(d for d in f.by_type("IfcDoor") if d.Name == "GD1")       # south side, offset 8 m, 1 m wide
    lo, hi = bounds(door)
    assert (lo[0], hi[0], lo[2], hi[2]) == pytest.approx((8.0, 9.0, 0.0, 2.1), abs=1e-6)
    stair = f.by_type("IfcStair")[0]
    lo, hi = bounds(stair)
    x0, y0, x1, y1 = b.levels[0].stairs[0].rect
    assert (lo[0], lo[1], hi[0], hi[1]) == pytest.approx((x0, y0, x1, y1), abs=1e-6)
    assert lo[2] == pytest.approx(0.0, abs=1e-6) and hi[2] < b.levels[0].height_m
    upper = next(s for s in f.by_type("IfcSlab") if s.Name == "L1 floor")
    lo, hi = bounds(upper)
    assert (lo[2], hi[2]) == pytest.approx((2.7, 2.9), abs=1e-6)
    roof = next(s for s in f.by_type("IfcSlab") if s.PredefinedType == "ROOF")
    lo, hi = bounds(roof)       # on the upper walls: 2.9 + 2.8 m, 0.2 m thick
    top = sum(lv.height_m for lv in b.levels)
    assert (lo[2], hi[2]) == pytest.approx((top, top + 0.2), abs=1e-6)


def _grid_members(building):
    """Real columns and beams of every level's grid, by the structural check itself (the members the
    plan and the DXF show): {level id: ([(x, y)], [(x0, y0, x1, y1, origin)])}."""
    from lib.solvers.structural.analysis import check_building
    out = {}
    for lv, lr in zip(building.levels, check_building(building, fix=False).levels):
        out[lv.id] = ([(c.x, c.y) for c in lr.grid.columns if not c.is_wall],
                      [(b.x0, b.y0, b.x1, b.y1, b.origin) for b in lr.grid.beams if b.kind == "real"])
    return out


def _members_read_back(f):
    """{storey name: ([column centre], [beam plan extent (x0, y0, x1, y1), z range])} from the IFC's geometry."""
    out = {}
    for e in f.by_type("IfcColumn") + f.by_type("IfcBeam"):
        lo, hi = bounds(e)
        cols, beams = out.setdefault(storey_of(e).Name, ([], []))
        if e.is_a("IfcColumn"):
            cols.append((e, (lo + hi)[:2] / 2, (lo[2], hi[2])))
        else:
            beams.append((e, (lo, hi)))
    return out


def _beam_axis(lo, hi, t):
    """The centre line (x0, y0, x1, y1) of a beam box of width t."""
    if hi[0] - lo[0] >= hi[1] - lo[1]:
        y = (lo[1] + hi[1]) / 2
        assert hi[1] - lo[1] == pytest.approx(t, abs=1e-6)
        return (lo[0], y, hi[0], y)
    x = (lo[0] + hi[0]) / 2
    assert hi[0] - lo[0] == pytest.approx(t, abs=1e-6)
    return (x, lo[1], x, hi[1])


@pytest.mark.parametrize("stem", ["02_house_two_storey", "03_block_four_storey", "14_building_D"])
def test_every_real_member_of_the_grid_is_an_ifc_member(models, stem):
    """The two-storey house's ground floor holds 2 real columns (under its stair's void) and real
    beams around the void and over its openings: the IFC had 0 IfcColumn and 0 IfcBeam. Every real
    column and beam of every level's grid is now an IFC member at its place, on its storey."""
    b, data = models[stem]
    f = read_ifc(data)
    assert validation_errors(data) == []
    grid = _grid_members(b)
    back = _members_read_back(f)
    z = level_elevations_m(b)
    t = b.materials.wall_thickness_m
    assert len(f.by_type("IfcColumn")) == sum(len(c) for c, _ in grid.values()) >= 2
    assert len(f.by_type("IfcBeam")) == sum(len(bm) for _, bm in grid.values()) >= 10
    for k, lv in enumerate(b.levels):
        cols, beams = grid[lv.id]
        got_cols, got_beams = back.get(lv.id, ([], []))
        assert sorted((round(x, 6), round(y, 6)) for _, (x, y), _ in got_cols) == \
            sorted((round(x, 6), round(y, 6)) for x, y in cols)
        for _, _, (z0, z1) in got_cols:
            assert (z0, z1) == pytest.approx((z[k], z[k] + lv.height_m), abs=1e-6)
        axes = sorted(tuple(round(v, 6) for v in _beam_axis(lo, hi, t)) for _, (lo, hi) in got_beams)
        assert axes == sorted(tuple(round(v, 6) for v in (min(x0, x1), min(y0, y1), max(x0, x1), max(y0, y1)))
                              for x0, y0, x1, y1, _ in beams)
        for e, (lo, hi) in got_beams:
            assert hi[2] <= z[k] + lv.height_m + 1e-6 and hi[2] - lo[2] == pytest.approx(0.4, abs=1e-6) \
                or e.PredefinedType == "LINTEL"
            if e.PredefinedType != "LINTEL":
                assert hi[2] == pytest.approx(z[k] + lv.height_m, abs=1e-6)   # under the ceiling


def test_a_lintel_sits_on_the_opening_it_spans(models):
    """A lintel beam of the grid rests on top of its door or window (sill + height), not under the ceiling."""
    b, data = models["02_house_two_storey"]
    f = read_ifc(data)
    z = level_elevations_m(b)
    lintels = [e for e in f.by_type("IfcBeam") if e.PredefinedType == "LINTEL"]
    assert lintels
    levels = {lv.id: k for k, lv in enumerate(b.levels)}
    for e in lintels:
        k = levels[storey_of(e).Name]
        lv = b.levels[k]
        lo, hi = bounds(e)
        tops = []
        for op in lv.openings:
            (ax, ay), (bx, by) = op.segment(lv.host_rect(op.host))
            if (min(ax, bx) >= lo[0] - 1e-4 and max(ax, bx) <= hi[0] + 1e-4 and min(ay, by) >= lo[1] - 0.3
                    and max(ay, by) <= hi[1] + 0.3):
                tops.append(op.sill_m + op.height_m)
        assert tops, e.Name
        assert lo[2] == pytest.approx(z[k] + max(tops), abs=1e-6)
        assert hi[2] <= z[k] + lv.height_m + 1e-6


def test_accepted_optimization_columns_and_beams_are_ifc_members(optimized_house):
    """The members the optimization stored keep their ids (a stored beam that other beams cross is
    written in pieces that all carry its id and together span it), with the grid's other real
    members beside them: the counts are the grid's."""
    data = export(optimized_house, "ifc")
    f = read_ifc(data)
    assert validation_errors(data) == []
    storeys = {s.Name: s for s in f.by_type("IfcBuildingStorey")}
    columns = f.by_type("IfcColumn")
    beams = f.by_type("IfcBeam")
    grid = _grid_members(optimized_house)
    assert len(columns) == sum(len(c) for c, _ in grid.values()) >= sum(len(lv.columns) for lv in optimized_house.levels) >= 1
    assert len(beams) == sum(len(bm) for _, bm in grid.values())
    z = level_elevations_m(optimized_house)
    for k, lv in enumerate(optimized_house.levels):
        for c in lv.columns:
            e, = [e for e in columns if e.Name == c.id]
            assert storey_of(e) == storeys[lv.id]
            lo, hi = bounds(e)
            assert (lo + hi)[:2] / 2 == pytest.approx((c.x, c.y), abs=1e-6)
            assert (lo[2], hi[2]) == pytest.approx((z[k], z[k] + lv.height_m), abs=1e-6)
        for bm in lv.beams:
            pieces = [e for e in beams if e.Name == bm.id]
            assert pieces and all(storey_of(e) == storeys[lv.id] for e in pieces)
            spans = [bounds(e) for e in pieces]
            assert sum(max(hi[0] - lo[0], hi[1] - lo[1]) for lo, hi in spans) == pytest.approx(bm.length_m, abs=1e-6)
            assert all(hi[2] == pytest.approx(z[k] + lv.height_m, abs=1e-6) for lo, hi in spans)


def test_precast_layout_as_a_bim_model(cast_flat):
    """A cast layout's IFC: its rooms as spaces and the casting's windows, valid."""
    data = export(cast_flat.layout, "ifc", casting=cast_flat.casting)
    f = read_ifc(data)
    assert len(f.by_type("IfcSpace")) == len(cast_flat.layout.rooms)
    assert len(f.by_type("IfcWindow")) == sum(op.kind == "window" for op in cast_flat.casting.openings_optimized)
    assert validation_errors(data) == []
