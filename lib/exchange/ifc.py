"""IFC4 models of Buildings, written with IfcOpenShell.

Spatial structure: ``IfcProject`` → ``IfcSite`` → ``IfcBuilding`` → one
``IfcBuildingStorey`` per level, at its elevation (the sum of the storey heights below).
Every element has a swept-solid body (``IfcExtrudedAreaSolid``) that BIM programs show:

- ``IfcWall`` per wall piece (:func:`lib.exchange.geometry.wall_pieces`), the piece's plan
  outline extruded over the storey height, with ``Qto_WallBaseQuantities`` (Length, Width =
  the wall thickness, Height), ``Pset_WallCommon`` (IsExternal, LoadBearing) and a material
  layer of the wall thickness;
- ``IfcOpeningElement`` voiding its wall (``IfcRelVoidsElement``) over the opening's width,
  sill and height, filled (``IfcRelFillsElement``) by an ``IfcDoor`` or ``IfcWindow`` with
  its overall width and height and a 50 mm panel in the middle of the wall;
- ``IfcSlab`` per level: the floor, the envelope less the level's voids, 0.2 m thick below
  the level's elevation (``BASESLAB`` on the ground, ``FLOOR`` above); and a flat ``ROOF``
  slab on the top level's walls, so that the model is closed;
- ``IfcSpace`` per room (Name = the room's id, LongName = its name), its floor inside the
  walls extruded over the storey height, with ``Qto_SpaceBaseQuantities`` GrossFloorArea
  (the room's rectangle, as the plan states it) and NetFloorArea (inside the walls);
- ``IfcColumn`` and ``IfcBeam`` for every real member of the level's structural grid
  (Steiner et al. 2016, §4.3), the members the plan and the DXF show: the columns under a
  void or a stair's foot and those carried down from the floor above, the beams around
  voids, from reflex corners and over openings, and the members stored on the level
  (placed by the designer or an accepted stabilization/optimization, §5). The grid is
  computed as the DXF computes it (the check without the consistency check's adjustments,
  so it belongs to the plan as it is); a plan the check cannot take gets its stored
  members only, and a stored member the grid could not use (a beam off the axes) is
  written as stored. A column is 0.3 m square over the storey height; a beam is of the
  wall thickness and 0.4 m deep, under the ceiling, or above the opening it spans for a
  lintel (``LINTEL``). A grid member keeps the id of the stored member it is (the pieces
  of a stored beam that other beams cross all carry its id), else its grid id; its
  Description says where it comes from (``void``, ``stair``, ``above``, ``lintel``, …);
- ``IfcStair`` per stair: its flights and landing as one stepped profile extruded across
  the stair's width (:func:`lib.exchange.geometry.stair_flights`).

Units: metre, square metre, cubic metre.
"""
from __future__ import annotations

import os
import tempfile
from typing import Optional

import ifcopenshell
import ifcopenshell.api
import ifcopenshell.guid
from shapely.geometry import Polygon, box
from shapely.ops import unary_union

from lib.model import Building

from .geometry import level_elevations_m, net_room_polygon, opening_boxes, stair_flights, wall_pieces

SLAB_THICKNESS_M = 0.2
COLUMN_SIZE_M = 0.3
BEAM_DEPTH_M = 0.4
LEAF_THICKNESS_M = 0.05
_MATCH_M = 1e-4    # a grid member within 0.1 mm of a stored one is that member


def _run(usecase, f, **kw):
    return ifcopenshell.api.run(usecase, f, **kw)


class _Writer:
    def __init__(self, name: str):
        f = ifcopenshell.file(schema="IFC4")
        self.f = f
        self.project = _run("root.create_entity", f, ifc_class="IfcProject", name=name or "Archistat project")
        units = [_run("unit.add_si_unit", f, unit_type=u) for u in ("LENGTHUNIT", "AREAUNIT", "VOLUMEUNIT")]
        units.append(_run("unit.add_si_unit", f, unit_type="PLANEANGLEUNIT"))
        _run("unit.assign_unit", f, units=units)
        model = _run("context.add_context", f, context_type="Model")
        self.body = _run("context.add_context", f, context_type="Model", context_identifier="Body",
                         target_view="MODEL_VIEW", parent=model)
        self.axis = _run("context.add_context", f, context_type="Model", context_identifier="Axis",
                         target_view="GRAPH_VIEW", parent=model)

    # ---- geometry helpers --------------------------------------------------------------
    def placement(self, relative_to=None, xyz=(0.0, 0.0, 0.0), x_dir=None):
        f = self.f
        axis = f.createIfcAxis2Placement3D(f.createIfcCartesianPoint(tuple(float(v) for v in xyz)),
                                           f.createIfcDirection((0.0, 0.0, 1.0)) if x_dir is not None else None,
                                           f.createIfcDirection(tuple(float(v) for v in x_dir)) if x_dir else None)
        return f.createIfcLocalPlacement(relative_to, axis)

    def _curve(self, pts):
        f = self.f
        pts = [(float(x), float(y)) for x, y in pts]
        if pts[0] != pts[-1]:
            pts.append(pts[0])
        return f.createIfcPolyline([f.createIfcCartesianPoint(p) for p in pts])

    def profile(self, poly):
        """A shapely polygon (with holes) as an IFC profile, in its placement's xy."""
        f = self.f
        outer = self._curve(list(poly.exterior.coords))
        if poly.interiors:
            return f.createIfcArbitraryProfileDefWithVoids("AREA", None, outer,
                                                           [self._curve(list(r.coords)) for r in poly.interiors])
        return f.createIfcArbitraryClosedProfileDef("AREA", None, outer)

    def extrusion(self, profile, depth_m, z0_m=0.0, position=None, direction=(0.0, 0.0, 1.0)):
        f = self.f
        pos = position or f.createIfcAxis2Placement3D(f.createIfcCartesianPoint((0.0, 0.0, float(z0_m))), None, None)
        return f.createIfcExtrudedAreaSolid(profile, pos, f.createIfcDirection(direction), float(depth_m))

    def body_of(self, product, *solids, axis_length_m=None):
        """The product's body; with ``axis_length_m`` also its axis, from its origin along local x."""
        f = self.f
        reps = [f.createIfcShapeRepresentation(self.body, "Body", "SweptSolid", list(solids))]
        if axis_length_m is not None:
            line = f.createIfcPolyline([f.createIfcCartesianPoint((0.0, 0.0)),
                                        f.createIfcCartesianPoint((float(axis_length_m), 0.0))])
            reps.insert(0, f.createIfcShapeRepresentation(self.axis, "Axis", "Curve2D", [line]))
        product.Representation = f.createIfcProductDefinitionShape(None, None, reps)

    def element(self, ifc_class, name, placement, **attrs):
        el = _run("root.create_entity", self.f, ifc_class=ifc_class, name=name, **attrs)
        el.ObjectPlacement = placement
        return el

    def qto(self, product, name, props):
        q = _run("pset.add_qto", self.f, product=product, name=name)
        _run("pset.edit_qto", self.f, qto=q, properties={k: float(v) for k, v in props.items()})

    def pset(self, product, name, props):
        p = _run("pset.add_pset", self.f, product=product, name=name)
        _run("pset.edit_pset", self.f, pset=p, properties=props)


def building_ifc(building: Building) -> bytes:
    """An IFC4 model of a Building (see the module notes); the file as bytes."""
    w = _Writer(building.name)
    f = w.f
    site = _run("root.create_entity", f, ifc_class="IfcSite", name="Site")
    bldg = _run("root.create_entity", f, ifc_class="IfcBuilding", name=building.name or "Building")
    _run("aggregate.assign_object", f, products=[site], relating_object=w.project)
    _run("aggregate.assign_object", f, products=[bldg], relating_object=site)
    site.ObjectPlacement = w.placement()
    bldg.ObjectPlacement = w.placement(site.ObjectPlacement)
    t = building.materials.wall_thickness_m
    layer_set = _run("material.add_material_set", f, name=f"Masonry {t * 1000:.0f} mm", set_type="IfcMaterialLayerSet")
    masonry = _run("material.add_material", f, name="Masonry", category="brick")
    layer = _run("material.add_layer", f, layer_set=layer_set, material=masonry)
    _run("material.edit_layer", f, layer=layer, attributes={"LayerThickness": float(t)})
    elevations = level_elevations_m(building)
    members = structural_members(building)
    for k, lv in enumerate(building.levels):
        z = elevations[k]
        storey = _run("root.create_entity", f, ifc_class="IfcBuildingStorey", name=lv.id)
        storey.Elevation = float(z)
        storey.ObjectPlacement = w.placement(bldg.ObjectPlacement, (0.0, 0.0, z))
        _run("aggregate.assign_object", f, products=[storey], relating_object=bldg)
        w.qto(storey, "Qto_BuildingStoreyBaseQuantities", {"GrossHeight": lv.height_m,
                                                            "GrossFloorArea": lv.envelope().area})
        sp = storey.ObjectPlacement
        contained = []
        h = lv.height_m
        pieces = wall_pieces(lv, t)
        walls = {}
        for p in pieces:
            wall = _wall(w, p, h, sp, layer_set)
            w.qto(wall, "Qto_WallBaseQuantities", {"Length": p.length_m, "Width": p.thickness_m, "Height": h,
                                                   "GrossFootprintArea": p.polygon.area})
            w.pset(wall, "Pset_WallCommon", {"IsExternal": bool(p.is_exterior), "LoadBearing": True})
            walls[p.id] = wall
            contained.append(wall)
        for b in opening_boxes(lv, pieces):
            op = b.opening
            x0, y0, x1, y1 = b.rect
            opening = w.element("IfcOpeningElement", f"{op.id} opening", w.placement(sp),
                                predefined_type="OPENING")
            w.body_of(opening, w.extrusion(w.profile(box(x0, y0, x1, y1)), op.height_m, op.sill_m))
            if b.wall is not None:
                _run("feature.add_feature", f, feature=opening, element=walls[b.wall])
            ifc_class = "IfcDoor" if op.kind == "door" else "IfcWindow"
            filler = w.element(ifc_class, op.id, w.placement(sp), predefined_type=op.kind.upper())
            filler.OverallWidth = float(op.width_m)
            filler.OverallHeight = float(op.height_m)
            if b.axis == "x":
                ym = (y0 + y1) / 2
                leaf = box(x0, ym - LEAF_THICKNESS_M / 2, x1, ym + LEAF_THICKNESS_M / 2)
            else:
                xm = (x0 + x1) / 2
                leaf = box(xm - LEAF_THICKNESS_M / 2, y0, xm + LEAF_THICKNESS_M / 2, y1)
            w.body_of(filler, w.extrusion(w.profile(leaf), op.height_m, op.sill_m))
            _run("feature.add_filling", f, opening=opening, element=filler)
            contained.append(filler)
        # the floor slab: envelope less this level's voids
        floor = lv.envelope()
        if lv.voids:
            floor = floor.difference(unary_union([box(*v.rect) for v in lv.voids]))
        for n, part in enumerate(getattr(floor, "geoms", [floor])):
            slab = w.element("IfcSlab", f"{lv.id} floor" + (f" {n + 1}" if n else ""), w.placement(sp),
                             predefined_type="BASESLAB" if k == 0 else "FLOOR")
            w.body_of(slab, w.extrusion(w.profile(part.simplify(1e-9)), SLAB_THICKNESS_M, -SLAB_THICKNESS_M))
            w.qto(slab, "Qto_SlabBaseQuantities", {"Width": SLAB_THICKNESS_M, "GrossArea": part.area})
            contained.append(slab)
        if k == len(building.levels) - 1:
            # the top floor's ceiling is the roof: a flat slab on its walls, over the envelope
            roof = w.element("IfcSlab", f"{lv.id} roof", w.placement(sp), predefined_type="ROOF")
            w.body_of(roof, w.extrusion(w.profile(lv.envelope().simplify(1e-9)), SLAB_THICKNESS_M, h))
            w.qto(roof, "Qto_SlabBaseQuantities", {"Width": SLAB_THICKNESS_M, "GrossArea": lv.envelope().area})
            contained.append(roof)
        spaces = []
        for room in lv.rooms:
            net = net_room_polygon(room.rect, pieces)
            space = w.element("IfcSpace", room.id, w.placement(sp), predefined_type="INTERNAL")
            space.LongName = room.name or room.id
            w.body_of(space, w.extrusion(w.profile(net), h))
            x0, y0, x1, y1 = room.rect
            w.qto(space, "Qto_SpaceBaseQuantities", {"GrossFloorArea": (x1 - x0) * (y1 - y0),
                                                     "NetFloorArea": net.area, "Height": h})
            spaces.append(space)
        if spaces:   # written directly, as the containment below: the placements are final
            f.createIfcRelAggregates(ifcopenshell.guid.new(), None, f"{lv.id} spaces", None, storey, spaces)
        columns, beams = members[k]
        for name, origin, (x, y) in columns:
            col = w.element("IfcColumn", name, w.placement(sp), predefined_type="COLUMN")
            col.Description = origin
            s = COLUMN_SIZE_M / 2
            w.body_of(col, w.extrusion(w.profile(box(x - s, y - s, x + s, y + s)), h))
            w.qto(col, "Qto_ColumnBaseQuantities", {"Length": h})
            w.pset(col, "Pset_ColumnCommon", {"LoadBearing": True, "IsExternal": False})
            contained.append(col)
        for name, origin, (x0, y0, x1, y1) in beams:
            z0, depth = h - BEAM_DEPTH_M, BEAM_DEPTH_M
            if origin == "lintel":
                z0, depth = _lintel_height(lv, (x0, y0, x1, y1), h)
            beam = w.element("IfcBeam", name, w.placement(sp), predefined_type="LINTEL" if origin == "lintel"
                             else "BEAM")
            beam.Description = origin
            half = t / 2
            if abs(y1 - y0) < 1e-9:
                plan = box(min(x0, x1), y0 - half, max(x0, x1), y0 + half)
            else:
                plan = box(x0 - half, min(y0, y1), x0 + half, max(y0, y1))
            w.body_of(beam, w.extrusion(w.profile(plan), depth, z0))
            w.qto(beam, "Qto_BeamBaseQuantities", {"Length": abs(x1 - x0) + abs(y1 - y0)})
            w.pset(beam, "Pset_BeamCommon", {"LoadBearing": True})
            contained.append(beam)
        for st in lv.stairs:
            stair = _stair(w, st, h, sp)
            contained.append(stair)
        if contained:
            # one relationship per storey, written directly: the API's assign_container
            # also rewrites every placement, which the placements here already are
            f.createIfcRelContainedInSpatialStructure(ifcopenshell.guid.new(), None, f"{lv.id} elements", None,
                                                      contained, storey)
    return _to_bytes(f)


def structural_grids(building: Building) -> Optional[list]:
    """The structural grid of every level, as the DXF draws it, or None when the plan cannot be
    checked (the check without adjustments: the grid of the plan as it is)."""
    from lib.solvers.structural.analysis import check_building
    try:
        result = check_building(building, fix=False)
    except (ValueError, KeyError, IndexError, ArithmeticError):
        return None
    return [lr.grid for lr in result.levels]


def _on(a: float, lo: float, hi: float) -> bool:
    return min(lo, hi) - _MATCH_M <= a <= max(lo, hi) + _MATCH_M


def structural_members(building: Building) -> list[tuple[list, list]]:
    """Per level, the columns ``(name, origin, (x, y))`` and beams ``(name, origin, (x0, y0, x1, y1))``
    the model holds: every real member of the level's grid, and the stored members the grid
    did not place (module notes). Coordinates in m, in the level's plan."""
    grids = structural_grids(building)
    out = []
    for k, lv in enumerate(building.levels):
        grid = grids[k] if grids is not None else None
        columns, beams = [], []
        used_cols, used_beams = set(), set()
        if grid is not None:
            for c in grid.columns:
                if c.is_wall:
                    continue
                stored = next((s for s in lv.columns if abs(s.x - c.x) <= _MATCH_M and abs(s.y - c.y) <= _MATCH_M), None)
                if stored is not None:
                    used_cols.add(stored.id)
                columns.append((stored.id if stored else c.id, "stored" if stored else c.origin, (c.x, c.y)))
            for b in grid.beams:
                if b.kind != "real":
                    continue
                stored = next((s for s in lv.beams if _covers_piece(s, b)), None)
                if stored is not None:
                    used_beams.add(stored.id)
                beams.append((stored.id if stored else b.id, "stored" if stored else b.origin,
                              (b.x0, b.y0, b.x1, b.y1)))
        columns += [(c.id, "stored", (c.x, c.y)) for c in lv.columns if c.id not in used_cols]
        beams += [(b.id, "stored", (b.x0, b.y0, b.x1, b.y1)) for b in lv.beams if b.id not in used_beams
                  and (abs(b.x0 - b.x1) < 1e-9 or abs(b.y0 - b.y1) < 1e-9)]
        out.append((columns, beams))
    return out


def _covers_piece(stored, piece) -> bool:
    """Whether a grid beam piece lies on a stored beam (the grid splits stored beams at crossings)."""
    if abs(stored.y0 - stored.y1) < 1e-9 and abs(piece.y0 - piece.y1) < 1e-9:
        return (abs(stored.y0 - piece.y0) <= _MATCH_M and _on(piece.x0, stored.x0, stored.x1)
                and _on(piece.x1, stored.x0, stored.x1))
    if abs(stored.x0 - stored.x1) < 1e-9 and abs(piece.x0 - piece.x1) < 1e-9:
        return (abs(stored.x0 - piece.x0) <= _MATCH_M and _on(piece.y0, stored.y0, stored.y1)
                and _on(piece.y1, stored.y0, stored.y1))
    return False


def _lintel_height(level, plan, height_m: float) -> tuple[float, float]:
    """(bottom z, depth) of a lintel: on top of the tallest opening under it, at most 0.4 m deep."""
    x0, y0, x1, y1 = plan
    line = box(min(x0, x1) - _MATCH_M, min(y0, y1) - _MATCH_M, max(x0, x1) + _MATCH_M, max(y0, y1) + _MATCH_M)
    tops = []
    for op in level.openings:
        try:
            (ax, ay), (bx, by) = op.segment(level.host_rect(op.host))
        except (KeyError, ValueError):
            continue
        if line.intersects(box(min(ax, bx), min(ay, by), max(ax, bx), max(ay, by)).buffer(1e-9)):
            tops.append(op.sill_m + op.height_m)
    if not tops or max(tops) >= height_m - 1e-6:
        return height_m - BEAM_DEPTH_M, BEAM_DEPTH_M
    top = max(tops)
    return top, min(BEAM_DEPTH_M, height_m - top)


def _wall(w: _Writer, piece, height_m, storey_placement, layer_set):
    """An IfcWall for a wall piece.

    A rectangular piece (every piece but those at odd junctions) is written the way BIM
    programs build walls themselves: placed at the start of its centre line with local x
    along it, an ``Axis`` curve, a rectangle profile and an ``IfcMaterialLayerSetUsage``
    whose layer straddles the axis (offset −t/2), so the program reads it as a wall of that
    thickness it can edit. Any other piece keeps its outline as the profile and the layer
    set without usage.
    """
    x0, y0, x1, y1 = piece.polygon.bounds
    is_rect = abs((x1 - x0) * (y1 - y0) - piece.polygon.area) <= 1e-9
    f = w.f
    if not is_rect:
        wall = w.element("IfcWall", piece.id, w.placement(storey_placement), predefined_type="SOLIDWALL")
        w.body_of(wall, w.extrusion(w.profile(piece.polygon), height_m))
        _run("material.assign_material", f, products=[wall], type="IfcMaterialLayerSet", material=layer_set)
        return wall
    if piece.axis == "x":
        t, length = y1 - y0, x1 - x0
        origin, x_dir = (x0, (y0 + y1) / 2), (1.0, 0.0, 0.0)
    else:
        t, length = x1 - x0, y1 - y0
        # local y = z × x points west: the layer runs from +t/2 (east) to −t/2 (west) either way
        origin, x_dir = ((x0 + x1) / 2, y0), (0.0, 1.0, 0.0)
    wall = w.element("IfcWall", piece.id, w.placement(storey_placement, (origin[0], origin[1], 0.0), x_dir),
                     predefined_type="SOLIDWALL")
    w.body_of(wall, w.extrusion(w.profile(box(0.0, -t / 2, length, t / 2)), height_m), axis_length_m=length)
    usage = f.createIfcMaterialLayerSetUsage(layer_set, "AXIS2", "POSITIVE", -t / 2)
    f.createIfcRelAssociatesMaterial(ifcopenshell.guid.new(), None, None, None, [wall], usage)
    return wall


def _stair(w: _Writer, st, height_m, storey_placement):
    """An IfcStair: the stepped side profile extruded across the stair's width."""
    f = w.f
    risers, pts = stair_flights(st, height_m)
    x0, y0, x1, y1 = st.rect
    # local frame: x along the run (up the stair), y across it, z up; the profile is drawn in
    # the x-z plane, so the extrusion's own placement turns the profile plane upright
    d = st.direction
    # the foot of the stair on its left edge: the width is extruded to the right of the run
    if d == "+x":
        origin, run_dir = (x0, y1), (1.0, 0.0, 0.0)
    elif d == "-x":
        origin, run_dir = (x1, y0), (-1.0, 0.0, 0.0)
    elif d == "+y":
        origin, run_dir = (x0, y0), (0.0, 1.0, 0.0)
    else:
        origin, run_dir = (x1, y1), (0.0, -1.0, 0.0)
    stair = w.element("IfcStair", st.id, w.placement(storey_placement, (origin[0], origin[1], 0.0), run_dir),
                      predefined_type="TWO_STRAIGHT_RUN_STAIR")
    profile = w.profile(Polygon(pts))
    # profile x = along the run, profile y = up; extrude along local +y (across the width)
    pos = f.createIfcAxis2Placement3D(f.createIfcCartesianPoint((0.0, 0.0, 0.0)),
                                      f.createIfcDirection((0.0, -1.0, 0.0)), f.createIfcDirection((1.0, 0.0, 0.0)))
    w.body_of(stair, w.extrusion(profile, st.width_m, position=pos, direction=(0.0, 0.0, 1.0)))
    w.pset(stair, "Pset_StairCommon", {"NumberOfRiser": int(risers), "NumberOfTreads": int(risers - 2),
                                       "RiserHeight": float(height_m / risers)})
    return stair


def _to_bytes(f) -> bytes:
    fd, path = tempfile.mkstemp(suffix=".ifc")
    os.close(fd)
    try:
        f.write(path)
        with open(path, "rb") as fh:
            return fh.read()
    finally:
        os.unlink(path)


def validation_errors(data: bytes, express_rules: bool = False) -> list:
    """``ifcopenshell.validate``'s statements for an IFC file given as bytes (empty: valid)."""
    import ifcopenshell.validate
    f = ifcopenshell.file.from_string(data.decode("utf-8"))
    logger = ifcopenshell.validate.json_logger()
    ifcopenshell.validate.validate(f, logger, express_rules=express_rules)
    return list(logger.statements)
