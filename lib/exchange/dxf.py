"""DXF (AutoCAD R2010) drawings of plans, precast layouts, irregular layouts and masonry blocks.

Written with ezdxf. Units are metres (``$INSUNITS`` = 6, ``$MEASUREMENT`` = 1).

**One file, a block and a sheet per level.** Each level (or storey) is a block named after
it, drawn at its true plan coordinates; model space inserts the blocks side by side along
x, 5 m apart, each labelled with its name and elevation, and every level also gets its own
paper-space layout (sheet) with a viewport on it. A CAD user opens one file, sees every
floor, prints one sheet per floor, and can bind a block as an external reference of its
own; coordinates inside a block are those of the app (edit the block to measure them).
One file per level would scatter one building over several downloads.

Layers of a plan: ``BOUNDARY`` (the envelope), ``WALLS`` (one closed polyline per wall
piece, broken at openings as a plan cut shows them), ``WALLS_HATCH`` (their solid fill,
the poché of cut walls), ``ROOMS`` (one closed polyline per room with its name and area as
text at its centre), ``STAIRS`` (outline, treads, landing, run arrow), ``VOIDS`` (outline and cross), ``OPENINGS`` (the opening through the wall; a
door's leaf and swing, a window's glazing line), and from the structural grid
(Steiner et al. 2016, §4.3) ``COLUMNS`` (real columns), ``COLUMNS_WALL`` (wall columns),
``BEAMS`` (real beams) and ``SLABS`` (slab panels).
"""
from __future__ import annotations

import io
import re
from typing import Optional

import ezdxf
from ezdxf.enums import TextEntityAlignment
from shapely.geometry import box
from shapely.ops import unary_union

from lib.model import Building

from .geometry import level_elevations_m, opening_boxes, stair_flights, wall_pieces

LEVEL_GAP_M = 5.0
TEXT_HEIGHT_M = 0.25
REAL_COLUMN_RADIUS_M = 0.15

# layer: (ACI colour, line weight in 1/100 mm)
PLAN_LAYERS = {
    "BOUNDARY": (8, 25), "WALLS": (7, 50), "WALLS_HATCH": (8, 0), "ROOMS": (3, 18), "STAIRS": (6, 18), "VOIDS": (1, 18),
    "OPENINGS": (4, 18), "COLUMNS": (1, 35), "COLUMNS_WALL": (5, 25), "BEAMS": (2, 35), "SLABS": (9, 13),
    "LABELS": (7, 18),
}
PRECAST_LAYERS = {
    "BOUNDARY": (8, 25), "ROOMS": (3, 18), "WALL_LAYERS": (7, 25), "PANELS": (5, 18), "PANELS_CUT": (1, 25),
    "OPENINGS": (4, 18), "LABELS": (7, 18),
}
IRREGULAR_LAYERS = {"BOUNDARY": (8, 25), "WALLS": (7, 50), "ROOMS": (3, 18), "LABELS": (7, 18)}
MASONRY_LAYERS = {"BLOCKS": (7, 18), "BLOCKS_SUPPORT": (8, 18), "CABLES": (1, 25)}


def new_document(layers: dict):
    doc = ezdxf.new("R2010", setup=True)
    doc.units = ezdxf.units.M          # $INSUNITS = 6
    doc.header["$MEASUREMENT"] = 1     # metric
    doc.header["$LUNITS"] = 2          # decimal
    for name, (color, weight) in layers.items():
        doc.layers.add(name, color=color, lineweight=weight)
    return doc


def to_bytes(doc, extents=None) -> bytes:
    """The document as DXF bytes; with ``extents`` ``(x0, y0, z0, x1, y1, z1)`` (m) it opens
    zoomed to them.

    ezdxf keeps no model-space extents of its own (computing them over every entity costs
    seconds); the writers know them. Without ``$EXTMIN``/``$EXTMAX`` and the active
    viewport, a CAD program may open the file looking at an empty spot.
    """
    if extents is not None:
        x0, y0, z0, x1, y1, z1 = (float(v) for v in extents)
        msp = doc.modelspace()
        msp.dxf.extmin = (x0, y0, z0)
        msp.dxf.extmax = (x1, y1, z1)
        w, h = x1 - x0, y1 - y0
        doc.set_modelspace_vport(height=max(h, w * 9 / 16, 1.0) * 1.1, center=((x0 + x1) / 2, (y0 + y1) / 2))
    stream = io.StringIO()
    doc.write(stream)
    return stream.getvalue().encode("utf-8")


def _extents_of(rects, z=(0.0, 0.0)):
    """(x0, y0, z0, x1, y1, z1) around plan rectangles (x0, y0, x1, y1)."""
    rects = list(rects)
    return (min(r[0] for r in rects), min(r[1] for r in rects), z[0],
            max(r[2] for r in rects), max(r[3] for r in rects), z[1])


def block_name(doc, label: str) -> str:
    """A valid, unused block name for a level (DXF names exclude <>/\\":;?*|=`)."""
    base = re.sub(r'[<>/\\":;?*|=`,\s]+', "_", label) or "LEVEL"
    name, n = base, 1
    while name in doc.blocks:
        n += 1
        name = f"{base}_{n}"
    return name


def _poly(target, pts, layer, closed=True):
    return target.add_lwpolyline([(float(x), float(y)) for x, y in pts], close=closed, dxfattribs={"layer": layer})


def _rect(target, r, layer):
    x0, y0, x1, y1 = r
    return _poly(target, [(x0, y0), (x1, y0), (x1, y1), (x0, y1)], layer)


def _text(target, text, xy, layer, height=TEXT_HEIGHT_M):
    t = target.add_text(text, height=height, dxfattribs={"layer": layer})
    t.set_placement((float(xy[0]), float(xy[1])), align=TextEntityAlignment.MIDDLE_CENTER)
    return t


def _label_room(target, name, area_m2, point):
    x, y = point
    if name:
        _text(target, name, (x, y + 0.6 * TEXT_HEIGHT_M), "ROOMS")
    _text(target, f"{area_m2:.2f} m²", (x, y - 0.6 * TEXT_HEIGHT_M), "ROOMS", 0.8 * TEXT_HEIGHT_M)


def _polygon_rings(target, poly, layer):
    _poly(target, list(poly.exterior.coords)[:-1], layer)
    for ring in poly.interiors:
        _poly(target, list(ring.coords)[:-1], layer)


def _solid_hatch(target, poly, layer) -> None:
    """A solid fill of a polygon in its layer's colour (the poché of cut walls)."""
    hatch = target.add_hatch(dxfattribs={"layer": layer, "color": 256})
    hatch.paths.add_polyline_path([(float(x), float(y)) for x, y in list(poly.exterior.coords)[:-1]],
                                  is_closed=True, flags=1)     # the external boundary
    for ring in poly.interiors:                               # holes, filled by odd parity
        hatch.paths.add_polyline_path([(float(x), float(y)) for x, y in list(ring.coords)[:-1]], is_closed=True)


def _sheets(doc, placed: list[tuple[str, tuple[float, float, float, float]]]) -> None:
    """A paper-space layout per level, an A3 sheet whose viewport frames the level."""
    for name, (x0, y0, x1, y1) in placed:
        sheet = doc.layouts.new(sheet_name(doc, name))
        sheet.page_setup(size=(420, 297), margins=(10, 10, 10, 10), units="mm")
        w, h = max(x1 - x0, 1.0), max(y1 - y0, 1.0)
        # the viewport keeps the sheet's proportions; the level fills it with a margin
        view_h = max(h, w * 277.0 / 400.0) * 1.1
        sheet.add_viewport(center=(200, 138.5), size=(400, 277), view_center_point=((x0 + x1) / 2, (y0 + y1) / 2),
                           view_height=view_h)
    if len(doc.layouts) > 2 and "Layout1" in doc.layouts:
        doc.layouts.delete("Layout1")


def sheet_name(doc, label: str) -> str:
    """A valid, unused paper-space layout name."""
    base = re.sub(r'[<>/\\":;?*|=`]+', "_", label)[:200] or "Level"
    name, n = base, 1
    while name in doc.layouts:
        n += 1
        name = f"{base} ({n})"
    return name


# ---- Building ------------------------------------------------------------------------------

def building_dxf(building: Building, structure: bool = True, level: Optional[str] = None) -> bytes:
    """A Building as a DXF: a block and a sheet per level (see the module notes).

    Parameters
    ----------
    building : Building
    structure : bool
        Draw the structural grid of the check (columns, beams, slabs; Steiner §4.3), which
        includes the members stored on each level (an accepted stabilization or
        optimization). It is computed here; it takes milliseconds.
    level : str, optional
        The id of the one level to write (a file per level, for offices that keep one
        drawing per floor); every level when None.

    Notes
    -----
    The first level drawn is inserted at the origin, so its model-space coordinates are
    the plan's; the next ones follow to the east.
    """
    indices = list(range(len(building.levels)))
    if level is not None:
        ids = [lv.id for lv in building.levels]
        if level not in ids:
            raise ValueError(f"the building has no level {level!r}; its levels are {', '.join(ids)}")
        indices = [ids.index(level)]
    doc = new_document(PLAN_LAYERS)
    msp = doc.modelspace()
    grids = _grids(building) if structure else None
    t = building.materials.wall_thickness_m
    elevations = level_elevations_m(building)
    placed = []
    x_at = building.levels[indices[0]].envelope().bounds[0]
    for k in indices:
        lv = building.levels[k]
        name = block_name(doc, lv.id)
        blk = doc.blocks.new(name)
        _draw_level(blk, lv, t, grids[k] if grids else None)
        bx0, by0, bx1, by1 = lv.envelope().bounds
        msp.add_blockref(name, (x_at - bx0, 0.0), dxfattribs={"layer": "0"})
        _text(msp, f"{lv.id}  +{elevations[k]:.2f} m", (x_at + (bx1 - bx0) / 2, by0 - 1.0), "LABELS", 0.5)
        placed.append((f"{lv.id} +{elevations[k]:.2f}", (x_at, by0 - 1.5, x_at + bx1 - bx0, by1)))
        x_at += (bx1 - bx0) + LEVEL_GAP_M
    _sheets(doc, placed)
    return to_bytes(doc, _extents_of(r for _, r in placed))


def _grids(building: Building) -> Optional[list]:
    """The structural grid of every level, or None when the plan cannot be checked.

    The check runs without the consistency check's adjustments (``fix=False``): the grid
    must belong to the plan the drawing shows, not to an adjusted copy of it.
    """
    from lib.solvers.structural.analysis import check_building
    try:
        result = check_building(building, fix=False)
    except (ValueError, KeyError, IndexError, ArithmeticError):
        return None
    return [lr.grid for lr in result.levels]


def _draw_level(blk, lv, t, grid) -> None:
    envelope = lv.envelope()
    for poly in getattr(envelope, "geoms", [envelope]):
        _polygon_rings(blk, poly.simplify(1e-9), "BOUNDARY")
    pieces = wall_pieces(lv, t)
    boxes = opening_boxes(lv, pieces)
    cut = unary_union([box(*b.rect) for b in boxes]) if boxes else None
    for p in pieces:
        geom = p.polygon.difference(cut) if cut is not None else p.polygon
        for poly in getattr(geom, "geoms", [geom]):
            if poly.area > 1e-9:
                poly = poly.simplify(1e-9)
                _polygon_rings(blk, poly, "WALLS")
                _solid_hatch(blk, poly, "WALLS_HATCH")
    for room in lv.rooms:
        x0, y0, x1, y1 = room.rect
        _rect(blk, room.rect, "ROOMS")
        _label_room(blk, room.name or room.id, (x1 - x0) * (y1 - y0), ((x0 + x1) / 2, (y0 + y1) / 2))
    for st in lv.stairs:
        _draw_stair(blk, st, lv.height_m)
    for v in lv.voids:
        x0, y0, x1, y1 = v.rect
        _rect(blk, v.rect, "VOIDS")
        blk.add_line((x0, y0), (x1, y1), dxfattribs={"layer": "VOIDS"})
        blk.add_line((x0, y1), (x1, y0), dxfattribs={"layer": "VOIDS"})
    for b in boxes:
        _draw_opening(blk, b)
    if grid is not None:
        for c in grid.columns:
            if c.is_wall:
                blk.add_circle((c.x, c.y), t / 2.0, dxfattribs={"layer": "COLUMNS_WALL"})
            else:
                blk.add_circle((c.x, c.y), REAL_COLUMN_RADIUS_M, dxfattribs={"layer": "COLUMNS"})
        for bm in grid.beams:
            if bm.kind == "real":
                blk.add_line((bm.x0, bm.y0), (bm.x1, bm.y1), dxfattribs={"layer": "BEAMS"})
        for s in grid.slabs:
            if not s.is_void:
                _rect(blk, s.rect, "SLABS")


def _draw_stair(blk, st, height_m) -> None:
    x0, y0, x1, y1 = st.rect
    _rect(blk, st.rect, "STAIRS")
    risers, profile = stair_flights(st, height_m)
    # nosings are the profile's vertical edges (risers): draw each as a tread line
    along = st.direction[1]
    sign = 1 if st.direction[0] == "+" else -1
    positions = sorted({round(a, 9) for (a, z), (b, w) in zip(profile, profile[1:]) if abs(a - b) < 1e-9
                        and w > z and 0 < a < st.run_m})
    lo, hi = (x0, x1) if along == "x" else (y0, y1)
    for s in positions:
        c = lo + s if sign > 0 else hi - s
        if along == "x":
            blk.add_line((c, y0), (c, y1), dxfattribs={"layer": "STAIRS"})
        else:
            blk.add_line((x0, c), (x1, c), dxfattribs={"layer": "STAIRS"})
    # run arrow up the stair, on its centre line
    if along == "x":
        ym = (y0 + y1) / 2
        a, b = (x0 + 0.2, x1 - 0.2) if sign > 0 else (x1 - 0.2, x0 + 0.2)
        pts = [(a, ym), (b, ym), (b - sign * 0.3, ym + 0.15), (b, ym), (b - sign * 0.3, ym - 0.15)]
    else:
        xm = (x0 + x1) / 2
        a, b = (y0 + 0.2, y1 - 0.2) if sign > 0 else (y1 - 0.2, y0 + 0.2)
        pts = [(xm, a), (xm, b), (xm + 0.15, b - sign * 0.3), (xm, b), (xm - 0.15, b - sign * 0.3)]
    _poly(blk, pts, "STAIRS", closed=False)


def _draw_opening(blk, b) -> None:
    x0, y0, x1, y1 = b.rect
    _rect(blk, b.rect, "OPENINGS")
    if b.opening.kind == "window":
        if b.axis == "x":
            ym = (y0 + y1) / 2
            blk.add_line((x0, ym), (x1, ym), dxfattribs={"layer": "OPENINGS"})
        else:
            xm = (x0 + x1) / 2
            blk.add_line((xm, y0), (xm, y1), dxfattribs={"layer": "OPENINGS"})
        return
    # a door: its leaf open at 90° on the inner side of the wall, hinged at the near jamb
    w = b.opening.width_m
    inward = 1.0 if b.opening.side in ("south", "west") else -1.0
    if b.axis == "x":
        face = y1 if inward > 0 else y0
        hinge = (x0, face)
        leaf_end = (x0, face + inward * w)
        start, end = (0.0, 90.0) if inward > 0 else (270.0, 360.0)
    else:
        face = x1 if inward > 0 else x0
        hinge = (face, y0)
        leaf_end = (face + inward * w, y0)
        start, end = (0.0, 90.0) if inward > 0 else (90.0, 180.0)
    blk.add_line(hinge, leaf_end, dxfattribs={"layer": "OPENINGS"})
    blk.add_arc(hinge, w, start, end, dxfattribs={"layer": "OPENINGS"})


# ---- Precast layout --------------------------------------------------------------------------

def layout_dxf(layout, casting=None) -> bytes:
    """A precast layout with its casting (Liu et al. 2013, §6): a block and sheet per storey.

    Layers: ``BOUNDARY`` (the outline's centre line), ``ROOMS`` (each room's outline with
    its name and area), ``WALL_LAYERS`` (the two face layers of every wall, as lines),
    ``PANELS`` (each full panel as a rectangle from its face to the wall's centre line),
    ``PANELS_CUT`` (each cut panel the same way) and ``OPENINGS`` (doors and windows
    through both layers).

    Parameters
    ----------
    layout : Layout
    casting : CastingResult, optional
        The casting to draw; without one the layout is cast as it stands (direct casting).
    """
    from .panels import casting_of, casting_panels, half_thickness_mm
    casting = casting_of(layout, casting)
    lay = casting.layout
    half = half_thickness_mm(lay) / 1000.0
    doc = new_document(PRECAST_LAYERS)
    msp = doc.modelspace()
    panels = casting_panels(casting)
    W, H = lay.outline_m
    placed = []
    x_at = 0.0
    for s in range(lay.program.storeys):
        name = block_name(doc, f"S{s}")
        blk = doc.blocks.new(name)
        _rect(blk, (0.0, 0.0, W, H), "BOUNDARY")
        for i in lay.storey_rooms(s):
            r = lay.rooms[i]
            shape = unary_union([box(*p) for p in r.parts])
            for poly in getattr(shape, "geoms", [shape]):
                _polygon_rings(blk, poly.simplify(1e-9), "ROOMS")
            pt = shape.representative_point() if not r.is_rectangle else shape.centroid
            _label_room(blk, r.name, r.area_m2, (pt.x, pt.y))
        for p in casting.pieces_optimized:
            if p.storey != s:
                continue
            a, b, c = p.start_mm / 1000, p.end_mm / 1000, p.line_mm / 1000
            if p.axis == "x":
                blk.add_line((a, c), (b, c), dxfattribs={"layer": "WALL_LAYERS"})
            else:
                blk.add_line((c, a), (c, b), dxfattribs={"layer": "WALL_LAYERS"})
        for pn in panels:
            if pn.piece.storey == s:
                _rect(blk, pn.rect_m(half_thickness_mm(lay)), "PANELS_CUT" if pn.is_cut else "PANELS")
        for op in casting.openings_optimized:
            if op.storey != s:
                continue
            a, b, c = op.offset_mm / 1000, (op.offset_mm + op.width_mm) / 1000, op.line_mm / 1000
            r = (a, c - half, b, c + half) if op.axis == "x" else (c - half, a, c + half, b)
            _rect(blk, r, "OPENINGS")
            if op.kind == "window":
                if op.axis == "x":
                    blk.add_line((a, c), (b, c), dxfattribs={"layer": "OPENINGS"})
                else:
                    blk.add_line((c, a), (c, b), dxfattribs={"layer": "OPENINGS"})
        msp.add_blockref(name, (x_at + half, 0.0), dxfattribs={"layer": "0"})
        _text(msp, f"Storey {s}", (x_at + half + W / 2, -1.0), "LABELS", 0.5)
        placed.append((f"Storey {s}", (x_at, -1.5, x_at + W + 2 * half, H + half)))
        x_at += W + 2 * half + LEVEL_GAP_M
    _sheets(doc, placed)
    return to_bytes(doc, _extents_of(r for _, r in placed))


# ---- Irregular -------------------------------------------------------------------------------

def irregular_dxf(rooms, components=None, boundary=None) -> bytes:
    """Room polygons with their names (Hua 2016), and the wall components' centre lines.

    Parameters
    ----------
    rooms : sequence of (name, shapely Polygon, area m²)
        In metres, y to the north.
    components : ComponentSet, optional
        Wall components drawn as centre lines on ``WALLS``.
    boundary : (x0, y0, x1, y1), optional
        The outline (m) on ``BOUNDARY``.
    """
    doc = new_document(IRREGULAR_LAYERS)
    msp = doc.modelspace()
    if boundary is not None:
        _rect(msp, boundary, "BOUNDARY")
    if components is not None:
        for c in components.components:
            for p, q in c.segments():
                msp.add_line(p, q, dxfattribs={"layer": "WALLS"})
    seen = [boundary] if boundary is not None else []
    for name, poly, area in rooms:
        if poly is None or poly.is_empty:
            continue
        for part in getattr(poly, "geoms", [poly]):
            _polygon_rings(msp, part, "ROOMS")
        pt = poly.representative_point()
        _label_room(msp, name, area, (pt.x, pt.y))
        seen.append(poly.bounds)
    return to_bytes(doc, _extents_of(seen) if seen else None)


# ---- Masonry ---------------------------------------------------------------------------------

def assembly_dxf(assembly) -> bytes:
    """Masonry blocks (Whiting et al. 2012) as one MESH each, in 3D model space (m, z up).

    Supports are on ``BLOCKS_SUPPORT``, the other blocks on ``BLOCKS``, cables as lines on
    ``CABLES``. A MESH keeps each block one closed solid with its own polygonal faces, which
    CAD programs show shaded and can convert to a solid.
    """
    doc = new_document(MASONRY_LAYERS)
    msp = doc.modelspace()
    for b in assembly.blocks:
        mesh = msp.add_mesh(dxfattribs={"layer": "BLOCKS_SUPPORT" if b.support else "BLOCKS"})
        with mesh.edit_data() as data:
            data.vertices = [tuple(float(c) for c in v) for v in b.vertices]
            data.faces = [tuple(f) for f in b.faces]
    for c in assembly.cables:
        msp.add_line(tuple(c.start.point), tuple(c.end.point), dxfattribs={"layer": "CABLES"})
    pts = [v for b in assembly.blocks for v in b.vertices]
    extents = None
    if pts:
        extents = tuple(min(p[k] for p in pts) for k in range(3)) + tuple(max(p[k] for p in pts) for k in range(3))
    return to_bytes(doc, extents)
