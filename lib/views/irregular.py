"""Pure views of the Irregular tool (Hua 2016): the document, its edits, scenes and hit tests.

The Irregular tab's work is one document, :class:`IrregularDocument`: the room program (with
its ``scale_m_per_px``), the wall components of the vector mode, and the image of the raster
mode (its name and PNG bytes). Everything here is plain data in, plain data out:

- **Edits** return a new document (or program) and a sentence saying what changed: rooms and
  connections, the scale (the image's width in metres, or a known length between two points,
  :func:`scale_from_width`, :func:`scale_from_length`), and the wall components (add, move,
  rotate, change arm lengths, delete).
- **Scenes** (:func:`scene`) in metres, with the origin at the image's bottom-left pixel and
  y up, as the solver's polygons: the detected regions over the image, the rooms of the shown
  result with their names and areas, the template rectangles of the vector result (Fig. 7f),
  the walls, the selected component and the length being measured. :func:`graph_scene` draws
  the connection graph with whole room names.
- **Hit tests** (:func:`hit_component`): the wall of a component the pointer is on (the handle
  the component tool drags), the nearest one; among walls equally near, the smallest component
  (shortest total wall length). :func:`room_at` picks the smallest room or region containing
  a point.

No widget imports here; ``tests/views/test_views_irregular.py`` exercises this module.
"""
from __future__ import annotations

import base64
import dataclasses
import math
from dataclasses import dataclass, field
from typing import Optional

import shapely

from lib.model import DocumentError, Program
from lib.model.irregular import IrregularDocument  # noqa: F401  (the page imports it from here)
from lib.solvers.irregular import Component, ComponentSet
from lib.solvers.irregular.vector import KINDS
from lib.views.draw import Circle, Poly, Prim, Text, segment

FILLS = ("#f4d9a6", "#b9dcb4", "#a9c8ec", "#efb9cf", "#d9d79a", "#a8dcd6", "#e5c0a0", "#c9b8ea", "#f0a8a0",
         "#b0d0a0", "#d0b0d8", "#a0c0c0")
WALL = "#2b2f3a"
SELECTED = "#e07020"
MEASURE = "#d62828"
DEFAULT_LENGTHS = {"bar": (4.0,), "L": (3.0, 3.0), "T": (2.0, 2.0, 3.0), "cross": (2.0, 2.0, 2.0, 2.0),
                   "quad": (3.0, 2.5)}

def image_bytes(doc: IrregularDocument) -> bytes:
    """The document's image as PNG bytes (``b""`` when it has none)."""
    if not doc.image_png_base64:
        return b""
    try:
        return base64.b64decode(doc.image_png_base64, validate=True)
    except (ValueError, TypeError):
        raise DocumentError("image_png_base64", "the image is not valid base64 text") from None


def with_image(doc: IrregularDocument, name: str, png: bytes) -> IrregularDocument:
    return dataclasses.replace(doc, image_name=name, image_png_base64=base64.b64encode(png).decode("ascii"))


# ---- view state ---------------------------------------------------------------------------------

@dataclass(frozen=True)
class IrregularView:
    """``mode`` "raster" or "vector"; ``regions`` / ``method`` steer the segmentation; ``result``
    the index of the raster result shown; ``selected`` the component picked; ``measure`` the
    points (m) clicked for a known length (0, 1 or 2); ``measuring`` whether clicks measure;
    ``graph_pick`` the room picked in the connection graph."""

    mode: str = "raster"
    regions: int = 18
    method: str = "srm"
    result: int = 0
    selected: Optional[str] = None
    measure: tuple = ()
    measuring: bool = False
    graph_pick: Optional[str] = None
    drag_from: Optional[tuple] = field(default=None, compare=False)


# ---- program edits --------------------------------------------------------------------------------

def _program_with(program: Program, rooms: list[dict], adjacency) -> Program:
    d = program.to_dict()
    d["rooms"] = rooms
    d["adjacency"] = [list(p) for p in adjacency]
    try:
        return Program.from_dict(d)
    except DocumentError as exc:
        raise ValueError(_plain_document_error(exc)) from None


def _plain_document_error(exc: DocumentError) -> str:
    """A program check's message without its field path (``rooms[3].name: …``)."""
    text = str(exc)
    return text.split(": ", 1)[1] if ": " in text and text.split(": ", 1)[0].startswith(("rooms", "adjacency")) \
        else text


def add_room(program: Program) -> tuple[Program, str]:
    """A new 10 m² room ``Room N`` (no template size)."""
    names = {r.name for r in program.rooms}
    n = len(program.rooms) + 1
    while f"Room {n}" in names:
        n += 1
    rooms = [r.to_dict() for r in program.rooms] + [{"name": f"Room {n}", "kind": "room", "area_m2": 10.0}]
    return _program_with(program, rooms, program.adjacency), f"Added Room {n} (10 m²); connect it in the graph"


def optional_length_text(value_m: Optional[float]) -> str:
    """A template width or depth as its field shows it: ``""`` when not set.

    >>> optional_length_text(None), optional_length_text(3.0), optional_length_text(2.75)
    ('', '3', '2.75')
    """
    return "" if value_m is None else f"{float(value_m):g}"


def _optional_length(name: str, label: str, value) -> Optional[float]:
    """A typed template size: blank (or 0) is "not set"; text that is no number is refused."""
    if value is None or (isinstance(value, str) and not value.strip()):
        return None
    try:
        v = float(str(value).strip().replace(",", ".")) if isinstance(value, str) else float(value)
    except ValueError:
        raise ValueError(f"{name}: expected the {label} in metres (or nothing, for none), got {value!r}") from None
    if not math.isfinite(v) or v < 0 or v > 100:
        raise ValueError(f"{name}: expected the {label} in metres from 0 to 100 (or nothing, for none), "
                         f"got {value!r}")
    return v if v > 0 else None


def edit_room(program: Program, name: str, field_name: str, value) -> tuple[Program, str]:
    """Set ``name``, ``area_m2``, ``width_m`` or ``depth_m`` of a room.

    A template width or depth is optional: ``None``, a blank text or 0 clears it ("not set").
    """
    rooms = [r.to_dict() for r in program.rooms]
    try:
        row = next(r for r in rooms if r["name"] == name)
    except StopIteration:
        raise ValueError(f"there is no room named {name!r}") from None
    adjacency = [list(p) for p in program.adjacency]
    if field_name == "name":
        value = str(value).strip()
        if not value:
            raise ValueError("a room needs a name")
        if value != name and value in {r["name"] for r in rooms}:
            raise ValueError(f"there is already a room named {value!r}")
        row["name"] = value
        row["id"] = value
        adjacency = [[value if n == name else n for n in p] for p in adjacency]
        what = f"Renamed {name} to {value}"
    elif field_name == "area_m2":
        try:
            v = float(value)
        except (TypeError, ValueError):
            raise ValueError(f"{name}: expected the area in m², got {value!r}") from None
        if not math.isfinite(v) or v <= 0:
            raise ValueError(f"{name}: expected a positive number, got {value!r}")
        row[field_name] = v
        what = f"{name}: area {v:g} m²"
    elif field_name in ("width_m", "depth_m"):
        label = {"width_m": "template width", "depth_m": "template depth"}[field_name]
        v = _optional_length(name, label, value)
        row[field_name] = v
        what = f"{name}: {label} {v:g} m" if v is not None else f"{name}: no {label} (not set)"
    else:
        raise ValueError(f"a room has no field {field_name!r}")
    return _program_with(program, rooms, adjacency), what


def remove_room(program: Program, name: str) -> tuple[Program, str]:
    if len(program.rooms) <= 1:
        raise ValueError("a program needs at least one room")
    rooms = [r.to_dict() for r in program.rooms if r.name != name]
    if len(rooms) == len(program.rooms):
        raise ValueError(f"there is no room named {name!r}")
    adjacency = [p for p in program.adjacency if name not in p]
    return _program_with(program, rooms, adjacency), f"Removed {name}"


def toggle_connection(program: Program, a: str, b: str) -> tuple[Program, str]:
    if a == b:
        raise ValueError("choose two different rooms")
    pairs = [tuple(p) for p in program.adjacency]
    kept = [p for p in pairs if set(p) != {a, b}]
    connect = len(kept) == len(pairs)
    if connect:
        kept.append((a, b))
    return (_program_with(program, [r.to_dict() for r in program.rooms], kept),
            f"{'Connected' if connect else 'Disconnected'} {a} and {b}")


# ---- scale ------------------------------------------------------------------------------------------

def set_scale(program: Program, m_per_px: float) -> tuple[Program, str]:
    """The program with ``scale_m_per_px`` (m per image pixel)."""
    if not (isinstance(m_per_px, (int, float)) and math.isfinite(m_per_px) and m_per_px > 0):
        raise ValueError(f"expected a positive scale in metres per pixel, got {m_per_px!r}")
    d = program.to_dict()
    d["scale_m_per_px"] = float(m_per_px)
    return Program.from_dict(d), f"Scale {m_per_px:.4g} m per pixel"


def scale_from_width(width_px: int, width_m: float) -> float:
    """m per pixel of an image ``width_px`` wide that shows ``width_m`` metres.

    >>> scale_from_width(400, 20.0)
    0.05
    """
    if not width_px > 0:
        raise ValueError("open an image first")
    if not (math.isfinite(width_m) and width_m > 0):
        raise ValueError(f"expected the image's width in metres (above 0), got {width_m!r}")
    return float(width_m) / float(width_px)


def scale_from_length(a_m, b_m, scale_m_per_px: float, length_m: float) -> float:
    """The new m per pixel when the points ``a_m``, ``b_m`` (in metres at the current scale)
    are really ``length_m`` apart.

    >>> scale_from_length((0, 0), (3, 4), 0.05, 10.0)
    0.1
    """
    d_m = math.dist(a_m, b_m)
    if d_m <= 1e-9:
        raise ValueError("the two points are the same; click the two ends of a known length")
    if not (math.isfinite(length_m) and length_m > 0):
        raise ValueError(f"expected the known length in metres (above 0), got {length_m!r}")
    return scale_m_per_px * float(length_m) / d_m


def scale_text(scale_m_per_px: float, width_px: int = 0, height_px: int = 0) -> str:
    """``"0.05 m per pixel; the image is 15.0 × 10.0 m"``."""
    s = f"{scale_m_per_px:.4g} m per pixel"
    if width_px and height_px:
        s += f"; the image is {width_px * scale_m_per_px:.1f} × {height_px * scale_m_per_px:.1f} m"
    return s


# ---- component edits --------------------------------------------------------------------------------

def add_component(cs: ComponentSet, kind: str) -> tuple[ComponentSet, str]:
    """A new component of ``kind`` in the middle of the outline; returns the set and its id."""
    if kind not in KINDS:
        raise ValueError(f"expected a component kind among {', '.join(KINDS)}, got {kind!r}")
    x0, y0, x1, y1 = cs.boundary_m
    ids = {c.id for c in cs.components}
    k = 1
    while f"{kind}{k}" in ids:
        k += 1
    comp = Component(f"{kind}{k}", kind, round((x0 + x1) / 2, 2), round((y0 + y1) / 2, 2), 0.0, DEFAULT_LENGTHS[kind])
    return dataclasses.replace(cs, components=cs.components + (comp,)), comp.id


def component(cs: ComponentSet, cid: Optional[str]) -> Optional[Component]:
    return next((c for c in cs.components if c.id == cid), None)


def move_component(cs: ComponentSet, cid: str, x_m: float, y_m: float) -> ComponentSet:
    c = component(cs, cid)
    if c is None:
        raise ValueError(f"there is no component {cid!r}")
    return cs.with_component(dataclasses.replace(c, x_m=float(x_m), y_m=float(y_m)))


def rotate_component(cs: ComponentSet, cid: Optional[str], degrees: float) -> ComponentSet:
    c = component(cs, cid)
    if c is None:
        raise ValueError("select a component first (click one of its walls)")
    return cs.with_component(dataclasses.replace(c, angle_deg=(c.angle_deg + degrees) % 360.0))


def set_lengths(cs: ComponentSet, cid: Optional[str], text: str) -> ComponentSet:
    c = component(cs, cid)
    if c is None:
        raise ValueError("select a component first (click one of its walls)")
    try:
        values = tuple(float(v) for v in str(text).replace(";", ",").split(","))
    except ValueError:
        raise ValueError(f"expected arm lengths in metres separated by commas, got {text!r}") from None
    if len(values) != KINDS[c.kind] or not all(0 < v < 100 and math.isfinite(v) for v in values):
        raise ValueError(f"a {c.kind} needs {KINDS[c.kind]} positive lengths under 100 m")
    return cs.with_component(dataclasses.replace(c, lengths_m=values))


def delete_component(cs: ComponentSet, cid: Optional[str]) -> ComponentSet:
    c = component(cs, cid)
    if c is None:
        raise ValueError("select a component first (click one of its walls)")
    return dataclasses.replace(cs, components=tuple(x for x in cs.components if x.id != c.id))


# ---- hit tests ---------------------------------------------------------------------------------------

def _distance_to_segment(x, y, a, b) -> float:
    (ax, ay), (bx, by) = a, b
    dx, dy = bx - ax, by - ay
    L2 = dx * dx + dy * dy
    t = 0.0 if L2 == 0 else max(0.0, min(1.0, ((x - ax) * dx + (y - ay) * dy) / L2))
    return math.hypot(ax + t * dx - x, ay + t * dy - y)


def hit_component(cs: ComponentSet, x: float, y: float, tol_m: float) -> Optional[str]:
    """Id of the component whose wall passes within ``tol_m`` of (x, y): the nearest; among
    walls equally near (within 1 mm), the smallest component (shortest total wall length)."""
    best, key = None, None
    for c in cs.components:
        d = min((_distance_to_segment(x, y, a, b) for a, b in c.segments()), default=math.inf)
        if d <= tol_m:
            k = (round(d, 3), sum(math.dist(a, b) for a, b in c.segments()))
            if key is None or k < key:
                best, key = c.id, k
    return best


def room_at(polygons, x: float, y: float) -> Optional[int]:
    """Index of the smallest polygon containing (x, y), or ``None``."""
    p = shapely.Point(x, y)
    best, area = None, math.inf
    for i, poly in enumerate(polygons):
        if poly is not None and not poly.is_empty and poly.covers(p) and poly.area < area:
            best, area = i, poly.area
    return best


# ---- numbers shown ----------------------------------------------------------------------------------

def shape_errors(layout) -> tuple[tuple[str, ...], str]:
    """Each room's shape error g as shown (two decimals) and their sum G, as shown.

    The table's column and the result's caption both print these strings, so the numbers on
    screen add up: each g is rounded to hundredths once, and G is the sum of those rounded
    hundredths (exact integer arithmetic), not the rounded sum of the unrounded values (which
    differs from what the column adds up to by up to 0.005 per room). G is the sum of the
    rooms' shape costs (eq. 5 or eq. 4, Table 3's "Err sum"); the area term the annealing adds
    is left out, as the column leaves it out.

    Parameters
    ----------
    layout : RasterLayout
        Its rooms' ``shape_cost``.

    Returns
    -------
    (per_room, total)
        ``per_room[k]`` for ``layout.rooms[k]``, and ``total``.

    Examples
    --------
    Three rooms of g = 0.334 each show 0.33 three times, and G = 0.99 (not 1.00):

    >>> from types import SimpleNamespace as R
    >>> shape_errors(R(rooms=[R(shape_cost=0.334)] * 3))
    (('0.33', '0.33', '0.33'), '0.99')
    """
    hundredths = [int(round(100 * float(r.shape_cost))) for r in layout.rooms]
    return tuple(f"{h / 100:.2f}" for h in hundredths), f"{sum(hundredths) / 100:.2f}"


# ---- doors ----------------------------------------------------------------------------------------

DOOR = "#1d7a3a"


@dataclass(frozen=True)
class DoorMark:
    """A door drawn on the result: between rooms ``a`` and ``b``, its two ends (m), and whether
    it is a door drawn in the sketch (True) or one placed in the middle of the shared wall."""

    a: str
    b: str
    ends_m: tuple
    drawn: bool = False


def door_marks(document: IrregularDocument, view: IrregularView, result, seg=None) -> list[DoorMark]:
    """The doors of the required connections of the shown result.

    A connection that a sketch's drawn door joins gets that door where it is drawn (its gap,
    closed for segmentation, :class:`.linework.Door`); any other connection whose rooms share an
    edge gets a door ``Program.door_m[0]`` wide in the middle of the longest stretch of that
    edge (:func:`lib.solvers.irregular.topology.door_segment`). A missing connection gets none:
    the table names it.
    """
    from lib.solvers.irregular.topology import DEFAULT_MAX_GAP_M, door_segment
    rooms = shown_rooms(view, result if view.mode == "raster" else None, result if view.mode == "vector" else None)
    if not rooms:
        return []
    program = document.program
    door_m = program.door_m[0]
    poly = {name: p for name, p, _ in rooms}
    region = {}
    scale = program.scale_m_per_px
    if view.mode == "raster":
        lay = result.layouts[min(view.result, len(result.layouts) - 1)]
        region = {r.name: r.region for r in lay.rooms}
        scale = seg.scale_m_per_px if seg is not None else scale
    drawn = tuple(getattr(seg, "doors", ())) if view.mode == "raster" else ()
    out = []
    for a, b in program.adjacency:
        pa, pb = poly.get(a), poly.get(b)
        if pa is None or pb is None or pa.is_empty or pb.is_empty:
            continue
        mark = None
        for d in drawn:
            if {region.get(a), region.get(b)} == set(d.regions) and \
                    all(shapely.Point(d.centre_m).distance(p) <= DEFAULT_MAX_GAP_M for p in (pa, pb)):
                mark = DoorMark(a, b, (tuple(d.start_m), tuple(d.end_m)), True)
                break
        if mark is None:
            ends = door_segment(pa, pb, door_m, DEFAULT_MAX_GAP_M, 2.0 * scale)
            if ends is not None:
                mark = DoorMark(a, b, ends)
        if mark is not None:
            out.append(mark)
    return out


def door_prims(marks, rooms: dict) -> list[Prim]:
    """A door as a plan shows one: the wall opened (paper-white), a jamb at each end, and the
    leaf swung a quarter turn into the first room with its arc."""
    prims: list[Prim] = []
    for m in marks:
        (ax, ay), (bx, by) = m.ends_m
        L = math.hypot(bx - ax, by - ay)
        if L <= 1e-9:
            continue
        ux, uy = (bx - ax) / L, (by - ay) / L
        nx, ny = -uy, ux
        mid = shapely.Point(0.5 * (ax + bx) + 0.05 * nx, 0.5 * (ay + by) + 0.05 * ny)
        room = rooms.get(m.a)
        if room is not None and not room.is_empty and room.distance(mid) > room.distance(
                shapely.Point(0.5 * (ax + bx) - 0.05 * nx, 0.5 * (ay + by) - 0.05 * ny)):
            nx, ny = -nx, -ny                       # swing into the first room
        prims.append(segment((ax, ay), (bx, by), "#ffffff", 7))
        j = 0.18                                    # jambs: 0.18 m to each side of the wall's centre
        prims.append(segment((ax - j * nx, ay - j * ny), (ax + j * nx, ay + j * ny), WALL, 2.5))
        prims.append(segment((bx - j * nx, by - j * ny), (bx + j * nx, by + j * ny), WALL, 2.5))
        prims.append(segment((ax, ay), (ax + L * nx, ay + L * ny), DOOR, 2))
        arc = tuple((ax + L * (math.cos(t) * nx + math.sin(t) * ux), ay + L * (math.cos(t) * ny + math.sin(t) * uy))
                    for t in [k * math.pi / 24 for k in range(13)])
        prims.append(Poly(arc, stroke=DOOR, width_px=1.2, closed=False, dash=True))
    return prims


# ---- scenes ------------------------------------------------------------------------------------------

def poly_points(poly) -> tuple:
    if poly is None or poly.is_empty:
        return ()
    if poly.geom_type == "MultiPolygon":
        poly = max(poly.geoms, key=lambda g: g.area)
    return tuple((float(x), float(y)) for x, y in poly.exterior.coords[:-1])


def shown_rooms(view: IrregularView, raster_result=None, vector_result=None) -> list:
    """``(name, polygon, label)`` of the rooms of the result shown in ``view.mode``."""
    if view.mode == "raster" and raster_result is not None and raster_result.layouts:
        lay = raster_result.layouts[min(view.result, len(raster_result.layouts) - 1)]
        return [(r.name, r.polygon, f"{r.name} {r.area_m2:.1f} m²") for r in lay.rooms]
    if view.mode == "vector" and vector_result is not None and vector_result.rooms:
        return [(r.name, r.polygon, f"{r.name} {r.area_m2:.1f} m²") for r in vector_result.rooms]
    return []


def scene(document: IrregularDocument, result, view: IrregularView, seg=None, regions=()) -> list[Prim]:
    """What the Irregular canvas shows, in metres (the image behind it is drawn by the page).

    Parameters
    ----------
    document : IrregularDocument
    result : RasterResult or VectorResult or None
        The latest result of the view's mode.
    view : IrregularView
    seg : SegmentResult, optional
        The image's regions (raster mode).
    regions : tuple of Polygon
        The regions the components enclose (vector mode, before synthesis).
    """
    prims: list[Prim] = []
    raster = result if view.mode == "raster" else None
    vector = result if view.mode == "vector" else None
    if view.mode == "raster" and seg is not None:
        for reg in seg.regions:
            pts = poly_points(reg.polygon)
            if pts:
                prims.append(Poly(pts, stroke="#ffffff", width_px=1.5))
                prims.append(Poly(pts, stroke="#303040", width_px=0.8, dash=True))
    cs = document.components
    if view.mode == "vector" and cs is not None:
        x0, y0, x1, y1 = cs.boundary_m
        prims.append(Poly(((x0, y0), (x1, y0), (x1, y1), (x0, y1)), fill="#ffffff"))
        if not (vector and vector.rooms):
            for reg in regions:
                pts = poly_points(reg)
                if pts:
                    prims.append(Poly(pts, fill="#eef2f8", stroke="#c8d0e0", width_px=1))
    rooms = shown_rooms(view, raster, vector)
    # over a sketch the rooms are opaque: the drawing's own labels and strokes inside a room would
    # show through under the room's label (its walls stay in view between the rooms)
    alpha = 1.0 if getattr(seg, "method", "") == "sketch" else 0.85
    for k, (name, poly, label) in enumerate(rooms):
        pts = poly_points(poly)
        if pts:
            prims.append(Poly(pts, fill=FILLS[k % len(FILLS)], stroke=WALL, width_px=1.5, alpha=alpha))
    if view.mode == "vector" and cs is not None:
        if vector and vector.rooms:
            for r in vector.rooms:
                prims.append(Poly(poly_points(r.template), stroke="#b03030", width_px=1.2, dash=True))
            walls = vector.components
        else:
            walls = cs
        x0, y0, x1, y1 = walls.boundary_m
        prims.append(Poly(((x0, y0), (x1, y0), (x1, y1), (x0, y1)), stroke=WALL, width_px=3))
        outline = shapely.box(x0, y0, x1, y1)
        for c in walls.components:
            for a, b in c.segments():
                # walls end at the outline, as in detect_regions; the part outside is faint
                prims.append(segment(a, b, "#c0c6d2", 1.5))
                for part in shapely.get_parts(shapely.LineString([a, b]).intersection(outline)):
                    if part.geom_type == "LineString" and part.length > 0:
                        prims.append(Poly(tuple(part.coords), stroke=WALL, width_px=3, closed=False))
        c = component(cs, view.selected)
        if c is not None and not (vector and vector.rooms):
            prims += [segment(a, b, SELECTED, 5) for a, b in c.segments()]
    if rooms:
        prims += door_prims(door_marks(document, view, result, seg), {name: poly for name, poly, _ in rooms})
    for name, poly, label in rooms:
        if poly is not None and not poly.is_empty:
            p = poly.representative_point()
            prims.append(Text((p.x, p.y), label, size_px=11))
    if view.mode == "raster" and view.measure:
        pts = view.measure
        for q in pts:
            prims.append(Circle(tuple(q), 4, fill=MEASURE))
        if len(pts) == 2:
            prims.append(segment(tuple(pts[0]), tuple(pts[1]), MEASURE, 2, dash=True))
            mid = ((pts[0][0] + pts[1][0]) / 2, (pts[0][1] + pts[1][1]) / 2)
            prims.append(Text(mid, f"{math.dist(pts[0], pts[1]):.2f} m at this scale", color=MEASURE, size_px=12))
    return prims


GRAPH_W, GRAPH_H = 380, 230


def graph_positions(program: Program, width_px: int = GRAPH_W, height_px: int = GRAPH_H) -> dict:
    """Node positions (px) of the connection graph: rooms on an ellipse, in program order."""
    names = [r.name for r in program.rooms]
    n = max(len(names), 1)
    cx, cy = width_px / 2, height_px / 2
    rx, ry = width_px / 2 - 60, height_px / 2 - 28
    return {nm: (cx + rx * math.cos(2 * math.pi * k / n - math.pi / 2),
                 cy + ry * math.sin(2 * math.pi * k / n - math.pi / 2)) for k, nm in enumerate(names)}


def graph_hit(pos: dict, x_px: float, y_px: float, tol_px: float = 16.0) -> Optional[str]:
    best, d0 = None, tol_px
    for n, (px, py) in pos.items():
        d = math.hypot(px - x_px, py - y_px)
        if d <= d0:
            best, d0 = n, d
    return best


def graph_scene(program: Program, pos: dict, pick: Optional[str] = None) -> list[Prim]:
    """The connection graph in pixels (use an identity transform): links, a disc per room,
    and each room's whole name beside its disc (never cut to a few letters)."""
    out: list[Prim] = [segment(pos[a], pos[b], "#7a8499", 1.5) for a, b in program.adjacency]
    for k, r in enumerate(program.rooms):
        out.append(Circle(pos[r.name], 9, fill=FILLS[k % len(FILLS)], stroke=WALL, width_px=1))
        if r.name == pick:
            out.append(Circle(pos[r.name], 13, stroke="#1d4ed8", width_px=3))
    for r in program.rooms:
        x, y = pos[r.name]
        out.append(Text((x, y + 17), r.name, color="#1b1f24", size_px=11))
    return out


class PixelTransform:
    """Identity ``to_screen`` for scenes already in pixels (the graph)."""

    scale_px_per_m = 1.0

    @staticmethod
    def to_screen(x, y):
        return x, y
